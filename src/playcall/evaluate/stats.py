"""Means and shares with 95 % confidence intervals (docs/evaluate.md, "Statistics").

A mean over runs gets the normal interval mean ± 1.96 s/√n (s the sample standard
deviation); a share of runs (mission success, fuel incidents) the Wilson score interval,
which stays inside [0, 1] and is not empty at 0 or n successes. Runs are independent (one
seed each), so these are the textbook intervals; no outside statistics library."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

Z95 = 1.959963984540054
"""The 97.5 % quantile of the standard normal distribution."""


@dataclass(frozen=True, slots=True)
class Estimate:
    """A mean (or share) over ``n`` runs with its 95 % confidence interval."""

    mean: float | None
    low: float | None
    high: float | None
    n: int
    share: bool = False

    def to_json(self) -> dict[str, Any]:
        return {"mean": self.mean, "low": self.low, "high": self.high, "n": self.n}

    def text(self, digits: int = 2, scale: float = 1.0, unit: str = "") -> str:
        if self.mean is None or self.low is None or self.high is None:
            return "-"
        f = f"{{:.{digits}f}}"
        return (
            f"{f.format(self.mean * scale)}{unit} "
            f"[{f.format(self.low * scale)}, {f.format(self.high * scale)}]"
        )


def mean_interval(values: Sequence[float]) -> Estimate:
    """The mean of ``values`` with its normal 95 % interval (none for no values; a single
    value's interval is the value itself)."""
    n = len(values)
    if n == 0:
        return Estimate(None, None, None, 0)
    mean = math.fsum(values) / n
    if n == 1:
        return Estimate(mean, mean, mean, 1)
    variance = math.fsum((v - mean) ** 2 for v in values) / (n - 1)
    half = Z95 * math.sqrt(variance / n)
    return Estimate(mean, mean - half, mean + half, n)


def share_interval(successes: int, n: int) -> Estimate:
    """The share ``successes / n`` with its Wilson 95 % interval."""
    if n == 0:
        return Estimate(None, None, None, 0, share=True)
    p = successes / n
    z2 = Z95 * Z95
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = Z95 * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return Estimate(p, low, high, n, share=True)


__all__ = ["Z95", "Estimate", "mean_interval", "share_interval"]
