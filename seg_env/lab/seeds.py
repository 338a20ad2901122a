"""The seed sets, disjoint: calibration seeds tune parameters, test seeds check claims.

- ``CALIBRATION_SEEDS`` (0..999): every seed a calibration or an exploration of the rules may
  use. The first release's calibration of ``fall_jitter`` and of the lift profile used 0..15;
  the work on the even lift, the straight drop and the support of disks looked at 100..115,
  and at 200..455 for the left/right statistics.
- ``TEST_SEEDS`` (1000..1031): the seeds of the tests (claims, reference, support,
  invariants) and the default of ``seg-env reproduce``. No parameter of the model was chosen
  by looking at them; one test threshold was (docs/model.md, Seeds).
"""

from __future__ import annotations

CALIBRATION_SEEDS = range(0, 1000)
TEST_SEEDS = range(1000, 1032)


def first_test_seeds(n: int) -> range:
    """The first ``n`` test seeds."""
    if not 1 <= n <= len(TEST_SEEDS):
        raise ValueError(f"seeds: got {n}, expected 1..{len(TEST_SEEDS)} test seeds")
    return TEST_SEEDS[:n]
