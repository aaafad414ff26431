"""Returning freed memory to the system (glibc), so that a big request leaves the server's resident
set where it was.

glibc's malloc raises its mmap threshold dynamically: after a large buffer (a request body, a
parsed list of 100 000 rows, an answer's JSON) is freed, the next ones of that size come from the
heap, whose freed pages are kept. Measured on a 100 000-row batch: the server grew by ~50 MB per
round of four such requests with the default, and returned to within 10 MB with a fixed threshold
of 1 MiB (buffers above it are mmapped and unmapped on free). Elsewhere (musl, macOS) these are no-ops.
"""

from __future__ import annotations

import ctypes
from typing import Any

__all__ = ["fix_mmap_threshold", "trim_heap", "MMAP_THRESHOLD_BYTES"]

#: Allocations at least this large are mmapped (and given back on free), bytes.
MMAP_THRESHOLD_BYTES = 1 << 20
_M_MMAP_THRESHOLD = -3  # glibc <malloc.h>
_libc: Any = None


def _glibc() -> Any:
    global _libc
    if _libc is None:
        try:
            lib = ctypes.CDLL("libc.so.6")
            lib.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
            lib.malloc_trim.argtypes = [ctypes.c_size_t]
            _libc = lib
        except (OSError, AttributeError):
            _libc = False
    return _libc


def fix_mmap_threshold() -> None:
    """Fix glibc's mmap threshold at :data:`MMAP_THRESHOLD_BYTES` (disables its dynamic growth)."""
    lib = _glibc()
    if lib:
        lib.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)


def trim_heap() -> None:
    """glibc's ``malloc_trim(0)``: free heap pages at the top and in the middle back to the system."""
    lib = _glibc()
    if lib:
        lib.malloc_trim(0)
