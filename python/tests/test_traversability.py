"""The robot: its description, its poses on the terrain against analytic oracles, robot limits
in every planner (paths checked with the independent segment check), the calibration
experiment's machinery (a few drives), TOML loading and bad input."""

import math

import numpy as np
import pytest

import roughplan as rp
from roughplan import traversability as tv
from roughplan.cli import main


def plane(gx, gy, n=60, res=0.1):
    x = np.arange(n) * res
    X, Y = np.meshgrid(x, x)
    return rp.Terrain.from_heights(gx * X + gy * Y, res, (0.0, 0.0))


def test_robot_defaults_match_the_simulated_robot_and_validate():
    r = rp.Robot()
    assert (r.chassis_length, r.chassis_width, r.wheel_radius, r.wheelbase, r.track_width) == (
        0.55, 0.35, 0.15, 0.54, 0.44)
    assert rp.Robot(**r.to_dict()) == r
    assert math.isclose(r.pose_spacing, r.footprint_length / 4)
    for kw, text in [({"wheel_radius": 0.0}, "wheel_radius = 0"),
                     ({"chassis_length": float("nan")}, "chassis_length = NaN"),
                     ({"max_roll_deg": 120.0}, "max_roll_deg = 120"),
                     ({"max_step": -0.1}, "max_step = -0.1"),
                     ({"min_clearance": 0.5}, "min_clearance = 0.5")]:
        with pytest.raises(ValueError, match=text):
            rp.Robot(**kw)
    with pytest.raises(TypeError):
        rp.Robot(wheel_diameter=0.3)


def test_pose_on_planes_is_the_planes_euler_angles():
    rng = np.random.default_rng(3)
    for _ in range(10):
        gx, gy = rng.uniform(-0.5, 0.5, 2)
        t = plane(gx, gy)
        yaw = rng.uniform(-3, 3, 5)
        xy = rng.uniform(1.5, 4.5, (5, 2))
        p = t.pose(xy, yaw)
        b = gx * np.cos(yaw) + gy * np.sin(yaw)
        c = -gx * np.sin(yaw) + gy * np.cos(yaw)
        np.testing.assert_allclose(p.pitch_deg, np.degrees(np.arctan(b)), atol=1e-6)
        np.testing.assert_allclose(p.roll_deg, np.degrees(np.arctan(c / np.sqrt(1 + b * b))), atol=1e-6)
        assert np.all(p.step < 1e-9) and np.all(p.roughness < 1e-9)
        assert p.known.all() and p.wheel_support.shape == (5, 6)


def test_pose_unknown_footprint_and_allowed():
    h = np.zeros((40, 40))
    h[20, 23] = np.nan
    t = rp.Terrain.from_heights(h, 0.1, (0.0, 0.0))
    p = t.pose([[2.0, 2.0], [1.0, 1.0], [0.1, 2.0]], 0.0)
    assert list(p.known) == [False, True, False]
    assert list(p.allowed) == [False, True, False]
    assert np.isnan(p.roll_deg[0]) and p.clearance[1] == pytest.approx(0.08)
    steep = plane(math.tan(math.radians(40)), 0.0)
    q = steep.pose([3.0, 3.0], 0.0, rp.Robot(max_pitch_up_deg=35.0))
    assert not q.allowed[0] and "max_pitch_up_deg" in q.violations[0]
    # downhill the same slope is within a 45-degree pitch-down limit
    q = steep.pose([3.0, 3.0], math.pi, rp.Robot(max_pitch_up_deg=35.0, max_pitch_down_deg=45.0))
    assert q.allowed[0]
    with pytest.raises(ValueError, match="yaw has 2 values for 1 points"):
        steep.pose([3.0, 3.0], [0.0, 1.0])
    small = rp.Terrain.from_heights(np.zeros((4, 4)), 0.1, (0.0, 0.0))
    with pytest.raises(ValueError, match="larger than the terrain"):
        small.pose([0.15, 0.15], 0.0)


def test_limits_check_names_the_robot_limit_and_by_how_much():
    t = plane(math.tan(math.radians(25)), 0.0)
    lim = rp.Limits(robot=rp.Robot(max_pitch_up_deg=20.0, max_roll_deg=20.0, max_pitch_down_deg=30.0))
    v = lim.check(t, (1.5, 3.0), (4.5, 3.0))
    assert v["reason"] == "robot" and v["limit"] == "max_pitch_up_deg"
    assert v["value"] == pytest.approx(25.0, abs=1e-6) and v["excess"] == pytest.approx(5.0, abs=1e-6)
    assert v["point"] == pytest.approx((1.5, 3.0))
    assert lim.check(t, (4.5, 3.0), (1.5, 3.0)) is None  # downhill: 25 <= 30
    v = lim.check(t, (3.0, 1.5), (3.0, 4.5))
    assert v["limit"] == "max_roll_deg"
    assert rp.Limits(max_slope=30.0, robot=rp.Robot()).robot == rp.Robot()


