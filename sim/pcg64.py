"""numpy's PCG64 draws from numba code, in the same order as the Generator's own methods.

Compiled code gets a generator's state address (:func:`state_address`) and calls PCG64's C
functions through ctypes, numpy's documented way to use a BitGenerator in numba (handing
numba the Generator object costs about 7 us a call). :func:`integers` is
``Generator.integers(n)``: numpy's Lemire rejection on 32-bit draws, which draws nothing
when n is 1. :func:`binomial` is ``Generator.binomial(n, p)`` where numpy draws it by
inversion (numpy/random/src/distributions/distributions.c, ``random_binomial``: n * min(p,
1 - p) <= 30, :func:`inverts`); beyond that numpy switches to BTPE, which is not written
here. Functions that call these cannot be cached by numba (they hold a ctypes pointer):
they compile once per process.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["NEXT_DOUBLE", "NEXT_UINT32", "binomial", "integers", "inverts", "state_address"]

_CTYPES = np.random.PCG64().ctypes
#: the same C functions for every PCG64, called with a generator's state address
NEXT_DOUBLE = _CTYPES.next_double
NEXT_UINT32 = _CTYPES.next_uint32

#: numpy 2.4 computes the inversion's P(X = 0) = (1 - p)^n as exp(n log1p(-p)), earlier
#: releases as exp(n log(1 - p)) (numpy commit 72574772c1); the draws follow the one installed
_LOG1P = np.lib.NumpyVersion(np.__version__) >= "2.4.0rc1"
_LOW32 = np.uint64(0xFFFFFFFF)
_SHIFT = np.uint64(32)


def state_address(rng: np.random.Generator) -> int:
    bits = rng.bit_generator
    if not isinstance(bits, np.random.PCG64):
        name = type(bits).__name__
        raise TypeError(f"the compiled kernels draw from PCG64 generators, got {name}")
    return bits.ctypes.state_address


@numba.njit(cache=False, nogil=True)
def integers(state, n):
    """``rng.integers(n)`` for 1 <= n < 2**32, consuming the same draws."""
    if n <= 1:
        return 0
    excl = np.uint64(n)
    m = np.uint64(NEXT_UINT32(state)) * excl
    leftover = m & _LOW32
    if leftover < excl:
        threshold = (_LOW32 - np.uint64(n - 1)) % excl
        while leftover < threshold:
            m = np.uint64(NEXT_UINT32(state)) * excl
            leftover = m & _LOW32
    return np.int64(m >> _SHIFT)


@numba.njit(cache=True, nogil=True)
def inverts(n, p):
    """Whether numpy's ``Generator.binomial(n, p)`` draws by inversion (else BTPE)."""
    if n == 0 or p == 0.0:
        return True  # no draw at all
    if p <= 0.5:
        return p * n <= 30.0
    return (1.0 - p) * n <= 30.0


@numba.njit(cache=False, nogil=True)
def binomial(state, n, p):
    """``rng.binomial(n, p)`` for n >= 0 and 0 <= p <= 1 where :func:`inverts`, consuming
    the same draws (numpy's ``random_binomial``: for p > 0.5, n minus a draw at 1 - p)."""
    if not inverts(n, p):
        raise ValueError("numpy draws this binomial by BTPE, which is not compiled")
    if n == 0 or p == 0.0:
        return 0
    if p <= 0.5:
        return _inversion(state, n, p)
    return n - _inversion(state, n, 1.0 - p)


@numba.njit(cache=False, nogil=True)
def _inversion(state, n, p):
    """numpy's ``random_binomial_inversion``, operation for operation (the same floats)."""
    q = 1.0 - p
    qn = math.exp(n * math.log1p(-p)) if _LOG1P else math.exp(n * math.log(q))
    mean = n * p
    bound = np.int64(min(float(n), mean + 10.0 * math.sqrt(mean * q + 1)))
    x = 0
    px = qn
    u = NEXT_DOUBLE(state)
    while u > px:
        x += 1
        if x > bound:
            x = 0
            px = qn
            u = NEXT_DOUBLE(state)
        else:
            u -= px
            px = ((n - x + 1) * p * px) / (x * q)
    return x
