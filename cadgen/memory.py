"""Hand freed memory back to the system, so that the pipeline's processes stay small.

CPython and numpy free their objects into the C allocator, which keeps the pages for reuse: a
process that drew a picture or checked a part keeps its peak size until it ends. The pipeline's
peak is the sum over its processes (the main one, a MuJoCo renderer, a drawing worker), so each
returns what it no longer uses at the points where it has just let go of something large (after
a stage, after a picture). glibc's ``malloc_trim`` does it; elsewhere this is a no-op.
"""

from __future__ import annotations

import ctypes
import ctypes.util

_LIBC: list = []


def _libc():
    if not _LIBC:
        try:
            lib = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
            _LIBC.append(lib if hasattr(lib, "malloc_trim") else None)
        except OSError:
            _LIBC.append(None)
    return _LIBC[0]


def release() -> None:
    """Return the allocator's free pages to the system (what reference counting freed)."""
    lib = _libc()
    if lib is not None:
        lib.malloc_trim(0)
