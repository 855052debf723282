"""The output directory of a campaign: manifest, streamed rows, Parquet table, failure files.

Layout of ``DIR``::

    campaign.json      manifest: format, tunnelqp version, the campaign's identity
                       (everything that decides the episode set and their outcomes), the
                       episode count and seed, timestamps
    episodes.jsonl     one EpisodeRow per line, appended and flushed as each episode arrives
    episodes.parquet   the same rows as a table (nested fields flattened), written at the end
                       and on interruption, always rebuilt from the JSONL
    failures/KEY.yaml  a replayable scenario (``tunnelqp run``) per failing episode

Resume: a second run with the same identity reads the keys already in ``episodes.jsonl`` and
skips them; a different identity is refused.  Only the episode count may grow between runs
(the keys of a campaign depend on the seed, not on the count), so a campaign can be extended.
A torn last line (a process killed while writing) is dropped on open.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from tunnelqp.campaign.episodes import STAGES, CampaignError, EpisodeRow

__all__ = ["FORMAT", "CampaignStore", "read_manifest", "read_rows", "safe_name"]

FORMAT = "tunnelqp.campaign/1"
MANIFEST = "campaign.json"
JSONL = "episodes.jsonl"
PARQUET = "episodes.parquet"
FAILURES = "failures"
STATS = ("median", "p99", "max")


def safe_name(key: str) -> str:
    """A file name for an episode key (``dynamic/unicycle/7`` -> ``dynamic_unicycle_7``)."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", key).strip("_") or "episode"


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def read_manifest(out: str | Path) -> dict[str, Any]:
    """The manifest of a campaign directory.

    Raises
    ------
    CampaignError
        ``out`` has no readable ``campaign.json``.
    """
    path = Path(out) / MANIFEST
    try:
        d = json.loads(path.read_text())
    except FileNotFoundError:
        raise CampaignError(f"{out}: not a campaign directory (no {MANIFEST})") from None
    except (OSError, ValueError) as exc:
        raise CampaignError(f"{path}: unreadable manifest: {exc}") from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise CampaignError(f"{path}: not a tunnelqp campaign manifest")
    return d


def _iter_jsonl(path: Path) -> Iterator[dict[str, Any]]:
    if not path.exists():
        return
    with path.open() as fh:
        for line in fh:
            try:
                d = json.loads(line)
            except ValueError:
                continue  # a torn line (killed while writing)
            if isinstance(d, dict) and "key" in d:
                yield d


def read_rows(out: str | Path) -> list[EpisodeRow]:
    """Every episode row of a campaign directory, once per key (the first wins)."""
    seen: set[str] = set()
    rows = []
    for d in _iter_jsonl(Path(out) / JSONL):
        if d["key"] not in seen:
            seen.add(d["key"])
            rows.append(EpisodeRow.from_dict(d))
    return rows


def _first_difference(a: Mapping[str, Any], b: Mapping[str, Any]) -> str | None:
    for k in sorted(set(a) | set(b)):
        if a.get(k) != b.get(k):
            return f"{k}: {a.get(k)!r} here, {b.get(k)!r} requested"
    return None


