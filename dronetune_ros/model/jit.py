"""Numba's options for every kernel: cached, numpy's error model, no GIL.

``INLINE`` makes numba copy a function into each caller, for functions that take arrays (called, they pay
reference counting); functions of tuples and numbers alone take ``OPTS`` and are called, as LLVM inlines them
itself and numba's copies only cost compile time (docs/flight_stacks.md, docs/architecture.md).
"""

OPTS = dict(cache=True, error_model='numpy', nogil=True)
INLINE = dict(inline='always', **OPTS)
