"""Campaign engine on real Dask clusters: a LocalCluster (2 worker processes) started by the
tests, and a `dask scheduler` + two `dask worker` processes started with subprocess.

Episodes are short runs of built-in scenes with perturbed starts (10 steps), with stage
budgets raised so that an overloaded machine does not degrade steps (which would make rows
depend on timing, by design of the budgets).
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tunnelqp.campaign.campaign import CampaignConfig, identity, plan_episodes, run_campaign
from tunnelqp.campaign.engine import Engine
from tunnelqp.campaign.episodes import (
    CampaignError,
    ControllerSpec,
    EpisodeRow,
    EpisodeSpec,
    EpisodeStatus,
    run_episode,
)
from tunnelqp.campaign.store import CampaignStore, read_manifest, read_rows
from tunnelqp.campaign.summary import wilson
from tunnelqp.cli import main
from tunnelqp.scenarios import load_scenario

REPO = Path(__file__).resolve().parents[1]
#: Short episodes (10 steps) with stage budgets raised far above the steps' usual times
#: (their sum, with the planned turn's, must stay below dt; these robots never plan a turn),
#: on the CPU clock: budget overruns degrade a step by design, and the anytime parts (the
#: detour rule's survey, the route search) stop at their shares of a budget, which would make
#: rows depend on the machine's load (a worker descheduled under load is not charged).
OVERRIDES = {"duration": 2.0, "workspace_budget": 0.09, "path_budget": 0.04,
             "mpc_budget": 0.065, "plan_budget": 0.004, "budget_clock": "cpu"}
SCENES = ("corridor", "omni_static")


def _cfg(out: Path, episodes: int = 3, **kw) -> CampaignConfig:
    base = dict(out=out, scenes=SCENES, perturb=0.05, episodes=episodes, seed=0,
                overrides=OVERRIDES, progress=False, report=False)
    return CampaignConfig(**{**base, **kw})


def _differences(a: EpisodeRow, b: EpisodeRow) -> list[tuple[str, object, object]]:
    """Fields that differ, ignoring the wall-clock ones and float rounding (1e-9 relative:
    processes whose BLAS runs on another number of threads may sum in another order)."""
    da, db = a.comparable(), b.comparable()
    out = []
    for k in sorted(set(da) | set(db)):
        x, y = da.get(k), db.get(k)
        if isinstance(x, float) and isinstance(y, float):
            if not math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12):
                out.append((k, x, y))
        elif x != y:
            out.append((k, x, y))
    return out


def _budget_hit(row: EpisodeRow) -> bool:
    """A stage overran its budget (and degraded by design) somewhere in the episode."""
    return row.over_budget > 0 or any("budget" in reason for reason in row.fallbacks_by_reason)


def same_row(row: EpisodeRow, serial: dict[str, EpisodeRow]) -> bool:
    """Whether ``row`` (from a worker) equals the in-process row of its episode.

    A step that overran a stage budget (a process descheduled for ~0.1 s on the overloaded
    test machine) changes a trajectory by design; then the episode is run once more here.
    Returns True when the rows match, False when they differ only because one of the runs
    reported a budget fallback (not evidence either way); fails otherwise.
    """
    diff = _differences(row, serial[row.key])
    if not diff:
        return True
    spec = next(s for s in plan_episodes(_cfg(Path("unused"))) if s.key == row.key)
    again = run_episode(spec)
    if not _differences(row, again):
        return True
    assert _budget_hit(row) or (_budget_hit(serial[row.key]) and _budget_hit(again)), \
        (row.key, diff)
    return False


def assert_same_rows(rows: list[EpisodeRow], serial: dict[str, EpisodeRow]) -> None:
    """Every row matches or is excused by a budget fallback, and most rows match."""
    matched = sum(same_row(r, serial) for r in rows)
    assert matched >= len(rows) // 2, f"only {matched} of {len(rows)} rows compared"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def engine():
    eng = Engine(workers=2).start()
    try:
        assert eng.n_workers == 2
        yield eng
    finally:
        eng.close()


@pytest.fixture(scope="module")
def serial_rows():
    """Rows of the plan computed in this process, one episode after another."""
    specs = plan_episodes(_cfg(Path("unused")))
    return {s.key: run_episode(s) for s in specs}


@pytest.fixture
def factory_module(tmp_path, monkeypatch):
    """A user controller module (package.module:Factory) importable here and by workers."""
    (tmp_path / "user_ctrls.py").write_text(
        "import tunnelqp\n"
        "def ds(robot, params, scenario):\n"
        "    return tunnelqp.DSController(robot, params)\n"
        "class Boom:\n"
        "    def reset(self): pass\n"
        "    def step(self, x, obstacles, goal, t):\n"
        "        raise RuntimeError('boom at t=%g' % t)\n"
        "def boom(robot, params, scenario):\n"
        "    return Boom()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


# --------------------------------------------------------------------------------------
# episodes, without a cluster
# --------------------------------------------------------------------------------------
def test_episode_row_is_complete_and_repeats(serial_rows):
    spec = plan_episodes(_cfg(Path("unused")))[0]
    row = serial_rows[spec.key]
    assert row.key == "scene:corridor/0" and row.robot == "unicycle"
    assert row.status in (EpisodeStatus.REACHED, EpisodeStatus.TIMEOUT)
    assert row.collisions == 0 and row.min_clearance > 0
    assert row.steps == 10 and row.duration == 2.0
    assert row.path_length > 0 and row.reachable is True and row.shortest_path_length > 5
    assert {"step", "workspace", "path", "mpc", "total"} <= set(row.step_time)
    for stats in row.step_time.values():
        assert 0 < stats["median"] <= stats["p99"] <= stats["max"]
    assert_same_rows([run_episode(spec)], serial_rows)
    assert EpisodeRow.from_dict(json.loads(json.dumps(row.to_dict()))) == row
    # the perturbed starts differ from each other and from the file's start
    x0 = load_scenario("corridor").x0
    rows = [serial_rows[f"scene:corridor/{i}"] for i in range(3)]
    assert len({r.path_length for r in rows}) == 3
    assert all(r.min_clearance > 0 for r in rows) and x0 is not None


def test_exception_in_episode_is_a_row(factory_module):
    spec = plan_episodes(_cfg(Path("unused")))[0]
    row = run_episode(spec, ControllerSpec("user_ctrls:boom"))
    assert row.status is EpisodeStatus.EXCEPTION and not row.reached
    assert "RuntimeError: boom at t=0" in row.error
    assert row.failed


def test_wilson_interval():
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and 0.25 < hi < 0.35  # 0.2775
    lo, hi = wilson(10, 10)
    assert hi == 1.0 and 0.65 < lo < 0.75
    lo, hi = wilson(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-3) and hi == pytest.approx(0.5962, abs=1e-3)


# --------------------------------------------------------------------------------------
# LocalCluster
# --------------------------------------------------------------------------------------
def test_campaign_on_local_cluster_files_resume_and_identity(engine, serial_rows, tmp_path):
    out = tmp_path / "c"
    res = run_campaign(_cfg(out), engine=engine)
    assert res.new == 6 and not res.interrupted
    rows = read_rows(out)
    keys = [r.key for r in rows]
    assert sorted(keys) == sorted(serial_rows) and len(set(keys)) == len(keys)
    # one worker process (this one) or two workers: the same rows
    assert_same_rows(rows, serial_rows)
    # parquet from the jsonl
    import pyarrow.parquet as pq

    table = pq.read_table(out / "episodes.parquet")
    assert table.num_rows == 6 and "step_total_p99" in table.column_names
    assert sorted(table.column("key").to_pylist()) == sorted(keys)
    # failures: replayable scenario files reproducing the episode
    from tunnelqp.controller import TunnelController
    from tunnelqp.simulation import simulate

    failed = [r for r in rows if r.failed]
    files = sorted((out / "failures").glob("*.yaml")) if failed else []
    assert len(files) == len(failed)
    if failed:
        r = failed[0]
        sc = load_scenario(out / "failures" / f"{r.key.replace(':', '_').replace('/', '_')}"
                                              ".yaml")
        replay = simulate(sc, TunnelController(sc.robot, sc.controller_params()))
        assert len(replay.inputs) == r.steps and replay.reached == r.reached
    manifest = read_manifest(out)
    assert manifest["identity"]["perturb"] == 0.05 and manifest["seed"] == 0

    # resume: nothing new; extend: only the new episodes run
    again = run_campaign(_cfg(out), engine=engine)
    assert again.new == 0 and again.skipped == 6
    more = run_campaign(_cfg(out, episodes=4), engine=engine)
    assert more.new == 2 and len(read_rows(out)) == 8
    # another campaign in the same directory: refused, nothing changed
    before = (out / "episodes.jsonl").read_bytes()
    with pytest.raises(CampaignError, match="another campaign"):
        run_campaign(_cfg(out, seed=5), engine=engine)
    assert (out / "episodes.jsonl").read_bytes() == before

    # the report
    from tunnelqp.campaign.report import write_report

    report = write_report(out, gallery=2)
    text = report.read_text()
    assert "Wilson 95 %" in text and "corridor / unicycle" in text
    assert "omni_static / omnidirectional" in text
    for name in ("success.png", "step_times.png", "clearance.png", "gallery.png"):
        assert (out / name).stat().st_size > 1000, name
        assert f"]({name})" in text


def test_sweep_grid_and_optimize(engine, tmp_path):
    from tunnelqp.campaign.sweep import SweepConfig, run_sweep

    base = dict(scenes=("corridor",), perturb=0.05, episodes=2, overrides=OVERRIDES,
                progress=False)
    res = run_sweep(SweepConfig(out=tmp_path / "g", params=("cs=200,500", "N=4,5"), **base),
                    engine=engine)
    lines = (tmp_path / "g" / "sweep.jsonl").read_text().splitlines()
    assert len(lines) == 4 == len(res.results)
    sets = [json.loads(x)["params"] for x in lines]
    assert sorted((p["cs"], p["N"]) for p in sets) == [(200, 4), (200, 5), (500, 4), (500, 5)]
    assert all(r.episodes == 2 for r in res.results)
    assert any(r.pareto for r in res.results)
    assert "rate [95% CI]" in (tmp_path / "g" / "sweep.md").read_text()
    opt = run_sweep(SweepConfig(out=tmp_path / "o", optimize=True, trials=2,
                                params=("cs=100:1000", "N=4,5"), **base), engine=engine)
    assert len(opt.results) == 2
    for r in opt.results:
        assert 100 <= r.params["cs"] <= 1000 and r.params["N"] in (4, 5)


def test_compare_two_controllers(engine, factory_module, tmp_path):
    from tunnelqp.campaign.compare import CompareConfig, run_compare

    out = tmp_path / "cmp"
    engine.client.upload_file(str(factory_module / "user_ctrls.py"))  # user code on workers
    res = run_compare(CompareConfig(out=out, controllers=("tunnel", "user_ctrls:ds"),
                                    scenes=("omni_static",), perturb=0.05, episodes=2,
                                    overrides=OVERRIDES, progress=False, figures=1),
                      engine=engine)
    data = json.loads((out / "compare.json").read_text())
    assert set(data["metrics"]) == {"tunnel", "user_ctrls:ds"}
    for m in data["metrics"].values():
        assert m["episodes"] == 2 and m["exceptions"] == 0, res.rows
        assert m["step_median_ms"] > 0 and m["collisions"] == 0
    keys = {r.key for r in res.rows}
    assert keys == {f"{c}|scene:omni_static/{i}" for c in ("tunnel", "user_ctrls:ds")
                    for i in (0, 1)}
    assert "| user_ctrls:ds" in (out / "compare.md").read_text()
    for name in ("success.png", "step_times.png", "trajectories_scene_omni_static_0.png"):
        assert (out / name).stat().st_size > 1000, name
    # the comparison grows: one more controller runs only its own episodes, the rows of the
    # others stay as they were
    before = (out / "episodes.jsonl").read_text().splitlines()
    grown = run_compare(CompareConfig(out=out, controllers=("tunnel", "user_ctrls:ds", "ds"),
                                      scenes=("omni_static",), perturb=0.05, episodes=2,
                                      overrides=OVERRIDES, progress=False, figures=0),
                        engine=engine)
    after = (out / "episodes.jsonl").read_text().splitlines()
    assert after[:len(before)] == before and len(after) == len(before) + 2
    assert {r.key for r in grown.rows} == keys | {f"ds|scene:omni_static/{i}" for i in (0, 1)}
    assert set(json.loads((out / "compare.json").read_text())["metrics"]) == {
        "tunnel", "user_ctrls:ds", "ds"}
    assert grown.metrics["ds"]["collisions"] == 0
    with pytest.raises(CampaignError, match=r"known: .*tunnel"):
        run_compare(CompareConfig(out=tmp_path / "x", controllers=("tunnel", "nosuch"),
                                  scenes=("omni_static",)), engine=engine)
    assert not (tmp_path / "x").exists()


def test_ctrl_c_keeps_what_finished_and_resumes(engine, tmp_path):
    """A real SIGINT to this process while the campaign runs (after its first row)."""
    import threading

    out = tmp_path / "int"
    cfg = _cfg(out, episodes=6)
    running = threading.Event()
    running.set()

    def interrupt_after_first_row():
        jsonl = out / "episodes.jsonl"
        deadline = time.monotonic() + 120
        while running.is_set() and time.monotonic() < deadline:
            if jsonl.exists() and jsonl.read_bytes().count(b"\n") >= 1:
                if running.is_set():
                    os.kill(os.getpid(), signal.SIGINT)
                return
            time.sleep(0.005)

    # a process started in the background by a non-interactive shell inherits SIGINT
    # ignored, and Python then installs no KeyboardInterrupt handler: install it here
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    watcher = threading.Thread(target=interrupt_after_first_row, daemon=True)
    watcher.start()
    try:
        res = run_campaign(cfg, engine=engine)
    finally:
        running.clear()
        watcher.join()
        signal.signal(signal.SIGINT, previous)
    assert res.interrupted and 1 <= len(res.rows) < 12
    import pyarrow.parquet as pq

    assert pq.read_table(out / "episodes.parquet").num_rows == len(res.rows)
    again = run_campaign(cfg, engine=engine)
    assert not again.interrupted and again.skipped == len(res.rows)
    assert again.new == 12 - len(res.rows)
    keys = [r.key for r in read_rows(out)]
    assert len(keys) == len(set(keys)) == 12


def test_killed_worker_loses_nothing(engine, tmp_path):
    specs = plan_episodes(_cfg(tmp_path / "k", episodes=8))
    items = [(s.key, s, ControllerSpec()) for s in specs]
    store = CampaignStore(tmp_path / "k", {"kind": "test"})
    store.open()
    pids = engine.worker_pids()
    assert len(pids) == 2
    killed = []

    def on_row(key, row, yaml_text):
        store.append(row)
        if not killed:  # the other worker is busy with a batch now: kill it mid-task
            victim = next(pid for pid in pids.values())
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    n = engine.run(items, on_row, batch_size=1)
    store.close()
    assert killed and n == len(specs)
    lines = [json.loads(x) for x in (tmp_path / "k" / "episodes.jsonl").read_text().splitlines()]
    keys = [d["key"] for d in lines]
    assert sorted(keys) == sorted(s.key for s in specs)  # every episode exactly once
    assert all(d["status"] != "exception" for d in lines)


# --------------------------------------------------------------------------------------
# dask scheduler + dask worker processes, through the CLI
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module", autouse=True)
def external_cluster(tmp_path_factory):
    """A `dask scheduler` and two `dask worker` processes on 127.0.0.1 (started when the
    module starts, so that they boot while the other tests run; stopped at its end)."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])}
    logs = tmp_path_factory.mktemp("dask-logs")
    files = [(logs / "scheduler.log").open("w")]  # closed below (filterwarnings = error)
    procs = [subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", str(port), "--no-dashboard"], env=env,
        stdout=subprocess.DEVNULL, stderr=files[0])]
    try:
        for i in range(2):
            files.append((logs / f"worker{i}.log").open("w"))
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1",
                 "--no-nanny", "--no-dashboard", "--host", "127.0.0.1", "--name", f"w{i}"],
                env=env, stdout=subprocess.DEVNULL, stderr=files[-1]))
        yield addr
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for f in files:
            f.close()


