"""Any cell model from its CellML (or gotranx .ode) as numba kernels with TT06's scheme.

The path: the model file -> myokit (reads CellML 1.0/1.1/2.0; gotranx .ode files go through
gotranx.gotran_to_myokit) -> the membrane potential, the stimulus current and the per-point
fields found by their oxmeta annotations -> gotranx (its ODE: states, parameters and the
topologically sorted assignments as sympy expressions, and its `diagonal_jacobian`) -> Python
source for numba, written once into the user cache under a SHA-256 of the model files, of this
module and of the options (`compile_model`), and imported from there with `cache=True`: a second
process loads the compiled kernels from disk and needs neither myokit, gotranx nor sympy.

The scheme is TT06's (emsolver/ionic/tt06.py), step for step:
    w^{n+1} = Rush-Larsen(v^n, w^n, c^n)            (the gating variables: see below)
    c^{n+1} = c^n + dt f(v^n, w^{n+1}, c^n)         (every other state, forward Euler)
    I_ion^{n+1} = -dV/dt(v^n, w^{n+1}, c^{n+1})     (with the stimulus off)
`step_godunov` moves V too, by forward Euler with the new states, V^{n+1} = V^n + dt dV/dt,
the stimulus entering the model's own stimulus variable (so it goes wherever the CellML sends
it, e.g. into dK_i/dt in TT06 and ToR-ORd). Rush-Larsen, "where the model allows": a state y
whose derivative is affine in y, f = a + b y with a, b free of y (through every intermediate;
b = gotranx's diagonal Jacobian entry): y^{n+1} = y + f/b expm1(b dt), exact for frozen a and b
(gotranx's forward_rush_larsen formula; forward Euler where |b| < 1e-8). Every such state of
the model is a gate unless named in `euler_states` or coupled both ways to another affine state:
the occupancies of a Markov chain (ToR-ORd's IKr) take one backward Euler step together, with
their rates at V^n (see generate_source).

Requirements on a model (else `CellModelError`, a ValueError the CLI reports with exit 2):
a membrane potential state (oxmeta `membrane_voltage`, else myokit's guess) in mV, time in ms,
dV/dt = -(I_ion + I_stim) with the stimulus current's coefficient -1 (uA/uF = mV/ms), and no
explicit use of time outside the stimulus (which emsolver replaces by its own).
"""
from __future__ import annotations

import dataclasses
import hashlib
import importlib.util
import math
import os
import pathlib
import sys
import tempfile
from collections.abc import Mapping, Sequence

import numpy as np

from .. import kernel_cache
from .base import cell_type_codes, check_dt, check_step_arrays, point_field, stimulus_array
from .stretch_activated import SACParameters, apply_sac

__all__ = ["CellModelError", "ModelSpec", "GeneratedCell", "compile_model", "generate_source",
           "generated_key", "ship", "user_cell_model"]

# Per-point fields an ischemic region sets, by the oxmeta annotation of their CellML variable.
OXMETA_FIELDS = {
    "Ko": "extracellular_potassium_concentration",
    "f_atp": "membrane_atp_dependent_potassium_current_conductance",
}
# The states and constant a split-step I_sac reads (stretch_activated.py), by oxmeta
_SAC_TERMS = {"Na_i": "cytosolic_sodium_concentration",
              "K_i": "cytosolic_potassium_concentration",
              "Na_o": "extracellular_sodium_concentration"}
_ISTIM = "emsolver_i_stim"     # the parameter that replaces the model's stimulus current
_DELTA = 1e-8                  # |b| below which Rush-Larsen is forward Euler (gotranx's delta)


class CellModelError(ValueError):
    """A model file that cannot be used: unreadable, no membrane potential, wrong units."""


@dataclasses.dataclass(frozen=True)
class ModelSpec:
    """What to build. `sources`: one model file per cell type (cell_type_names[k] from
    sources[k]); the kernel comes from sources[0], the others give their initial states only
    and must differ from it in nothing else but `cell_type_parameter` (checked).
    `fields`: per-point field name -> oxmeta annotation of the model constant it replaces
    (those the model lacks are left out). `euler_states`: affine states stepped by forward
    Euler anyway (e.g. TT06's R_prime, to match the hand kernel)."""
    name: str
    sources: tuple[str, ...]
    cell_type_names: tuple[str, ...] = ("default",)
    cell_type_parameter: str | None = None
    fields: tuple[tuple[str, str], ...] = tuple(OXMETA_FIELDS.items())
    euler_states: tuple[str, ...] = ()
    remove_singularities: bool = True
    # A folder of this spec's generated modules shipped with the package (`ship`), used when
    # its key is current: generating ToR-ORd costs ~15 CPU s on a new machine.
    shipped: str | None = dataclasses.field(default=None, compare=False)

    def __post_init__(self):
        if len(self.sources) != len(self.cell_type_names) or not self.sources:
            raise ValueError("ModelSpec: one source per cell type is required")
        if len(self.sources) > 1 and self.cell_type_parameter is None:
            raise ValueError("ModelSpec: several cell types need a cell_type_parameter")


