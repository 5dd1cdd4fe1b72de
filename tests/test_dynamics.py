"""Elastodynamics (generalized-alpha, Chung & Hulbert 1993) and the viscous stress of the
cardiac elastodynamics benchmark (issue 26 items 2 and 4), against closed forms:

* a bar in uniaxial strain (rollers on its sides), fixed at x = 0 and free at x = L, started in
  its fundamental mode u = A sin(k x), k = pi/(2L), oscillates as A sin(k x) cos(omega t) with
  omega = k sqrt(M/rho), M the small-strain P-wave modulus of the law (isotropic Guccione
  C/2 (exp(b E:E) - 1) plus K (J - 1)^2: mu = C b/2, lambda = 2 K, M = 2 K + C b); the tip's
  error falls as dt^2 (the observed order is printed);
* rho_inf = 1 (the trapezoidal rule) conserves the energy, rho_inf < 1 damps modes with
  omega dt >> 1 by rho_inf per step (CH's spectral radius at infinite frequency);
* with the viscous stress S_v = eta E_dot the mode decays as exp(-eta k^2 t / (2 rho))
  (the modal equation rho a + eta k^2 v + M k^2 u = 0);
* a dashpot on the free end reflects waves by the plane-wave impedance ratio;
* quasi-static, a homogeneously stretched block creeping under a constant pull obeys the
  ODE lambda (S_e(lambda) + eta lambda lambda_dot) = -p (scipy's solve_ivp as the reference);
* 2 ranks give the 1-rank (COMM_SELF) history on each rank;
* Taylor-Hood keeps its constraint, the bordered solve its cavity volume, at the end of the
  step u_{n+1};
* a coupled run built from [mechanics.dynamics] is the quasi-static one at tissue scale;
* a bad choice of the integrator is rejected, naming the key, before compute.
"""
import math

import numpy as np
import pytest
import ufl
from dolfinx import fem, la
from dolfinx import mesh as dmesh
from mpi4py import MPI
from test_coupled import tiny

from emsolver.mechanics.elastodynamics import Inertia, Viscosity
from emsolver.mechanics.solver import MechanicsSolver, Pressure, Roller
from emsolver_forms import kinematics
from emsolver_forms.dynamics import GeneralizedAlpha, density_in_code_units
from emsolver_forms.materials import CardiacMaterial, Guccione, VolumetricPenalty

# isotropic Guccione (b_f = b_t = b_fs = b: W = C/2 (exp(b E:E) - 1)) and the bulk penalty
C_G, B_G, K_V = 10.0, 1.0, 45.0
MODULUS = 2 * K_V + C_G * B_G            # kPa: M = lambda + 2 mu of the linearised law
MATERIAL = CardiacMaterial(Guccione(C=C_G, b_f=B_G, b_t=B_G, b_fs=B_G),
                           VolumetricPenalty(K_V), None)
RHO = density_in_code_units(1000.0)      # kg/m^3 -> kPa ms^2/cm^2 (= 100)
L, H = 1.0, 0.25                         # cm
K_WAVE = math.pi / (2 * L)
OMEGA = K_WAVE * math.sqrt(MODULUS / RHO)    # 1/ms: pi/2, a period of 4 ms
AMPLITUDE = 1e-5                         # cm: strains ~2e-5, the law linear to ~1e-5
# (J - 1 ~ 1e-5 carries a round-off of 1e-16: relative 1e-11, below rtol)
TIGHT = {"snes_rtol": 1e-9, "snes_atol": 1e-15}   # nodal forces ~1e-5 here


def _bar(comm, n=8):
    return dmesh.create_box(comm, [[0, 0, 0], [L, H, H]], [n, 1, 1], dmesh.CellType.hexahedron)


def _uniaxial_bcs():
    return [Roller("left", 0), Roller("front", 1), Roller("back", 1),
            Roller("bottom", 2), Roller("top", 2)]


