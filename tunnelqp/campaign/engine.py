"""Episodes as tasks on ``dask.distributed``: the cluster, the warm-up plugin, batching and
exactly-once streaming of results.

:class:`Engine` owns a :class:`distributed.Client`, either on a fresh
``LocalCluster(processes=True, threads_per_worker=1)`` on the loopback interface (one worker
process per core by default) or connected to an existing scheduler (``tcp://HOST:PORT``; the
workers there must be able to import ``tunnelqp``).  Every worker runs :class:`WarmupPlugin`
once when it starts: it imports tunnelqp and runs a few controller steps per robot model, so
the numba kernels are loaded (from the on-disk cache) before the first episode, not inside
its step times.

:meth:`Engine.run` submits the items (episode key, :class:`EpisodeSpec`,
:class:`ControllerSpec`) in batches of ``batch_size`` per task - enough tasks for every
worker to get several (load balance, streaming), few enough that the scheduler's per-task cost
(about a millisecond) is negligible beside seconds-long episodes - and hands each row to a
callback as its batch completes (``as_completed``).  A worker that dies makes the scheduler
re-run its batches elsewhere; the client keeps the set of keys it has delivered, so a row
arrives exactly once even if a batch were computed twice.  A batch whose workers die
repeatedly (``KilledWorker``) turns into ``exception`` rows instead of stopping the run.
"""

from __future__ import annotations

import math
import os
import re
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from tunnelqp.campaign.episodes import (
    CampaignError,
    ControllerSpec,
    EpisodeRow,
    EpisodeSpec,
    EpisodeStatus,
    simulate_episode,
)
from tunnelqp.campaign.store import safe_name

__all__ = ["CONNECT_TIMEOUT", "Engine", "Item", "WarmupPlugin", "run_batch", "warm_up"]

#: Seconds to wait for an existing scheduler before giving up.
CONNECT_TIMEOUT = 5.0
#: Seconds to wait for a first worker on a scheduler that has none.
WORKER_TIMEOUT = 60.0
#: Target number of tasks per worker (load balance and streaming granularity).
TASKS_PER_WORKER = 4
#: Largest number of episodes in one task.
MAX_BATCH = 8

#: (key, episode, controller): one unit of work.
Item = tuple[str, EpisodeSpec, ControllerSpec]


def warm_up() -> float:
    """Import tunnelqp and run a few controller steps per robot model; returns seconds."""
    tic = time.perf_counter()
    from tunnelqp.controller import TunnelController
    from tunnelqp.params import ControllerParams
    from tunnelqp.robots import make_robot

    try:  # the scene generator too, when present (its geometry imports)
        import tunnelqp.scenes  # noqa: F401
    except ImportError:
        pass
    for model in ("unicycle", "omnidirectional", "bicycle"):
        robot = make_robot(model, radius=0.25)
        R = (250.0, 2.5) if robot.nu == 2 else (1.0,) * robot.nu
        TunnelController(robot, ControllerParams(R=R))  # its constructor runs 3 steps
    return time.perf_counter() - tic


try:
    from distributed.diagnostics.plugin import WorkerPlugin as _WorkerPluginBase
except ImportError:  # pragma: no cover - dask is a dependency; keep the import light
    _WorkerPluginBase = object


class WarmupPlugin(_WorkerPluginBase):  # type: ignore[misc,valid-type]
    """Worker plugin: :func:`warm_up` once per worker process, when it starts."""

    name = "tunnelqp-warmup"

    def setup(self, worker: Any) -> None:
        # once per process: a second campaign on the same cluster re-registers the plugin
        if getattr(worker, "tunnelqp_warmup_seconds", None) is None:
            worker.tunnelqp_warmup_seconds = warm_up()


def _failure_yaml(scenario: Any, key: str) -> str:
    return replace(scenario, name=safe_name(key),
                   description=f"campaign failure {key}").to_yaml()


def run_batch(items: Sequence[Item]) -> list[tuple[str, dict[str, Any], str | None]]:
    """Worker side: run the episodes of one task; ``(key, row dict, failure YAML or None)``."""
    out = []
    for key, spec, ctrl in items:
        scenario, _, row = simulate_episode(spec, ctrl)
        yaml_text = None
        if row.failed and scenario is not None:
            try:
                yaml_text = _failure_yaml(scenario, key)
            except Exception as exc:  # never lose the row for its file
                row = replace(row, error=(row.error + f"; failure file: {exc}").lstrip("; "))
        out.append((key, row.to_dict() | {"key": key}, yaml_text))
    return out


def _lost_row(key: str, spec: EpisodeSpec, ctrl: ControllerSpec, why: str) -> dict[str, Any]:
    return EpisodeRow(key=spec.key, seed=spec.seed, family=spec.family, robot=spec.robot,
                      scene=spec.scene, controller=ctrl.name, status=EpisodeStatus.EXCEPTION,
                      reached=False, time_to_goal=None, duration=math.nan, steps=0,
                      collisions=0, max_depth=0.0, min_clearance=None, fallbacks=0,
                      error=why).to_dict() | {"key": key}


_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx)://[^\s:/]+(:\d+)?$")


