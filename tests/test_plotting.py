"""Figures and animations: the paper's visual language, on hand-built and on real runs."""

from __future__ import annotations

import math
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import matplotlib.text
import numpy as np
import pytest
import shapely
from PIL import Image

from tunnelqp import plotting
from tunnelqp.controller import StepInfo
from tunnelqp.errors import TunnelQPError
from tunnelqp.mpc import MPCSolution
from tunnelqp.path import PathPolynomial, ReferencePath
from tunnelqp.robots import Unicycle
from tunnelqp.starworld import StarObstacle, StarWorld


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# ------------------------------------------------------------------------------------------
# hand-built instances of the result contracts
# ------------------------------------------------------------------------------------------


class _Box:
    """Minimal obstacle: an axis-aligned box moving at constant velocity (``at(t)``)."""

    def __init__(self, x0, y0, x1, y1, v=(0.0, 0.0)):
        self.b = (x0, y0, x1, y1)
        self.v = np.asarray(v, dtype=float)

    def at(self, t):
        x0, y0, x1, y1 = self.b
        dx, dy = self.v * t
        return shapely.box(x0 + dx, y0 + dy, x1 + dx, y1 + dy)


def _synthetic_run(n_steps=10, rho=0.3, dt=0.2, seed=0):
    """A scenario-like namespace and a result-like namespace with real contract instances."""
    rng = np.random.default_rng(seed)
    robot = Unicycle(0.25)
    obstacles = [_Box(2, 1, 3, 2), _Box(2, 3, 3, 4, v=(0.1, 0.0))]
    sc = SimpleNamespace(name="synthetic", obstacles=obstacles, robot=robot,
                         goal=np.array([5.0, 2.5]), bounds=[[0, 0], [6, 5]], dt=dt,
                         x0=np.array([0.5, 2.5, 0.0]))
    x = sc.x0.copy()
    infos, states, inputs, times = [], [x.copy()], [], []
    N = 5
    for k in range(n_steps):
        t = k * dt
        dil = [shapely.buffer(o.at(t), 0.25 + rho) for o in obstacles]
        # one merged star obstacle (hull of both) on even steps, two on odd steps
        if k % 2 == 0:
            stars = (StarObstacle(shapely.convex_hull(shapely.union_all(dil)),
                                  np.array([2.5, 2.5]), (0, 1), True),)
        else:
            stars = tuple(StarObstacle(shapely.convex_hull(d), np.array(d.centroid.coords[0]),
                                       (i,)) for i, d in enumerate(dil))
        p = x[:2].copy()
        world = StarWorld(obstacles=stars, rho=rho, r0=p, rg=sc.goal, dilated=tuple(dil))
        s = np.linspace(0, N, 26)
        samples = p + np.c_[0.3 * s, rng.uniform(0.02, 0.08) * np.sin(s)]
        poly = PathPolynomial.fit(s, samples, 4, p, N=N)
        path = ReferencePath(samples=samples, s=s, poly=poly, epsilon=0.02, rho=rho,
                             e_max=rho - 0.02, N=N)
        u = np.array([1.0, rng.uniform(-0.2, 0.2)])
        xp = [x.copy()]
        for _ in range(N):
            xp.append(robot.f(xp[-1], u, dt))
        mpc = MPCSolution(u=u, ds=np.full(N, 0.8), u_seq=np.tile(u, (N, 1)), x_pred=np.array(xp),
                          s_pred=np.r_[0.0, np.cumsum(np.full(N, 0.8))],
                          e_pred=np.zeros((N + 1, 2)), cost=0.0, status="optimal",
                          certified=True, fallback_reason=None, iterations=1, solve_time=1e-3)
        infos.append(StepInfo(t=t, u=u, rho=rho, r0=p, rg=sc.goal, world=world, path=path,
                              mpc=mpc, status="ok"))
        times.append(t)
        inputs.append(u)
        x = robot.f(x, u, dt)
        states.append(x.copy())
    times.append(n_steps * dt)
    res = SimpleNamespace(times=np.array(times), states=np.array(states), inputs=np.array(inputs),
                          step_infos=infos, reached=False, time_to_goal=None,
                          obstacles_wkt=[[o.at(t).wkt for o in obstacles] for t in times])
    return sc, res