def _vibrating_bar(comm, dt, steps, rho_inf=1.0, eta=None, amplitude=AMPLITUDE, scheme=None):
    """The bar started in its fundamental mode; returns (solver, times, tip u_x, energies)."""
    mesh = _bar(comm)
    scheme = scheme or GeneralizedAlpha.from_spectral_radius(rho_inf)
    solver = MechanicsSolver(mesh, MATERIAL, fibre=(1, 0, 0), sheet=(0, 1, 0),
                             bcs=_uniaxial_bcs(), degree=2, petsc_options=TIGHT,
                             inertia=Inertia(RHO, dt, scheme),
                             viscosity=None if eta is None else Viscosity(eta))
    solver.u.interpolate(lambda x: np.stack([amplitude * np.sin(K_WAVE * x[0]),
                                             0 * x[0], 0 * x[0]]))
    # the mode's acceleration -omega^2 u (and, viscous, -eta k^2 v/rho = 0 at rest)
    solver.acceleration.interpolate(lambda x: np.stack(
        [-OMEGA ** 2 * amplitude * np.sin(K_WAVE * x[0]), 0 * x[0], 0 * x[0]]))
    dx = ufl.Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
    F = kinematics.deformation_gradient(solver.u)
    C = kinematics.right_cauchy_green(F)
    energy = fem.form(MATERIAL.strain_energy(C, solver.a0, solver.t0) * dx
                      + 0.5 * RHO * ufl.inner(solver.velocity, solver.velocity) * dx)

    def total():
        return comm.allreduce(fem.assemble_scalar(energy), MPI.SUM)

    times, tip, energies = [0.0], [solver.displacement_at((L, H / 2, H / 2))[0]], [total()]
    for n in range(1, steps + 1):
        solver.solve(t=n * dt, step=n)
        times.append(n * dt)
        tip.append(solver.displacement_at((L, H / 2, H / 2))[0])
        energies.append(total())
    return solver, np.array(times), np.array(tip), np.array(energies)


@pytest.mark.serial   # a closed-form check; parallel runs are tested apart
@pytest.mark.parametrize("rho_inf", [1.0, 0.5])
def test_bar_vibrates_at_its_analytic_frequency_second_order_in_dt(rho_inf):
    period = 2 * math.pi / OMEGA
    errors = []
    for steps in (20, 40, 80):
        dt = period / steps
        _, t, tip, _ = _vibrating_bar(MPI.COMM_WORLD, dt, steps, rho_inf)
        errors.append(np.max(np.abs(tip - AMPLITUDE * np.cos(OMEGA * t))) / AMPLITUDE)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    print(f"rho_inf {rho_inf}: tip errors over one period {errors}, observed orders {orders}")
    assert errors[-1] < 5e-3                 # the analytic frequency, to the time error
    assert np.all(orders > 1.9) and np.all(orders < 2.2)


def _modal_energies(scheme, omega_dt, steps):
    """Energy (u^2 + v^2/omega^2)/2 of u'' + omega^2 u = 0 from u = 1, v = 0, a = -omega^2,
    stepped by Chung & Hulbert's equations written out for one mode (time in 1/omega)."""
    am, af, b, g, h = scheme.alpha_m, scheme.alpha_f, scheme.beta, scheme.gamma, omega_dt
    u, v, a = 1.0, 0.0, -1.0
    out = [0.5]
    for _ in range(steps):
        # (1 - am) a1 + am a + (1 - af) u1 + af u = 0, u1 = u + h v + h^2 ((1/2 - b) a + b a1)
        a1 = -(am * a + af * u + (1 - af) * (u + h * v + h * h * (0.5 - b) * a)) \
            / ((1 - am) + (1 - af) * h * h * b)
        u, v, a = (u + h * v + h * h * ((0.5 - b) * a + b * a1),
                   v + h * ((1 - g) * a + g * a1), a1)
        out.append(0.5 * (u * u + v * v))
    return np.array(out) / out[0]