# ---------------------------------------------------------------------------------------------
# Reading the model (myokit) and preparing it: V, stimulus, fields.
def _read_myokit(path: pathlib.Path):
    import myokit
    import myokit.formats.cellml
    if not path.is_file():
        raise CellModelError(f"cell model file {str(path)!r} does not exist")
    try:
        if path.suffix == ".ode":
            import gotranx
            from gotranx.myokit import gotran_to_myokit
            return gotran_to_myokit(gotranx.load_ode(path), time_unit="ms")
        return myokit.formats.cellml.CellMLImporter().model(str(path))
    except Exception as e:   # lxml, myokit and gotranx each raise their own kinds
        raise CellModelError(f"cell model file {str(path)!r} could not be read as "
                             f"{'a gotranx .ode' if path.suffix == '.ode' else 'CellML'}: "
                             f"{type(e).__name__}: {e}") from e


def _by_oxmeta(model, term: str):
    for var in model.variables(deep=True):
        if var.meta.get("oxmeta") == term:
            return var
    return None


def _unit_is(var, unit) -> bool:
    u = var.unit()
    return u is None or u == unit


def _prepare(model, path: pathlib.Path, fields: Sequence[tuple[str, str]],
             cell_type_parameter: str | None):
    """Find V, replace the stimulus by the parameter _ISTIM, find the fields. Returns
    (V, calcium state or None, {field: variable}, cell type variable or None)."""
    import myokit
    import myokit.lib.guess
    V = _by_oxmeta(model, "membrane_voltage") or myokit.lib.guess.membrane_potential(model)
    if V is None or not V.is_state():
        raise CellModelError(f"cell model file {str(path)!r}: no membrane potential found (a "
                             "state annotated oxmeta:membrane_voltage, or named like V)")
    if not _unit_is(V, myokit.parse_unit("mV")):
        raise CellModelError(f"{str(path)!r}: the membrane potential {V.qname()} is in "
                             f"{V.unit()}, not mV")
    t = model.time()
    if t is not None and not _unit_is(t, myokit.parse_unit("ms")):
        raise CellModelError(f"{str(path)!r}: time is in {t.unit()}, not ms")
    stim = _by_oxmeta(model, "membrane_stimulus_current") or \
        myokit.lib.guess.stimulus_current(model)
    amp = _by_oxmeta(model, "membrane_stimulus_current_amplitude")
    if amp is None and stim is not None:
        amp = myokit.lib.guess.stimulus_current_info(model).get("amplitude")
    amplitude = float(amp.eval()) if amp is not None and amp.is_literal() else None
    comp = (stim or V).parent(myokit.Component)
    istim = comp.add_variable_allow_renaming(_ISTIM)
    istim.set_rhs(myokit.Number(0.0))
    if stim is not None:
        stim.set_rhs(myokit.Name(istim))
    else:                   # no stimulus in the model: dV/dt - I_stim
        V.set_rhs(myokit.Minus(V.rhs(), myokit.Name(istim)))
    found = {}
    for field, term in fields:
        var = _by_oxmeta(model, term)
        if var is not None:
            if not var.is_literal():
                raise CellModelError(f"{str(path)!r}: {var.qname()} ({term}) is not a constant")
            found[field] = var
    ctvar = None
    if cell_type_parameter is not None:
        matches = [v for v in model.variables(deep=True) if v.name() == cell_type_parameter]
        if len(matches) != 1 or not matches[0].is_literal():
            raise CellModelError(f"{str(path)!r}: no single constant {cell_type_parameter!r}")
        ctvar = matches[0]
    cai = _by_oxmeta(model, "cytosolic_calcium_concentration")
    if cai is not None and (not cai.is_state() or not _unit_is(cai, myokit.parse_unit("mM"))):
        cai = None
    return V, cai, found, ctvar, amplitude


# ---------------------------------------------------------------------------------------------
# Code generation.
def _printer():
    from sympy.printing.pycode import PythonCodePrinter

    class Printer(PythonCodePrinter):
        """sympy -> Python for numba: model symbols get the prefix m_ (no clash with the
        kernel's own names or Python keywords)."""

        def _print_Symbol(self, expr):
            return "m_" + expr.name

    return Printer({"fully_qualified_modules": True, "standard": "python3"})


def _depends(assignments, seeds: set) -> set:
    """The symbols of `assignments` (topologically sorted) that depend on any of `seeds`."""
    dep = set(seeds)
    for a in assignments:
        if a.expr.free_symbols & dep:
            dep.add(a.symbol)
    return dep


def _total_derivative(assignments, target, wrt):
    """d target / d wrt through the sorted assignments (forward mode, as gotranx's
    diagonal_jacobian)."""
    import sympy
    tangent = {wrt: sympy.Integer(1)}
    for a in assignments:
        d = sympy.Integer(0)
        for s in a.expr.free_symbols:
            if tangent.get(s, 0) != 0:
                d += sympy.diff(a.expr, s) * tangent[s]
        tangent[a.symbol] = d
        if a.symbol == target:
            return d
    raise KeyError(target)


def _needed(assignments, exprs) -> list:
    """The assignments (in order) that the expressions need, directly or through others."""
    need = set().union(*(e.free_symbols for e in exprs)) if exprs else set()
    out = []
    for a in reversed(assignments):
        if a.symbol in need:
            out.append(a)
            need |= a.expr.free_symbols
    return out[::-1], need


