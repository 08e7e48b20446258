"""The one place that owns the numba decorator policy and the compiled-kernel cache.

Every kernel in :mod:`entryguide.core` is compiled with ``njit`` from here:
no-python mode, no fast-math (IEEE semantics, so NaN detection and results are
reproducible), ``nogil``, an on-disk cache of the machine code, and no reference
counting of arrays (numba's ``_nrt=False``).

Why no reference counting: numba increments and decrements the reference count of
every array argument of a function that has more than one basic block (an atomic
operation each); the refcount pruning pass removes the pairs only in straight-line
code.  The closed loop passes seven arrays through several small branchy kernels at
every right-hand-side evaluation, and those atomics cost three times the arithmetic
(measured: 430 ns against 120 ns per evaluation).  The kernels never allocate or
return arrays, so they need no reference counting; only the entry points that
allocate their scratch arrays (``allocates=True``: ``fly``) keep it.

The cache never lives inside the installed package, and it is keyed by
everything that defines the kernels.  numba's own ``cache=True`` writes into the
package's ``__pycache__`` (which survives ``pip uninstall``) and invalidates a
function only when its own file changes, so after an edit of a file it calls or
inlines (``core/atmosphere.py``, say) it would mix old and new machine code.
Here every function is cached under ``<root>/entryguide/<key>/`` where

* ``<root>`` is ``$NUMBA_CACHE_DIR`` when set (numba's own setting), else the
  per-user cache folder (``$XDG_CACHE_HOME`` or ``~/.cache`` on Linux,
  ``~/Library/Caches`` on macOS, ``%LOCALAPPDATA%`` on Windows);
* ``<key>`` (:func:`cache_key`) is ``py<X.Y>-numba<version>-<hash>``, the hash
  being a SHA-256 of every shared kernel source file (``core/**/*.py`` and this file,
  found by globbing) and of the Python, numba, llvmlite and NumPy versions.

A kernel outside ``core/`` (a law's: ``laws/<law>/``, or a third party's) is keyed on its own: the
stamp of each of its kernels is the digest of its package's files (of its own file, for a module
outside a package) and of the packages of this project's laws it imports
(:func:`law_module_digest`; ``laws/fnpeg_adaptive`` imports ``laws/fnpeg``).  The full loop takes a law's kernels as first-class functions
and never links them in; a law's plain loop build (``core/loop_plain.py``) holds its law's
code, and its stamp carries that law's digests too (``LAW_SOURCES``).  So editing a law, or
adding one, recompiles that law (its kernels and its plain build) alone.
Any change to a shared kernel file, or an upgrade, gives a new key: the first run
compiles once (``scripts/bench.py compile --plugin``), later ones load the machine
code (``scripts/bench.py startup``).  Only the :data:`KEEP_KEYS` most
recently used key folders are kept; the designed references (:mod:`entryguide.flight.reference`)
are kept in them too.  When no cache folder can be written, the kernels compile in
memory on every run.

Loading cached machine code skips numba's refresh of the target context (see
``_KeyedFunctionCache.load_overload``): half a second of every start that only compiling needs.

Setting ``NUMBA_DISABLE_JIT=1`` runs every kernel as plain Python.
"""
from __future__ import annotations

import ast
import atexit
import functools
import hashlib
import json
import os
import shutil
import sys
import time
import warnings
from datetime import datetime, timezone
from pathlib import Path

import llvmlite
import numba
import numba.core.event
import numpy as np
from numba.core import caching
from numba.core.dispatcher import Dispatcher
from numba.core.errors import NumbaExperimentalFeatureWarning
from numba.core.runtime import rtsys

__all__ = ["njit", "cache_key", "cache_dir", "kernel_sources", "is_cached", "keeps_cache", "on_first_compile",
           "PACKAGE_DIR"]

PACKAGE_DIR = Path(__file__).resolve().parent
KERNEL_GLOBS = ("core/**/*.py", "_jit.py")  # every file that defines shared compiled code
LAW_PACKAGES = "laws"  # laws/<law>/: this project's law packages (each keyed on its own, law_module_digest)
KEEP_KEYS = 5  # key folders kept under <root>/entryguide (the most recently used)