@pytest.mark.serial   # a closed-form check; parallel runs are tested apart
def test_energy_conserved_at_rho_inf_1_high_modes_damped_below():
    # omega dt = 100 for the fundamental mode (the others have more): the amplification of
    # generalized-alpha tends to rho_inf there (CH eq. 25's spectral radius at infinite
    # frequency), and it is 1 for rho_inf = 1 at any omega dt
    dt = 100.0 / OMEGA
    _, _, _, e1 = _vibrating_bar(MPI.COMM_WORLD, dt, 4, rho_inf=1.0)
    drift = np.max(np.abs(e1 - e1[0])) / e1[0]
    print(f"rho_inf 1: energy drift {drift}")
    assert drift < 1e-5, drift
    scheme = GeneralizedAlpha.from_spectral_radius(0.5)
    _, _, _, e = _vibrating_bar(MPI.COMM_WORLD, dt, 12, scheme=scheme)
    modal = _modal_energies(scheme, 100.0, 12)
    per_step = (e[-1] / e[-3]) ** 0.25          # amplitude ratio per step (energy ~ amp^2)
    print(f"rho_inf 0.5: E/E0 {e / e[0]} (one mode: {modal}), last ratio per step {per_step}")
    assert np.allclose(e / e[0], modal, rtol=1e-3, atol=0)
    assert np.all(np.diff(e[1:]) < 0) and abs(per_step - 0.5) < 0.05
    scheme = GeneralizedAlpha.from_spectral_radius(0.0)
    _, _, _, e0 = _vibrating_bar(MPI.COMM_WORLD, dt, 4, scheme=scheme)
    print(f"rho_inf 0: E/E0 {e0 / e0[0]} (one mode: {_modal_energies(scheme, 100.0, 4)})")
    assert np.allclose(e0 / e0[0], _modal_energies(scheme, 100.0, 4), rtol=1e-3, atol=0)
    assert e0[-1] < 1e-6 * e0[1]            # annihilated in a few steps


@pytest.mark.serial   # a closed-form check; parallel runs are tested apart
def test_viscous_bar_decays_at_the_analytic_rate():
    eta = 2.0                                   # kPa ms: zeta = eta k^2 / (2 rho omega) ~ 0.016
    decay = eta * K_WAVE ** 2 / (2 * RHO)       # 1/ms
    omega_d = math.sqrt(OMEGA ** 2 - decay ** 2)
    period = 2 * math.pi / OMEGA
    steps = 160
    dt = 2 * period / steps
    solver, t, tip, _ = _vibrating_bar(MPI.COMM_WORLD, dt, steps, rho_inf=1.0, eta=eta)
    exact = AMPLITUDE * np.exp(-decay * t) * (np.cos(omega_d * t)
                                              + decay / omega_d * np.sin(omega_d * t))
    error = np.max(np.abs(tip - exact)) / AMPLITUDE
    undamped = np.max(np.abs(tip - AMPLITUDE * np.cos(OMEGA * t))) / AMPLITUDE
    print(f"viscous bar: error {error}, distance from the undamped solution {undamped}")
    # 2 periods at 80 steps a period: the time error of the undamped bar is 2.5e-3 a period
    assert error < 0.05 * undamped and error < 6e-3