def test_planners_with_robot_limits_return_paths_the_check_accepts():
    t = rp.Terrain.synthetic("hills", size=(16.0, 16.0), resolution=0.2, seed=1)
    b = t.bounds
    start, goal = (b[0] + 2.0, b[2] + 2.0), (b[1] - 2.0, b[3] - 2.0)
    lim = rp.Limits(robot=rp.Robot())
    results = [rp.dijkstra(t, start, goal, limits=lim), rp.astar(t, start, goal, limits=lim),
               rp.theta_star(t, start, goal, limits=lim),
               rp.rrt_star(t, start, goal, limits=lim, iterations=1500, seed=2)]
    found = 0
    for r in results:
        if not r.found:
            continue
        found += 1
        path = np.asarray(r.path)[:, :2]
        for p, q in zip(path[:-1], path[1:]):
            assert lim.check(t, p, q) is None, (r.planner, p, q, lim.check(t, p, q))
    assert found >= 3


def test_traversability_check_small_run_machinery():
    report = tv.traversability_check(drives=8, seed=1, terrains=["synthetic:hills"], paper_share=0.0,
                                     threads=2)
    assert len(report.drives) == 8 and report.check_mismatches == 0
    assert sum(report.outcomes().values()) == 8
    for row in report.rows:
        for c in (row.train, row.held_out):
            assert c.tp + c.fp + c.fn + c.tn == 4
    assert len(report.rows) == 2 + len(tv.SLOPE_LIMITS)
    assert "blanket point slope <= 35 deg" in report.markdown()
    rules = 1 + (report.given != report.chosen) + len(tv.SLOPE_LIMITS)
    assert report.per_terrain_markdown().count("synthetic:hills") == rules
    for d in report.drives:
        assert 1.0 <= math.dist(d.start, d.end) <= 3.0


def test_traversability_check_with_path_pieces():
    report = tv.traversability_check(drives=6, seed=2, terrains=["synthetic:hills"], paper_share=0.0,
                                     threads=2, path_drives=8, rounds=1, path_precision=1.0)
    pieces = [d for d in report.drives if d.kind == "path"]
    assert 4 <= len(pieces) <= 8 and all(d.round == 1 for d in pieces)
    assert {d.train for d in pieces} == {True, False}
    assert report.check_mismatches == 0 and len(report.history) == 2
    for d in pieces:
        line = d.polyline()
        assert len(line) >= 2 and 1.0 - 1e-9 <= float(np.sum(np.hypot(*(line[1:] - line[:-1]).T))) <= 3.0 + 1e-9
    assert "path, all" in report.per_kind_markdown()
    with pytest.raises(ValueError, match="path_precision must be from 0 to 1, got 2"):
        tv.traversability_check(drives=4, path_precision=2.0)


# A drive whose worst pose breaks nothing but (perhaps) the roll: gentle pitch, no step, the
# full clearance.
_FLAT = {"max_pitch_up_deg": 5.0, "max_pitch_down_deg": 5.0, "max_step": 0.0, "min_clearance": 0.08}


def _roll_drive(roll, driven, failure="tipped_over"):
    return tv.Drive("x", (0, 0), (1, 0), "goal_reached" if driven else failure,
                    {"max_roll_deg": float(roll), **_FLAT}, {}, True)


def test_choose_limits_is_exact_on_a_constructed_set():
    drives = [_roll_drive(r, r < 30.0) for r in np.arange(5.0, 50.0, 1.0)]
    chosen = tv.choose_limits(drives, rp.Robot())
    # every roll below 30 drove: the limit is the largest candidate below 30
    assert chosen.max_roll_deg == 27.5
    assert chosen.max_pitch_up_deg == 10.0 and chosen.min_clearance == 0.08


