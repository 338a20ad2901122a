"""numba options of the engine's kernels, in one place.

- ``KERNEL``: every kernel. On-disk cache; numpy's error model (no Python-semantics checks on
  integer division and modulo, which cannot divide by zero here).
- ``LEAF``: the sub-steps, their helpers and the random stream (``steps.py``, ``fall.py``,
  ``rng.py``), which allocate nothing and only read and write arrays their caller holds:
  compiled without numba's reference counting (``_nrt=False``, a private numba option),
  whose atomic increments on every array handed to a helper were most of the run time
  (docs/model.md, Speed). If a numba release drops the option, take it out here: the
  results do not change, only the speed.
"""

from __future__ import annotations

KERNEL = {"cache": True, "error_model": "numpy"}
LEAF = {**KERNEL, "_nrt": False}