@pytest.mark.serial   # a closed-form check; parallel runs are tested apart
def test_dashpot_on_the_integrators_velocity_absorbs_as_a_plane_wave_impedance():
    """A dashpot eta on the bar's free end reflects a plane wave by R = (Z - eta)/(Z + eta),
    Z = sqrt(M rho) the impedance. The mode at rest splits into two waves of half the energy:
    the right-going one meets the end in 0 < t < L/c, the left-going one after its reflection at
    x = 0 in L/c < t < 2L/c, and the first reflection returns in 2L/c < t < 3L/c, so
    E(3L/c)/E_0 = R^2/2 + R^4/2 (0 for the matched eta = Z). rho_inf = 0.5: the velocity is the
    integrator's v_{n+1-alpha_f}, not (u - u_prev)/dt."""
    from emsolver.mechanics.solver import Spring

    impedance = math.sqrt(MODULUS * RHO)           # kPa ms/cm (c = 1 cm/ms)
    dt, steps = 0.02, 150                          # 3 ms = 3 L/c
    for eta in (impedance, impedance / 2):
        mesh = _bar(MPI.COMM_WORLD, 16)
        solver = MechanicsSolver(
            mesh, MATERIAL, fibre=(1, 0, 0), sheet=(0, 1, 0), degree=2,
            # the waves leave: atol 1e-8 of the initial nodal forces, above round-off
            petsc_options={"snes_rtol": 1e-9, "snes_atol": 1e-13},
            bcs=_uniaxial_bcs() + [Spring("right", 0.0, "full", dashpot=eta, dt=dt)],
            inertia=Inertia(RHO, dt, GeneralizedAlpha.from_spectral_radius(0.5)))
        solver.u.interpolate(lambda x: np.stack([AMPLITUDE * np.sin(K_WAVE * x[0]),
                                                 0 * x[0], 0 * x[0]]))
        solver.acceleration.interpolate(lambda x: np.stack(
            [-OMEGA ** 2 * AMPLITUDE * np.sin(K_WAVE * x[0]), 0 * x[0], 0 * x[0]]))
        dx = ufl.Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
        C = kinematics.right_cauchy_green(kinematics.deformation_gradient(solver.u))
        energy = fem.form(MATERIAL.strain_energy(C, solver.a0, solver.t0) * dx
                          + 0.5 * RHO * ufl.inner(solver.velocity, solver.velocity) * dx)
        e0 = MPI.COMM_WORLD.allreduce(fem.assemble_scalar(energy), MPI.SUM)
        for _ in range(steps):
            solver.solve()
        left = MPI.COMM_WORLD.allreduce(fem.assemble_scalar(energy), MPI.SUM) / e0
        R = (impedance - eta) / (impedance + eta)
        expected = R ** 2 / 2 + R ** 4 / 2
        print(f"dashpot {eta:.4g} kPa ms/cm: E(3 ms)/E0 = {left:.6g}, plane waves {expected:.6g}")
        if R == 0:
            assert left < 1e-5
        else:
            assert left == pytest.approx(expected, rel=5e-3)


def _uniaxial_stress(lam):
    """S_11 of the law under F = diag(lam, 1, 1): C b E exp(b E^2) + 2 K (lam - 1)/lam. With
    P_11 = lam S_11 = -p on the pulled face and S = S_e + eta E_dot, E_dot_11 = lam lam_dot:
    lam_dot = (-p/lam - S_e)/(eta lam)."""
    E = 0.5 * (lam ** 2 - 1)
    return C_G * B_G * E * np.exp(B_G * E ** 2) + 2 * K_V * (lam - 1) / lam


@pytest.mark.serial   # a closed-form check; parallel runs are tested apart
def test_quasi_static_viscous_creep_against_the_ode():
    from scipy.integrate import solve_ivp

    eta, p, t_end = 200.0, -20.0, 10.0          # kPa ms, kPa (a pull), ms: tau ~ eta/M = 2 ms
    lam_ode = solve_ivp(lambda t, y: (-p / y - _uniaxial_stress(y)) / (eta * y),
                        (0, t_end), [1.0], rtol=1e-12, atol=1e-14, dense_output=True).sol
    errors = []
    for steps in (20, 40, 80):
        dt = t_end / steps
        mesh = dmesh.create_box(MPI.COMM_WORLD, [[0, 0, 0], [1, 1, 1]], [1, 1, 1],
                                dmesh.CellType.hexahedron)
        solver = MechanicsSolver(mesh, MATERIAL, fibre=(1, 0, 0), sheet=(0, 1, 0),
                                 bcs=_uniaxial_bcs(), loads=[Pressure("right", p)],
                                 petsc_options=TIGHT, viscosity=Viscosity(eta, dt))
        err = 0.0
        for n in range(1, steps + 1):
            solver.solve()
            lam = 1 + solver.displacement_at((1.0, 0.5, 0.5))[0]
            err = max(err, abs(lam - lam_ode(n * dt)[0]))
        errors.append(err)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    print(f"creep: stretch errors {errors}, observed orders {orders} (backward Euler: 1)")
    assert np.all(orders > 0.9) and np.all(orders < 1.1)
    assert lam_ode(t_end)[0] > 1.1               # a large stretch: the law's nonlinearity


