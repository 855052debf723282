"""The ``tunnelqp`` command: listing, help, exit codes, --set parsing, run outputs."""

from __future__ import annotations

import json

import numpy as np
import pytest

import tunnelqp.controller
from tunnelqp.cli import main, parse_overrides
from tunnelqp.errors import InvalidScenarioError
from tunnelqp.scenarios import builtin_scenario_names
from tunnelqp.simulation import Result


def test_scenarios_lists_builtins(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == builtin_scenario_names()
    assert all(len(line.split(maxsplit=1)) == 2 for line in out)


@pytest.mark.parametrize("argv", [["--help"], ["scenarios", "--help"], ["run", "--help"]])
def test_help_everywhere(argv, capsys):
    assert main(argv) == 0
    assert "usage: tunnelqp" in capsys.readouterr().out


def test_no_command_and_bad_usage(capsys):
    assert main([]) == 2
    assert main(["run"]) == 2
    assert main(["fly"]) == 2


@pytest.mark.parametrize(
    "argv, match",
    [
        (["run", "no_such_scenario"], "unknown scenario"),
        (["run", "missing/file.yaml"], "not found"),
        (["run", "static", "--set", "horizon=3"], "unknown parameter"),
        (["run", "static", "--set", "N"], "key=value"),
        (["run", "static", "--set", "gamma=3"], "gamma"),
        (["run", "static", "--set", "R=[1, 2"], "cannot parse"),
        (["run", "static", "--duration", "-1"], "duration"),
    ],
)
def test_invalid_input_exits_2_with_one_line(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("tunnelqp: error: ") and match in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_parse_overrides_yaml_values():
    got = parse_overrides(["cs=300", "rho0=0.5", "R=[250, 2.5]", "make_convex=false",
                           "tunnel=socp"])
    assert got == {"cs": 300, "rho0": 0.5, "R": (250, 2.5), "make_convex": False,
                   "tunnel": "socp"}
    with pytest.raises(InvalidScenarioError):
        parse_overrides(["=3"])


class WallDriver:
    """Drives straight ahead at full speed: stands in for TunnelController."""

    def __init__(self, robot, params) -> None:
        self.robot, self.params = robot, params

    def reset(self) -> None:
        pass

    def step(self, x, obstacles, goal, t):
        return np.array([self.robot.u_max[0], 0.0]), {"status": "ok", "timings": {"total": 1e-4}}


def test_collision_exits_1(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(tunnelqp.controller, "TunnelController", WallDriver)
    scn = tmp_path / "wall.yaml"
    scn.write_text("goal: [6, 0]\nrobot: {model: unicycle, radius: 0.25, state: [0, 0]}\n"
                   "obstacles:\n  - polygon: [[2, -1], [3, -1], [3, 1], [2, 1]]\n"
                   "    name: wall\n")
    js = tmp_path / "r.json"
    assert main(["run", str(scn), "--quiet", "--duration", "3", "--json", str(js),
                 "--set", "N=4"]) == 1
    out = capsys.readouterr().out
    assert "wall" in out and "collisions" in out
    res = Result.from_json(js)
    assert res.collisions and res.recheck()


@pytest.mark.slow
def test_run_with_tunnel_controller(tmp_path, capsys):
    js = tmp_path / "static.json"
    code = main(["run", "static", "--quiet", "--duration", "2", "--json", str(js)])
    out = capsys.readouterr().out
    res = Result.from_json(js)
    assert code == (1 if res.collisions else 0)
    assert not res.collisions, out  # the controller must keep the robot collision-free
    assert len(res.inputs) == 10 and res.recheck() == []
    for stage in ("workspace", "path", "mpc"):
        assert stage in out


@pytest.mark.slow
def test_run_writes_figures_and_gif(tmp_path, capsys):
    out_dir = tmp_path / "figs"
    code = main(["run", "static", "--quiet", "--duration", "1", "--out", str(out_dir),
                 "--gif"])
    assert code == 0, capsys.readouterr()
    files = {p.suffix for p in out_dir.iterdir()}
    assert ".gif" in files and len(list(out_dir.iterdir())) >= 2


def test_bench_writes_per_stage_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    rc = main(["bench", "--scenarios", "static", "--obstacles", "5", "--steps", "4",
               "--json", str(out)])
    assert rc == 0
    data = json.loads(out.read_text())
    row = data["scenarios"][0]
    assert row["scenario"] == "static" and row["reached"] and row["collisions"] == 0
    for stage in ("workspace", "path", "mpc", "total"):
        st = row["stages"][stage]
        assert st["n"] == row["steps"] > 0 and 0 < st["median_ms"] <= st["p99_ms"] <= st["max_ms"]
    assert data["growth"][0]["obstacles"] == 5 and data["growth"][0]["steps"] == 3
    assert "workspace" in capsys.readouterr().out


def test_summary_counts_stage_degradations():
    from tunnelqp.cli import stage_degradations

    def st(status, reason="", degraded=False):
        return {"status": status, "reason": reason, "degraded": degraded}

    infos = [{"stages": {"workspace": st("fallback", "budget (21 ms) exceeded", True),
                         "path": st("truncated", degraded=True)}},
             {"stages": {"workspace": st("complete"), "path": st("complete")}},
             {"stages": {"workspace": st("fallback", "budget", True),
                         "mpc": st("fallback", "certificate", True)}},
             {"t": 0.0}]
    assert stage_degradations(infos) == {"workspace fallback": 2, "path truncated": 1,
                                          "mpc fallback": 1}


HEAD_ON = ("holds: false\ngoal: [6, 0]\n"
           "robot: {model: omnidirectional, radius: 0.25, state: [0, 0]}\n"
           "obstacles:\n  - circle: {center: [3.0, 0.0], radius: 0.4}\n"
           "    motion: {velocity: [-1.0, 0.0]}\n    name: walker\n")


def test_run_prints_continuous_time_contacts_by_class(tmp_path, capsys, fake_clock):
    """Holds off, a disc walks head-on into the robot: the summary and --json report the
    continuous-time contacts by class; with velocity awareness the robot gets out of its way
    and there are none."""
    scn = tmp_path / "headon.yaml"
    scn.write_text(HEAD_ON)
    js = tmp_path / "r.json"
    code = main(["run", str(scn), "--quiet", "--duration", "8", "--json", str(js),
                 "--set", "N=4"])
    out = capsys.readouterr().out
    res = Result.from_json(js)
    counts = json.loads(js.read_text())["contact_counts"]
    assert counts == res.contact_counts() and counts["obstacle_fault"] >= 1
    assert sum(counts.values()) == len(res.contacts)
    assert (f"contacts       {len(res.contacts)} in continuous time (robot's fault "
            f"{counts['robot_fault']}, obstacle's fault {counts['obstacle_fault']}; holds off)"
            ) in out
    assert "walker" in out and "obstacle_fault (approach: robot" in out
    assert code == (1 if res.collisions else 0)
    code = main(["run", str(scn), "--quiet", "--duration", "8", "--json", str(js),
                 "--set", "N=4", "--set", "v_obs_max=.inf"])
    out = capsys.readouterr().out
    assert code == 0 and "contacts       0 in continuous time" in out
    assert Result.from_json(js).contacts == ()
