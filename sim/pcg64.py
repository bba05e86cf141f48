"""numpy's PCG64 draws from numba code, in the same order as the Generator's own methods.

Compiled code gets a generator's state address (:func:`state_address`) and calls PCG64's C
functions through ctypes, numpy's documented way to use a BitGenerator in numba (handing
numba the Generator object costs about 7 us a call). :func:`integers` is
``Generator.integers(n)``: numpy's Lemire rejection on 32-bit draws, which draws nothing
when n is 1. Functions that call these cannot be cached by numba (they hold a ctypes
pointer): they compile once per process.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["NEXT_DOUBLE", "NEXT_UINT32", "integers", "state_address"]

_CTYPES = np.random.PCG64().ctypes
#: the same C functions for every PCG64, called with a generator's state address
NEXT_DOUBLE = _CTYPES.next_double
NEXT_UINT32 = _CTYPES.next_uint32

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
