"""The ventricle through the config: demos/cases/lv_passive.toml (Land et al. 2015 problem 2,
Taylor-Hood from `mechanics.element`) built by emsolver.app.build and stepped by the coupled solver
gives the apex and cavity volume of the benchmark path (emsolver/mechanics/lv_benchmark.py, whose mesh
series against the consensus and fenicsx-pulse is in benchmarks/RESULTS.md) on the same mesh:
the config path (cm, coupled loop, pressure ramp per mechanics step) must not change the answer.
Reduced load (problem 2 at 0.3 x 10 kPa) on the coarse mesh, so that it takes seconds."""
import tomllib

import numpy as np
import pytest
from conftest import REPO
from mpi4py import MPI

from emsolver.app.build import build_solver, mechanics_degree
from emsolver.app.loading import config_from_dict
from emsolver.mechanics import lv_benchmark as lvb
from emsolver.mechanics.solver import evaluate_at

MESH = 6.0       # mm: a coarse gmsh mesh, the same in both paths
LOAD = 0.3       # of problem 2's 10 kPa


def passive_case(**mechanics):
    data = tomllib.loads((REPO / "demos/cases/lv_passive.toml").read_text())
    data["geometry"]["mesh_size"] = MESH
    data["case"] |= {"t_end": 4.0, "dt": 0.5, "mechanics_every": 2}
    data["mechanics"] |= mechanics
    data["mechanics"]["loads"] = [{"type": "pressure", "where": "ENDO", "curve": "ramp",
                                   "value": 10.0 * LOAD, "ramp_time": 3.0}]
    data["output"] = {"interval": 1.0, "vtx_interval": 0.0, "snapshots": []}
    return config_from_dict(data)


def _passive():
    return tomllib.loads((REPO / "demos/cases/lv_passive.toml").read_text())["mechanics"]["passive"]


def test_ventricle_element_defaults_and_choices():
    cfg = passive_case()
    assert cfg.mechanics.element == "taylor-hood" and mechanics_degree(cfg) == (2, 4)
    data = tomllib.loads((REPO / "demos/cases/lv_active.toml").read_text())
    assert config_from_dict(data).mechanics.element == "p2"      # the ventricle default
    assert config_from_dict({}).mechanics.element == "p1"        # the paper's square


@pytest.mark.serial   # a check of the numbers; 2 ranks = 1 rank is tested apart
@pytest.mark.parametrize("element", ["taylor-hood", "p2"])
def test_config_run_equals_the_benchmark_on_the_same_mesh(element):
    cfg = passive_case(element=element)
    if element == "p2":   # the benchmark's penalty (config default K is the paper square's)
        cfg = passive_case(element=element, passive={**_passive(), "K": 1.0e3})
    solver = build_solver(cfg, MPI.COMM_WORLD)
    for _ in range(7):     # mechanics at t^{n+1} = 0.5, 1.5, 2.5, 3.5 ms (p held from 3 ms)
        solver.step()
    u = solver.mechanics.u
    endo_cm = np.array(lvb.ENDO_APEX) / 10.0
    epi_cm = np.array(lvb.EPI_APEX) / 10.0
    endo = lvb.ENDO_APEX[2] + 10.0 * float(evaluate_at(u, endo_cm)[2])
    epi = lvb.EPI_APEX[2] + 10.0 * float(evaluate_at(u, epi_cm)[2])
    t, p, volume = solver.pressure_volume
    assert t == pytest.approx(3.5) and p == pytest.approx(10.0 * LOAD)

    ref = lvb.solve(lvb.PROBLEM_2.scaled(LOAD), mesh_size=MESH, formulation=element,
                    load_steps=3, unfold=False)
    # the apex moves ~3 mm here; both paths solve the same discrete equations to Newton's
    # tolerance (rtol 1e-9..1e-10 of the residual): agreement far below the mesh error
    assert endo - lvb.ENDO_APEX[2] < -1.0
    assert endo == pytest.approx(ref.endo_apex_z, abs=1e-6)
    assert epi == pytest.approx(ref.epi_apex_z, abs=1e-6)
    assert volume * 1e3 == pytest.approx(ref.volume, rel=1e-7)     # mL -> mm^3