def _by_gid(ax, gid):
    return [a for a in (*ax.patches, *ax.lines, *ax.collections) if a.get_gid() == gid]


def _patch_area(patch):
    """Area of a PathPatch region (signed ring areas: holes count negative)."""
    total = 0.0
    for ring in patch.get_path().to_polygons(closed_only=True):
        x, y = ring[:, 0], ring[:, 1]
        total += 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1])
    return total


def _is_color(c, name):
    return np.allclose(mcolors.to_rgb(c), mcolors.to_rgb(plotting.COLORS[name]))


def check_step_axes(ax, sc, info, result=None):
    """The artists of one plot_step panel match the step's contents."""
    stars = _by_gid(ax, "star")
    assert len(stars) == len(info.world.obstacles)
    assert all(_is_color(p.get_facecolor(), "star") for p in stars)
    assert len(_by_gid(ax, "dilated")) == sum(not g.is_empty for g in info.world.dilated)
    grey = _by_gid(ax, "obstacle")
    assert len(grey) == len(sc.obstacles)
    # dashed red tunnel boundary, every vertex at distance ~e_max from the polynomial curve
    (tunnel,) = _by_gid(ax, "tunnel")
    assert tunnel.get_linestyle() == "--" and _is_color(tunnel.get_color(), "tunnel")
    xy = np.asarray(tunnel.get_xydata())
    xy = xy[np.isfinite(xy).all(axis=1)]
    curve = shapely.LineString(info.path.poly(np.linspace(0, info.path.poly.N, 400)))
    d = shapely.distance(curve, shapely.points(xy))
    e_max = info.e_max if np.isfinite(getattr(info, "e_max", np.nan)) else info.path.e_max
    assert e_max <= info.path.e_max
    assert np.all(np.abs(d - e_max) < 0.02 * e_max + 1e-3)
    # green path through the samples, dotted prediction through x_pred
    (path,) = _by_gid(ax, "path")
    np.testing.assert_allclose(path.get_xydata(), info.path.samples)
    (pred,) = _by_gid(ax, "prediction")
    assert pred.get_linestyle() == ":"
    np.testing.assert_allclose(pred.get_xydata(), info.mpc.x_pred[:, :2])
    (last,) = _by_gid(ax, "last_reference")
    np.testing.assert_allclose(last.get_xydata()[0], info.path.poly(info.mpc.s_pred[-1]))
    assert last.get_marker() == "x"
    # yellow triangle at the current position, tip along the heading
    (tri,) = _by_gid(ax, "robot")
    verts = tri.get_xy()[:3]
    assert _is_color(tri.get_facecolor(), "robot")
    x0 = info.mpc.x_pred[0]
    centre = verts.mean(axis=0)
    tip = verts[np.argmax(np.linalg.norm(verts - x0[:2], axis=1))]
    assert np.linalg.norm(centre - x0[:2]) < sc.robot.radius
    heading = np.arctan2(*(tip - x0[:2])[::-1])
    assert abs(math.remainder(heading - x0[2], 2 * math.pi)) < 1e-9
    (goal,) = _by_gid(ax, "goal")
    assert goal.get_marker() == "*"
    np.testing.assert_allclose(goal.get_xydata()[0], sc.goal)
    b = np.asarray(sc.bounds, dtype=float)
    assert ax.get_xlim() == pytest.approx((b[0, 0], b[1, 0]))
    assert ax.get_ylim() == pytest.approx((b[0, 1], b[1, 1]))
    if result is not None:
        (trav,) = _by_gid(ax, "travelled")
        k = int(np.argmin(np.abs(np.asarray(result.times) - info.t)))
        np.testing.assert_allclose(trav.get_xydata(), np.asarray(result.states)[: k + 1, :2])


# ------------------------------------------------------------------------------------------
# synthetic tests
# ------------------------------------------------------------------------------------------


