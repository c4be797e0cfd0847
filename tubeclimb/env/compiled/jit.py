"""The numba decorator of the compiled route, and the rounding slack it shares with numpy.

Kept apart so every domain module imports it without importing another domain.
"""

from __future__ import annotations

import numba

#: The decorator of every function that allocates nothing: compiled without numba's reference
#: counting. With it, each inlined call of a helper taking arrays (``feasible_nb`` and the like,
#: called ~500 times per state) increfs and decrefs every array argument with atomic
#: instructions, which measured 65 % of the kernel's time; these functions only read their
#: arrays and write into scratch the caller allocated, so no count is needed. Arrays are made
#: in the few functions that keep plain ``numba.njit`` (``landing_table_nb`` and the starts).
no_refcount = numba.njit(cache=True, _nrt=False)
#: A helper inlined into its callers at numba's IR level (small functions of scalars and
#: arrays on the hot path).
inline = numba.njit(cache=True, inline="always")
#: Rounding slack of every half-plane and rectangle membership test, mm (as in the numpy route).
TOL = 1e-9
