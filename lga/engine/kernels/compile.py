"""Compile control of the kernels: the :func:`kernel` decorator, the disk cache and the compile.

Every function of the kernels is a :func:`kernel`; the one entry point
(:func:`lga.engine.kernels.run`) is cached on disk by :class:`_SourceCache`, whose key holds a
hash of every file of this package and of lga/engine/bitops.py (:func:`source_files`), so an
edit of any of them compiles again. :func:`load_or_compile` compiles an entry point once across
processes (a file lock per signature), inside :func:`kernel_pipeline` (LLVM's vectorisers set
per kind of kernel). :func:`cache_hooks_missing` checks the Numba internals the cache relies on.
"""

from __future__ import annotations

import fcntl
import hashlib
import inspect
import warnings
from contextlib import contextmanager, nullcontext
from pathlib import Path

from numba import njit, typeof
from numba.core import config as numba_config
from numba.core.compiler_lock import global_compiler_lock
from numba.core.registry import cpu_target

try:  # Numba internals: checked by cache_hooks_missing, with a fallback to the plain cache
    from numba.core.caching import FunctionCache
except ImportError:  # pragma: no cover - a Numba release that moved it
    FunctionCache = object

from lga.engine.kernels.types import FixedRulesType


def source_files() -> list[Path]:
    """The files whose content is part of the kernels' cache key (:class:`_SourceCache`): every
    module of this package and lga/engine/bitops.py (whose helpers the kernels inline), sorted."""
    here = Path(__file__).resolve().parent
    return sorted([*here.glob("*.py"), here.parent / "bitops.py"])