def test_plot_step_artists_match_the_step():
    sc, res = _synthetic_run()
    for k in (0, 3, 7):
        info = res.step_infos[k]
        ax = plotting.plot_step(sc, info, result=res)
        check_step_axes(ax, sc, info, res)
        assert f"t = {info.t:.1f}" in ax.get_title()


def test_plot_step_grey_obstacles_come_from_the_recorded_polygons():
    sc, res = _synthetic_run()
    # the simulator may hold an obstacle still: the recorded WKT, not the motion model, is drawn
    res.obstacles_wkt = [[o.at(0.0).wkt for o in sc.obstacles] for _ in res.times]
    info = res.step_infos[-1]
    ax = plotting.plot_step(sc, info, result=res)
    drawn = [p.get_path().vertices for p in _by_gid(ax, "obstacle")]
    for verts, o in zip(drawn, sc.obstacles, strict=True):
        assert shapely.Polygon(verts).equals(o.at(0.0))
        assert not shapely.Polygon(verts).equals(o.at(info.t)) or np.all(o.v == 0)


def test_plot_step_with_missing_stages_still_draws():
    sc, res = _synthetic_run(n_steps=2)
    info = res.step_infos[0]
    bare = StepInfo(t=0.0, u=info.u, rho=float("nan"), r0=info.r0, rg=info.rg, world=None,
                    path=None, mpc=None, status="fallback")
    ax = plotting.plot_step(sc, bare, result=res)
    assert not _by_gid(ax, "star") and not _by_gid(ax, "tunnel")
    assert len(_by_gid(ax, "robot")) == 1  # from the result's state


@pytest.mark.parametrize("seed", range(8))
def test_tunnel_boundary_is_at_distance_e_max(seed):
    rng = np.random.default_rng(seed)
    N = float(rng.integers(3, 8))
    s = np.linspace(0, N, 40)
    pts = np.c_[s * rng.uniform(0.1, 0.4), rng.uniform(-0.5, 0.5) * np.sin(s * rng.uniform(0.3, 1))]
    r0 = pts[0]
    poly = PathPolynomial.fit(s, pts, int(rng.integers(2, 8)), r0, N=N)
    e_max = float(rng.uniform(0.05, 0.3))
    bnd = plotting.tunnel_boundary(poly, N, e_max)
    xy = shapely.get_coordinates(bnd)
    curve = shapely.LineString(poly(np.linspace(0, N, 2000)))
    d = shapely.distance(curve, shapely.points(xy))
    assert np.all(np.abs(d - e_max) < 0.01 * e_max + 1e-4)
    # and the region it bounds contains every ball B(r̂(s), e_max) (up to the chord error)
    region = shapely.buffer(curve, e_max, quad_segs=16)
    assert region.contains(shapely.Point(poly(N / 2)).buffer(0.99 * e_max))


def test_tunnel_boundary_degenerate_cases():
    poly = PathPolynomial.fit(np.linspace(0, 5, 10), np.zeros((10, 2)) + 1.0, 3, [1.0, 1.0], N=5)
    circle = plotting.tunnel_boundary(poly, 5, 0.2)  # a path standing still: a circle
    d = shapely.distance(shapely.Point(1, 1), shapely.points(shapely.get_coordinates(circle)))
    np.testing.assert_allclose(d, 0.2, rtol=1e-9)
    assert plotting.tunnel_boundary(poly, 5, 0.0).is_empty
    assert plotting.tunnel_boundary(poly, 5, float("nan")).is_empty


@pytest.mark.parametrize("seed", range(6))
def test_initial_reference_set_is_the_free_part_of_the_ball(seed):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0, 3, (5, 2))
    dilated = list(shapely.buffer(shapely.points(centres), rng.uniform(0.2, 0.6, 5)))
    p = rng.uniform(0, 3, 2)
    rho = float(rng.uniform(0.1, 0.5))
    f = float(rng.uniform(0.2, 1.0))
    P0 = plotting.initial_reference_set(p, rho, dilated, fraction=f)
    ball = shapely.Point(p).buffer(f * rho, quad_segs=16)
    assert P0.difference(ball).area < 1e-12
    assert shapely.union_all(dilated).intersection(P0).area < 1e-12
    np.testing.assert_allclose(P0.area + ball.intersection(shapely.union_all(dilated)).area,
                               ball.area, rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="fraction"):
        plotting.initial_reference_set(p, rho, dilated, fraction=0.0)