def _wait_for_workers(addr: str, n: int, timeout: float = 180) -> None:
    from distributed import Client

    deadline = time.monotonic() + timeout
    while True:
        try:
            with Client(addr, timeout=5) as c:
                c.wait_for_workers(n, timeout=max(1, deadline - time.monotonic()))
            return
        except (OSError, TimeoutError):
            if time.monotonic() > deadline:
                raise
            time.sleep(1)


def test_cli_campaign_on_external_scheduler(external_cluster, serial_rows, tmp_path, capsys):
    addr = external_cluster
    _wait_for_workers(addr, 2)
    out = tmp_path / "ext"
    argv = ["campaign", "--scenes", *SCENES, "--perturb", "0.05", "--episodes", "3",
            "--out", str(out), "--scheduler", addr, "--quiet", "--gallery", "0",
            *[a for k, v in OVERRIDES.items() for a in ("--set", f"{k}={v}")]]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "corridor / unicycle" in text and "all" in text
    rows = read_rows(out)
    assert sorted(r.key for r in rows) == sorted(serial_rows)
    assert_same_rows(rows, serial_rows)
    assert (out / "REPORT.md").exists() and (out / "episodes.parquet").exists()


# --------------------------------------------------------------------------------------
# bad input: one line on stderr, exit 2, nothing written
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("args, message", [
    (["--family", "nosuch"], "unknown family 'nosuch'"),
    (["--scenes", "corridor", "--episodes", "0"], "--episodes must be an integer > 0"),
    (["--scenes", "corridor", "--set", "nosuch=1"], "--set nosuch: unknown parameter"),
    (["--scenes", "corridor", "--controller", "nosuch"], "unknown controller 'nosuch'"),
    (["--scenes", "no/such/file.yaml"], "not found"),
    (["--family", "crowd", "--knob", "nosuch=1"], "--knob nosuch: no chosen family"),
    (["--family", "crowd", "--knob", "pedestrians=nosuch"], "unknown name(s) ['nosuch']"),
    (["--scenes", "corridor", "--knob", "pedestrians=social_force"], "give --family"),
])
def test_cli_bad_input(args, message, tmp_path, capsys):
    out = tmp_path / "bad"
    assert main(["campaign", *args, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not out.exists()


def test_cli_unreachable_scheduler(tmp_path, capsys):
    out = tmp_path / "bad"
    addr = f"tcp://127.0.0.1:{_free_port()}"
    tic = time.monotonic()
    assert main(["campaign", "--scenes", "corridor", "--out", str(out), "--scheduler", addr,
                 "--quiet"]) == 2
    assert time.monotonic() - tic < 60
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot connect" in err, err
    assert not out.exists()


def test_cli_out_of_another_campaign(tmp_path, capsys):
    out = tmp_path / "other"
    store = CampaignStore(out, {"kind": "campaign", "seed": 99})
    store.open()
    store.close()
    before = sorted(p.name for p in out.iterdir())
    manifest = (out / "campaign.json").read_text()
    assert main(["campaign", "--scenes", "corridor", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "holds another campaign" in err, err
    assert sorted(p.name for p in out.iterdir()) == before
    assert (out / "campaign.json").read_text() == manifest
    # a non-empty directory that is not a campaign at all
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "notes.txt").write_text("mine")
    assert main(["campaign", "--scenes", "corridor", "--out", str(junk), "--quiet"]) == 2
    assert "not a campaign" in capsys.readouterr().err
    assert sorted(p.name for p in junk.iterdir()) == ["notes.txt"]


def test_manifest_holds_an_infinite_override_and_resumes(tmp_path):
    """``--set v_obs_max=.inf``: JSON has no infinity, the manifest still is JSON and the
    same campaign reopens, a finite value is another campaign."""
    def store(v):
        cfg = _cfg(tmp_path / "inf", overrides={**OVERRIDES, "v_obs_max": v})
        specs = plan_episodes(cfg)
        return CampaignStore(cfg.out, identity(specs, [ControllerSpec.of()], cfg))

    first = store(math.inf)
    first.open()
    first.close()
    assert read_manifest(tmp_path / "inf")["identity"]["overrides"]["v_obs_max"] == "inf"
    assert store(math.inf).check() == set()
    with pytest.raises(CampaignError, match="another campaign"):
        store(1e9).check()


def test_episode_spec_keys():
    sc = load_scenario("corridor")
    a = EpisodeSpec.from_scenario(sc, "corridor", 3, 0.1)
    assert a.key == "scene:corridor/3"
    assert EpisodeSpec(seed=7, family="dynamic", robot="unicycle").key == "dynamic/unicycle/7"


def test_plan_all_families_and_robots():
    from tunnelqp.scenes import FAMILIES, ROBOTS

    cfg = CampaignConfig(out=Path("unused"), families=("all",), robots=("all",),
                         episodes=2 * len(FAMILIES) * len(ROBOTS) + 1, seed=10)
    specs = plan_episodes(cfg)
    assert len(specs) == cfg.episodes and len({s.key for s in specs}) == len(specs)
    combos = {(s.family, s.robot) for s in specs}
    assert combos == {(f, r) for f in FAMILIES for r in ROBOTS}
    assert [s.seed for s in specs] == list(range(10, 10 + cfg.episodes))
    # the keys do not depend on the count: a longer campaign extends a shorter one
    short = plan_episodes(CampaignConfig(out=Path("unused"), families=("all",),
                                         robots=("all",), episodes=5, seed=10))
    assert [s.key for s in short] == [s.key for s in specs[:5]]


def test_family_knobs_reach_the_scene_and_the_identity():
    """``--knob pedestrians=social_force`` makes a crowd campaign of social-force walkers;
    a family that lacks the knob (clutter) keeps its own defaults; the manifest's identity
    records the knob, so a directory of the default crowd is not resumed with it."""
    from tunnelqp.campaign.episodes import build_scenario

    cfg = CampaignConfig(out=Path("unused"), families=("crowd", "clutter"),
                         robots=("unicycle",), episodes=2, seed=3,
                         knobs={"pedestrians": "social_force"})
    crowd, clutter = plan_episodes(cfg)
    assert crowd.knobs == (("pedestrians", "social_force"),) and clutter.knobs == ()
    sc = build_scenario(crowd)
    from tunnelqp.crowd import SocialForce

    assert tuple(sc.meta["knobs"]["pedestrians"]) == ("social_force",)
    assert not sc.holds
    assert all(isinstance(o.motion, SocialForce) for o in sc.obstacles)
    plain = CampaignConfig(out=Path("unused"), families=("crowd", "clutter"),
                           robots=("unicycle",), episodes=2, seed=3)
    assert identity(plan_episodes(cfg), [], cfg)["knobs"] == {"pedestrians": "social_force"}
    assert "knobs" not in identity(plan_episodes(plain), [], plain)
    assert build_scenario(plan_episodes(plain)[0]).holds


def test_goal_inside_an_obstacle_is_counted_not_printed():
    """An episode whose goal lies inside an obstacle: the row counts the steps (goal_blocked)
    and the controller's GoalUnreachableWarning does not reach the campaign's output (the
    suite turns warnings into errors, so an escaped one fails here)."""
    from tunnelqp.campaign.episodes import run_episode
    from tunnelqp.scenarios import scenario_from_dict

    sc = load_scenario("corridor")
    d = sc.to_dict()
    inside = sc.obstacles[0].at(0.0).representative_point()
    d.update(goal=[inside.x, inside.y], duration=2.0)
    spec = EpisodeSpec.from_scenario(scenario_from_dict(d, source=None), "blocked")
    row = run_episode(spec)
    assert row.status != "exception", row.error
    assert not row.reached and row.goal_blocked == row.steps > 0
    free = run_episode(EpisodeSpec.from_scenario(sc.with_overrides(duration=2.0), "free"))
    assert free.goal_blocked == 0