class CampaignStore:
    """Writer of one campaign directory (see the module docstring).

    Use :meth:`check` before starting any work (it writes nothing), then :meth:`open`.

    Parameters
    ----------
    out : path
    identity : dict
        JSON-ready description of what decides the episodes and their outcomes; a directory
        holding a different identity is refused.
    extra : dict
        Other manifest fields (episode count, seed, command line), updated on every open.
    """

    def __init__(self, out: str | Path, identity: Mapping[str, Any],
                 extra: Mapping[str, Any] | None = None) -> None:
        self.out = Path(out)
        self.identity = json.loads(json.dumps(dict(identity)))  # normalise tuples -> lists
        self.extra = dict(extra or {})
        self._fh: Any = None
        self.done: set[str] = set()

    @property
    def jsonl(self) -> Path:
        return self.out / JSONL

    @property
    def parquet(self) -> Path:
        return self.out / PARQUET

    @property
    def failures(self) -> Path:
        return self.out / FAILURES

    def check(self) -> set[str]:
        """Validate ``out`` for this campaign; return the keys already done (writes nothing).

        Raises
        ------
        CampaignError
            ``out`` is a file, a non-empty directory that is not a campaign, or a campaign
            with another identity.
        """
        if self.out.exists() and not self.out.is_dir():
            raise CampaignError(f"--out {self.out}: exists and is not a directory")
        if not self.out.exists() or not any(self.out.iterdir()):
            return set()
        if not (self.out / MANIFEST).exists():
            raise CampaignError(f"--out {self.out}: a non-empty directory that is not a "
                                "campaign (no campaign.json); choose another")
        old = read_manifest(self.out)
        diff = _first_difference(old.get("identity", {}), self.identity)
        if diff is not None:
            raise CampaignError(f"--out {self.out} holds another campaign ({diff}); "
                                "choose another --out")
        return {d["key"] for d in _iter_jsonl(self.jsonl)}

    def open(self) -> set[str]:
        """Create or reopen the directory, write the manifest, open the JSONL for appending."""
        self.done = self.check()
        self.out.mkdir(parents=True, exist_ok=True)
        path = self.out / MANIFEST
        created = read_manifest(self.out).get("created") if path.exists() else None
        manifest = {"format": FORMAT, **self.extra, "identity": self.identity,
                    "created": created or _now(), "updated": _now()}
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(manifest, indent=1, allow_nan=False))
        tmp.replace(path)
        self._drop_torn_tail()
        self._fh = self.jsonl.open("a")
        return self.done

    def _drop_torn_tail(self) -> None:
        if not self.jsonl.exists():
            return
        data = self.jsonl.read_bytes()
        if data and not data.endswith(b"\n"):
            cut = data.rfind(b"\n") + 1
            with self.jsonl.open("r+b") as fh:
                fh.truncate(cut)

    def append(self, row: Mapping[str, Any]) -> bool:
        """Append one row (a dict of ``EpisodeRow.to_dict``), flushed; False if its key is
        already there (exactly-once)."""
        if row["key"] in self.done:
            return False
        self._fh.write(json.dumps(row, allow_nan=False) + "\n")
        self._fh.flush()
        self.done.add(row["key"])
        return True

    def save_failure(self, key: str, yaml_text: str) -> Path:
        """Write the replayable scenario of a failing episode; returns its path."""
        self.failures.mkdir(exist_ok=True)
        path = self.failures / f"{safe_name(key)}.yaml"
        path.write_text(yaml_text)
        return path

    def close(self) -> None:
        """Close the JSONL and (re)write the Parquet table from it (once per open)."""
        if self._fh is None:
            return
        self._fh.close()
        self._fh = None
        write_parquet(self.out)


def flat_row(d: Mapping[str, Any]) -> dict[str, Any]:
    """A row dict with ``step_time`` as ``step_<stage>_<stat>`` columns [s] and
    ``fallbacks_by_reason`` as a JSON string (Parquet wants flat, fixed columns)."""
    out = {k: v for k, v in d.items() if k not in ("step_time", "fallbacks_by_reason")}
    out["fallbacks_by_reason"] = json.dumps(d.get("fallbacks_by_reason") or {}, sort_keys=True)
    st = d.get("step_time") or {}
    for stage in STAGES:
        for stat in STATS:
            v = (st.get(stage) or {}).get(stat)
            out[f"step_{stage}_{stat}"] = float(v) if v is not None else math.nan
    return out


def write_parquet(out: str | Path) -> Path:
    """Rebuild ``episodes.parquet`` from ``episodes.jsonl`` (one row per key)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out)
    rows = [flat_row(r.to_dict()) for r in read_rows(out)]
    schema = pa.schema([
        ("key", pa.string()), ("seed", pa.int64()), ("family", pa.string()),
        ("robot", pa.string()), ("scene", pa.string()), ("controller", pa.string()),
        ("status", pa.string()), ("reached", pa.bool_()), ("time_to_goal", pa.float64()),
        ("duration", pa.float64()), ("steps", pa.int64()), ("collisions", pa.int64()),
        ("max_depth", pa.float64()), ("min_clearance", pa.float64()),
        ("fallbacks", pa.int64()), ("fallbacks_by_reason", pa.string()),
        ("over_budget", pa.int64()),
        ("stall_time", pa.float64()), ("path_length", pa.float64()),
        ("smoothness", pa.float64()), ("reachable", pa.bool_()),
        ("shortest_path_length", pa.float64()), ("wall_time", pa.float64()),
        ("cpu_time", pa.float64()),
        ("error", pa.string()), ("robot_fault_contacts", pa.int64()),
        ("obstacle_fault_contacts", pa.int64()), ("robot_fault_depth", pa.float64()),
        ("goal_blocked", pa.int64()),
        *[(f"step_{s}_{t}", pa.float64()) for s in STAGES for t in STATS],
    ])
    cols = {f.name: [r.get(f.name) for r in rows] for f in schema}
    table = pa.Table.from_pydict(cols, schema=schema)
    path = out / PARQUET
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    tmp.replace(path)
    return path