@pytest.mark.parametrize("seed", range(5))
def test_region_paths_keep_holes_and_parts(seed):
    rng = np.random.default_rng(seed)
    outer = shapely.Point(0, 0).buffer(2.0)
    hole = shapely.Point(rng.uniform(-0.5, 0.5, 2)).buffer(0.5)
    far = shapely.box(5, 5, 6, 6)
    geom = shapely.union(outer.difference(hole), far)  # MultiPolygon with a hole
    if seed % 2:  # reversed rings must not matter
        geom = shapely.reverse(geom)
    path = plotting._geometry_path(geom)
    # nonzero fill rule: exteriors counter-clockwise, holes clockwise, so the signed areas
    # of the sub-paths add up to the area of the region
    signed = []
    for ring in path.to_polygons(closed_only=True):
        x, y = ring[:, 0], ring[:, 1]
        signed.append(0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))
    assert len(signed) == 3
    assert sorted(np.sign(signed)) == [-1, 1, 1]
    np.testing.assert_allclose(sum(signed), geom.area, rtol=1e-9)
    # and the rendered hole is empty
    fig, ax = plt.subplots(figsize=(3, 3), dpi=50)
    plotting._add_regions(ax, [geom], "x", facecolor="r", edgecolor="none")
    ax.set_xlim(-3, 7)
    ax.set_ylim(-3, 7)
    ax.set_axis_off()
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())
    for pt, red in ((hole.centroid.coords[0], False), ((1.75, 0.0), True), ((5.5, 5.5), True)):
        px, py = ax.transData.transform(pt)
        rgba = img[round(img.shape[0] - py), round(px)]
        assert (rgba[1] < 50) == red, (pt, rgba)


def test_plot_controls_shows_inputs_and_bounds():
    sc, res = _synthetic_run()
    fig = plotting.plot_controls(res, sc.robot)
    axes = fig.axes
    assert len(axes) == sc.robot.nu
    for i, ax in enumerate(axes):
        (line,) = _by_gid(ax, "input")
        y = line.get_ydata()
        np.testing.assert_allclose(y[:-1], res.inputs[:, i])
        bounds = sorted(b.get_ydata()[0] for b in _by_gid(ax, "bound"))
        np.testing.assert_allclose(bounds, [sc.robot.u_min[i], sc.robot.u_max[i]])
        assert all(b.get_linestyle() == "--" for b in _by_gid(ax, "bound"))
    with pytest.raises(ValueError, match="no applied inputs"):
        plotting.plot_controls(SimpleNamespace(times=[0.0], inputs=np.zeros((0, 2))))


def test_plot_snapshots_uses_the_nearest_steps():
    sc, res = _synthetic_run()
    fig = plotting.plot_snapshots(sc, res, times=(0.0, 0.61, 5.0))
    assert len(fig.axes) == 3
    # the step drawn is the nearest one, and a panel not at the asked time says so
    expect = ["t = 0.0 s", "t = 0.6 s (nearest step to 0.61 s)",
              f"t = {res.step_infos[-1].t:.1f} s (nearest step to 5 s)"]
    for ax, title in zip(fig.axes, expect, strict=True):
        assert ax.get_title() == title
        assert ax.title.get_fontsize() == plotting.FONT_SIZE + 1  # the same size in every panel
    with pytest.raises(ValueError, match="keep_infos"):
        plotting.plot_snapshots(sc, SimpleNamespace(times=res.times, states=res.states,
                                                    step_infos=None))


def test_animate_gif_frames(tmp_path):
    sc, res = _synthetic_run(n_steps=8)
    out = plotting.animate(res, tmp_path / "run.gif", scenario=sc)
    assert out.stat().st_size > 0
    with Image.open(out) as im:
        assert im.n_frames == len(res.step_infos)
    # without a scenario: frames from the states and the recorded obstacle polygons
    out2 = plotting.animate(res, tmp_path / "states.gif", fps=10)
    with Image.open(out2) as im:
        assert im.n_frames == len(res.states)


