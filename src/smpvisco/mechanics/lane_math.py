"""exp, expm1 and log written as arithmetic (numba), so that a loop over lanes packs them.

LLVM has no vector math library here, so ``np.exp``, ``np.expm1`` and ``np.log`` stay
scalar calls in a loop over the lanes (``mechanics.lanes``), each a long dependent chain.
These are the classic reductions (fdlibm's, for log) with the bit manipulations as integer
arithmetic on the double's bits and no branch, so the same loop runs them W lanes at a time.

Accuracy: within 2 ulp of the exact value (``tests/test_lane_math.py`` checks the bound
against long-double references over dense samples), for exp and expm1 on [-707, 709] and
log on positive doubles. exp and expm1 reduce x = k ln2 + r, |r| <= ln2 / 2, with ln2 in
two parts (k ln2_hi exact), take expm1(r) from its Taylor polynomial of degree 13 (the
remainder below 2^-56 |r|), and scale by 2^k; log is fdlibm's (x = 2^k (1 + f) with
1 + f in [sqrt(2)/2, sqrt(2)), a series in s = f / (2 + f)). Outside the range exp gives 0
below and inf above, expm1 -1 and inf; log(0) = -inf, log(inf) = inf, log of a negative
number NaN; a NaN gives NaN.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from smpvisco.mechanics.jit import inline_jit


@intrinsic
def _bits(typingctx, x):
    """The int64 whose bits are the float64 x."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _float(typingctx, i):
    """The float64 whose bits are the int64 i."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


# 1.5 * 2^52: x + SHIFT - SHIFT rounds x to an integer (|x| < 2^51), and the low bits of
# x + SHIFT hold that integer, so it needs no float-to-int conversion (AVX2 has none packed).
_SHIFT = 6755399441055744.0
_INV_LN2 = 1.4426950408889634
# ln2 in two parts, the first with 32 trailing zero bits (k * LN2_HI exact for |k| < 2^20).
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_EXP_LO, _EXP_HI = -707.0, 709.0
# 1 / n! for n = 2..13 (Taylor of expm1: the truncation after r^13 is below 2^-56 r).
_C2, _C3, _C4, _C5 = 1.0 / 2.0, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0
_C6, _C7, _C8 = 1.0 / 720.0, 1.0 / 5040.0, 1.0 / 40320.0
_C9, _C10, _C11 = 1.0 / 362880.0, 1.0 / 3628800.0, 1.0 / 39916800.0
_C12, _C13 = 1.0 / 479001600.0, 1.0 / 6227020800.0


@inline_jit
def _reduce(x):
    """(expm1(r), 2^k) with x = k ln2 + r, |r| <= ln2 / 2, for x clamped to the range."""
    xc = min(max(x, _EXP_LO), _EXP_HI)
    t = xc * _INV_LN2 + _SHIFT
    kf = t - _SHIFT
    r = (xc - kf * _LN2_HI) - kf * _LN2_LO
    k = _bits(t) - _bits(_SHIFT)
    scale = _float((k + 1023) << 52)
    q = _C12 + r * _C13
    q = _C11 + r * q
    q = _C10 + r * q
    q = _C9 + r * q
    q = _C8 + r * q
    q = _C7 + r * q
    q = _C6 + r * q
    q = _C5 + r * q
    q = _C4 + r * q
    q = _C3 + r * q
    q = _C2 + r * q
    return r + (r * r) * q, scale


@inline_jit
def exp(x):
    """exp(x), to 2 ulp on [-707, 709] (see the module)."""
    p, scale = _reduce(x)
    y = scale * (1.0 + p)
    y = 0.0 if x < _EXP_LO else y
    y = np.inf if x > _EXP_HI else y
    return x if x != x else y


@inline_jit
def expm1(x):
    """exp(x) - 1, to 2 ulp on [-707, 709] (see the module): 2^k expm1(r) + (2^k - 1),
    the second term exact and the sum without cancellation (|2^k expm1(r)| < 0.42 * 2^k)."""
    p, scale = _reduce(x)
    y = scale * p + (scale - 1.0)
    y = -1.0 if x < _EXP_LO else y
    y = np.inf if x > _EXP_HI else y
    # x for a NaN, and for a zero (expm1(-0.0) is -0.0; the polynomial gives +0.0)
    return x if x != x or x == 0.0 else y


# fdlibm's e_log.c: log(1 + f) = f - f^2 / 2 + s (f^2 / 2 + R(s^2)), s = f / (2 + f).
_LG1, _LG2 = 6.666666666666735130e-01, 3.999999999940941908e-01
_LG3, _LG4 = 2.857142874366239149e-01, 2.222219843214978396e-01
_LG5, _LG6 = 1.818357216161805012e-01, 1.531383769920937332e-01
_LG7 = 1.479819860511658591e-01
_TWO54 = 18014398509481984.0
_MANT = 0x000FFFFFFFFFFFFF
_ONE_BITS = 0x3FF0000000000000
# added to the mantissa bits, carries into bit 52 when the mantissa is >= sqrt(2) - 1
_SQRT2_CARRY = 0x00095F6400000000
_BIT52 = 0x0010000000000000
_MIN_NORMAL = 2.2250738585072014e-308


@inline_jit
def log(x):
    """log(x), to 1 ulp for positive x (see the module): x = 2^k (1 + f) with
    1 + f in [sqrt(2)/2, sqrt(2)), then fdlibm's series."""
    sub = x < _MIN_NORMAL
    xs = x * _TWO54 if sub else x
    ix = _bits(xs)
    mant = ix & _MANT
    i = (mant + _SQRT2_CARRY) & _BIT52
    k = (ix >> 52) - 1023 + (i >> 52) - (54 if sub else 0)
    f = _float(mant | (_ONE_BITS ^ i)) - 1.0
    dk = _float(k + _bits(_SHIFT)) - _SHIFT
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    t1 = w * (_LG2 + w * (_LG4 + w * _LG6))
    t2 = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7)))
    R = t2 + t1
    hfsq = 0.5 * f * f
    y = dk * _LN2_HI - ((hfsq - (s * (hfsq + R) + dk * _LN2_LO)) - f)
    y = -np.inf if x == 0.0 else y
    y = np.nan if x < 0.0 else y
    return x if not (x < np.inf) else y