def generate_source(spec: ModelSpec) -> str:
    """The Python source of the kernels and tables of `spec` (slow: myokit, gotranx, sympy)."""
    import gotranx
    import myokit
    from gotranx import atoms
    from gotranx.linearization import diagonal_jacobian
    from gotranx.myokit import myokit_to_gotran, reserved_names

    paths = [pathlib.Path(s) for s in spec.sources]
    model = _read_myokit(paths[0])
    V, cai, fields, ctvar, amplitude = _prepare(model, paths[0], spec.fields,
                                                spec.cell_type_parameter)
    states_mk = [V] + [s for s in model.states() if s is not V]
    init_rows = [[s.initial_value(True) for s in states_mk]]
    for p in paths[1:]:
        other = _read_myokit(p)
        o = _prepare(other, p, spec.fields, spec.cell_type_parameter)
        _check_same_equations(model, other, paths[0], p, ctvar.qname(), o[0])
        init_rows.append([other.get(s.qname()).initial_value(True) for s in states_mk])

    _quiet_gotranx()
    ode = myokit_to_gotran(model)          # sets the unique names (uname) it uses
    # through gotranx's .ode text: the ODE it reads back has the expression trees that its
    # sorting and singularity removal need (as gotranx's own cellml2ode does)
    with tempfile.TemporaryDirectory() as d:
        ode.save(pathlib.Path(d) / "model.ode")
        ode = gotranx.load_ode(pathlib.Path(d) / "model.ode",
                               remove_singularities=spec.remove_singularities)

    def gname(var):
        n = var.uname()
        return f"{n}_" if n in reserved_names else n

    sym = ode.symbols
    state_names = [gname(s) for s in states_mk]
    bad = set(spec.euler_states) - set(state_names)
    if bad:
        raise CellModelError(f"euler_states {sorted(bad)} are not states of {spec.name}")
    state_sym = [sym[n] for n in state_names]
    assignments = list(ode.sorted_assignments(remove_unused=True))
    der = {a.state.name: a for a in assignments if isinstance(a, atoms.StateDerivative)}
    if ode.t in set().union(*(a.expr.free_symbols for a in assignments)):
        raise CellModelError(f"{str(paths[0])!r}: the equations use time explicitly "
                             "(other than the stimulus, which emsolver replaces)")
    istim_sym = sym[gname(model.get(_istim_qname(model)))]
    coef = _total_derivative(assignments, der[state_names[0]].symbol, istim_sym)
    if coef.free_symbols or abs(float(coef) + 1.0) > 1e-12:
        raise CellModelError(f"{str(paths[0])!r}: dV/dt must be -(I_ion + I_stim) (the stimulus "
                             f"current's coefficient is {coef}, not -1)")

    # Gates: states whose derivative is affine in themselves and that are not coupled both
    # ways to another such state (a Markov chain: ToR-ORd's IKr C1, C2, C3, I, O). The
    # Rush-Larsen step is exact for one linear ODE with frozen coefficients; applied state by
    # state to a chain it breaks the conservation of its occupancies (their derivatives sum
    # to 0): ToR-ORd's C3 reached 1.01 after 50 beats at dt 0.01 and APD90 fell 5.6 % below
    # CVODE's after 500 beats.
    jac = diagonal_jacobian(ode, remove_unused=True)
    dependents = {n: _depends(assignments, {s}) for n, s in zip(state_names, state_sym)}
    affine = [n for n in state_names[1:]
              if not jac[n].is_zero and n not in spec.euler_states
              and not (jac[n].free_symbols & dependents[n])]
    reach = {n: {z for z in affine if z != n and der[n].symbol in dependents[z]}
             for n in affine}
    for _ in affine:                                     # transitive closure (few states)
        reach = {n: r.union(*(reach[z] for z in r)) for n, r in reach.items()}
    gates = [n for n in affine if not any(n in reach[z] for z in reach[n])]
    # The chains: linear in their occupancies y, f = A y + c with A, c frozen over a step
    # (V^n). Backward Euler, (I - dt A) y^{n+1} = y^n + dt c, keeps their sum (the columns of
    # A sum to 0) and is stable at any dt (forward Euler's IKr chain blew up at dt 0.05 ms).
    chains = []
    for n in affine:
        if n not in gates and not any(n in c for c in chains):
            chains.append([z for z in affine if z == n or (z in reach[n] and n in reach[z])])
    chained = {n for c in chains for n in c}
    euler = [n for n in state_names[1:] if n not in gates and n not in chained]

    # What a split-step I_sac needs (stretch_activated.py): Na_i and K_i states in mM, Na_o
    ions = {key: _by_oxmeta(model, term) for key, term in _SAC_TERMS.items()}
    ion_rows = {key: (states_mk.index(var) if var is not None and var.is_state()
                      and _unit_is(var, myokit.parse_unit("mM")) else -1)
                for key, var in ions.items() if key != "Na_o"}
    nao = ions["Na_o"]
    nao_name = gname(nao) if nao is not None and nao.is_literal() else None

    field_names = list(fields)
    field_sym = {sym[gname(v)]: k for k, v in enumerate(fields.values())}
    ct_sym = sym[gname(ctvar)] if ctvar is not None else None
    params = [p for p in ode.parameters
              if p.symbol not in field_sym and p.symbol != ct_sym and p.symbol != istim_sym]
    param_index = {p.symbol: k for k, p in enumerate(params)}
    state_index = {s: k for k, s in enumerate(state_sym)}
    pr = _printer()

    def body(targets: list[tuple[str, object]], v_arg: bool) -> list[str]:
        """Lines computing `targets` (name, sympy expr) from the states, p, the fields."""
        needed, syms = _needed(assignments, [e for _, e in targets])
        lines = []
        for s in sorted(syms & set(state_sym), key=state_index.get):
            k = state_index[s]
            lines.append(f"m_{s.name} = V" if k == 0 and v_arg else f"m_{s.name} = s[{k}, i]")
        for s in sorted(syms & set(param_index), key=param_index.get):
            lines.append(f"m_{s.name} = p[{param_index[s]}]")
        for s in sorted(syms & set(field_sym), key=field_sym.get):
            lines.append(f"m_{s.name} = F[{field_sym[s]}][i]")
        if ct_sym is not None and ct_sym in syms:
            lines.append(f"m_{ct_sym.name} = ct")
        if istim_sym in syms:
            lines.append(f"m_{istim_sym.name} = istim")
        for a in needed:
            lines.append(f"m_{a.symbol.name} = {pr.doprint(a.expr)}")
        for name, e in targets:
            lines.append(f"{name} = {pr.doprint(e)}")
        return ["    " + ln for ln in lines]

    # 1. gates at the old states
    gate_targets = []
    for n in gates:
        gate_targets += [(f"f_{n}", der[n].expr), (f"b_{n}", jac[n])]
    for c in chains:
        for a in c:
            gate_targets.append((f"f_{a}", der[a].expr))
            gate_targets += [(f"A_{a}__{b}", _total_derivative(assignments, der[a].symbol,
                                                               sym[b])) for b in c]
    src = [_HEADER.format(name=spec.name)]
    src.append(_POINT_DECORATOR)
    src.append("def _gates_point(s, i, V, dt, p, F, ct, istim):")
    src.append('    """Rush-Larsen step of the gates (backward Euler of the Markov chains) at '
               'point i, all other states held."""')
    src += body(gate_targets, True) if gate_targets else []
    for n in gates:
        k = state_names.index(n)
        src.append(f"    s[{k}, i] = _rush_larsen(s[{k}, i], f_{n}, b_{n}, dt)")
    for c in chains:
        src += ["    " + ln for ln in _backward_euler_lines(c, state_names)]
    src.append("    return\n\n")
    # 2. the other states, forward Euler with the new gates
    src.append(_POINT_DECORATOR)
    src.append("def _euler_point(s, i, V, dt, p, F, ct, istim):")
    src.append('    """Forward Euler step of the non-gate states (not V) at point i."""')
    targets = [(f"f_{n}", der[n].expr) for n in euler]
    src += body(targets, True) if euler else []
    for n in euler:
        k = state_names.index(n)
        src.append(f"    s[{k}, i] = s[{k}, i] + dt * f_{n}")
    src.append("    return\n\n")
    # 3. dV/dt
    src.append(_POINT_DECORATOR)
    src.append("def _dvdt_point(s, i, V, p, F, ct, istim):")
    src.append('    """dV/dt at point i for membrane potential V and the states in s[:, i]."""')
    src += body([("dvdt", der[state_names[0]].expr)], True)
    src.append("    return dvdt\n\n")
    src.append(_KERNELS)

    def tup(xs):
        return "(" + "".join(f"{x!r}, " for x in xs) + ")"
    meta = [
        f"NAME = {spec.name!r}",
        f"STATE_NAMES = {tup(state_names)}",
        f"STATE_QNAMES = {tup(s.qname() for s in states_mk)}",
        f"GATES = {tup(gates)}",
        f"CHAINS = {tuple(tuple(c) for c in chains)!r}",
        f"PARAMETER_NAMES = {tup(p.name for p in params)}",
        f"PARAMETER_DEFAULTS = np.array({[float(p.value) for p in params]!r})",
        f"FIELD_NAMES = {tup(field_names)}",
        f"FIELD_DEFAULTS = {tup(float(v.eval()) for v in fields.values())}",
        f"CELL_TYPE_NAMES = {tup(spec.cell_type_names)}",
        f"CALCIUM_INDEX = {states_mk.index(cai) if cai is not None else -1}",
        f"STIMULUS_AMPLITUDE = {amplitude!r}",
        f"SODIUM_INDEX = {ion_rows['Na_i']}",
        f"POTASSIUM_INDEX = {ion_rows['K_i']}",
        f"SODIUM_OUTSIDE_PARAMETER = {nao_name!r}",
        f"INITIAL_STATES = np.array({[[float(x) for x in r] for r in init_rows]!r})",
    ]
    return "\n".join(src) + "\n\n" + "\n".join(meta) + "\n"