def _source_hash() -> str:
    """A hash of the name and content of each of :func:`source_files`, in their order."""
    h = hashlib.sha256()
    for path in source_files():
        h.update(path.name.encode() + b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


_SOURCE_HASH = _source_hash()


#: the parts of Numba's cache that :class:`_SourceCache` overrides or calls, with the
#: parameters it relies on (Numba 0.60-0.68; tests/test_engine.py fails naming a change)
CACHE_HOOKS = {
    "_index_key": ("self", "sig", "codegen"),
    "load_overload": ("self", "sig", "target_context"),
    "save_overload": ("self", "sig", "data"),
    "flush": ("self",),
}


def cache_hooks_missing() -> str | None:
    """What of Numba's internals :class:`_SourceCache` relies on is missing or changed (None:
    everything is as expected). When something is, the kernels fall back to Numba's plain
    cache (:func:`kernel`)."""
    if FunctionCache is object:
        return "numba.core.caching.FunctionCache cannot be imported"
    for name, params in CACHE_HOOKS.items():
        fn = getattr(FunctionCache, name, None)
        if fn is None:
            return f"numba.core.caching.FunctionCache.{name} is gone"
        got = tuple(inspect.signature(fn).parameters)
        if got != params:
            return f"FunctionCache.{name} takes {got}, expected {params}"
    if not callable(getattr(cpu_target.typing_context, "refresh", None)):
        return "numba.core.registry.cpu_target.typing_context.refresh is gone"
    return None


_CACHE_HOOKS_MISSING = cache_hooks_missing()


class _SourceCache(FunctionCache):
    """Numba's on-disk cache with the hash of the kernels' sources (:func:`source_files`) in
    the key.

    Numba checks only the file of the cached function itself; a kernel compiled against an
    older phase, type or bitops.py helper (all of which it has inlined or linked in) would
    otherwise be loaded again.
    """

    def _index_key(self, sig, codegen):
        return (*super()._index_key(sig, codegen), _SOURCE_HASH)

    def load_overload(self, sig, target_context):
        # Numba refreshes the target context here, before the typing context. When that is the
        # first refresh of a process, the typing context ends up trying seven overload templates
        # of `getitem`/`setitem` (typed dict, list, unicode, ...) before the array template at
        # every array index: 21,652 template calls instead of 2,364 in a cold compile of `run`,
        # 0.7 s. Refreshing the typing context first keeps the usual order (the same order a
        # function without a cache gets); when nothing is new the refresh costs nothing.
        cpu_target.typing_context.refresh()
        try:
            return super().load_overload(sig, target_context)
        except Exception as err:  # an empty or damaged index or data file: compile again
            self._drop(err)
            return None

    def save_overload(self, sig, data):
        try:
            super().save_overload(sig, data)
        except Exception as err:  # the index was damaged after it was read: start it anew
            self._drop(err)
            super().save_overload(sig, data)

    def _drop(self, err: Exception) -> None:
        """Replace an unreadable cache index of this function by an empty one (Numba's own
        flush), saying so: the kernel is compiled again and its new entry saved."""
        warnings.warn(
            f"lga: unreadable kernel cache in {self.cache_path} ({type(err).__name__}: {err}); "
            "compiling again",
            RuntimeWarning,
            stacklevel=2,
        )
        self.flush()


def kernel(fn=None, *, entry=False, **options):
    """``njit(**options)`` for the kernels' functions.

    Only an entry point (``entry=True``: :func:`run`) is called from Python: it has a CPython
    wrapper (no C one) and is cached on disk with :class:`_SourceCache` (or Numba's plain
    cache, with a warning, when :func:`cache_hooks_missing` finds its internals changed). The
    other functions are called from compiled code only: no wrappers (their unboxing of every
    field of the NamedTuple arguments is a large part of a cold compile) and no cache entry of
    their own (an entry point's cached machine code holds its callees, so theirs would never be
    read, and writing them lengthened a cold compile: docs/performance.md).
    """
    options = {"no_cfunc_wrapper": True, **options}
    if not entry:
        options["no_cpython_wrapper"] = True

    def wrap(f):
        d = njit(cache=entry, **options)(f)
        if entry:
            if _CACHE_HOOKS_MISSING is None and hasattr(d, "_cache"):
                d._cache = _SourceCache(f)
            else:
                warnings.warn(
                    f"lga: Numba's cache internals changed ({_CACHE_HOOKS_MISSING or '_cache'}); "
                    "using Numba's plain cache, which sees edits of the cached function's own "
                    "file only: delete the kernel cache (lga/engine/kernels/__pycache__, or "
                    "$NUMBA_CACHE_DIR) after changing lga/engine/kernels or lga/engine/bitops.py",
                    RuntimeWarning,
                    stacklevel=2,
                )
        return d

    return wrap(fn) if fn is not None else wrap


def load_or_compile(entry, args: tuple) -> None:
    """Load or compile the entry point ``entry`` (a :func:`kernel` with ``entry=True``, as
    :func:`lga.engine.kernels.run`) for the arguments ``args`` (those of a call), holding a file
    lock named after the signature in the kernel cache's folder: jobs started together
    (``snakemake -j2``, jobs of a cluster sharing the cache) compile a rule set's kernel once,
    and the others wait and load it from the cache instead of compiling it too. Without a
    cache folder it can create, it just compiles (or loads). A compile runs inside
    :func:`kernel_pipeline` (LLVM's vectorisers set per kind of kernel)."""
    sig = tuple(typeof(a) for a in args)
    if sig in getattr(entry, "overloads", {sig: None}):  # loaded, or not a Numba dispatcher
        return
    folder = getattr(getattr(entry, "_cache", None), "cache_path", None)
    stem = getattr(getattr(entry, "py_func", None), "__name__", "entry")
    try:
        if folder is None:
            raise OSError("no cache folder")
        Path(folder).mkdir(parents=True, exist_ok=True)
        name = hashlib.sha256(f"{_SOURCE_HASH} {sig}".encode()).hexdigest()[:16]
        fh = open(Path(folder) / f"{stem}-{name}.lock", "a")  # noqa: SIM115 - held while compiling
    except OSError:
        fh = None  # no lock file: compile (or load) unlocked
    with fh if fh is not None else nullcontext():
        if fh is not None:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX)
            except OSError:  # a file system without locks: compile (or load) unlocked
                pass
        with kernel_pipeline(isinstance(sig[0], FixedRulesType)):
            entry.compile(sig)


@contextmanager
def kernel_pipeline(specialised: bool):
    """Compile inside with LLVM's SLP vectoriser on and, for a specialised kernel, its loop
    vectoriser off (Numba's ``NUMBA_SLP_VECTORIZE`` and ``NUMBA_LOOP_VECTORIZE``, whose
    defaults are off and on), holding Numba's compiler lock so that no other thread compiles
    meanwhile; the settings are restored after.

    Why: the specialised kernels' loops run over the few words of a column, too few for
    vectors, and the vectorised copies LLVM adds (with their run-time checks) slow them down,
    while the shared kernel gains from them; the SLP vectoriser (which packs straight-line
    code) helps both. The measurements, on every case of ``benchmarks/speed.py``, are in
    docs/performance.md ("Speed, part 3, seventh round"). The machine code differs, the runs
    do not (the same operations on integers). Numba reads both settings each time it builds an optimisation
    pipeline (``numba.core.codegen``); ``tests/test_engine.py`` checks that it still does.
    """
    with global_compiler_lock:
        old = numba_config.LOOP_VECTORIZE, numba_config.SLP_VECTORIZE
        numba_config.SLP_VECTORIZE = 1
        if specialised:
            numba_config.LOOP_VECTORIZE = 0
        try:
            yield
        finally:
            numba_config.LOOP_VECTORIZE, numba_config.SLP_VECTORIZE = old
