"""Shared pytest setup. The suite runs twice: serially and as `mpirun -n 2 python -m pytest`.
Tests marked `serial` run only on a 1-rank run, so the 2-rank pass spends its time on what
parallelism can break: every rank comparison and restart, the distributed outputs, one run per
pipeline and each solver path stay on 2 ranks. Mesh-free checks, and checks of numbers that pass
through a path another 2-rank test runs (closed forms, convergence rates, Newton and
factorisation counts), are `serial`, the covering test named beside the mark. The 1-rank pass
spreads the files over the cores (scripts/test-all: pytest-xdist, --dist loadfile), the slowest
files first."""
import logging
import os
import pathlib

import pytest
from mpi4py import MPI

from emsolver.ionic import TT06_DATA

REPO = pathlib.Path(__file__).resolve().parents[1]


def pytest_configure(config):
    config.addinivalue_line("markers", "serial: run only when MPI size is 1")


# The slowest files, slowest first (`pytest --durations=0` of a cold 1-rank pass, summed per
# file; benchmarks/RESULTS.md "New machine"). xdist's loadfile hands files to the workers in
# collection order: starting the long ones first keeps the two workers' ends close. Only the
# order changes (a stable sort: the other files keep theirs), and only in xdist's workers: on 2
# MPI ranks this order failed 3 tests that pass in file order (test_fibres' transmural Laplace
# solve, test_ventricle_restart's mesh check), an order dependence not yet found.
SLOWEST_FIRST = ("test_dynamics.py", "test_circulation.py", "test_lv_config_run.py",
                 "test_mechanics.py", "test_sensitivity.py", "test_ventricle_config.py",
                 "test_generated_cell.py", "test_curved_geometry.py", "test_study.py",
                 "test_holzapfel_ogden.py", "test_tt06.py", "test_lv_study.py",
                 "test_lv_mechanics.py", "test_human_geometries.py", "test_torord.py",
                 "test_aroestica_benchmark.py", "test_regazzoni.py", "test_mechanics_springs.py",
                 "test_land.py", "test_linear_solver.py")


def pytest_collection_modifyitems(config, items):
    if "PYTEST_XDIST_WORKER" in os.environ:
        rank = {name: k for k, name in enumerate(SLOWEST_FIRST)}
        items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
    if MPI.COMM_WORLD.size > 1:
        skip = pytest.mark.skip(reason="serial-only test (MPI size > 1)")
        for item in items:
            if "serial" in item.keywords:
                item.add_marker(skip)


@pytest.fixture(scope="session")
def comm():
    return MPI.COMM_WORLD


@pytest.fixture(scope="session")
def tt06_data():
    """The TT06 CellML files and parameter table shipped with emsolver (never outside the repo)."""
    assert TT06_DATA.is_dir(), f"TT06 reference data missing from the package: {TT06_DATA}"
    return TT06_DATA


@pytest.fixture
def tmp_shared(tmp_path_factory, comm):
    """A temporary folder that every rank sees (rank 0 creates it)."""
    path = tmp_path_factory.mktemp("shared") if comm.rank == 0 else None
    return pathlib.Path(comm.bcast(str(path) if path else None, root=0))


@pytest.fixture
def study_log(caplog):
    """The studies' progress lines (INFO on the emsolver.app.study loggers), captured also where an
    earlier emsolver CLI call set up the emsolver logger, which then does not propagate to the
    root logger that caplog listens on (emsolver/log.py)."""
    logger = logging.getLogger("emsolver.app.study")
    logger.addHandler(caplog.handler)
    caplog.set_level(logging.INFO, logger="emsolver.app.study")
    yield caplog
    logger.removeHandler(caplog.handler)
