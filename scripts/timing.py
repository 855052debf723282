"""Shared by the benchmark scripts: the summary every timing is reported with."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def stats(v: Sequence[float]) -> tuple[float, float, float]:
    """Median, p99 and max of timings ``v`` [s], in milliseconds."""
    a = np.asarray(v, dtype=float) * 1e3
    return float(np.median(a)), float(np.percentile(a, 99)), float(a.max())
