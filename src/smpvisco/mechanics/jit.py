"""numba compilation settings of the package's kernels, and views without a memory owner.

Every compiled function of the package (the material kernel's modules and
``fe.assembly_kernel``) goes through :func:`cached_njit`, i.e. ``cache=True``: compilation
happens once per checkout, the cache landing in ``NUMBA_CACHE_DIR`` if set, else next to
the source in ``__pycache__`` (ignored by git), or, in a read-only checkout, in numba's
per-user cache directory; with none writable, once per process. numba keys a cached
function on its own source file only: after an edit of a helper module (``tensor3``,
``branch_update``, ``spatial_tangent``, ``lanes``, ``lane_math``, this one) clear the
``__pycache__`` caches (``*.nbi``, ``*.nbc``) of the modules that inline it.

Two decorators: :data:`loop_jit` for the loops called from Python, :data:`inline_jit` for
the branch and point helpers, which are inlined into the loops at numba's IR level. As
separate functions every call increfs and decrefs each array it is handed and binds (the
work buffers travel in tuples: some 20 arrays per branch), an atomic operation each; that
bookkeeping was about a third of the material update (benchmarks/bench_membrane.py). The
arithmetic is unchanged, so the results are bitwise those of the separate functions. For
the same reason the work arrays are views of one store without a memory owner
(:func:`piece`): binding and passing them costs no reference-count update.
"""

from __future__ import annotations

import numba
from numba import njit, types
from numba.extending import intrinsic


def cached_njit(fn=None, **options):
    """njit with the on-disk cache; without any writable cache location (numba tries
    NUMBA_CACHE_DIR, the source tree's __pycache__, then the user's cache directory) the
    kernel is compiled once per process instead of failing at import.

    Parameters
    ----------
    fn : callable, optional
        The function to compile (None: return a decorator taking it).
    **options
        Further ``numba.njit`` options.

    Returns
    -------
    numba dispatcher, or a decorator when ``fn`` is None
    """
    if fn is None:
        return lambda f: cached_njit(f, **options)
    try:
        return njit(cache=True, **options)(fn)
    except RuntimeError:
        return njit(**options)(fn)


# error_model="numpy": a float division by zero gives inf/nan instead of raising, so the
# compiled loops carry no zero-divisor branch per division (the kernels check J > 0 and
# positive eigenvalues themselves and report a status); the arithmetic, hence every result
# on valid input, is bitwise the same.
loop_jit = cached_njit(error_model="numpy")
inline_jit = cached_njit(inline="always", error_model="numpy")


@intrinsic
def _data_pointer(typingctx, array):
    """Pointer to the first element of a contiguous array (for ``numba.carray``)."""
    sig = types.CPointer(array.dtype)(array)

    def codegen(context, builder, signature, args):
        return context.make_array(signature.args[0])(context, builder, value=args[0]).data

    return sig, codegen


@inline_jit
def piece(store, offset, shape):
    """A view of ``store`` without a memory owner, so that numba keeps no reference count
    for it (compiled code only; ``store`` must outlive the view).

    Parameters
    ----------
    store : 1-D contiguous float array
    offset : int
        First element of the view in ``store``.
    shape : tuple of int
        Shape of the view (C order); offset + its size must not exceed ``store.size``.

    Returns
    -------
    array
        The view.
    """
    return numba.carray(_data_pointer(store[offset:]), shape)