def _quiet_gotranx() -> None:
    """gotranx logs every conversion step through structlog (which only gotranx uses here):
    keep its errors only."""
    import logging

    import structlog
    structlog.configure(wrapper_class=structlog.make_filtering_bound_logger(logging.ERROR))


def _backward_euler_lines(chain: list[str], state_names: list[str]) -> list[str]:
    """Straight-line code for (I - dt A) y_new = y + dt (f - A y) over the chain's states
    (f_<a>, A_<a>__<b> and the m_<a> states already computed), by Gaussian elimination
    without pivoting: I - dt A is column diagonally dominant for a rate matrix A (off-diagonal
    rates >= 0, each column summing to 0), so no pivot vanishes."""
    k = len(chain)
    out = []
    for r, a in enumerate(chain):
        ay = " + ".join(f"A_{a}__{b} * m_{b}" for b in chain)
        out.append(f"r{r} = m_{a} + dt * (f_{a} - ({ay}))")
        for c, b in enumerate(chain):
            out.append(f"M{r}_{c} = {1.0 if r == c else 0.0!r} - dt * A_{a}__{b}")
    for piv in range(k):
        for r in range(piv + 1, k):
            out.append(f"q = M{r}_{piv} / M{piv}_{piv}")
            out += [f"M{r}_{c} -= q * M{piv}_{c}" for c in range(piv + 1, k)]
            out.append(f"r{r} -= q * r{piv}")
    for r in reversed(range(k)):
        rest = "".join(f" - M{r}_{c} * y{c}" for c in range(r + 1, k))
        out.append(f"y{r} = (r{r}{rest}) / M{r}_{r}")
    out += [f"s[{state_names.index(a)}, i] = y{r}" for r, a in enumerate(chain)]
    return out