def test_animate_rejects_bad_targets(tmp_path, monkeypatch):
    sc, res = _synthetic_run(n_steps=2)
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        plotting.animate(res, tmp_path / "run.avi", scenario=sc)
    monkeypatch.setattr(plotting.shutil, "which", lambda name: None)
    with pytest.raises(TunnelQPError, match="ffmpeg"):
        plotting.animate(res, tmp_path / "run.mp4", scenario=sc)
    assert not (tmp_path / "run.mp4").exists()


def test_save_run_figures_writes_pngs(tmp_path):
    sc, res = _synthetic_run(n_steps=6)
    paths = plotting.save_run_figures(sc, res, tmp_path / "figs")
    assert [p.name for p in paths] == ["synthetic_trajectory.png", "synthetic_controls.png",
                                       "synthetic_snapshots.png"]
    for p in paths:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 100
            assert im.mode == "P"  # palette-quantised: small files for docs


@pytest.mark.parametrize("seed", range(3))
def test_field_arrows_show_the_guiding_field_outside_the_star_world(seed):
    from tunnelqp.field import field, random_star_world

    rng = np.random.default_rng(seed)
    world = random_star_world(rng, 6, size=8.0)
    _, ax = plt.subplots()
    q = plotting._field_arrows(ax, world, np.array([0.0, 0.0]), np.array([8.0, 8.0]), n=15)
    assert q.get_gid() == "field"
    xy = np.asarray(q.get_offsets())
    uv = np.c_[q.U, q.V]
    assert xy.shape[0] > 100
    union = shapely.union_all(world.polygons)
    assert not shapely.contains_xy(union, xy[:, 0], xy[:, 1]).any()
    ref = field(world, xy, world.rg)
    ref = ref / np.linalg.norm(ref, axis=1, keepdims=True)
    np.testing.assert_allclose(uv, ref, atol=1e-9)
    # the arrows at the goal side point towards rg when no obstacle is near
    far = shapely.distance(union, shapely.points(xy)) > 2.0
    if far.any():
        to_goal = world.rg - xy[far]
        cos = np.sum(uv[far] * to_goal, axis=1) / np.linalg.norm(to_goal, axis=1)
        assert np.median(cos) > 0.5


def test_plot_step_with_field():
    sc, res = _synthetic_run(n_steps=2)
    ax = plotting.plot_step(sc, res.step_infos[1], show_field=True)
    assert len(_by_gid(ax, "field")) == 1


# ------------------------------------------------------------------------------------------
# real closed-loop runs
# ------------------------------------------------------------------------------------------


def _simulate(name, **kw):
    from tunnelqp.controller import TunnelController
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate

    sc = load_scenario(name)
    return sc, simulate(sc, TunnelController(sc.robot, sc.controller_params()), keep_infos=True,
                        **kw)


@pytest.fixture(scope="module")
def corridor_run():
    return _simulate("corridor")


def test_corridor_snapshots_from_a_real_run(corridor_run):
    sc, res = corridor_run
    times = (0.0, 2.2, 4.2, 11.2)
    fig = plotting.plot_snapshots(sc, res, times)
    assert len(fig.axes) == 4
    infos = res.step_infos
    for ax, t in zip(fig.axes, times, strict=True):
        info = infos[int(np.argmin([abs(i.t - t) for i in infos]))]
        check_step_axes(ax, sc, info, res)
        # the grey obstacles are where the simulator had them (per-obstacle clocks)
        k = int(np.argmin(np.abs(res.times - info.t)))
        for patch, o, tau in zip(_by_gid(ax, "obstacle"), sc.obstacles, res.clocks[k],
                                 strict=True):
            drawn = shapely.Polygon(patch.get_path().vertices)
            assert drawn.symmetric_difference(o.at(float(tau))).area < 1e-9