@pytest.mark.skipif(MPI.COMM_WORLD.size == 1, reason="compares this run's ranks with one rank")
def test_two_ranks_give_the_serial_history():
    """The bar (viscous, rho_inf = 0.8) on COMM_WORLD and on COMM_SELF: the same tip history
    to the Newton tolerance."""
    dt = 0.4
    kw = {"rho_inf": 0.8, "eta": 1.0, "amplitude": 1e-4}
    _, _, tip, e = _vibrating_bar(MPI.COMM_WORLD, dt, 8, **kw)
    _, _, tip_1, e_1 = _vibrating_bar(MPI.COMM_SELF, dt, 8, **kw)
    assert np.allclose(tip, tip_1, rtol=0, atol=1e-9 * 1e-4)
    assert np.allclose(e, e_1, rtol=1e-7)


def test_taylor_hood_constraint_holds_at_the_end_of_the_step():
    """Incompressible with inertia: int q (J - 1) dX vanishes at u_{n+1} (to the Newton
    tolerance), not at the generalized-alpha state u_{n+1-alpha_f} (forms/dynamics.py)."""
    from emsolver_forms.materials import Incompressible

    mesh = dmesh.create_box(MPI.COMM_WORLD, [[0, 0, 0], [1, 1, 1]], [2, 2, 2],
                            dmesh.CellType.hexahedron)
    material = CardiacMaterial(Guccione(C=C_G, b_f=B_G, b_t=B_G, b_fs=B_G), Incompressible(),
                               None)
    scheme = GeneralizedAlpha.from_spectral_radius(0.5)
    solver = MechanicsSolver(mesh, material, fibre=(1, 0, 0), sheet=(0, 1, 0), degree=2,
                             bcs=[Roller("left", 0), Roller("front", 1), Roller("bottom", 2)],
                             loads=[Pressure("right", -2.0)], petsc_options={"snes_rtol": 1e-11},
                             inertia=Inertia(RHO, 0.5, scheme))
    u_n = fem.Function(solver.V)
    for n in range(1, 4):
        u_n.x.array[:] = solver.u.x.array
        solver.solve(t=0.5 * n, step=n)
    q = ufl.TestFunction(solver.Q)

    def constraint(u):
        vec = fem.assemble_vector(fem.form(
            q * (ufl.det(kinematics.deformation_gradient(u)) - 1)
            * ufl.dx(metadata={"quadrature_degree": 4})))       # the solver's (2 x degree)
        vec.scatter_reverse(la.InsertMode.add)
        return np.sqrt(mesh.comm.allreduce(
            float(np.sum(vec.array[:solver.Q.dofmap.index_map.size_local] ** 2)), MPI.SUM))

    at_end = constraint(solver.u)
    at_alpha = constraint((1 - scheme.alpha_f) * solver.u + scheme.alpha_f * u_n)
    stretch = solver.displacement_at((1.0, 0.5, 0.5))[0]
    print(f"|int q (J - 1)|: {at_end:.3g} at u_(n+1), {at_alpha:.3g} at u_(n+1-alpha_f); "
          f"u_x(1) = {stretch:.4g}")
    assert abs(stretch) > 1e-3              # it moves
    assert at_end < 1e-11 and at_alpha > 1e6 * at_end


