"""Statistics of censored segregation times and of per-seed measures: medians with runs that
never got there (None, later than the cycle cap), the one-sided log-rank test, mean and
standard error."""

from __future__ import annotations

import math
import statistics

import numpy as np


def count_censored(times: list[int | None]) -> int:
    """Runs that did not get there by the cap."""
    return sum(t is None for t in times)


def median_value(times: list[int | None]) -> float:
    """The median with censored runs (None) counted as later than every reached one (inf)."""
    return float(statistics.median(sorted(t if t is not None else np.inf for t in times)))


def median_censored(times: list[int | None], cap: int) -> str:
    """:func:`median_value` as text, "> cap" where it falls among the censored runs."""
    m = median_value(times)
    return f"> {cap}" if not np.isfinite(m) else f"{m:g}"


def sooner(times: list[int | None], other: list[int | None], cap: int) -> bool:
    """Are ``times`` sooner than ``other``, counting censored runs (None) as later than ``cap``?

    True when, at every cycle up to the cap, at least as many runs of ``times`` as of ``other``
    have got there, and more at some cycle: the empirical distribution of ``times`` is earlier,
    which stays meaningful where medians are censored.
    """
    ahead = False
    for t in range(1, cap + 1):
        a = sum(x is not None and x <= t for x in times)
        b = sum(x is not None and x <= t for x in other)
        if a < b:
            return False
        ahead = ahead or a > b
    return ahead


def describe_times(times: list[int | None], cap: int) -> str:
    censored = count_censored(times)
    shown = ", ".join(f"> {cap}" if t is None else str(t) for t in times)
    return f"median {median_censored(times, cap)} ({censored} of {len(times)} censored; {shown})"


def logrank_p(first: list[int | None], second: list[int | None], cap: int) -> float:
    """One-sided log-rank p-value that ``first`` segregates sooner than ``second``; ``None``
    is a run censored at ``cap`` (scipy.stats.logrank; small p: sooner). nan when the test
    has no information (its variance is 0, as when no run of either set segregated): such a
    comparison never passes."""
    from scipy.stats import CensoredData, logrank

    def data(times: list[int | None]) -> CensoredData:
        return CensoredData(uncensored=[t for t in times if t is not None],
                            right=[cap] * sum(t is None for t in times))  # fmt: skip

    if not first or not second:
        raise ValueError("times: got an empty set of runs, expected at least one in each")
    with np.errstate(invalid="ignore"):  # a variance of 0 gives nan, not a warning
        return float(logrank(data(first), data(second), alternative="greater").pvalue)


def censored_share(times: list[int | None]) -> float:
    return count_censored(times) / len(times)


def mean_se(values: list[float] | np.ndarray) -> tuple[float, float]:
    """Mean and standard error of the finite values."""
    v = np.asarray([x for x in values if np.isfinite(x)], float)
    if v.size < 2:
        return (float(v.mean()) if v.size else math.nan), math.nan
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size))


def survival(times: list[int | None], cap: int) -> tuple[np.ndarray, np.ndarray]:
    """The Kaplan-Meier estimate of the share of runs not yet segregated, as a step function:
    cycles ``0, t1, t2, ...`` and the survival from each of them on (scipy's ``ecdf`` on right-
    censored data; runs censored at ``cap`` count as at risk up to it). The last point is at
    ``cap``."""
    from scipy.stats import CensoredData, ecdf

    reached = [t for t in times if t is not None]
    if not reached:  # nobody segregated: the curve stays at 1
        return np.array([0.0, cap]), np.array([1.0, 1.0])
    data = CensoredData(uncensored=reached, right=[cap] * count_censored(times))
    sf = ecdf(data).sf
    tail = [] if sf.quantiles[-1] >= cap else [cap]
    cycles = np.concatenate([[0.0], sf.quantiles, tail])
    values = np.concatenate([[1.0], sf.probabilities, sf.probabilities[-1:][: len(tail)]])
    return cycles, values
