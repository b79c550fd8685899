"""The ``roughplan`` command line: ``plan`` end to end (files and their numbers), the console
script, ``--help`` and bad arguments."""

import csv
import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import roughplan
from roughplan import cli

START = roughplan.PAPER_START
GOAL = roughplan.PAPER_GOAL


def read_path_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0].keys()) == ["x", "y", "z", "heading_deg"]
    return np.array([[float(r[k]) for k in ("x", "y", "z", "heading_deg")] for r in rows])


def run_main(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def synthetic():
    return roughplan.Terrain.synthetic("motocross", resolution=0.3, seed=0)


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """One default plan (Dijkstra, distance) on the built-in terrain, written by main()."""
    out = tmp_path_factory.mktemp("plan")
    assert cli.main(["plan", "--out", str(out)]) == 0
    return out


def resampled_distance(xy, terrain, step):
    """The 3D length of a polyline cut into ceil(L / step) equal pieces per segment, with
    heights read from the terrain: the evaluator's distance, recomputed independently."""
    total = 0.0
    for a, b in zip(xy[:-1], xy[1:]):
        length = math.hypot(*(b - a))
        if length == 0:
            continue
        n = max(1, math.ceil(length / step - 1e-9))
        pts = a + np.outer(np.linspace(0, 1, n + 1), b - a)
        z = np.asarray(terrain.height(pts))
        total += float(np.sum(np.sqrt(np.sum(np.diff(pts, axis=0) ** 2, axis=1) + np.diff(z) ** 2)))
    return total


def test_plan_writes_every_file(planned):
    for name in ("path.csv", "path.json", "evaluation.json", "evaluation.md", "plan.png"):
        assert (planned / name).is_file(), name


def test_plan_path_runs_from_start_to_goal_on_the_terrain(planned, synthetic):
    p = read_path_csv(planned / "path.csv")
    assert len(p) > 10
    np.testing.assert_allclose(p[0, :2], START, atol=1e-12)
    np.testing.assert_allclose(p[-1, :2], GOAL, atol=1e-12)
    # z is the terrain's height at (x, y)
    np.testing.assert_allclose(p[:, 2], synthetic.height(p[:, :2]), atol=1e-9)
    # path.json holds the same columns
    j = json.loads((planned / "path.json").read_text())
    assert j["points"] == len(p)
    for i, k in enumerate(("x", "y", "z", "heading_deg")):
        np.testing.assert_allclose(j[k], p[:, i], rtol=0, atol=1e-12)
    assert j["planner"] == "Dijkstra" and j["metric"] == "distance"


def test_plan_heading_column_is_the_direction_of_travel(planned):
    p = read_path_csv(planned / "path.csv")
    d = np.diff(p[:, :2], axis=0)
    moving = np.hypot(d[:, 0], d[:, 1]) > 0
    expected = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    # angles compared on the circle
    diff = (p[:-1, 3][moving] - expected[moving] + 180.0) % 360.0 - 180.0
    np.testing.assert_allclose(diff, 0.0, atol=1e-9)
    assert p[-1, 3] == p[-2, 3]
    assert np.all((p[:, 3] > -180.0 - 1e-9) & (p[:, 3] <= 180.0 + 1e-9))


def test_plan_evaluation_matches_a_recomputation_from_the_csv(planned, synthetic):
    ev = json.loads((planned / "evaluation.json").read_text())
    p = read_path_csv(planned / "path.csv")
    e = ev["evaluation"]
    assert e["step_m"] == cli.DEFAULT_STEP
    # the evaluator's distance at its fixed step
    assert e["distance_m"] == pytest.approx(resampled_distance(p[:, :2], synthetic, e["step_m"]), rel=1e-9)
    # the planner's own (distance) cost: the 3D length through the CSV's own vertices
    own = float(np.sum(np.linalg.norm(np.diff(p[:, :3], axis=0), axis=1)))
    assert ev["planner"]["cost"] == pytest.approx(own, rel=1e-9)
    assert ev["planner"]["cost_on_own_vertices"] == pytest.approx(own, rel=1e-9)
    # a finer sampling only adds relief
    assert e["distance_m"] >= own - 1e-9
    assert e["planar_length_m"] <= e["distance_m"]
    assert set(e["costs"]) == {"distance", "height", "slope", "combined", "energy"}
    assert e["costs"]["distance"] == pytest.approx(e["distance_m"], rel=1e-12)
    for k in ("height_variation_m", "inclination_deg", "max_slope_deg", "energy_j"):
        assert math.isfinite(e[k]) and e[k] > 0
    md = (planned / "evaluation.md").read_text()
    assert f"{e['distance_m']:.3f}" in md and "0.1 m" in md


def test_plan_png_is_a_real_figure(planned):
    import matplotlib.image as mpimg

    png = planned / "plan.png"
    assert png.stat().st_size > 30_000
    img = mpimg.imread(str(png))
    h, w = img.shape[:2]
    assert w > 1000 and 400 < h < w


def test_plan_rrtstar_combined_with_weights_and_max_slope(tmp_path, capsys, synthetic):
    code, out, err = run_main(
        ["plan", "--planner", "rrtstar", "--metric", "combined", "--weights", "0.5,0.25,0.25",
         "--iterations", "1500", "--seed", "3", "--max-slope", "40", "--out", str(tmp_path)], capsys)
    assert code == 0, err
    ev = json.loads((tmp_path / "evaluation.json").read_text())
    assert ev["planner"]["name"] == "RRT*" and ev["planner"]["iterations"] == 1500 and ev["planner"]["seed"] == 3
    assert ev["weights"] == pytest.approx([0.5, 0.25, 0.25])
    p = read_path_csv(tmp_path / "path.csv")
    np.testing.assert_allclose(p[0, :2], START, atol=1e-12)
    assert math.hypot(*(p[-1, :2] - GOAL)) <= 0.5 + 1e-9  # within the goal radius
    assert ev["evaluation"]["max_slope_deg"] < 40.0 + 1.0
    # the planner's cost re-measured on its vertices with the same (terrain-scaled) metric
    assert ev["planner"]["cost_on_own_vertices"] == pytest.approx(ev["planner"]["cost"], rel=1e-6)
    assert "RRT*" in out


def test_plan_astar_equals_dijkstra_cost(tmp_path, capsys):
    costs = {}
    for planner in ("dijkstra", "astar"):
        out = tmp_path / planner
        code, _, err = run_main(["plan", "--planner", planner, "--metric", "slope", "--out", str(out)], capsys)
        assert code == 0, err
        costs[planner] = json.loads((out / "evaluation.json").read_text())["planner"]["cost"]
    assert costs["astar"] == pytest.approx(costs["dijkstra"], rel=1e-9)


def test_plan_thetastar_is_shorter_than_astar(tmp_path, capsys):
    evals = {}
    for planner in ("astar", "thetastar"):
        out = tmp_path / planner
        code, stdout, err = run_main(["plan", "--planner", planner, "--metric", "distance", "--out", str(out)], capsys)
        assert code == 0, err
        evals[planner] = json.loads((out / "evaluation.json").read_text())
    assert evals["thetastar"]["planner"]["name"] == "Lazy Theta*"
    assert evals["thetastar"]["planner"]["cost"] < evals["astar"]["planner"]["cost"]
    assert evals["thetastar"]["evaluation"]["distance_m"] < evals["astar"]["evaluation"]["distance_m"]


def test_console_script_plan_end_to_end(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "roughplan")
    cmd = [exe] if os.path.exists(exe) else ["roughplan"]
    r = subprocess.run(cmd + ["plan", "--metric", "height", "--start", "10,-8", "--goal", "-10,8",
                              "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    p = read_path_csv(tmp_path / "path.csv")
    np.testing.assert_allclose(p[0, :2], (10, -8), atol=1e-12)
    np.testing.assert_allclose(p[-1, :2], (-10, 8), atol=1e-12)
    assert "height metric" in r.stdout


def test_negative_coordinates_need_no_equals_sign(tmp_path, capsys):
    code, _, err = run_main(["plan", "--start", "-10,-8", "--goal", "-15,1.25", "--out", str(tmp_path)], capsys)
    assert code == 0, err
    ev = json.loads((tmp_path / "evaluation.json").read_text())
    assert ev["start"] == [-10.0, -8.0] and ev["goal"] == [-15.0, 1.25]


@pytest.mark.parametrize("sub", [None, "terrain", "plan", "reproduce"])
def test_help_is_complete_with_examples(sub, capsys):
    argv = ([sub] if sub else []) + ["--help"]
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    assert e.value.code == 0
    out = capsys.readouterr().out
    if sub is None:
        assert "plan" in out and "reproduce" in out and "terrain" in out
    else:
        assert "examples:" in out and f"roughplan {sub}" in out
    if sub == "plan":
        for opt in ("--terrain", "--resolution", "--start", "--goal", "--planner", "--metric", "--weights",
                    "--max-slope", "--iterations", "--seed", "--preprocess", "--out", "decimates by round(R/0.1)"):
            assert opt in out, opt
    if sub == "reproduce":
        for opt in ("--terrain", "--start", "--goal", "--runs", "--quick", "--threads", "--out",
                    "fig7_time.png", "table1.md"):
            assert opt in out, opt


BAD = [
    (["plan", "--metric", "speed"], "invalid choice: 'speed'"),
    (["plan", "--planner", "bfs"], "invalid choice: 'bfs'"),
    (["plan", "--metric", "combined", "--weights", "0.5,0.5,0.5"], "must sum to 1"),
    (["plan", "--metric", "combined", "--weights", "1,0,0"], "must all be > 0"),
    (["plan", "--metric", "combined", "--weights", "0.6,0.6,-0.2"], "must all be > 0"),
    (["plan", "--metric", "combined", "--weights", "a,b,c"], "three numbers"),
    (["plan", "--metric", "distance", "--weights", "0.2,0.3,0.5"], "only applies to --metric combined"),
    (["plan", "--iterations", "100"], "only applies to --planner rrtstar"),
    (["plan", "--start", "100,0"], "outside the terrain"),
    (["plan", "--goal", "0,-40"], "outside the terrain"),
    (["plan", "--start", "1;2"], "must be X,Y"),
    (["plan", "--start", "1,2,3"], "must be X,Y"),
    (["plan", "--goal", "nan,1"], "must be finite"),
    (["plan", "--terrain", "no/such/cloud.pcd"], "no such file"),
    (["plan", "--resolution", "-1"], "--resolution"),
    (["plan", "--max-slope", "95"], "--max-slope"),
    (["reproduce", "--terrain", "no/such/cloud.pcd"], "no such file"),
    (["reproduce", "--runs", "0"], "--runs"),
    (["reproduce", "--start", "100,0", "--goal", "0,0"], "outside the terrain"),
    (["terrain", "--terrain", "synthetic:volcano"], "volcano"),
    (["nonsense"], "invalid choice"),
]


@pytest.mark.parametrize("argv,message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_arguments_give_one_line_and_nonzero_exit(argv, message, tmp_path, capsys):
    code, out, err = run_main(argv + ["--out", str(tmp_path / "o")] if argv[0] != "nonsense" else argv, capsys)
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("roughplan: error: ")
    assert message in lines[0]
    assert "Traceback" not in err


def test_bad_arguments_through_the_console_script():
    exe = os.path.join(os.path.dirname(sys.executable), "roughplan")
    cmd = [exe] if os.path.exists(exe) else ["roughplan"]
    r = subprocess.run(cmd + ["plan", "--metric", "combined", "--weights", "0.5,0.5,0.5"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        "roughplan: error: --weights must sum to 1, got '0.5,0.5,0.5' (sum 1.5)"]
    assert r.stdout == ""


def test_file_options_map_the_resolution():
    assert cli.file_options(0.3) == {**roughplan.PAPER, "resolution": 0.1, "decimate": 3}
    assert cli.file_options(0.1)["decimate"] == 1
    assert cli.file_options(0.5)["decimate"] == 5
    assert cli.file_options(0.25) == {**roughplan.PAPER, "resolution": 0.25, "decimate": 1}
    assert cli.file_options(0.4, "none") == {"resolution": 0.4, "aggregation": "max"}


def test_headings_of_repeated_points_and_short_paths():
    h = cli.headings_deg(np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0]], dtype=float))
    np.testing.assert_allclose(h, [0, 0, 90, 90])
    assert cli.headings_deg(np.zeros((1, 3))).tolist() == [0.0]


def test_default_query_off_the_paper_field():
    t = roughplan.Terrain.synthetic("hills", size=(10.0, 6.0), resolution=0.25)
    s, g = cli.default_query(t)
    for p in (s, g):
        cli.check_point(t, p, "start")
    assert s[0] < g[0]


def test_resolution_auto_and_the_clean_preprocessing_from_the_command_line(tmp_path, capsys):
    rng = np.random.default_rng(4)
    xy = rng.uniform(0.0, 20.0, size=(4000, 2))  # 10 points/m^2
    f = tmp_path / "sparse.xyz"
    np.savetxt(f, np.column_stack([xy, 0.05 * xy[:, 0]]))
    code = cli.main(["terrain", "--terrain", str(f), "--resolution", "auto", "--preprocess", "clean",
                     "--out", str(tmp_path / "t")])
    out = capsys.readouterr().out
    assert code == 0
    # sqrt(ln 20 / 10) = 0.547 for the density itself; the measured one is within a few percent.
    assert re.search(r"resolution auto: 0\.5[4-8] m from a density of (9\.\d|10\.\d) points/m\^2", out), out
    for bad in ("fine", "-1", "0"):
        assert cli.main(["plan", "--resolution", bad]) == 2
        assert "expected 'auto' or a number of metres > 0" in capsys.readouterr().err
    args = cli.build_parser().parse_args(["reproduce", "--resolution", "auto", "--preprocess", "clean"])
    assert (args.resolution, args.preprocess) == ("auto", "clean")
    from roughplan import reproduce

    c = reproduce.Config.make(out=str(tmp_path / "r"), resolution=0.25, quick=True)
    assert 0.25 in c.resolutions and "--resolution 0.25" in c.command()
    c = reproduce.Config.make(out=str(tmp_path / "r"), resolution="auto")
    assert c.resolution == "auto" and "--resolution auto" in c.command()
