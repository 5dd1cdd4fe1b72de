"""Module boundaries (issue 15): no module reaches into another object's underscored attributes
or imports another module's private names. Read from the source (ast), nothing is imported.

Allowed: `self._x` and `cls._x` (an object's own attributes), dunder names (`__version__`,
`x.__class__`), and the names in ALLOWED (third-party internals with no public equivalent).
"""
import ast
import pytest

from conftest import REPO

pytestmark = pytest.mark.serial

PACKAGES = ("emsolver", "forms")

# dolfinx 0.9 has no Python wrapper of cpp.geometry.determine_point_ownership: the C++ mesh
# object behind dolfinx.mesh.Mesh is reachable only as `mesh._cpp_object` (transfer.py).
# numba has no public way to choose where cache=True kernels are filed: emsolver/kernel_cache.py
# puts its content-keyed locator into `CacheImpl._locator_classes`.
ALLOWED = {"_cpp_object", "_locator_classes"}


def _modules():
    for pkg in PACKAGES:
        yield from sorted((REPO / pkg).rglob("*.py"))


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _violations(source: str, rel: str) -> list[str]:
    tree = ast.parse(source, filename=rel)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr) and node.attr not in ALLOWED:
            owner = node.value
            if not (isinstance(owner, ast.Name) and owner.id in ("self", "cls")):
                out.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
        elif isinstance(node, ast.ImportFrom):
            for alias in node.names:
                if _private(alias.name):
                    out.append(f"{rel}:{node.lineno}: from {'.' * node.level}"
                               f"{node.module or ''} import {alias.name}")
    return out


def test_the_checker_sees_what_it_must():
    """The rule itself, on a snippet: a foreign `_x`, a private import; not self/cls/dunders."""
    src = ("from .m import _hidden, visible\nfrom . import __version__\n"
           "class A:\n    def f(self, other):\n        return self._a, cls._b, other._c, "
           "other.__class__, x._cpp_object\n")
    found = _violations(src, "probe.py")
    assert [f.split(": ", 1)[1] for f in found] == ["from .m import _hidden", "other._c"]


def test_no_module_touches_private_names_of_another():
    modules = list(_modules())
    assert len(modules) > 20    # the walk found the packages
    found = [v for path in modules
             for v in _violations(path.read_text(encoding="utf-8"), str(path.relative_to(REPO)))]
    assert not found, "private names used across objects or modules:\n" + "\n".join(found)


def test_public_api_is_reexported():
    """Every name in emsolver.__all__ resolves (to the object of the module it comes from)."""
    import emsolver
    import emsolver.coupled
    import emsolver.run

    assert len(emsolver.__all__) == len(set(emsolver.__all__)) > 20
    for name in emsolver.__all__:
        assert getattr(emsolver, name) is not None, name
    assert emsolver.CoupledSolver is emsolver.coupled.CoupledSolver
    assert emsolver.run_case is emsolver.run.run_case
    with pytest.raises(AttributeError):
        emsolver.no_such_name


# ------------------------------------------------------------ the loop names no cell model
# The modules that step, pre-pace, write and place regions read the cell protocol
# (emsolver/ionic/base.py) only; the cell models are entries of build.CELL_MODELS.
LOOP_MODULES = ("emsolver/coupled.py", "emsolver/prepace.py", "emsolver/run.py",
                "emsolver/regions.py")


def _cell_model_facts():
    """From the registry: the models' names (registry, class, parameter class), modules, and
    the words only a model gives meaning to: its state and layer names."""
    from emsolver.build import CELL_MODELS
    names, modules, states, layers = set(), set(), set(), set()
    for key, entry in CELL_MODELS.items():
        cls = entry.model
        names |= {key.lower(), cls.__name__.lower(), cls.name.lower()}
        params = entry.parameters.__annotations__.get("return")   # its parameter class
        if params is not None:
            names.add(getattr(params, "__name__", str(params)).lower())
        modules.add(cls.__module__)
        # a generated model knows its states once built (a hand kernel: on the class)
        states |= set(getattr(cls, "state_names", None) or cls(1).state_names)
        layers |= set(cls.cell_type_names)
    return names, modules, states, layers


