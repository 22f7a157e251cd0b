"""BLAS thread limits without rescanning the process's libraries on every call.

``threadpoolctl.threadpool_limits`` inspects every loaded shared library each time it
is entered; beside OCCT's hundreds of libraries that costs about 20 ms, as much as a
small fill's solve.  One :class:`threadpoolctl.ThreadpoolController` is made on first
use (numpy's and scipy's BLAS are loaded by then) and reused.
"""
from __future__ import annotations

from contextlib import AbstractContextManager

_controller = None


def one_blas_thread() -> AbstractContextManager:
    """A context in which BLAS runs single-threaded (the systems here are small and
    banded; a threaded BLAS beside another busy process slows them down tenfold)."""
    global _controller
    if _controller is None:
        import scipy.linalg  # noqa: F401  (loads scipy's BLAS before the scan)
        from threadpoolctl import ThreadpoolController
        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")