def law_modules(package_dir: Path = PACKAGE_DIR) -> list[Path]:
    """The kernel modules of this project's law packages (``laws/<law>/kernels.py``), sorted."""
    return sorted(p for p in (Path(package_dir) / LAW_PACKAGES).glob("*/kernels.py") if p.is_file())


def kernel_sources(package_dir: Path = PACKAGE_DIR) -> list[Path]:
    """Every shared kernel source file of the package at ``package_dir`` (the key's), sorted."""
    return sorted({p for pattern in KERNEL_GLOBS for p in Path(package_dir).glob(pattern) if p.is_file()})


def _package_files(path: Path) -> list[Path]:
    """The files that key the kernels of the module at ``path``: its package's, or itself outside a package."""
    folder = path.parent
    if (folder / "__init__.py").is_file():
        return sorted(p for p in folder.rglob("*.py") if p.is_file())
    return [path]


def _imported_law_packages(files: list[Path]) -> set[Path]:
    """The ``__init__.py`` of this project's law packages (``entryguide.laws.<x>``) that ``files`` import."""
    package = f"{PACKAGE_DIR.name}.{LAW_PACKAGES}"
    names = set()
    for path in files:
        for node in ast.walk(ast.parse(path.read_bytes(), filename=str(path))):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                module = node.module
                if module == package:  # from entryguide.laws import fnpeg
                    names.update(a.name for a in node.names)
                elif module.startswith(package + "."):  # from entryguide.laws.fnpeg.kernels import x
                    names.add(module[len(package) + 1:].split(".")[0])
            elif isinstance(node, ast.Import):
                names.update(a.name[len(package) + 1:].split(".")[0] for a in node.names
                             if a.name.startswith(package + "."))
    # the law packages of the entryguide package the files belong to (a copy's own), else of this one
    roots = [a for a in files[0].parents if a.name == PACKAGE_DIR.name and (a / "_jit.py").is_file()]
    folder = (roots[0] if roots else PACKAGE_DIR) / LAW_PACKAGES
    return {folder / n / "__init__.py" for n in names if (folder / n / "__init__.py").is_file()}


@functools.lru_cache(maxsize=None)
def law_module_digest(path: Path) -> str:
    """SHA-256 (hex) of the package of the module at ``path`` and of every law package it imports, directly or not.

    Each file is hashed with its path relative to its package's parent folder, so a copy of the package
    elsewhere keys the same.
    """
    seen, todo = set(), [Path(path).resolve()]
    files = set()
    while todo:
        p = todo.pop()
        own = _package_files(p)
        if own[0] in seen:
            continue
        seen.add(own[0])
        files.update(own)
        todo.extend(_imported_law_packages(own))
    h = hashlib.sha256()
    for f in sorted(files):
        root = f.parent.parent if (f.parent / "__init__.py").is_file() else f.parent
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def tree_digest(package_dir: Path, files: list[Path]) -> str:
    """SHA-256 (hex) of the relative paths and contents of ``files`` below ``package_dir``."""
    h = hashlib.sha256()
    for p in files:
        h.update(p.relative_to(package_dir).as_posix().encode() + b"\0")
        h.update(p.read_bytes() + b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=None)
def cache_key(package_dir: Path = PACKAGE_DIR) -> str:
    """``py<X.Y>-numba<version>-<16 hex>``: the kernel sources and tool versions the cache holds."""
    versions = f"{sys.version}|numba {numba.__version__}|llvmlite {llvmlite.__version__}|numpy {np.__version__}"
    digest = hashlib.sha256((tree_digest(package_dir, kernel_sources(package_dir)) + versions).encode()).hexdigest()
    return f"py{sys.version_info[0]}.{sys.version_info[1]}-numba{numba.__version__}-{digest[:16]}"


def cache_root() -> Path:
    """``<root>/entryguide``: ``$NUMBA_CACHE_DIR`` if set, else the per-user cache folder."""
    numba_dir = os.environ.get("NUMBA_CACHE_DIR") or numba.config.CACHE_DIR
    if numba_dir:
        return Path(numba_dir).expanduser() / "entryguide"
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local"
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base).expanduser() / "entryguide"