def test_choose_limits_path_precision_counts_the_path_pieces_apart():
    def drive(step, driven, kind):
        f = {"max_roll_deg": 5.0, "max_pitch_up_deg": 5.0, "max_pitch_down_deg": 5.0, "max_step": step,
             "min_clearance": 0.08}
        return tv.Drive("x", (0, 0), (1, 0), "goal_reached" if driven else "stuck", f, {}, True, kind=kind)
    # 200 random drives: every step below 0.15 m drove; one path piece with a 0.105 m step got stuck
    drives = [drive(s, s < 0.15, "random") for s in np.linspace(0.0, 0.2, 200)]
    drives += [drive(s, True, "path") for s in np.linspace(0.0, 0.1, 20)] + [drive(0.105, False, "path")]
    # 1 false positive in 170 called: within 99 %, so the step limit stays at 0.15 m ...
    assert tv.choose_limits(drives, rp.Robot(), confidence=None).max_step == pytest.approx(0.15)
    # ... unless the path pieces must be called without a false positive
    assert tv.choose_limits(drives, rp.Robot(), path_precision=1.0,
                            confidence=None).max_step == pytest.approx(0.10)


def test_precision_lower_bound_is_clopper_pearson():
    stats = pytest.importorskip("scipy.stats")
    for tp, called in [(1, 1), (5, 10), (299, 299), (299, 300), (661, 662), (705, 707), (990, 1000),
                       (3, 700), (1500, 1600)]:
        for conf in (0.8, 0.95, 0.99):
            want = float(stats.beta.ppf(1 - conf, tp, called - tp + 1))
            assert tv.precision_lower_bound(tp, called, conf) == pytest.approx(want, abs=1e-9), (tp, called)
            ci = stats.binomtest(tp, called, alternative="greater").proportion_ci(conf, method="exact")
            assert tv.precision_lower_bound(tp, called, conf) == pytest.approx(ci.low, abs=1e-9)
    assert tv.precision_lower_bound(0, 5) == 0.0 and math.isnan(tv.precision_lower_bound(0, 0))
    for bad in (0.0, 1.0, 1.5, float("nan")):
        with pytest.raises(ValueError, match="confidence must be between 0 and 1"):
            tv.precision_lower_bound(1, 2, bad)
    with pytest.raises(ValueError, match="tp=3, called=2"):
        tv.precision_lower_bound(3, 2)


def test_max_false_positives_against_the_bound():
    stats = pytest.importorskip("scipy.stats")
    for p0, conf in [(0.99, 0.95), (0.9, 0.95), (0.99, 0.8), (0.5, 0.95)]:
        table = tv.max_false_positives(700, p0, conf)
        assert table[0] == -1
        for m in range(1, 701, 7):
            ok = [f for f in range(m + 1)
                  if (stats.beta.ppf(1 - conf, m - f, f + 1) if m > f else 0.0) >= p0]
            assert table[m] == (max(ok) if ok else -1), (p0, conf, m)
    # 299 clean drives are the fewest that show 99 % at 95 % (0.95 ** ... 0.05 ** (1/299) >= 0.99)
    t = tv.max_false_positives(800, 0.99, 0.95)
    assert t[298] == -1 and t[299] == 0 and t[473] == 1 and t[800] == 3


def _drives_from_a_known_model(seed, n=800):
    # only the roll matters: every drive with a roll up to 25 deg is driven, 2.5 % of those
    # from 25 to 45 deg fail and half of those above. With rolls uniform on 0-50 deg the true
    # precision of a roll limit L is 1 - 0.025 (L - 25) / L up to 45 deg: at least 99 % up
    # to L = 41.7 deg
    rng = np.random.default_rng(seed)
    roll = rng.uniform(0.0, 50.0, n)
    fail = np.where(roll <= 25.0, 0.0, np.where(roll <= 45.0, 0.025, 0.5))
    driven = rng.uniform(size=n) >= fail
    return [_roll_drive(r, d, "stuck") for r, d in zip(roll, driven)]


def _true_precision(limit):
    if limit <= 25.0:
        return 1.0
    bad = 0.025 * (min(limit, 45.0) - 25.0) + 0.5 * max(0.0, limit - 45.0)
    return 1.0 - bad / limit


def test_the_bound_does_not_overfit_where_the_precision_itself_does():
    naive, bound = [], []
    for seed in range(12):
        drives = _drives_from_a_known_model(seed)
        naive.append(tv.choose_limits(drives, rp.Robot(), confidence=None).max_roll_deg)
        bound.append(tv.choose_limits(drives, rp.Robot()).max_roll_deg)
    # the precision itself: the largest roll whose sample precision happens to reach 99 %; in
    # a third of the samples (4 of these 12) one whose true precision is below it (45 deg)
    assert sum(_true_precision(r) < 0.99 for r in naive) >= 3, naive
    # the bound: a limit whose true precision is at least 99 % in every sample, and not the
    # most timid one in every sample
    assert all(_true_precision(r) >= 0.99 for r in bound), bound
    assert all(25.0 <= r for r in bound) and max(bound) >= 30.0, bound
    assert all(b <= a for a, b in zip(naive, bound))