def _istim_qname(model) -> str:
    for var in model.variables(deep=True):
        if var.name().startswith(_ISTIM):
            return var.qname()
    raise KeyError(_ISTIM)


def _check_same_equations(a, b, pa, pb, ct_qname: str, Vb) -> None:
    """b's equations and constants equal a's, but for the cell-type constant (initial values
    of the states may differ)."""
    for va in a.variables(deep=True):
        if va.qname() == ct_qname:
            continue
        try:
            vb = b.get(va.qname())
        except KeyError:
            raise CellModelError(f"{str(pb)!r} lacks {va.qname()} of {str(pa)!r}") from None
        if va.rhs().code() != vb.rhs().code():
            raise CellModelError(f"{str(pb)!r} differs from {str(pa)!r} in {va.qname()} "
                                 "(one kernel per model: only the cell-type constant and the "
                                 "initial states may differ)")


_HEADER = '''"""Generated by emsolver/ionic/generated.py for {name}: do not edit (regenerated when
the model files or the generator change)."""
import math

import numba
import numpy as np

# As TT06's kernels (emsolver/ionic/tt06.py _KERNEL_FASTMATH): NaN must survive (no nnan/ninf).
_KERNEL_FASTMATH = {{"arcp", "contract", "reassoc", "nsz"}}


@numba.njit(inline="always", fastmath=False)
def _rush_larsen(y, f, b, dt):
    if abs(b) > {delta!r}:
        return y + f / b * math.expm1(b * dt)
    return y + dt * f

'''.replace("{delta!r}", repr(_DELTA))

# The point functions are compiled once each and called by the four kernels (LLVM may inline
# them there). Inlined at numba's IR level instead (inline="always", as TT06's small helpers
# are), a model of ToR-ORd's size took numba's parallel passes over 5 minutes per kernel. The
# kernels hand them an int64 index: numba types a prange index uint64 in some loops and int64
# in others, and each type compiled every point function again.
_POINT_DECORATOR = "@numba.njit(fastmath=_KERNEL_FASTMATH, cache=True)"

_KERNELS = '''
@numba.njit(fastmath=_KERNEL_FASTMATH, cache=True)
def _advance_point(s, i, V, dt, p, F, ct, istim):
    """One IMEX step at point i with V frozen: gates (Rush-Larsen), then the rest (Euler)."""
    _gates_point(s, i, V, dt, p, F, ct, istim)
    _euler_point(s, i, V, dt, p, F, ct, istim)


@numba.njit(parallel=True, fastmath=_KERNEL_FASTMATH, cache=True)
def step_kernel(s, v, dt, p, F, ct, want_iion, iion):
    for k in numba.prange(s.shape[1]):
        i = numba.int64(k)
        V = v[i]
        s[0, i] = V
        _advance_point(s, i, V, dt, p, F, ct[i], 0.0)
        if want_iion:
            iion[i] = -_dvdt_point(s, i, V, p, F, ct[i], 0.0)


@numba.njit(fastmath=_KERNEL_FASTMATH, cache=True)
def _godunov_point(s, i, dt, p, F, ct, istim):
    V = s[0, i]
    _advance_point(s, i, V, dt, p, F, ct, istim)
    s[0, i] = V + dt * _dvdt_point(s, i, V, p, F, ct, istim)


@numba.njit(parallel=True, fastmath=_KERNEL_FASTMATH, cache=True)
def godunov_kernel(s, dt, p, F, ct, istim):
    for k in numba.prange(s.shape[1]):
        i = numba.int64(k)
        _godunov_point(s, i, dt, p, F, ct[i], istim[i])


@numba.njit(parallel=True, fastmath=_KERNEL_FASTMATH, cache=True)
def iion_kernel(s, v, p, F, ct, out):
    for k in numba.prange(s.shape[1]):
        i = numba.int64(k)
        out[i] = -_dvdt_point(s, i, v[i], p, F, ct[i], 0.0)


@numba.njit(inline="always")
def _stimulus(t, bcl, start, duration, amplitude):
    tm = t - math.floor(t / bcl) * bcl
    return amplitude if (tm >= start and tm <= start + duration) else 0.0


@numba.njit(parallel=True, fastmath=_KERNEL_FASTMATH, cache=True)
def pace_kernel(s, dt, nsteps, t_start, bcl, start, duration, amplitude, p, F, ct, rec,
                rec_every):
    for k in numba.prange(s.shape[1]):
        i = numba.int64(k)
        for n in range(nsteps):
            if rec_every > 0 and n % rec_every == 0:
                for q in range(s.shape[0]):
                    rec[n // rec_every, q, i] = s[q, i]
            istim = _stimulus(t_start + n * dt, bcl, start, duration, amplitude)
            _godunov_point(s, i, dt, p, F, ct[i], istim)

'''