def test_build_rates_from_the_config():
    from emsolver.app.build import build_rates
    from emsolver.app.loading import config_from_dict

    cfg = config_from_dict({"mechanics": {"dynamics": {"enabled": True, "viscosity": 100.0}}})
    rates = build_rates(cfg)
    inertia, viscosity = rates["inertia"], rates["viscosity"]
    assert inertia.density == pytest.approx(100.0)       # 1000 kg/m^3 in kPa ms^2/cm^2
    # the default rho_inf = 2/3 is the benchmark's alpha_m = 0.2, alpha_f = 0.4
    assert inertia.scheme.alpha_m == pytest.approx(0.2) and inertia.scheme.alpha_f == \
        pytest.approx(0.4)
    assert inertia.dt == cfg.case.dt * cfg.case.mechanics_every and viscosity.eta == 100.0
    off = build_rates(config_from_dict({}))
    assert off == {"inertia": None, "viscosity": None}


BAD = [
    ({"alpha_m": 0.5, "alpha_f": 0.4}, "mechanics.dynamics.alpha_m"),   # alpha_m > alpha_f
    ({"alpha_m": 0.2, "alpha_f": 0.6}, "mechanics.dynamics.alpha_f"),   # alpha_f > 1/2
    ({"alpha_m": 0.2}, "mechanics.dynamics.alpha_m: give alpha_m and alpha_f together"),
    ({"rho_inf": 1.5}, "mechanics.dynamics.rho_inf"),
    ({"density": 0.0}, "mechanics.dynamics.density"),
    ({"viscosity": -1.0}, "mechanics.dynamics.viscosity"),
    ({"beta": 0.3}, "unknown key 'mechanics.dynamics.beta'"),
]


@pytest.mark.parametrize("table, message", BAD, ids=[b[1] for b in BAD])
def test_bad_dynamics_config_rejected(table, message):
    from emsolver.app.loading import config_from_dict
    from emsolver.config import ConfigError

    with pytest.raises(ConfigError) as e:
        config_from_dict({"mechanics": {"dynamics": table}})
    assert message in str(e.value)
    if "alpha" in message and "together" not in message:
        assert "Chung & Hulbert" in str(e.value)


def test_bad_scheme_rejected_by_the_solver_specs():
    with pytest.raises(ValueError, match="alpha_f = 0.6 > 1/2"):
        GeneralizedAlpha.from_alphas(0.2, 0.6)
    with pytest.raises(ValueError, match="rho_inf"):
        GeneralizedAlpha.from_spectral_radius(-0.1)
    with pytest.raises(ValueError, match="beta"):
        Inertia(RHO, 1.0, GeneralizedAlpha(0.2, 0.4, 0.2, 0.7))
    with pytest.raises(ValueError, match="density"):
        Inertia(0.0, 1.0)
    with pytest.raises(ValueError, match="needs dt"):
        MechanicsSolver(_bar(MPI.COMM_WORLD, 2), MATERIAL, fibre=(1, 0, 0), sheet=(0, 1, 0),
                        viscosity=Viscosity(1.0))


@pytest.mark.serial   # the numbers; 2 ranks = 1 rank: test_two_ranks_give_the_serial_history
def test_a_coupled_run_with_inertia_is_the_quasi_static_one_at_tissue_scale():
    """[mechanics.dynamics] through the config, the builder and the coupled solver: in the
    2 mm tissue of tests/test_coupled.py the elastic waves cross in ~0.1 ms, far below the
    ~20 ms of the contraction, so inertia changes the displacement by ~(0.1/20)^2 relative;
    viscosity (eta 100 kPa ms, a relaxation time eta/K ~ 0.3 ms) delays it by about 1 %."""
    peaks = {}
    for name, extra in (("quasi-static", []), ("inertia", ["mechanics.dynamics.enabled=true"]),
                        ("viscous", ["mechanics.dynamics.enabled=true",
                                     "mechanics.dynamics.viscosity=100.0"])):
        s = tiny("case.scenario=S1", *extra)
        for _ in range(300):
            s.step()
        mech = s.mechanics
        assert ("velocity" in mech.state()) == (name != "quasi-static")
        peaks[name] = MPI.COMM_WORLD.allreduce(float(np.abs(mech.u.x.array).max()), MPI.MAX)
    inertia = abs(peaks["inertia"] / peaks["quasi-static"] - 1)
    viscous = abs(peaks["viscous"] / peaks["quasi-static"] - 1)
    print(f"peak |u| {peaks}: inertia {inertia:.2e}, viscosity {viscous:.2e} relative")
    assert peaks["quasi-static"] > 1e-5           # it contracts by 30 ms
    assert 0 < inertia < 1e-3 and 1e-3 < viscous < 0.1