class Engine:
    """A Dask client for running episodes (a context manager; see the module docstring).

    Parameters
    ----------
    workers : int, optional
        Worker processes of the local cluster (default: the core count).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of an existing scheduler; no local cluster is started then.
    connect_timeout : float
        Seconds to wait for that scheduler.

    Raises
    ------
    CampaignError
        ``workers`` < 1, both given, a malformed address, or a scheduler that does not answer.
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None, *,
                 connect_timeout: float = CONNECT_TIMEOUT) -> None:
        if workers is not None and scheduler is not None:
            raise CampaignError("give --workers or --scheduler, not both")
        if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
            raise CampaignError(f"--workers must be >= 1, got {workers}")
        if scheduler is not None and not _ADDRESS.match(scheduler):
            raise CampaignError(f"--scheduler {scheduler!r}: expected tcp://HOST:PORT")
        self.workers = int(workers) if workers is not None else (os.cpu_count() or 1)
        self.scheduler = scheduler
        self.connect_timeout = float(connect_timeout)
        self.cluster: Any = None
        self.client: Any = None

    # --- lifetime -------------------------------------------------------------------------
    def start(self) -> Engine:
        """Start the local cluster or connect; register the warm-up plugin."""
        import logging

        from distributed import Client, LocalCluster

        logging.getLogger("distributed").setLevel(logging.ERROR)
        if self.scheduler is not None:
            try:
                self.client = Client(self.scheduler, timeout=self.connect_timeout)
            except (OSError, TimeoutError) as exc:
                first = (str(exc).splitlines() or [""])[0]
                raise CampaignError(f"--scheduler {self.scheduler}: cannot connect within "
                                    f"{self.connect_timeout:g} s ({first})") from None
        else:
            with warnings.catch_warnings():  # its metrics HTTP server moves off a busy 8787
                warnings.filterwarnings("ignore", message="Port .* is already in use")
                self.cluster = LocalCluster(processes=True, n_workers=self.workers,
                                            threads_per_worker=1, host="127.0.0.1",
                                            dashboard_address=None,
                                            silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        try:
            self.client.register_plugin(WarmupPlugin())
        except Exception as exc:  # e.g. remote workers that cannot import tunnelqp
            where = self.scheduler or "local cluster"
            self.close()
            raise CampaignError(f"{where}: the workers' warm-up failed ({type(exc).__name__}: "
                                f"{(str(exc).splitlines() or [''])[0]})") from None
        return self

    def close(self) -> None:
        """Close the client, and the local cluster when this engine started it."""
        if self.client is not None:
            self.client.close()
            self.client = None
        if self.cluster is not None:
            self.cluster.close()
            self.cluster = None

    def __enter__(self) -> Engine:
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @property
    def n_workers(self) -> int:
        """Workers currently connected (waits briefly for at least one)."""
        info = self.client.scheduler_info()
        n = len(info.get("workers", {}))
        if n == 0:
            try:
                self.client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
            except TimeoutError:
                raise CampaignError(f"{self.scheduler or 'local cluster'}: no worker connected "
                                    f"within {WORKER_TIMEOUT:g} s") from None
            n = len(self.client.scheduler_info().get("workers", {}))
        return n

    def batch_size(self, n_items: int) -> int:
        """Episodes per task: ``n / (TASKS_PER_WORKER * workers)``, between 1 and MAX_BATCH."""
        per = n_items // max(1, TASKS_PER_WORKER * self.n_workers)
        return max(1, min(MAX_BATCH, per))

    # --- work -----------------------------------------------------------------------------
    def run(self, items: Sequence[Item],
            on_row: Callable[[str, dict[str, Any], str | None], None], *,
            batch_size: int | None = None) -> int:
        """Run ``items``; call ``on_row(key, row, failure_yaml)`` once per key as rows arrive.

        Returns the number of rows delivered.  On ``KeyboardInterrupt`` the pending tasks are
        cancelled and the interrupt propagates (the rows delivered so far are kept).
        """
        from distributed import as_completed

        if not items:
            return 0
        bs = batch_size or self.batch_size(len(items))
        batches = [list(items[i:i + bs]) for i in range(0, len(items), bs)]
        stamp = f"{os.getpid()}-{time.time_ns()}"
        futures = {self.client.submit(run_batch, b, key=f"tunnelqp-batch-{stamp}-{i}",
                                      pure=False, retries=0): b
                   for i, b in enumerate(batches)}
        seen: set[str] = set()
        try:
            for fut in as_completed(list(futures)):
                batch = futures[fut]
                try:
                    results = fut.result()
                except Exception as exc:  # KilledWorker after repeated worker deaths, ...
                    why = f"{type(exc).__name__}: {(str(exc).splitlines() or [''])[0]}"
                    results = [(k, _lost_row(k, s, c, f"task failed: {why}"), None)
                               for k, s, c in batch]
                for key, row, yaml_text in results:
                    if key in seen:
                        continue
                    seen.add(key)
                    on_row(key, row, yaml_text)
                fut.release()
        except BaseException:
            self.client.cancel(list(futures))
            raise
        return len(seen)

    def worker_pids(self) -> dict[str, int]:
        """Process id of every worker (by address)."""
        return self.client.run(os.getpid)