# ---------------------------------------------------------------------------------------------
# The disk cache of generated modules.
# The generator's own source, read once at import: the code that generates is the code keyed
# (an edit of this file while a process runs must not file the old code's output under the
# new digest).
_GENERATOR_SOURCE = pathlib.Path(__file__).read_bytes()


def _digest(spec: ModelSpec) -> str:
    h = hashlib.sha256()
    h.update(_GENERATOR_SOURCE)
    opts = {f.name: getattr(spec, f.name) for f in dataclasses.fields(spec)
            if f.name not in ("sources", "shipped")}
    h.update(repr(sorted(opts.items())).encode())
    for s in spec.sources:
        h.update(pathlib.Path(s).read_bytes())
    try:
        from importlib.metadata import version
        h.update(version("gotranx").encode() + version("myokit").encode())
    except Exception:           # not installed: only a cached module can be loaded
        pass
    return h.hexdigest()[:20]


GENERATED_ROOT = kernel_cache.CACHE_ROOT.parent / "generated"
_loaded: dict[str, object] = {}


def compile_model(spec: ModelSpec):
    """The generated module of `spec`: from memory, else from the cache folder, else generated
    (myokit + gotranx + sympy, seconds) and written there atomically first."""
    for s in spec.sources:
        if not pathlib.Path(s).is_file():
            raise CellModelError(f"cell model file {str(s)!r} does not exist")
    key = generated_key(spec)
    if key in _loaded:
        return _loaded[key]
    path = GENERATED_ROOT / f"{key}.py"
    if not path.is_file():
        shipped = pathlib.Path(spec.shipped or "") / f"{key}.py"
        text = shipped.read_text() if spec.shipped and shipped.is_file() else generate_source(spec)
        GENERATED_ROOT.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=GENERATED_ROOT, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        if not path.is_file():      # another process (an MPI rank) may have won the race
            os.replace(tmp, path)
        else:
            os.unlink(tmp)
    modname = f"emsolver_generated_{key}"
    ispec = importlib.util.spec_from_file_location(modname, path)
    module = importlib.util.module_from_spec(ispec)
    sys.modules[modname] = module
    ispec.loader.exec_module(module)
    _loaded[key] = module
    return module


def generated_key(spec: ModelSpec) -> str:
    """The name of spec's generated module: its name and the digest of the model files, this
    generator's source, the options and the gotranx and myokit versions."""
    return f"{_safe(spec.name)}_{_digest(spec)}"


def ship(spec: ModelSpec) -> pathlib.Path:
    """Generate spec's module into spec.shipped (replacing older ones there); its path."""
    folder = pathlib.Path(spec.shipped)
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob(f"{_safe(spec.name)}_*.py"):
        old.unlink()
    path = folder / f"{generated_key(spec)}.py"
    path.write_text(generate_source(spec))
    return path


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name)


# ---------------------------------------------------------------------------------------------


# Ranges of the known fields (checked like TT06's)
_FIELD_RANGES = {"Ko": dict(lo=0.0, lo_open=True), "f_atp": dict(lo=0.0, hi=1.0)}