def _names_a_cell_model(source: str, rel: str, names, modules, states,
                        layers=()) -> list[str]:
    """Imports of a cell model's module, identifiers or strings (docstrings aside) that name a
    model, state-name lookups (`.index("Ca_i")`, `.state_row("Ca_i")`) and layer names
    (`"endo"`) as strings."""
    tree = ast.parse(source, filename=rel)
    docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                  if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef))
                  and n.body and isinstance(n.body[0], ast.Expr)
                  and isinstance(n.body[0].value, ast.Constant)}
    package = "emsolver"
    out = []

    def names_one(word: str) -> bool:   # the name itself or a word of a snake_case name
        return bool(names & set(word.lower().split("_")))

    for node in ast.walk(tree):
        where = f"{rel}:{getattr(node, 'lineno', '?')}"
        if isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:   # relative to emsolver/ (the loop modules sit at its top)
                module = f"{package}.{module}" if module else package
            full = [module] + [f"{module}.{a.name}" for a in node.names]
            if any(m in modules for m in full) or any(names_one(a.name) for a in node.names):
                out.append(f"{where}: {ast.unparse(node)}")
        elif isinstance(node, ast.Import):
            if any(a.name in modules for a in node.names):
                out.append(f"{where}: {ast.unparse(node)}")
        elif isinstance(node, ast.Name) and names_one(node.id):
            out.append(f"{where}: {node.id}")
        elif isinstance(node, ast.Attribute) and names_one(node.attr):
            out.append(f"{where}: {ast.unparse(node)}")
        elif (isinstance(node, ast.Constant) and isinstance(node.value, str)
              and id(node) not in docstrings
              and (node.value.lower() in names or node.value in layers)):
            out.append(f"{where}: {node.value!r}")
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr in ("index", "state_row")
              and any(isinstance(a, ast.Constant) and a.value in states for a in node.args)):
            out.append(f"{where}: {ast.unparse(node)}")
    return out


def test_the_cell_model_checker_sees_what_it_must():
    src = ('"""TT06 in a docstring is prose."""\n'
           "from .ionic.tt06 import STATE_NAMES\nfrom .ionic import base\n"
           "import emsolver.ionic.tt06\nx = TT06(3)\ny = cell.states[STATE_NAMES.index('Ca_i')]\n"
           "z = cell.state_row('V')\nw = {'Ca_i': 1, 'model': 'tt06'}\nok = cell.calcium_index\n")
    found = _names_a_cell_model(src + "CELL_TYPES = {'epi': 0}\n", "probe.py",
                                {"tt06", "tt06parameters"}, {"emsolver.ionic.tt06"},
                                {"V", "Ca_i"}, {"epi"})
    assert sorted(f.split(": ", 1)[1] for f in found) == sorted([
        "from .ionic.tt06 import STATE_NAMES", "import emsolver.ionic.tt06", "TT06",
        "STATE_NAMES.index('Ca_i')", "cell.state_row('V')", "'tt06'", "'epi'"])


def test_the_loop_names_no_cell_model():
    """coupled.py, prepace.py, run.py and regions.py read the cell protocol only: no import
    of a registered model's module, no model's name, no lookup of its state names."""
    names, modules, states, layers = _cell_model_facts()
    assert "tt06" in names and "emsolver.ionic.tt06" in modules and "Ca_i" in states
    assert "endo" in layers
    found = [v for rel in LOOP_MODULES
             for v in _names_a_cell_model((REPO / rel).read_text(encoding="utf-8"), rel,
                                          names, modules, states, layers)]
    assert not found, "the loop names a cell model:\n" + "\n".join(found)


def test_the_loop_does_not_branch_on_the_kind_of_mechanics():
    """CoupledSolver advances and records one mechanics step object (mechanics_step.py): it
    reads none of the parts that pick the kind (circulation, cavity, their load)."""
    tree = ast.parse((REPO / "emsolver/coupled.py").read_text(encoding="utf-8"))
    solver = next(n for n in tree.body if isinstance(n, ast.ClassDef)
                  and n.name == "CoupledSolver")
    kinds = {"circulation", "cavity", "cavity_load", "pressure_curves"}
    found = [ast.unparse(n) for n in ast.walk(solver)
             if isinstance(n, ast.Attribute) and n.attr in kinds]
    assert not found, found
