"""numba's on-disk cache keyed on the kernel's source text, not on its file's path and mtime.

numba (`@numba.njit(cache=True)`) files its compiled kernels under a folder named after the
source file's absolute path and trusts them only while the file keeps its mtime and size. A
fresh clone has a new path and new mtimes, so it compiled every kernel again: 25-30 s of a
first run (the TT06 pacing and step kernels, Land's) against < 1 s to load them.

Here the kernels of emsolver's own modules are filed under a folder named after the module and
a SHA-256 of its source, in the user cache (NUMBA_CACHE_DIR if set, else
$XDG_CACHE_HOME/emsolver/numba, else ~/.cache/emsolver/numba): every checkout of the same
source finds them, and an edit (a new digest) compiles into a new folder without disturbing
the old one. numba still checks its own version, the argument types and the CPU (codegen
magic tuple) inside the index, so the key adds only what the path used to give.
Kernels of other packages keep numba's own locators.

The digest covers the kernel's file and the emsolver modules it imports from (one level:
land2017.py inlines land.py's h_lambda), so an edit of either compiles again; numba's own key
saw the kernel's file only. `python -m emsolver.kernel_cache --clear` removes the folder.

EMSOLVER_KERNEL_CACHE=path selects numba's own locators instead (benchmarks/bench_run_cost.py
measures both). `install()` must run before the kernels are defined (the decorators look the
locator up): the modules with kernels (ionic/tt06.py, active/land.py) call it first.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import os
import pathlib
import platform
import tempfile

__all__ = ["CACHE_ROOT", "ContentKeyedLocator", "cpu_tag", "install", "source_digest"]

_PACKAGE_DIR = pathlib.Path(__file__).resolve().parent


def _cache_root() -> pathlib.Path:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return pathlib.Path(os.environ["NUMBA_CACHE_DIR"]) / "emsolver"
    xdg = os.environ.get("XDG_CACHE_HOME") or str(pathlib.Path.home() / ".cache")
    return pathlib.Path(xdg) / "emsolver" / "numba"


CACHE_ROOT = _cache_root()


@functools.lru_cache(maxsize=None)
def cpu_tag() -> str:
    """A short key of this CPU (model name and instruction-set flags): compiled code is filed
    under it where the compiler does not check the CPU itself (jit.py's FFCx folder) and
    keys precompile.py's stamps. Light: no numba or dolfinx import."""
    try:
        lines = pathlib.Path("/proc/cpuinfo").read_text().splitlines()
        text = "\n".join(sorted({ln for ln in lines if ln.startswith(("model name", "flags"))}))
    except OSError:
        text = platform.processor() or platform.machine()
    return hashlib.sha1(text.encode()).hexdigest()[:12]


@functools.lru_cache(maxsize=None)    # once per file and process, not per kernel (15 in tt06)
def source_digest(py_file: str) -> str:
    """SHA-256 of the file and of the emsolver modules it imports from, in import order."""
    path = pathlib.Path(py_file).resolve()
    text = path.read_bytes()
    h = hashlib.sha256(text)
    for node in ast.walk(ast.parse(text)):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            base = path.parents[node.level - 1]
        elif (node.module or "").split(".")[0] == "emsolver":
            base = _PACKAGE_DIR.parent
        else:
            continue
        if node.module:      # from .land import h_lambda: land.py
            targets = [base.joinpath(*node.module.split("."))]
        else:                # from .. import kernel_cache: the modules named, not __init__
            targets = [base / alias.name for alias in node.names]
        for target in targets:
            for dep in (target.with_suffix(".py"), target / "__init__.py"):
                if dep.is_file() and dep != path:
                    h.update(dep.read_bytes())
                    break
    return h.hexdigest()[:20]


class ContentKeyedLocator:
    """A numba cache locator (the interface of numba.core.caching's locators) for functions
    defined in emsolver's own source files."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._digest = source_digest(py_file)
        module = pathlib.Path(py_file).resolve().relative_to(_PACKAGE_DIR).with_suffix("")
        self._cache_path = str(CACHE_ROOT / f"{'.'.join(module.parts)}-{self._digest}")

    def ensure_cache_path(self):
        os.makedirs(self._cache_path, exist_ok=True)
        tempfile.TemporaryFile(dir=self._cache_path).close()     # writable?

    def get_cache_path(self):
        return self._cache_path

    def get_source_stamp(self):
        return self._digest

    def get_disambiguator(self):
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            inside = pathlib.Path(py_file).resolve().is_relative_to(_PACKAGE_DIR)
        except (OSError, ValueError):
            return None
        if not inside or not os.path.isfile(py_file):
            return None
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:      # not writable: numba's own locators decide
            return None
        return self


def install() -> None:
    """Put ContentKeyedLocator first in numba's locator list (idempotent). The list is a
    numba internal with no public equivalent (tests/test_architecture.py ALLOWED).
    EMSOLVER_KERNEL_CACHE=path leaves numba's own path-keyed locators (the old behaviour,
    for benchmarks/bench_run_cost.py)."""
    if os.environ.get("EMSOLVER_KERNEL_CACHE", "content") == "path":
        return
    from numba.core import caching   # here: the digests and cpu_tag need no numba import
    classes = caching.CacheImpl._locator_classes
    if ContentKeyedLocator not in classes:
        classes.insert(0, ContentKeyedLocator)


if __name__ == "__main__":
    import argparse
    import shutil

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clear", action="store_true", help=f"remove {CACHE_ROOT}")
    args = ap.parse_args()
    if args.clear:
        shutil.rmtree(CACHE_ROOT, ignore_errors=True)
    print(CACHE_ROOT)
