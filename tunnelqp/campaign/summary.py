r"""Aggregates of episode rows: success rates with Wilson intervals, per-group tables.

The success rate of a group is measured **over its reachable episodes only** (a goal with no
collision-free path cannot be reached; counting it would blame the controller for the
scene).  Episodes whose reachability is unknown (hand-made scene files) count as reachable.
Its 95 % confidence interval is Wilson's score interval: for :math:`k` successes in
:math:`n` trials, :math:`\hat p = k/n`, :math:`z = 1.96`,

.. math::
    \frac{\hat p + z^2/2n \pm z\sqrt{\hat p(1-\hat p)/n + z^2/4n^2}}{1 + z^2/n},

which stays inside [0, 1] and is not degenerate at 0 or n successes (unlike the normal
approximation), the usual regime of a good controller.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from tunnelqp.campaign.episodes import EpisodeRow, EpisodeStatus

__all__ = ["Z95", "GroupStats", "by", "format_table", "group_stats", "pareto_front",
           "summary_table", "wilson"]

#: Two-sided 95 % normal quantile.
Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval ``(low, high)`` of ``k`` successes in ``n`` trials (``(nan, nan)``
    when ``n == 0``)."""
    if n <= 0:
        return math.nan, math.nan
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if k == 0 else max(0.0, centre - half)  # exact ends (no rounding past them)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


@dataclass(frozen=True)
class GroupStats:
    """Counts and rates of one group of episodes.

    ``rate`` = reached / reachable, with its Wilson interval ``ci``; times in seconds.
    """

    name: str
    n: int
    reachable: int
    reached: int
    timeout: int
    collision: int
    exception: int
    rate: float
    ci: tuple[float, float]
    ttg_median: float
    clearance_min: float
    fallbacks: int
    over_budget: int
    stall_time: float

    def as_dict(self) -> dict[str, object]:
        d = self.__dict__.copy()
        d["ci"] = list(self.ci)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in d.items()}


def _median(vals: Sequence[float]) -> float:
    return float(np.median(vals)) if len(vals) else math.nan


def group_stats(name: str, rows: Sequence[EpisodeRow]) -> GroupStats:
    """:class:`GroupStats` of ``rows``."""
    live = [r for r in rows if r.reachable is not False]
    k = sum(r.reached for r in live)
    clear = [r.min_clearance for r in rows if r.min_clearance is not None]
    return GroupStats(
        name=name, n=len(rows), reachable=len(live), reached=sum(r.reached for r in rows),
        timeout=sum(r.status is EpisodeStatus.TIMEOUT for r in rows),
        collision=sum(r.status is EpisodeStatus.COLLISION for r in rows),
        exception=sum(r.status is EpisodeStatus.EXCEPTION for r in rows),
        rate=k / len(live) if live else math.nan, ci=wilson(k, len(live)),
        ttg_median=_median([r.time_to_goal for r in rows if r.time_to_goal is not None]),
        clearance_min=min(clear) if clear else math.nan,
        fallbacks=sum(r.fallbacks for r in rows),
        over_budget=sum(r.over_budget for r in rows),
        stall_time=float(sum(r.stall_time for r in rows)),
    )


def by(rows: Iterable[EpisodeRow], key: Callable[[EpisodeRow], str]) -> dict[str, list]:
    """Rows grouped by ``key(row)``, groups in sorted order."""
    out: dict[str, list[EpisodeRow]] = {}
    for r in rows:
        out.setdefault(key(r), []).append(r)
    return dict(sorted(out.items()))


def _fmt(v: float, spec: str = ".2f") -> str:
    return "-" if not math.isfinite(v) else format(v, spec)


def summary_table(rows: Sequence[EpisodeRow], *, key: Callable[[EpisodeRow], str] | None = None,
                  markdown: bool = True) -> str:
    """Table of :class:`GroupStats` per group (default: family / robot / controller when the
    rows hold several controllers) plus an ``all`` line."""
    if key is None:
        many = len({r.controller for r in rows}) > 1
        key = (lambda r: f"{r.family} / {r.robot} / {r.controller}") if many \
            else (lambda r: f"{r.family} / {r.robot}")
    groups = [group_stats(k, g) for k, g in by(rows, key).items()]
    if len(groups) != 1:
        groups.append(group_stats("all", list(rows)))
    head = ["group", "episodes", "reachable", "reached", "rate [95% CI]", "timeout",
            "collision", "exception", "median ttg [s]", "min clearance [m]", "fallbacks",
            "over budget"]
    body = [[g.name, str(g.n), str(g.reachable), str(g.reached),
             f"{_fmt(100 * g.rate, '.1f')} % [{_fmt(100 * g.ci[0], '.1f')}, "
             f"{_fmt(100 * g.ci[1], '.1f')}]",
             str(g.timeout), str(g.collision), str(g.exception), _fmt(g.ttg_median),
             _fmt(g.clearance_min, ".3f"), str(g.fallbacks), str(g.over_budget)] for g in groups]
    return format_table(head, body, markdown=markdown)


def format_table(head: Sequence[str], body: Sequence[Sequence[str]], *,
                 markdown: bool = True) -> str:
    """A Markdown (or aligned plain-text) table."""
    widths = [max(len(h), *(len(r[i]) for r in body)) if body else len(h)
              for i, h in enumerate(head)]
    if markdown:
        lines = ["| " + " | ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)) + " |",
                 "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
        lines += ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) + " |"
                  for r in body]
    else:
        lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
        lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in body]
    return "\n".join(lines)


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points not dominated when maximising the first coordinate and
    minimising the second (NaN second coordinates count as worst)."""
    def norm(p: tuple[float, float]) -> tuple[float, float]:
        a = p[0] if math.isfinite(p[0]) else -math.inf
        b = p[1] if math.isfinite(p[1]) else math.inf
        return a, b

    pts = [norm(p) for p in points]
    front = []
    for i, (a, b) in enumerate(pts):
        dominated = any((a2 >= a and b2 <= b) and (a2 > a or b2 < b) for a2, b2 in pts)
        if not dominated:
            front.append(i)
    return front
