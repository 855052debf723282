"""Closed-loop campaigns on Dask: thousands of seeded episodes, reports, sweeps, comparisons.

``tunnelqp campaign`` / :func:`run_campaign` runs episodes (scene-family seeds, scenario files,
perturbed starts) as tasks on ``dask.distributed`` and streams one :class:`EpisodeRow` per
episode into an output directory (JSONL, Parquet, replayable failure files; resumable);
``tunnelqp report`` turns a directory into REPORT.md and plots; ``tunnelqp sweep`` runs grids
or optuna studies of controller parameters; ``tunnelqp compare`` runs the same episodes for
several controllers.  Module map (imports go one way, top to bottom):

- :mod:`~tunnelqp.campaign.episodes`: specs, the controller registry, ``run_episode``, rows;
- :mod:`~tunnelqp.campaign.store`: the output directory (manifest, JSONL, Parquet, failures);
- :mod:`~tunnelqp.campaign.engine`: the Dask cluster, warm-up plugin, batching, exactly-once;
- :mod:`~tunnelqp.campaign.summary`: rates, Wilson intervals, tables, Pareto fronts;
- :mod:`~tunnelqp.campaign.campaign`: planning and running a campaign;
- :mod:`~tunnelqp.campaign.report`, :mod:`~tunnelqp.campaign.sweep`,
  :mod:`~tunnelqp.campaign.compare`: the report, parameter sweeps, controller comparisons;
- :mod:`~tunnelqp.campaign.cli`: the subcommands of ``tunnelqp``.

Importing this package does not import Dask (the engine imports it when started).
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> defining module (imported on first use: ``tunnelqp --help`` stays fast).
_EXPORTS = {
    "CampaignConfig": "campaign", "CampaignOutcome": "campaign", "plan_episodes": "campaign",
    "run_campaign": "campaign",
    "Engine": "engine", "WarmupPlugin": "engine",
    "CampaignError": "episodes", "ControllerSpec": "episodes", "EpisodeRow": "episodes",
    "EpisodeSpec": "episodes", "EpisodeStatus": "episodes", "controller_names": "episodes",
    "resolve_controller": "episodes", "run_episode": "episodes",
    "simulate_episode": "episodes",
    "read_manifest": "store", "read_rows": "store",
    "wilson": "summary",
    "write_report": "report",
    "SweepConfig": "sweep", "run_sweep": "sweep",
    "CompareConfig": "compare", "run_compare": "compare",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"tunnelqp.campaign.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'tunnelqp.campaign' has no attribute {name!r}")


__all__ = sorted(_EXPORTS)