def test_choose_limits_without_a_qualifying_combination_takes_the_most_precise():
    # 20 drives cannot show 99 % at 95 % (that takes 299 without a failure): the choice is then
    # the largest recall without a false positive, not the loosest limits
    drives = [_roll_drive(r, r < 20.0) for r in np.arange(1.0, 41.0, 1.0)]
    assert tv.choose_limits(drives, rp.Robot()).max_roll_deg == 17.5
    with pytest.raises(ValueError, match="confidence must be between 0 and 1.*got 1.5"):
        tv.choose_limits(drives, rp.Robot(), confidence=1.5)


def test_cut_path_pieces_are_consecutive_and_1_to_3_m():
    rng = np.random.default_rng(0)
    path = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 7.0], [9.0, 10.0]])
    pieces = tv.cut_path(path, rng)
    assert len(pieces) >= 4
    total = 0.0
    for a, b in zip(pieces[:-1], pieces[1:]):
        np.testing.assert_allclose(a[-1], b[0])
    for p in pieces:
        length = float(np.sum(np.hypot(*(p[1:] - p[:-1]).T)))
        assert 1.0 - 1e-9 <= length <= 3.0 + 1e-9
        total += length
    assert total <= 17.0 + 1e-9 and 17.0 - total < 3.0
    np.testing.assert_allclose(pieces[0][0], path[0])
    assert any(np.allclose(q, [5.0, 0.0]) for p in pieces for q in p)  # the corner is kept


def test_robot_config_toml(tmp_path):
    good = tmp_path / "r.toml"
    good.write_text("[robot]\nmax_roll_deg = 25\nwheel_radius = 0.2\n")
    r = tv.load_robot_config(str(good))
    assert r.max_roll_deg == 25.0 and r.wheel_radius == 0.2 and r.wheelbase == 0.54
    bad = tmp_path / "bad.toml"
    bad.write_text("max_rol_deg = 25\n")
    with pytest.raises(ValueError, match="unknown robot key"):
        tv.load_robot_config(str(bad))
    worse = tmp_path / "worse.toml"
    worse.write_text("wheel_radius = -1\n")
    with pytest.raises(ValueError, match="wheel_radius = -1"):
        tv.load_robot_config(str(worse))
    assert main(["plan", "--robot-config", str(bad), "--out", str(tmp_path / "o")]) != 0


def test_cli_plan_with_robot(tmp_path, capsys):
    out = tmp_path / "plan"
    code = main(["plan", "--terrain", "synthetic:incline:10", "--resolution", "0.5", "--robot",
                 "--out", str(out)])
    assert code == 0
    assert (out / "evaluation.json").exists()


def test_cli_traversability_check_with_path_pieces(tmp_path, capsys):
    out = tmp_path / "check"
    code = main(["traversability-check", "--drives", "6", "--path-drives", "4", "--rounds", "1", "--no-paper",
                 "--terrains", "synthetic:hills", "--threads", "2", "--out", str(out)])
    assert code == 0
    md = (out / "check.md").read_text()
    assert "| path, all (" in md and "Chosen after each round: (" in md
    assert {d["kind"] for d in __import__("json").loads((out / "check.json").read_text())["drives"]} == {
        "random", "path"}
    assert main(["traversability-check", "--drives", "4", "--path-precision", "1.5", "--no-paper",
                 "--out", str(out)]) == 1
    assert "path_precision must be from 0 to 1, got 1.5" in capsys.readouterr().err
    assert main(["traversability-check", "--confidence", "2", "--out", str(out)]) != 0
    assert "expected 'none' or a number between 0 and 1 (exclusive), got '2'" in capsys.readouterr().err


def test_simulate_accepts_a_robot():
    t = rp.Terrain.synthetic("flat", size=(10.0, 10.0), resolution=0.25)
    path = np.array([[2.0, 2.0], [5.0, 2.0]])
    a = rp.simulate(t, path, robot=rp.Robot(), model="kinematic")
    b = rp.simulate(t, path, model="kinematic")
    assert a.outcome == b.outcome == "goal_reached"
    with pytest.raises(ValueError, match="robot must be a Robot or a dict"):
        rp.simulate(t, path, robot=3)