def test_corridor_controls_from_a_real_run(corridor_run):
    sc, res = corridor_run
    fig = plotting.plot_controls(res, sc.robot)
    for i, ax in enumerate(fig.axes):
        (line,) = _by_gid(ax, "input")
        np.testing.assert_allclose(line.get_ydata()[:-1], res.inputs[:, i])
        assert np.all(line.get_ydata() >= sc.robot.u_min[i] - 1e-9)
        assert np.all(line.get_ydata() <= sc.robot.u_max[i] + 1e-9)


def test_corridor_gif_has_one_frame_per_step(corridor_run, tmp_path):
    sc, res = corridor_run
    short = SimpleNamespace(times=res.times[:21], states=res.states[:21], inputs=res.inputs[:20],
                            step_infos=res.step_infos[:20], clocks=res.clocks[:21],
                            obstacles_wkt=None)
    out = plotting.animate(short, tmp_path / "corridor.gif", scenario=sc, dpi=50)
    with Image.open(out) as im:
        assert im.n_frames == 20
        assert im.size[0] > 100


def test_save_run_figures_for_the_corridor(corridor_run, tmp_path):
    sc, res = corridor_run
    paths = plotting.save_run_figures(sc, res, tmp_path)
    assert {p.name for p in paths} == {"corridor_trajectory.png", "corridor_controls.png",
                                       "corridor_snapshots.png"}
    assert all(0 < p.stat().st_size < 150_000 for p in paths)


def test_workspace_cases_from_real_runs():
    runs = [_simulate(name, duration=2.0) for name, _ in plotting.STATIC_CASES]
    fig = plotting.plot_workspace_cases([s for s, _ in runs], [r for _, r in runs])
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 4
    for ax, (sc, res) in zip(axes, runs, strict=True):
        info = res.step_infos[0]
        assert len(_by_gid(ax, "star")) == len(info.world.obstacles)
        assert len(_by_gid(ax, "obstacle")) == len(sc.obstacles)
        assert len(_by_gid(ax, "field")) == 1
        (trav,) = _by_gid(ax, "travelled")
        assert trav.get_linestyle() == "--"
        np.testing.assert_allclose(trav.get_xydata(), res.states[:, :2])
    # panel (a): P0 for two robot positions, each inside its ball and outside O^rho
    p0 = _by_gid(axes[0], "P0")
    assert len(p0) == 2
    areas = sorted(_patch_area(p) for p in p0)
    r = plotting.P0_FRACTION * runs[0][0].controller_params().rho0
    assert areas[0] < 0.95 * math.pi * r**2  # the squeezed start: only part of its ball
    assert areas[1] > 0.99 * math.pi * r**2  # the free position: the whole ball B(p, f rho)


def test_omnidirectional_robot_points_along_its_velocity():
    sc, res = _simulate("omni_static", duration=1.0)
    assert sc.robot.heading(res.states[0]) is None
    for info in res.step_infos[1:]:
        ax = plotting.plot_step(sc, info, result=res)
        (tri,) = _by_gid(ax, "robot")
        verts = tri.get_xy()[:3]
        p = info.mpc.x_pred[0][:2]
        tip = verts[np.argmax(np.linalg.norm(verts - p, axis=1))]
        u = np.asarray(info.u)
        if np.hypot(*u) > 1e-9:
            angle = np.arctan2(*(tip - p)[::-1]) - np.arctan2(u[1], u[0])
            assert abs(math.remainder(angle, 2 * math.pi)) < 1e-9
        plt.close(ax.figure)


# ------------------------------------------------------------------------------------------
# figures people read: metres, a legend of the paper's colours, legible type
# ------------------------------------------------------------------------------------------


def _legend_entries(legend):
    return {t.get_text(): h for t, h in zip(legend.get_texts(), legend.legend_handles,
                                            strict=True)}


def check_readable(fig, dpi=80):
    """Every visible map panel in metres; all text at least 9 pt (>= 10 px at 80 dpi)."""
    fig.canvas.draw()
    for ax in fig.axes:
        if not ax.get_visible() or ax.get_aspect() != 1.0:
            continue
        assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    for text in fig.findobj(matplotlib.text.Text):
        if text.get_visible() and text.get_text().strip():
            assert text.get_fontsize() >= plotting.FONT_SIZE, text.get_text()
            assert text.get_fontsize() * dpi / 72 >= 10


