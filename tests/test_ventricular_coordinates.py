"""Ventricular coordinates (t, l, phi): analytic on Land et al. 2015's ellipsoid (recovering the
(t, u, v) that built a point), the metric against finite differences, the mesh (Laplace + long
axis) coordinates against the analytic ones, convergence of the Laplace t, 1 rank = 2 ranks."""
import numpy as np
import pytest
from mpi4py import MPI

from emsolver.geometry.lv_ellipsoid import LVEllipsoid, lv_ellipsoid
from emsolver.geometry.refine import refine_uniformly
from emsolver.ventricular.coordinates import (EllipsoidCoordinates, LongAxis, MeshCoordinates,
                                              marker_nodes)

SHAPE = LVEllipsoid(mesh_size=3.0)          # Land 2015 sizes (mm); meshes in cm


def land_samples(n=400, seed=1, t=None):
    """Random (t, u, v) in the wall: u from just off the apex to the base of its level."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(0.0, 1.0, n) if t is None else np.full(n, t)
    u_base = -np.arccos(SHAPE.z_base / SHAPE.radii(t)[1])
    u = -np.pi + (u_base + np.pi) * rng.uniform(0.02, 1.0, n)
    v = rng.uniform(-np.pi, np.pi, n)
    return t, u, v


@pytest.mark.serial
def test_ellipsoid_recovers_land_parameters_and_axial_coordinates():
    c = EllipsoidCoordinates(SHAPE, scale=0.1)
    t, u, v = land_samples()
    x = c.land_point(t, u, v)
    t2, u2, v2 = c.land_parameters(x)
    np.testing.assert_allclose(t2, t, atol=1e-12)
    np.testing.assert_allclose(u2, u, atol=1e-9)
    np.testing.assert_allclose(np.angle(np.exp(1j * (v2 - v))), 0.0, atol=1e-9)
    # l: the z-based coordinate from the epicardial apex (z = -2 cm) to the base (z = 0.5 cm)
    tt, l, phi = c.at(x)
    np.testing.assert_allclose(tt, t, atol=1e-12)
    np.testing.assert_allclose(l, (SHAPE.radii(t)[1] * np.cos(u) + 20.0) / 25.0, atol=1e-12)
    # phi from anterior (+y) towards septal (+x); x = r sin(u) cos(v) with sin(u) < 0
    expected = np.degrees(np.arctan2(-np.cos(v), -np.sin(v)))
    np.testing.assert_allclose(np.angle(np.exp(1j * np.radians(phi - expected))), 0.0, atol=1e-9)
    assert c.l_cavity == pytest.approx(3.0 / 25.0)        # the endocardial apex z = -1.7 cm


@pytest.mark.serial
def test_metric_is_the_gradient_of_the_coordinates():
    """|grad t| (implicit-function formula), |grad l| = 1/L and rho against central
    differences of the coordinates themselves."""
    c = EllipsoidCoordinates(SHAPE, scale=0.1)
    x = c.land_point(*land_samples(n=100, seed=2))
    x = x[np.hypot(x[:, 0], x[:, 1]) > 0.2]
    g_t, g_l, rho = c.metric(x)
    eps = 1e-6
    for k, (name, ref) in enumerate((("t", g_t), ("l", g_l))):
        grad = np.column_stack([
            (c.at(x + eps * e)[k] - c.at(x - eps * e)[k]) / (2 * eps) for e in np.eye(3)])
        np.testing.assert_allclose(np.linalg.norm(grad, axis=1), ref, rtol=1e-5, err_msg=name)
    phi = lambda y: np.radians(c.at(y)[2])
    grad = np.column_stack([np.angle(np.exp(1j * (phi(x + eps * e) - phi(x - eps * e)))) / (2 * eps)
                            for e in np.eye(3)])
    np.testing.assert_allclose(np.linalg.norm(grad, axis=1), 1.0 / rho, rtol=1e-5)


def test_long_axis_sense_and_bad_directions():
    ax = LongAxis((0.0, 0.0, -2.0), (0.0, 0.0, 0.5))
    l, phi, rho = ax.axial(np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.5]]))
    np.testing.assert_allclose(l, [0.8, 0.8, 1.0])
    np.testing.assert_allclose(phi, [0.0, 90.0, 180.0])       # anterior +y, septal +x
    with pytest.raises(ValueError, match="anterior"):
        LongAxis((0, 0, -2.0), (0, 0, 0.5), anterior=(0, 0, 1.0)).frame()
    with pytest.raises(ValueError, match="septal"):
        LongAxis((0, 0, -2.0), (0, 0, 0.5), septal=(0, 2.0, 1.0)).frame()


@pytest.fixture(scope="module")
def lv_meshes():
    coarse = lv_ellipsoid(SHAPE, unit="cm", comm=MPI.COMM_WORLD)
    return [refine_uniformly(coarse, r) for r in range(3)]


def test_mesh_coordinates_on_the_ellipsoid_mesh(lv_meshes):
    """l and phi (long axis from the mesh: apex node, BASE centroid) equal the analytic ones to
    round-off, l_cavity too. The Laplace t is a different coordinate (harmonic, Bayer 2012)
    than Land's (linear radii); it matches on ENDO/EPI and differs inside the wall (measured:
    mean 0.11 at Land's t = 0.5, like concentric spheres' 1/r profile), see the next test."""
    geo = lv_meshes[1]
    ana, mc = EllipsoidCoordinates(SHAPE, 0.1), MeshCoordinates(geo)
    np.testing.assert_allclose(mc.axis.apex, (0.0, 0.0, -2.0), atol=1e-12)
    np.testing.assert_allclose(mc.axis.base_centroid, (0.0, 0.0, 0.5), atol=1e-6)
    assert mc.l_cavity == pytest.approx(ana.l_cavity, abs=1e-9)
    x = geo.mesh.geometry.x
    t_a, l_a, phi_a = ana.at(x)
    t_m, l_m, phi_m = mc.at(x)
    np.testing.assert_allclose(l_m, l_a, atol=1e-6)
    off_axis = np.hypot(x[:, 0], x[:, 1]) > 0.05
    np.testing.assert_allclose(np.angle(np.exp(1j * np.radians(phi_m - phi_a)))[off_axis], 0.0,
                               atol=1e-6)
    # a given apex point (ventricle.apex) replaces the farthest node
    np.testing.assert_allclose(MeshCoordinates(geo, apex=(0.0, 0.0, -1.9)).at(x)[1],
                               np.clip((x[:, 2] + 1.9) / 2.4, 0, 1), atol=1e-6)
    for name, value in (("ENDO", 0.0), ("EPI", 1.0)):
        nodes = marker_nodes(geo, name)
        np.testing.assert_allclose(t_m[nodes], value, atol=1e-8)
    # gmsh's boundary nodes lie on the CAD surfaces (refined ones on the flat facets do not)
    coarse = lv_meshes[0]
    for name, value in (("ENDO", 0.0), ("EPI", 1.0)):
        nodes = marker_nodes(coarse, name)
        np.testing.assert_allclose(ana.transmural(coarse.mesh.geometry.x[nodes]), value,
                                   atol=1e-7)


@pytest.mark.serial
def test_laplace_transmural_converges_under_refinement(lv_meshes):
    """At mid-wall points, |t_h - t_h/4| falls by more than 4x from h to h/2 (P1: O(h^2))."""
    ana = EllipsoidCoordinates(SHAPE, 0.1)
    x = ana.land_point(*land_samples(n=200, seed=3, t=0.5))
    t = [MeshCoordinates(g).transmural(x) for g in lv_meshes]
    e0, e1 = np.abs(t[0] - t[2]).mean(), np.abs(t[1] - t[2]).mean()
    assert e1 < 0.25 * e0, (e0, e1)
    assert 0.05 < np.abs(t[2] - 0.5).mean() < 0.15      # Laplace vs Land: a modelling gap


@pytest.mark.skipif(MPI.COMM_WORLD.size == 1, reason="compares this run's ranks with one rank")
def test_two_ranks_give_the_serial_coordinates():
    """The coordinates at each rank's nodes equal those of the whole mesh solved on one rank
    (an unrefined mesh: gmsh makes it on one rank, so both runs have the same cells)."""
    shape = LVEllipsoid(mesh_size=2.0)
    geo = lv_ellipsoid(shape, unit="cm", comm=MPI.COMM_WORLD)
    mc = MeshCoordinates(geo)
    x = geo.mesh.geometry.x
    serial = MeshCoordinates(lv_ellipsoid(shape, unit="cm", comm=MPI.COMM_SELF))
    (t, l, phi), (t1, l1, phi1) = mc.at(x), serial.at(x)
    np.testing.assert_allclose(t, t1, atol=1e-8)
    np.testing.assert_allclose(l, l1, atol=1e-8)
    # phi as arc length (cm): near the axis the angle itself is ill-conditioned
    rho = mc.metric(x)[2]
    np.testing.assert_allclose(rho * np.angle(np.exp(1j * np.radians(phi - phi1))), 0.0, atol=1e-8)
    np.testing.assert_allclose(mc.metric(x)[0], serial.metric(x)[0], rtol=1e-6)
    assert mc.l_cavity == pytest.approx(serial.l_cavity, abs=1e-12)