def test_volume_constrained_solve_holds_the_end_of_step_volume_with_inertia():
    """The bordered cavity-volume solve (circulation/constrained.py) with inertia: V(u_{n+1})
    is the target to the constraint's tolerance at every step, while the cavity of the
    generalized-alpha state u_{n+1-alpha_f} is not (forms/dynamics.py; fenicsx-pulse PR 197)."""
    from emsolver.circulation import VolumeConstrainedSolve
    from emsolver.fibres.rule_based import lv_rule
    from emsolver.geometry.lv_ellipsoid import LVEllipsoid, lv_ellipsoid
    from emsolver.mechanics.cavity import CavityVolume
    from emsolver.mechanics.solver import Fixed
    from emsolver_forms.materials import ActiveSecondPiolaFibreStress

    shape = LVEllipsoid(mesh_size=6.0)
    g = lv_ellipsoid(shape, unit="cm", comm=MPI.COMM_WORLD)
    micro = lv_rule(g, 60.0, -60.0, space=("Quadrature", 2), ellipsoid=shape)
    material = CardiacMaterial(Guccione(C=2.0, b_f=8.0, b_t=2.0, b_fs=4.0),
                               VolumetricPenalty(K=1000.0), ActiveSecondPiolaFibreStress())
    Ta = fem.Function(fem.functionspace(g.mesh, ("DG", 0)))
    base, endo = (g.facet_tags.find(g.marker(n)) for n in ("BASE", "ENDO"))
    scheme = GeneralizedAlpha.from_spectral_radius(2 / 3)     # the benchmark's 0.2, 0.4
    solver = MechanicsSolver(g.mesh, material, fibre=micro.f0, bcs=[Fixed(base)],
                             loads=[Pressure(endo, 0.0)], active_tension=Ta, degree=1,
                             quadrature_degree=2, inertia=Inertia(RHO, 1.0, scheme))
    cavity = CavityVolume(g, solver.u)
    solver.pressures[0].value = 1.0
    solver.solve()
    V_filled = cavity()
    constrained = VolumeConstrainedSolve(solver, cavity, 0, volume_rtol=1e-10)
    u_n = fem.Function(solver.V)
    alpha_u = fem.Function(solver.V)
    alpha_cavity = CavityVolume(g, alpha_u)
    gaps = []
    for T in (10.0, 20.0, 30.0):
        Ta.x.array[:] = T
        u_n.x.array[:] = solver.u.x.array
        info = constrained.solve(lambda p: (V_filled, 0.0))
        assert abs(cavity() - V_filled) <= 1e-10 * V_filled
        alpha_u.x.array[:] = (1 - scheme.alpha_f) * solver.u.x.array \
            + scheme.alpha_f * u_n.x.array
        gaps.append(abs(alpha_cavity() - V_filled) / V_filled)
    print(f"isovolumic with inertia: p = {info.pressure:.4g} kPa, |V(u_alpha) - V|/V = {gaps}")
    assert info.pressure > 2.0 and max(gaps) > 1e-6


@pytest.mark.serial
def test_the_command_line_rejects_an_unstable_scheme_with_exit_2():
    import subprocess
    import sys

    from conftest import REPO
    r = subprocess.run([sys.executable, "-m", "emsolver", "run", "--set",
                        "mechanics.dynamics.enabled=true", "--set",
                        "mechanics.dynamics.alpha_m=0.2", "--set",
                        "mechanics.dynamics.alpha_f=0.6"],
                       cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "mechanics.dynamics.alpha_f" in r.stderr and "Traceback" not in r.stderr + r.stdout
    assert len(r.stderr.strip().splitlines()) == 1
