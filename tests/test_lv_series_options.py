"""The mesh series' solver measurements (issue 25 items 4, 5): the fixed-tolerance Krylov count
of the final tangent (lv_benchmark.tangent_krylov_iterations), the Schur preconditioner's
scaling with the augmentation, and bench_lv.py's new options refused when out of range. The
series itself is benchmarks/RESULTS.md's (bench_lv.py --series)."""
import pathlib
import sys

import pytest

from emsolver.mechanics import lv_benchmark as lb
from emsolver.mechanics.linear_solver import LinearSolver

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

SMALL = lb.PROBLEM_2.scaled(0.1)          # a few Newton steps on the 6 mm mesh
KAPPA = 20.0 * SMALL.passive.shear_modulus  # the augmentation used below 2 mm (RESULTS.md)


@pytest.mark.serial   # counts; the fieldsplit on 2 ranks: test_linear_solver
def test_tangent_solve_is_counted_and_leaves_newton_tolerances_alone():
    """One solve of the converged tangent to rtol 1e-8 with the Schur fieldsplit converges, in
    more iterations than an Eisenstat-Walker Newton step's loose solves need on average and far
    fewer than the limit (measured on the loaded machine: 3 mm, full load, 66 for problem 2);
    the KSP's tolerances are the Newton solve's again afterwards; the direct path has no count."""
    case = lb.make_case(SMALL, 6.0)
    solver, _ = lb.build_solver(SMALL, case, kappa=KAPPA,
                                linear_solver=LinearSolver("iterative"))
    solver.pressures[0].value = SMALL.pressure
    solver.solve(step=1)
    before = solver.snes.getKSP().getTolerances()
    its = lb.tangent_krylov_iterations(solver, rtol=1e-8)
    assert 5 < its < 500
    assert solver.snes.getKSP().getTolerances() == before
    # the augmentation's grad-div term enters the Schur approximation -M_p / (mu + kappa)
    assert solver.schur_modulus == pytest.approx(SMALL.passive.shear_modulus + KAPPA)
    direct = lb.solve(SMALL, case=case, load_steps=1, kappa=KAPPA, tangent_rtol=1e-8)
    assert direct.tangent_krylov == 0


@pytest.mark.parametrize("argv", [["--series", "--tangent-rtol", "1.5"],
                                  ["--series", "--augmentation", "-1"],
                                  ["--series", "--linear-solver", "cg"]])
def test_bad_series_options_exit_2_before_compute(argv, capsys):
    import bench_lv
    with pytest.raises(SystemExit) as exc:
        bench_lv.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert ("tangent-rtol" in err or "augmentation" in err or "linear-solver" in err)
