"""The one place that decides how force laws and kernels are compiled.

Every force law is written once as a scalar function and compiled with :data:`jit`; the batched
integrator, the ``solve_ivp`` reference right-hand side and the array wrappers all call the same
compiled function.
"""

from numba import njit, prange  # noqa: F401  (prange re-exported for the kernels)

#: Scalar force laws and helpers: compiled, cached on disk, no fast-math (bit-reproducible).
jit = njit(cache=True, nogil=True, fastmath=False, error_model="numpy")

#: Batch kernels: one record per parallel iteration; records never interact.
jit_parallel = njit(cache=True, nogil=True, fastmath=False, parallel=True, error_model="numpy")
