"""Compiler options for the C kernels that FFCx generates from the UFL forms (dolfinx JIT).

dolfinx compiles with -O2 by default. The time-stepped forms (pulled-back monodomain, mechanics
residual and Jacobian, fibre stretch) are compiled here with -O3 for this CPU and value-safe
"fast math" minus its finite-math part, so that NaN and Inf still propagate and a diverging
run is still caught. Measured on the paper's default case (2601 DOFs, 1 rank,
benchmarks/RESULTS.md): monodomain matrix 1.16 -> 0.67 ms, right-hand side 0.63 -> 0.24 ms,
mechanics Jacobian 0.18 -> 0.13 ms per assembly; results agree to round-off.

Kernels built for one CPU must not be loaded on another, so they live in a cache folder named
after this CPU's model and instruction-set flags.
"""
from __future__ import annotations

import pathlib

from dolfinx import fem
from dolfinx.jit import get_options

from .kernel_cache import cpu_tag

FLAGS = ["-O3", "-march=native", "-fno-math-errno", "-fno-trapping-math", "-fassociative-math",
         "-freciprocal-math", "-fno-signed-zeros", "-ffp-contract=fast", "-g0"]


JIT_OPTIONS = {
    "cffi_extra_compile_args": FLAGS,
    "cache_dir": str(pathlib.Path(get_options()["cache_dir"]) / f"native-{cpu_tag()}"),
}


def form(ufl_form, **kwargs) -> fem.Form:
    """dolfinx.fem.form with JIT_OPTIONS."""
    return fem.form(ufl_form, jit_options=JIT_OPTIONS, **kwargs)


def expression(ufl_expr, points, **kwargs) -> fem.Expression:
    """dolfinx.fem.Expression with JIT_OPTIONS."""
    return fem.Expression(ufl_expr, points, jit_options=JIT_OPTIONS, **kwargs)
