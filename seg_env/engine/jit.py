"""numba options of the engine's kernels, in one place.

- ``KERNEL``: the cycle, lift, batch and measure kernels (and, through ``LEAF``, the
  sub-steps). On-disk cache; numpy's error model (no Python-semantics checks on integer
  division and modulo, which cannot divide by zero here).
- ``LEAF``: the loop of sub-steps (``cycle.settle_in``), the sub-steps, their helpers, the
  random stream and the lift's per-particle helpers (``steps.py``, ``fall.py``, ``rng.py``;
  ``lift.target_state``, ``lift.target_single``, ``lift.lift_to``),
  which allocate nothing and only read and write arrays their caller holds:
  compiled without numba's reference counting (``_nrt=False``, a private numba option),
  whose atomic increments on every array handed to a helper were most of the run time
  (docs/model.md, Speed). numba refuses options it does not know, so the option is used only
  where this numba's CPU target lists it; without it the results are the same, only slower.

numba's on-disk cache keys a function by its own file, not by these options: after editing this
file, delete the ``__pycache__`` folders (``make clean`` does, and removes ``.venv`` too) before
running the kernels. The same after editing any file that holds a kernel, even its docstrings:
a caller compiled again beside a parallel kernel of another file loaded from the cache can
crash (a known numba bug with cached callers of parallel functions; seen with
``task.measure_and_evaluate`` over ``batch.measure_batch``). A fresh install compiles
everything and is not affected.
"""

from __future__ import annotations

from numba.core.cpu import CPUTargetOptions

KERNEL = {"cache": True, "error_model": "numpy"}
LEAF = {**KERNEL, "_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else dict(KERNEL)