@functools.lru_cache(maxsize=None)
def cache_dir() -> Path:
    """The folder of this installation's compiled kernels; prunes old keys when it is new."""
    folder = cache_root() / cache_key()
    try:
        if folder.is_dir():
            os.utime(folder)  # mark as recently used
        else:
            folder.mkdir(parents=True, exist_ok=True)
            _prune(folder.parent, keep=folder)
    except OSError:
        pass  # numba's locator below checks writability and falls back to no cache
    return folder


def _prune(root: Path, keep: Path) -> None:
    """Delete all but the KEEP_KEYS most recently used key folders under ``root``."""
    try:
        olds = sorted((p for p in root.glob("py*-numba*-*") if p.is_dir() and p != keep),
                      key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in olds[KEEP_KEYS - 1:]:
        shutil.rmtree(old, ignore_errors=True)


# --------------------------------------------------- numba cache plumbing ----
# numba picks a cache folder with the locator classes of its CacheImpl; this
# cache class has exactly one, which puts every function under cache_dir().


@functools.lru_cache(maxsize=None)
def _file_digest(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def source_digest(py_file: str) -> str:
    """The digest that keys the kernels of ``py_file``: a shared kernel file's own (the cache key covers them all),
    else its law package's and those it imports (:func:`law_module_digest`)."""
    path = Path(py_file).resolve()
    if path.is_relative_to(PACKAGE_DIR / "core") or path == PACKAGE_DIR / "_jit.py":
        return _file_digest(py_file)
    return law_module_digest(path)


class _KeyedLocator(caching._CacheLocator):
    """Locates a function's cache in ``cache_dir()/<its folder relative to the package>``."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        # a module that executes another file's source (core/loop_plain.py: core/loop.py's, with a switch
        # preset) compiles other code under the same file and line: its name keeps the two apart
        module = py_func.__module__.rpartition(".")[2]
        self._variant = "" if module == Path(py_file).stem else "-" + module
        # a loop build for one law (core/loop_plain.plain_loop) holds that law's code: its sources key it too
        self._law_sources = tuple(py_func.__globals__.get("LAW_SOURCES", ()))
        here = Path(py_file).resolve().parent
        try:
            sub = here.relative_to(PACKAGE_DIR).as_posix() or "."
        except ValueError:  # a function outside the package: its own file is in the stamp
            sub = "_other/" + self.get_suitable_cache_subpath(py_file)
        self._cache_path = str(cache_dir() / sub)

    def get_cache_path(self):
        return self._cache_path

    def get_source_stamp(self):
        return (cache_key(), source_digest(self._py_file), *(source_digest(p) for p in self._law_sources))

    def get_disambiguator(self):
        return f"{self._lineno}{self._variant}"

    @classmethod
    def from_function(cls, py_func, py_file):
        if not os.path.exists(py_file):
            return None
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            return None
        return self


class _KeyedCacheImpl(caching.CompileResultCacheImpl):
    _locator_classes = [_KeyedLocator]


class _KeyedFunctionCache(caching.FunctionCache):
    _impl_class = _KeyedCacheImpl

    def load_overload(self, sig, target_context):
        """The cached machine code of ``sig``, or None; the target context is not refreshed first.

        numba's own ``load_overload`` first refreshes the context: it imports and installs every
        lowering registry (and, through ``numba.np.arraymath``, scipy.linalg to probe for BLAS),
        about half a second of every start-up that only compiling needs.  Loading machine code
        needs the runtime (NRT) of the kernels that allocate, initialised here as the refresh
        would; numba refreshes the context itself before any compile (``CompilerBase``) and on
        a lowering miss (``BaseContext.get_function``).  Checked on the numba versions of
        :data:`QUICK_LOAD_NUMBA`; any other takes numba's own path.
        """
        if not _QUICK_LOAD:
            return super().load_overload(sig, target_context)
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)


#: numba versions (major, minor) whose cached kernels load without a refresh of the target context
QUICK_LOAD_NUMBA = ((0, 68),)
_QUICK_LOAD = tuple(numba.version_info.short) in QUICK_LOAD_NUMBA


_WARNED = []


class _LazyCache:
    """The keyed cache of one kernel, made on its first use.

    Making a cache locates its folder and checks that it can be written (a folder made, a file
    opened): a few milliseconds for each of the package's hundred-odd kernels at every import,
    where a warm start loads only the loop and the flown law's (the loop's machine code holds
    its callees).  Until then this stands in for numba's ``_cache``.
    """

    __slots__ = ("_py_func", "_cache")

    def __init__(self, py_func):
        self._py_func = py_func
        self._cache = None

    def real(self):
        """The cache itself: keyed, or numba's null cache when no folder can be written (warned once)."""
        if self._cache is None:
            try:
                self._cache = _KeyedFunctionCache(self._py_func)
            except Exception as exc:  # no writable cache folder: compile in memory (slower, never stale)
                self._cache = caching.NullCache()
                if not _WARNED:
                    _WARNED.append(True)
                    warnings.warn(f"entryguide: no compiled-kernel cache ({exc}); kernels compile on every run",
                                  RuntimeWarning, stacklevel=2)
        return self._cache

    def __getattr__(self, name):
        return getattr(self.real(), name)


def _attach_cache(dispatcher) -> None:
    dispatcher._cache = _LazyCache(dispatcher.py_func)


def _cache_of(dispatcher):
    """``dispatcher``'s cache itself (a lazy one made now), or None (NUMBA_DISABLE_JIT=1: a plain function)."""
    cache = getattr(dispatcher, "_cache", None)
    return cache.real() if isinstance(cache, _LazyCache) else cache


def keeps_cache(dispatcher) -> bool:
    """Whether ``dispatcher``'s machine code is kept in the keyed cache (False: compiled in memory, or not at all)."""
    return isinstance(_cache_of(dispatcher), _KeyedFunctionCache)


def is_cached(dispatcher) -> bool:
    """Whether the cache holds machine code of ``dispatcher`` for the current sources (True when not compiled)."""
    if not isinstance(dispatcher, Dispatcher):  # NUMBA_DISABLE_JIT=1: nothing to compile
        return True
    cache = _cache_of(dispatcher)
    if not isinstance(cache, _KeyedFunctionCache):
        return False
    try:
        return bool(cache._cache_file._load_index())  # {} when absent, unreadable or of older sources
    except Exception:
        return False


# ------------------------------------------------------- the compile notice ----
# A cold compile takes tens of seconds; numba says nothing meanwhile.  numba announces every
# compile that its cache could not serve ("numba:compile", never for a cache hit): the first
# one of an entryguide kernel prints one line on stderr, once per process, with what the last
# cold compile took on this machine (measured from the first compile's start to the last one's
# end, written to the cache root when the process ends), or, never measured here, an estimate.

COMPILE_LOG = "last_cold_compile.json"  #: in the cache root: {"seconds": ..., "utc": ...} of the last cold compile
COMPILE_ESTIMATE = "about 20-40 s on two cores, never measured on this machine yet"
COMPILE_NOTICE = "entryguide: compiling kernels once ({took}); the machine code is cached in {folder}"
COMPILE_NOTICE_NO_CACHE = "entryguide: compiling the kernels ({took}; no writable cache folder, so on every run)"


def last_cold_compile() -> dict | None:
    """The last measured cold compile on this machine ({"seconds", "utc"}), or None."""
    try:
        record = json.loads((cache_root() / COMPILE_LOG).read_text())
        return record if isinstance(record, dict) and float(record["seconds"]) > 0.0 else None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def compile_took_text() -> str:
    """What the notice says a cold compile takes: the last one measured here, or the estimate."""
    record = last_cold_compile()
    if record is None:
        return COMPILE_ESTIMATE
    return f"the last cold compile on this machine took {float(record['seconds']):.0f} s, {record.get('utc', '')}"


class _CompileNotice(numba.core.event.Listener):
    def __init__(self):
        self.said = False
        self.started = self.ended = None

    def on_start(self, event):
        if self.said:
            return
        dispatcher = (event.data or {}).get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
        if not module.startswith("entryguide"):
            return
        self.said = True
        self.started = time.perf_counter()
        atexit.register(self._record)
        took = compile_took_text()
        text = (COMPILE_NOTICE.format(took=took, folder=cache_dir()) if keeps_cache(dispatcher)
                else COMPILE_NOTICE_NO_CACHE.format(took=took))
        try:
            print(text, file=sys.stderr, flush=True)
        except (OSError, ValueError):  # no stderr (closed): compile in silence
            pass
        for callback in _FIRST_COMPILE:
            try:
                callback()
            except Exception:  # noqa: BLE001 (a helper's failure must never fail the compile it saw)
                pass

    def on_end(self, event):
        if self.said:
            self.ended = time.perf_counter()

    def _record(self):
        """At exit: what this process's compiles took, first start to last end (the next notice says it)."""
        if self.started is None or self.ended is None or self.ended <= self.started:
            return
        try:
            root = cache_root()
            root.mkdir(parents=True, exist_ok=True)
            utc = datetime.now(timezone.utc).strftime("%Y-%m-%d")
            (root / COMPILE_LOG).write_text(json.dumps({"seconds": round(self.ended - self.started, 1), "utc": utc}))
        except OSError:  # no writable cache: nothing to remember
            pass


_NOTICE = _CompileNotice()
numba.core.event.register("numba:compile", _NOTICE)
_FIRST_COMPILE: list = []


def on_first_compile(callback) -> None:
    """Run ``callback()`` at the first compile of an entryguide kernel in this process, or now if one was.

    A warm start (everything loaded from the cache) never runs it.
    """
    if _NOTICE.said:
        callback()
    else:
        _FIRST_COMPILE.append(callback)


# the full loop takes a law's kernels as first-class functions (entryguide.core.contract.Kernels);
# numba flags them as experimental
warnings.filterwarnings("ignore", category=NumbaExperimentalFeatureWarning)


def _quiet_wraparound(f):
    """``f`` run as plain Python with numpy's overflow warnings off: its uint64 arithmetic wraps around on
    purpose (a hash), as the compiled code's does silently; the results are the same."""
    @functools.wraps(f)
    def plain(*args):
        with np.errstate(over="ignore"):
            return f(*args)

    return plain


def njit(func=None, *, allocates: bool = False, inline: str = "never", wraps_around: bool = False,
         internal: bool = False):
    """Compile ``func`` with the project's numba policy (keyed cache, no fastmath, nogil, no refcounting).

    ``allocates=True`` for a kernel that creates arrays (it keeps numba's reference
    counting); every other kernel may only read and write the arrays it is given.
    ``inline="always"`` inlines the kernel into its callers in numba's IR: only for the
    small kernels of the right-hand side (a call passes every array as seven machine
    words; LLVM does not inline across numba's per-function modules).
    ``wraps_around=True`` for a kernel whose unsigned integer arithmetic overflows on purpose
    (the sensor-noise hash): with ``NUMBA_DISABLE_JIT=1`` it runs without numpy's overflow
    warnings (compiled, nothing changes).
    ``internal=True`` for a kernel only other kernels call: numba builds it no Python or C
    entry wrapper (which are compiled, and linked into every caller's module, for nothing;
    the closed loop's internals compile 2 s faster), and it cannot be called from Python.
    """
    options = dict(cache=False, fastmath=False, nogil=True, error_model="numpy", inline=inline)
    if not allocates:
        options["_nrt"] = False
    if internal:
        options.update(no_cpython_wrapper=True, no_cfunc_wrapper=True)

    def compile_(f):
        dispatcher = numba.njit(**options)(f)
        if isinstance(dispatcher, Dispatcher):  # not with NUMBA_DISABLE_JIT=1
            _attach_cache(dispatcher)
        elif wraps_around:
            return _quiet_wraparound(dispatcher)
        return dispatcher

    return compile_ if func is None else compile_(func)