class GeneratedCell:
    """A cell model from `compile_model(spec)` at `num_points` points, a drop-in for TT06
    (base.CellModel and the cell protocol: name, calcium_index, cell_type_names,
    region_fields, stretch).

    Per-point fields (1-D float64, writable in place): one attribute per name in
    `region_fields` (e.g. `Ko` [mM], `f_atp`), `stretch` (the fibre stretch of the seed
    paper's I_sac, stretch_activated.py, on with sac=True where the model allows: `has_sac`),
    `cell_type` (int8, code k =
    cell_type_names[k]). `params`: {parameter name: value} over the model's defaults.
    The stimulus of step_godunov and pace enters the model's own stimulus variable, i.e.
    wherever its equations send it (TT06's and ToR-ORd's CellML: also into dK_i/dt, TT06's
    stim_in_Ki=True); `step` (the tissue's, where the stimulus is the PDE's I_app) has none.
    stim_in_Ki=False (TT06's tissue keyword) forbids a membrane stimulus instead."""

    def __init__(self, spec: ModelSpec, num_points: int, params: Mapping | None = None,
                 cell_type=None, stretch=1.0, sac: bool = False, stim_in_Ki: bool = True,
                 sac_parameters: SACParameters | None = None, **fields):
        if int(num_points) != num_points or num_points < 0:
            raise ValueError(f"num_points must be a non-negative integer, got {num_points}")
        n = int(num_points)
        self._m = compile_model(spec)
        m = self._m
        self.spec = spec
        self.name: str = m.NAME
        self.state_names: tuple[str, ...] = m.STATE_NAMES
        self.state_qnames: tuple[str, ...] = m.STATE_QNAMES   # component.variable in the file
        self.gates: tuple[str, ...] = m.GATES
        self.chains: tuple[tuple[str, ...], ...] = m.CHAINS   # backward Euler together
        self.calcium_index: int = m.CALCIUM_INDEX   # -1: no Ca_i state in mM
        # the model file's stimulus amplitude [uA/uF], -52 if it has none (TT06's)
        self.stimulus_amplitude: float = (-52.0 if m.STIMULUS_AMPLITUDE is None
                                          else m.STIMULUS_AMPLITUDE)
        self.cell_type_names: tuple[str, ...] = m.CELL_TYPE_NAMES
        self.region_fields: tuple[str, ...] = m.FIELD_NAMES
        self.stim_in_Ki = bool(stim_in_Ki)
        unknown = set(fields) - set(self.region_fields)
        if unknown:
            raise ValueError(f"{self.name} has no field(s) {sorted(unknown)}; its fields are "
                             f"{self.region_fields}")
        for k, f in enumerate(self.region_fields):
            value = fields.get(f, m.FIELD_DEFAULTS[k])
            setattr(self, f, point_field(value, n, f, **_FIELD_RANGES.get(f, {})))
        self.stretch = point_field(stretch, n, "stretch (lambda)", lo=0.0, lo_open=True)
        self.cell_type = cell_type_codes(self.cell_type_names[0] if cell_type is None
                                         else cell_type, n, self.cell_type_names)
        self.params = dict(zip(m.PARAMETER_NAMES, m.PARAMETER_DEFAULTS.tolist()))
        bad = set(params or {}) - set(self.params)
        if bad:
            raise ValueError(f"{self.name} has no parameter(s) {sorted(bad)}")
        self.params.update(params or {})
        self._p = np.array([self.params[k] for k in m.PARAMETER_NAMES], dtype=np.float64)
        self.states = np.ascontiguousarray(m.INITIAL_STATES[self.cell_type].T)
        self._zeros = np.zeros(n)
        # I_sac (stretch_activated.py) as a split step after the model's own
        self.sac_parameters = sac_parameters or SACParameters()
        self.sac_flux = self._sac_flux()
        self.has_sac = self.sac_flux is not None
        if sac and not self.has_sac:
            raise ValueError(f"{self.name} cannot take the stretch-activated current (sac=True):"
                             " it needs Na_i and K_i states in mM, a constant Na_o (oxmeta "
                             "cytosolic_sodium_concentration, cytosolic_potassium_concentration, "
                             "extracellular_sodium_concentration), the field Ko, and a "
                             "stimulus current that enters dK_i/dt")
        self.sac = bool(sac)

    def _sac_flux(self) -> float | None:
        """d(dK_i/dt)/dI [mM/ms per uA/uF] of the model (negative): the factor that carries a
        K+ (or Na+) current into its concentration, read off the stimulus current, which the
        model routes into dK_i/dt (TT06, ToR-ORd); None if the model lacks what I_sac needs.
        Exact: the concentrations take a forward Euler step, linear in the stimulus."""
        m = self._m
        if (m.SODIUM_INDEX < 0 or m.POTASSIUM_INDEX < 0 or m.SODIUM_OUTSIDE_PARAMETER is None
                or "Ko" not in self.region_fields):
            return None
        F = tuple(np.array([v]) for v in m.FIELD_DEFAULTS)
        ct = np.zeros(1, dtype=np.int8)
        dt, amplitude = 1.0, 1000.0          # a large probe keeps round-off at ~1e-13
        k_after = []
        for istim in (0.0, amplitude):
            s = np.ascontiguousarray(m.INITIAL_STATES[:1].T.copy())
            m.godunov_kernel(s, dt, self._p, F, ct, np.full(1, istim))
            k_after.append(s[m.POTASSIUM_INDEX, 0])
        flux = (k_after[1] - k_after[0]) / (dt * amplitude)
        return flux if flux < 0.0 else None

    def _apply_sac(self, v, dt, iion_out, move_v: bool) -> None:
        m, q = self._m, self.sac_parameters
        want = iion_out is not None
        apply_sac(self.states, v, dt, np.ascontiguousarray(self.stretch, dtype=np.float64),
                  np.ascontiguousarray(self.Ko, dtype=np.float64),
                  self.params[m.SODIUM_OUTSIDE_PARAMETER], m.SODIUM_INDEX, m.POTASSIUM_INDEX,
                  self.sac_flux, q.G_sac, q.G_Ko, q.v_R, iion_out if want else self._zeros,
                  want, move_v)

    @property
    def num_points(self) -> int:
        return self.states.shape[1]

    # -- the state protocol (emsolver/state.py) ------------------------------------------------
    def state(self) -> dict[str, np.ndarray]:
        return {"states": self.states, "stretch": self.stretch}

    def invalidate(self) -> None:
        """Nothing cached between steps."""

    def reset_history(self) -> None:
        """Nothing cached between steps."""

    def _fields(self):
        n = self.num_points
        out = []
        for name in self.region_fields:
            a = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if a.shape != (n,):
                raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
            out.append(a)
        ct = np.ascontiguousarray(self.cell_type, dtype=np.int8)
        return tuple(out), ct

    def step(self, v: np.ndarray, dt: float, iion_out: np.ndarray | None = None) -> None:
        dt = check_dt(dt)
        v = check_step_arrays(v, self.num_points, iion_out)
        F, ct = self._fields()
        want = iion_out is not None
        self._m.step_kernel(self.states, v, dt, self._p, F, ct, want,
                            iion_out if want else self._zeros)
        if self.sac:
            self._apply_sac(v, dt, iion_out, move_v=False)

    def step_godunov(self, dt: float, i_stim: np.ndarray | float = 0.0) -> None:
        dt = check_dt(dt)
        istim = stimulus_array(i_stim, self.num_points)
        if not self.stim_in_Ki and np.any(istim != 0.0):
            raise ValueError("stim_in_Ki=False: this cell takes no membrane stimulus")
        F, ct = self._fields()
        v_old = self.states[0].copy() if self.sac else None
        self._m.godunov_kernel(self.states, dt, self._p, F, ct, istim)
        if self.sac:
            self._apply_sac(v_old, dt, None, move_v=True)

    def ionic_current(self, v: np.ndarray, out: np.ndarray) -> None:
        v = np.ascontiguousarray(v, dtype=np.float64)
        if v.shape != (self.num_points,) or out.shape != v.shape or out.dtype != np.float64:
            raise ValueError(f"v and out must be float64 arrays of shape ({self.num_points},)")
        F, ct = self._fields()
        self._m.iion_kernel(self.states, v, self._p, F, ct, out)

    def pace(self, dt: float, nsteps: int, bcl: float = 1000.0, stim_start: float = 0.0,
             stim_duration: float = 1.0, stim_amplitude: float | None = None,
             t_start: float = 0.0, record_every: int = 0) -> np.ndarray | None:
        """As TT06.pace: nsteps of step_godunov under the periodic stimulus (on while
        stim_start <= t mod bcl <= stim_start + stim_duration), in one compiled loop; with
        record_every > 0 the states every record_every steps, the first at t_start.
        stim_amplitude None: the model file's (`stimulus_amplitude`; ToR-ORd -53 uA/uF)."""
        dt = check_dt(dt)
        if stim_amplitude is None:
            stim_amplitude = self.stimulus_amplitude
        nsteps = int(nsteps)
        if nsteps < 0 or bcl <= 0 or stim_duration < 0:
            raise ValueError("nsteps >= 0, bcl > 0 and stim_duration >= 0 are required")
        if not self.stim_in_Ki and stim_amplitude != 0.0:
            raise ValueError("stim_in_Ki=False: this cell takes no membrane stimulus")
        every = int(record_every)
        nrec = -(-nsteps // every) if every > 0 else 0
        rec = np.empty((nrec, len(self.state_names), self.num_points))
        if self.sac:        # the split I_sac step: a Python loop over the compiled steps
            for n in range(nsteps):
                if every > 0 and n % every == 0:
                    rec[n // every] = self.states
                t = t_start + n * dt
                tm = t - math.floor(t / bcl) * bcl        # as the kernels' _stimulus
                on = stim_start <= tm <= stim_start + stim_duration
                self.step_godunov(dt, stim_amplitude if on else 0.0)
            return rec if every > 0 else None
        F, ct = self._fields()
        self._m.pace_kernel(self.states, dt, nsteps, float(t_start), float(bcl),
                            float(stim_start), float(stim_duration), float(stim_amplitude),
                            self._p, F, ct, rec, every)
        return rec if every > 0 else None

    def state_row(self, name: str) -> np.ndarray:
        return self.states[self.state_names.index(name)]


_user_classes: dict[str, type] = {}


def user_cell_model(path) -> type:
    """The cell-model class of a user's model file (cell.model = "file"): a GeneratedCell whose
    name, layers, region fields and `has_sac` are class attributes (what the registry reads
    before anything is built). Compiles the file on first use (CellModelError if it cannot
    be used); one class per file."""
    source = str(pathlib.Path(path).expanduser().resolve())
    if source in _user_classes:
        return _user_classes[source]
    spec = ModelSpec(name=pathlib.Path(source).stem, sources=(source,))
    m = compile_model(spec)
    probe = GeneratedCell(spec, 1)

    class UserCell(GeneratedCell):
        __doc__ = f"{spec.name} from {source} (generated path)."
        name = "file"
        cell_type_names = tuple(m.CELL_TYPE_NAMES)
        region_fields = tuple(m.FIELD_NAMES)
        has_sac = probe.has_sac

        def __init__(self, num_points: int, params=None, cell_type=None, stretch=1.0,
                     sac: bool = False, stim_in_Ki: bool = True, sac_parameters=None, **fields):
            super().__init__(spec, num_points, params=params, cell_type=cell_type,
                             stretch=stretch, sac=sac, stim_in_Ki=stim_in_Ki,
                             sac_parameters=sac_parameters, **fields)

    _user_classes[source] = UserCell
    return UserCell