def test_traversability_metric_alone_and_by_name():
    t = rp.Terrain.synthetic("hills", size=(16.0, 16.0), resolution=0.25, seed=2)
    b = t.bounds
    start, goal = (b[0] + 2.0, b[2] + 2.0), (b[1] - 2.0, b[3] - 2.0)
    m = rp.Traversability(robot=rp.Robot(), weight=4.0)
    r = rp.dijkstra(t, start, goal, metric=m)
    d = rp.dijkstra(t, start, goal, metric=rp.Distance())
    assert r.found and r.metric == "traversability"
    # at least the planar length, and a detour from the distance path costs distance
    planar = np.sum(np.hypot(*np.diff(r.path[:, :2], axis=0).T))
    assert r.cost >= planar - 1e-9
    poses_r = [t.pose(p, 0.0) for p in r.path[::10, :2]]
    assert all(p.known[0] for p in poses_r)
    assert rp.dijkstra(t, start, goal, metric="traversability").cost == pytest.approx(r.cost)
    assert d.found
    with pytest.raises(ValueError, match="weight"):
        rp.Traversability(weight=-1.0)


def test_combined_with_a_traversability_term():
    t = rp.Terrain.synthetic("hills", size=(16.0, 16.0), resolution=0.25, seed=2)
    b = t.bounds
    start, goal = (b[0] + 2.0, b[2] + 2.0), (b[1] - 2.0, b[3] - 2.0)
    robot = rp.Robot(max_roll_deg=25.0)
    trav = rp.Traversability(robot=robot, weight=2.0)
    four = rp.Combined(weights=(0.1, 0.2, 0.3, 0.4), traversability=trav).for_terrain(t)
    assert four.weights == pytest.approx((0.1, 0.2, 0.3, 0.4))
    assert four.traversability is not None and four.traversability.weight == 2.0
    assert four.traversability.robot.max_roll_deg == 25.0
    three = rp.Combined(weights=(0.1 / 0.6, 0.2 / 0.6, 0.3 / 0.6)).for_terrain(t)
    # The first three terms keep the three-term metric's terrain scales.
    assert four.scales == pytest.approx(three.scales, rel=1e-12)
    r = rp.astar(t, start, goal, metric=four)
    assert r.found and r.metric == "combined"
    assert rp.dijkstra(t, start, goal, metric=four).cost == pytest.approx(r.cost, rel=1e-9)
    # Its cost, re-measured on the path's own vertices, is the weighted sum of the parts'.
    parts = rp.evaluate(r.path, t, step=None, metrics=[four, three, trav])
    c4, c3, ct = (parts.cost(k) for k in range(3))
    assert c4 == pytest.approx(r.cost, rel=1e-9)
    assert c4 == pytest.approx(0.6 * c3 + 0.4 * ct, rel=1e-9)
    # Weights: four with the term, three without; the default with the term is 1/4 each.
    assert rp.Combined(traversability=trav).weights == (0.25, 0.25, 0.25, 0.25)
    with pytest.raises(ValueError, match="four numbers"):
        rp.Combined(weights=(0.2, 0.3, 0.5), traversability=trav)
    with pytest.raises(ValueError, match="three numbers"):
        rp.Combined(weights=(0.1, 0.2, 0.3, 0.4))
    with pytest.raises(ValueError, match="weights"):
        rp.Combined(weights=(0.1, 0.2, 0.3, 0.5), traversability=trav)


def test_cli_traversability_metric_and_four_weights(tmp_path):
    import json

    for extra in (["--metric", "traversability"], ["--metric", "combined", "--weights", "0.4,0.2,0.2,0.2"]):
        out = tmp_path / extra[1]
        # (the default robot; a short query, as the metric places the robot along every edge)
        code = main(["plan", "--terrain", "synthetic:hills", "--resolution", "0.5", "--planner", "astar",
                     "--start=-6,-5", "--goal", "4,3", *extra, "--out", str(out)])
        assert code == 0
        ev = json.loads((out / "evaluation.json").read_text())
        costs = ev["evaluation"]["costs"]
        assert set(costs) == {"distance", "height", "slope", "combined", "energy", "traversability"}
        # The traversability metric costs at least the planar length.
        assert costs["traversability"] >= ev["evaluation"]["planar_length_m"] - 1e-9
        if extra[1] == "traversability":
            assert ev["planner"]["cost"] == pytest.approx(costs["traversability"], rel=0.05)
    assert main(["plan", "--terrain", "synthetic:hills", "--resolution", "0.5", "--metric", "combined",
                 "--weights", "0.4,0.2,0.2,0.1,0.1", "--out", str(tmp_path / "bad")]) == 2
