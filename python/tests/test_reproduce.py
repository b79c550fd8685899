"""``roughplan reproduce --quick`` end to end: the figures, Table 1's numbers, the report; the
driven columns with the kinematic simulation; and the paper's field when its data is present."""

import csv
import io
import json
import math
import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import roughplan
from roughplan import cli, reproduce
from roughplan.progress import StageProgress

PAPER_FIELD = Path(__file__).resolve().parents[3] / "shared" / "data" / "campinhoremaster3.pcd"
NUMBERS = ("distance_m", "height_m", "inclination_deg", "max_angle_deg", "energy_j", "planning_s", "planner_cost")


def read_table(out):
    with open(out / "table1.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0].keys()) == reproduce.TABLE_COLUMNS
    return {(r["planner"], r["metric"]): r for r in rows}


def num(row, col):
    return float(row[col])


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """reproduce --quick on the built-in synthetic terrain, through main() (with progress)."""
    out = tmp_path_factory.mktemp("quick")
    import contextlib

    err, std = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        code = cli.main(["reproduce", "--quick", "--no-simulate", "--out", str(out), "--html", str(out / "fig9.html")])
    assert code == 0, err.getvalue()
    return out, std.getvalue(), err.getvalue()


def test_quick_writes_every_output(quick):
    out, _, _ = quick
    import matplotlib.image as mpimg

    for name in ("fig7_time.png", "fig8_distance.png", "fig9_paths.png"):
        png = out / name
        assert png.stat().st_size > 30_000, name
        h, w = mpimg.imread(str(png)).shape[:2]
        assert w >= 1000 and h >= 400, name
    for name in ("table1.md", "table1.csv", "report.md", "results.json"):
        assert (out / name).stat().st_size > 500, name


def test_quick_writes_the_3d_view(quick):
    out, stdout, _ = quick
    html = (out / "fig9.html").read_text()
    assert "Plotly.newPlot" in html and len(html) > 1_000_000
    # every planned path of Table 1 (both planners, five metrics), with the start and the goal
    for planner in ("Dijkstra", "RRT*"):
        for metric in reproduce.TABLE_METRICS:
            assert f'"name":"{planner} {metric}"' in html, (planner, metric)
    assert '"name":"start"' in html and '"name":"goal"' in html
    assert "--html" in json.loads((out / "results.json").read_text())["config"]["command"]


def test_quick_table1_numbers(quick):
    out, _, _ = quick
    t = read_table(out)
    assert set(t) == {(p, m) for p in ("dijkstra", "thetastar", "rrtstar") for m in reproduce.TABLE_METRICS}
    for key, r in t.items():
        assert r["found"] == "True", key
        assert num(r, "step_m") == cli.DEFAULT_STEP
        for c in NUMBERS:
            v = num(r, c)
            assert math.isfinite(v) and v > 0, (key, c, v)
        # a path is at least as long in 3D as in plan, and no shorter than the straight line
        assert num(r, "planar_length_m") <= num(r, "distance_m")
        assert num(r, "planar_length_m") >= math.dist(roughplan.PAPER_START, roughplan.PAPER_GOAL) - 0.6
        assert num(r, "max_angle_deg") < 90
        # the planner's own cost is its path's cost in its metric on its own vertices
        assert num(r, "planner_cost") == pytest.approx(num(r, f"own_cost_{key[1]}"), rel=1e-6)
        assert r["driven_distance_m"] == ""  # no simulation
    for m in reproduce.TABLE_METRICS:
        r = t[("rrtstar", m)]
        assert int(r["rrt_runs"]) == 2 and int(r["rrt_found"]) == 2 and int(r["iterations"]) == 2000
        assert num(r, "rrt_cost_min") <= num(r, "planner_cost") <= num(r, "rrt_cost_max")


def test_quick_theta_star_row_is_shorter_than_dijkstras(quick):
    out, _, _ = quick
    t = read_table(out)
    # any-angle: shorter than the 8-connected grid path by the evaluator, in the distance metric
    assert num(t[("thetastar", "distance")], "distance_m") < num(t[("dijkstra", "distance")], "distance_m")
    report = (out / "report.md").read_text()
    assert "Lazy Theta*" in report


def test_quick_each_metrics_own_dijkstra_path_is_best_in_its_metric(quick):
    out, _, _ = quick
    t = read_table(out)
    dij = {m: t[("dijkstra", m)] for m in reproduce.PAPER_METRICS}
    # by the one evaluator at the fixed step: the length-weighted columns
    for metric, col in (("distance", "distance_m"), ("height", "height_m")):
        best = min(dij, key=lambda m: num(dij[m], col))
        assert best == metric, (col, {m: num(r, col) for m, r in dij.items()})
    # in the planners' own measure (each path on its own vertices): every metric, by grid optimality
    for metric in reproduce.PAPER_METRICS:
        col = f"own_cost_{metric}"
        values = {m: num(r, col) for m, r in dij.items()}
        assert values[metric] <= min(values.values()) * (1 + 1e-9), (col, values)


def test_quick_report_ties_it_together(quick):
    out, stdout, stderr = quick
    report = (out / "report.md").read_text()
    for needle in ("![Fig. 7](fig7_time.png)", "![Fig. 8](fig8_distance.png)", "![Fig. 9](fig9_paths.png)",
                   "## Table 1", "## Reading", "os.cpu_count()", f"| cores (os.cpu_count()) | {os.cpu_count()} |",
                   "roughplan reproduce --quick", "evaluator step", "subsampled"):
        assert needle in report, needle
    results = json.loads((out / "results.json").read_text())
    t = read_table(out)
    # the report's table shows the CSV's numbers
    assert f"{num(t[('dijkstra', 'distance')], 'distance_m'):.3f}" in report
    assert [e["iterations"] for e in results["rrt_sweep"]] == [250, 500, 1000, 2000]
    assert [e["resolution_m"] for e in results["dijkstra_sweep"]] == [0.2, 0.3, 0.5]
    assert all(len(e["runs"]) == 2 for e in results["rrt_sweep"])
    assert all(len(e["seconds"]) == 2 for e in results["dijkstra_sweep"])
    # the 0.3 m sweep entry is Table 1's Dijkstra distance path
    e03 = next(e for e in results["dijkstra_sweep"] if e["resolution_m"] == 0.3)
    assert e03["distance_m"] == pytest.approx(num(t[("dijkstra", "distance")], "distance_m"), rel=1e-12)
    assert results["machine"]["cpu_count"] == os.cpu_count()
    # progress on stderr (not a terminal here: one plain line per stage, no bar redrawn in
    # place), the summary on stdout
    assert "Table 1: RRT*" in stderr and "100%" in stderr and "\r" not in stderr
    stages = [ln for ln in stderr.splitlines() if ln.startswith("[")]
    assert 10 < len(stages) < 60 and stages[-1].split("]")[0].endswith("s")
    assert "done in" in stdout and "Table 1" in stdout and "report.md" in stdout


REAL_SIMULATE = roughplan.simulate


def kinematic_simulate(terrain, path, **kwargs):
    """``roughplan.simulate`` with the kinematic model: the real path follower, no physics (fast)."""
    return REAL_SIMULATE(terrain, path, model="kinematic", **kwargs)


def test_driven_columns_with_a_simulation(tmp_path, monkeypatch):
    monkeypatch.setattr(roughplan, "simulate", kinematic_simulate)
    cfg = reproduce.Config.make(out=str(tmp_path), quick=True, progress=False)
    cfg.iterations_sweep, cfg.resolutions, cfg.table_iterations = [500], [0.3], 1000
    results = reproduce.run(cfg)
    assert results["simulation"] is True
    t = read_table(tmp_path)
    for key, r in t.items():
        assert r["driven_outcome"] == "goal_reached", key
        assert 0 <= num(r, "driven_max_tilt") < 90
        assert 0 <= num(r, "driven_max_cross_track_m") < 0.5
        # following the path closely: nearly the same distance (the follower rounds corners)
        assert num(r, "driven_distance_m") == pytest.approx(num(r, "distance_m"), rel=0.08), key
        assert num(r, "driven_height_m") > 0 and num(r, "driven_inclination_deg") > 0
    # The driven columns are the evaluator's measures of the driven path resampled at the step.
    row = results["table1"][0]
    assert row["driven_distance_m"] > 0 and row["step_m"] == cfg.step
    md = (tmp_path / "table1.md").read_text()
    assert "driven: distance" in md
    # report.md states how many paths reached the goal, per planner, and under which limits
    n = len(t)
    assert (f"every path planned under no limits reaches the goal in the simulation: holds. {n} of {n} "
            "paths reached the goal: Dijkstra") in (tmp_path / "report.md").read_text()
    # Fig. 9 gains a column of driven panels: two rows of two instead of one row
    import matplotlib.image as mpimg

    h, w = mpimg.imread(str(tmp_path / "fig9_paths.png")).shape[:2]
    assert h > 0.65 * w


def test_progress_bar_lines_when_not_a_terminal():
    s = io.StringIO()
    bar = StageProgress(4, stream=s)
    assert not bar.interactive and bar.callback() is None
    bar.stage("first")
    bar.advance(2)
    bar.stage("second")
    bar.close()
    lines = s.getvalue().splitlines()
    assert len(lines) == 3
    assert lines[0].startswith("[   0/4   0%") and "first" in lines[0]
    assert "2/4" in lines[1] and "second" in lines[1]
    assert "4/4 100%" in lines[2] and "done" in lines[2]
    assert "\r" not in s.getvalue()


def test_median_run_and_resampling():
    runs = [SimpleNamespace(found=f, cost=c) for f, c in [(True, 3.0), (False, 0.0), (True, 1.0), (True, 2.0),
                                                          (True, 5.0)]]
    assert reproduce.median_run(runs).cost == 2.0
    assert reproduce.median_run([SimpleNamespace(found=False, cost=1.0)]) is None


def test_table1_row_columns_follow_the_csv_order():
    m = reproduce.Measures(30.0, 5.0, 1000.0, 30.0, 9000.0, None, 29.0, 300)
    row = reproduce.Table1Row("rrtstar", "distance", True, 0.1, planning_s=0.01, planner_cost=29.5, measures=m,
                              own_costs={"distance": 29.5}, rrt_seed=3,
                              paper=reproduce.PathMeasures(31.0, 6.0, 2000.0, 40.0))
    cols = row.columns()
    assert list(cols) == [c for c in reproduce.TABLE_COLUMNS if c in cols]
    assert cols["distance_m"] == 30.0 and cols["max_angle_deg"] == 30.0 and cols["samples"] == 300
    assert cols["own_cost_distance"] == 29.5 and cols["rrt_seed"] == 3
    assert cols["paper_distance_m"] == 31.0 and cols["paper_max_angle_deg"] == 40.0
    assert "driven_outcome" not in cols and "iterations" not in cols


@pytest.mark.skipif(not PAPER_FIELD.is_file(), reason=f"the paper's field is not at {PAPER_FIELD} (../shared/data)")
def test_quick_on_the_paper_field(tmp_path):
    code = cli.main(["reproduce", "--quick", "--terrain", str(PAPER_FIELD), "--start", "13.8,-4.1",
                     "--goal", "-15,1.25", "--no-simulate", "--out", str(tmp_path)])
    assert code == 0
    t = read_table(tmp_path)
    d = t[("dijkstra", "distance")]
    # the paper: 31.944 m on the 0.3 m grid
    assert num(d, "distance_m") == pytest.approx(31.944, abs=1.0)
    assert num(d, "paper_distance_m") == 31.944
    assert num(t[("rrtstar", "slope")], "paper_max_angle_deg") == 26.32
    dij = {m: t[("dijkstra", m)] for m in reproduce.PAPER_METRICS}
    for metric, col in (("distance", "distance_m"), ("height", "height_m")):
        assert min(dij, key=lambda m: num(dij[m], col)) == metric
    report = (tmp_path / "report.md").read_text()
    assert "paper: distance" in report and "Dijkstra distance at 0.3 m is about 32 m" in report


def test_quick_with_a_slope_limit_and_the_real_simulation(tmp_path, capsys):
    """--max-slope plans every path under the limit, and the real simulation fills the driven
    columns with a known outcome for each path."""
    out = tmp_path / "limited"
    assert cli.main(["reproduce", "--quick", "--max-slope", "30", "--runs", "2", "--out", str(out)]) == 0
    rows = read_table(out)
    assert len(rows) == len(reproduce.PLANNERS) * len(reproduce.TABLE_METRICS)
    outcomes = {"goal_reached", "tipped_over", "stuck", "timeout", "left_terrain"}
    for key, row in rows.items():
        # The limit is certified along every segment and the evaluator's maximum is exact (the
        # table rounds it to 2 decimals).
        assert num(row, "max_angle_deg") <= 30.0 + 0.005, key
        assert row["driven_outcome"] in outcomes, key
    reached = [k for k, r in rows.items() if r["driven_outcome"] == "goal_reached"]
    assert len(reached) >= len(rows) // 2, rows
    for k in reached:
        assert num(rows[k], "driven_distance_m") == pytest.approx(num(rows[k], "distance_m"), rel=0.25)
    report = (out / "report.md").read_text()
    assert "30 deg" in report
    assert (f"every path planned under a 30-degree slope limit reaches the goal in the simulation" in report
            and f"{len(reached)} of {len(rows)} paths reached the goal" in report)