def test_snapshot_legend_uses_the_paper_colours():
    sc, res = _synthetic_run(n_steps=4)
    fig = plotting.plot_snapshots(sc, res, times=(0.0, 0.4))
    check_readable(fig)
    (legend,) = fig.legends
    entries = _legend_entries(legend)
    assert _is_color(entries[r"obstacles $\mathcal{O}$"].get_facecolor(), "obstacle")
    assert _is_color(entries[r"$\rho$-dilated $\mathcal{O}^\rho$"].get_facecolor(), "dilated")
    assert _is_color(entries[r"star world $\mathcal{O}^\star$"].get_facecolor(), "star")
    assert _is_color(entries["reference path"].get_color(), "path")
    tunnel = entries["tunnel boundary"]
    assert _is_color(tunnel.get_color(), "tunnel") and tunnel.get_linestyle() == "--"
    pred = entries["MPC prediction"]
    assert pred.get_linestyle() == ":" and mcolors.to_rgb(pred.get_color()) == (0.0, 0.0, 0.0)
    last = entries[r"last reference $\hat r(s_N)$"]
    assert last.get_marker() == "x" and _is_color(last.get_color(), "last_reference")
    assert _is_color(entries["robot"].get_markerfacecolor(), "robot")
    assert entries["goal"].get_marker() == "*"
    # only what is drawn is listed: no field, no P0 in the snapshots
    assert "guiding field" not in entries and not any("P}^0" in k for k in entries)


def test_plot_step_alone_has_its_own_legend_and_metres():
    sc, res = _synthetic_run(n_steps=2)
    ax = plotting.plot_step(sc, res.step_infos[1], result=res)
    check_readable(ax.figure)
    assert "travelled path" in _legend_entries(ax.get_legend())
    # drawn into a caller's axes: no legend unless asked
    _, ax2 = plt.subplots()
    plotting.plot_step(sc, res.step_infos[1], ax2)
    assert ax2.get_legend() is None


def test_trajectory_and_controls_are_readable():
    sc, res = _synthetic_run(n_steps=5)
    ax = plotting.plot_trajectory(sc, res)
    check_readable(ax.figure)
    entries = _legend_entries(ax.get_legend())
    assert {"travelled path", "robot", "start", "goal"} <= set(entries)
    # the second box moves: its start pose is outlined, the static one is not repeated
    assert len(_by_gid(ax, "obstacle_start")) == 1
    fig = plotting.plot_controls(res, sc.robot)
    check_readable(fig)
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == [
        "applied input", "input bounds"]


def test_plot_comparison_one_panel_per_controller():
    sc, res = _synthetic_run(n_steps=6)
    hit = SimpleNamespace(**{**vars(res), "collisions": ({"time": 0.4},), "reached": False})
    fig = plotting.plot_comparison(sc, {"tunnel": res, "other": hit})
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in axes] == ["tunnel: goal not reached",
                                               "other: goal not reached, 1 collision"]
    assert axes[0].get_xlim() == axes[1].get_xlim() and axes[0].get_ylim() == axes[1].get_ylim()
    for ax in axes:
        (trav,) = _by_gid(ax, "travelled")
        np.testing.assert_allclose(trav.get_xydata(), res.states[:, :2])
    (cross,) = _by_gid(axes[1], "collision")
    np.testing.assert_allclose(cross.get_xydata(), res.states[[2], :2])
    assert not _by_gid(axes[0], "collision")
    check_readable(fig)
    assert "collision" in _legend_entries(fig.legends[0])
    with pytest.raises(ValueError, match="at least one"):
        plotting.plot_comparison(sc, {})


def test_workspace_cases_figure_is_readable():
    runs = [_simulate(name, duration=0.4) for name, _ in plotting.STATIC_CASES]
    fig = plotting.plot_workspace_cases([s for s, _ in runs], [r for _, r in runs])
    check_readable(fig)
    entries = _legend_entries(fig.legends[0])
    assert {"guiding field", r"initial reference set $\mathcal{P}^0$", "start"} <= set(entries)
    assert entries["travelled path"].get_linestyle() == "--"
