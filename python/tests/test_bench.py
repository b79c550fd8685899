"""Planner sweeps (roughplan.bench): spec parsing, job keys, results against direct planner
calls, OMPL's database schema and log format, resuming after SIGKILL and Ctrl-C, engine
equality (threads and a real 2-worker Dask LocalCluster), plots."""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Dict, Iterator, List, Tuple

import numpy as np
import pytest

import roughplan as rp
from roughplan import bench
from roughplan.cli import main

REPO = Path(__file__).resolve().parents[2]

SMALL = """
name = "small"
seeds = [0, 1]
metrics = ["distance", "energy"]

[limits]
max_slope = 30.0

[[terrains]]
name = "hills"
synthetic = "hills"
size = [12.0, 12.0]
resolution = 0.25
seed = 3

[queries]
pairs = [[[-4.5, -4.5], [4.5, 4.0]]]
random = 1
min_distance = 5.0
seed = 2

[[planners]]
type = "dijkstra"

[[planners]]
type = "astar"

[[planners]]
type = "theta_star"

[[planners]]
type = "rrt_star"
iterations = [300, 600]
informed = [false, true]
"""


def small_spec() -> bench.Spec:
    return bench.parse_spec(SMALL)


def comparable(records: List[Dict[str, Any]]) -> List[tuple]:
    """Everything of a record that the engine must not change (times are measured, not results)."""
    out = []
    for r in records:
        v = tuple((k, r[k]) for k in bench.RUN_COLUMNS if k not in ("time", "wall_time"))
        prog = tuple((it, c) for _, it, c in r["progress"])
        out.append((r["experiment"], r["planner"], v, r["path"].tobytes(), prog))
    return out


# --------------------------------------------------------------------------- spec and jobs


def test_the_jobs_are_the_cross_product_with_stable_distinct_keys():
    spec = small_spec()
    jobs = bench.expand(spec)
    # 1 terrain x 2 queries x (dijkstra + astar + theta_star + 4 rrt_star grid points) x 2 metrics
    # x 2 seeds
    assert len(jobs) == 1 * 2 * 7 * 2 * 2
    assert len({j.key for j in jobs}) == len(jobs)
    assert [j.key for j in bench.expand(small_spec())] == [j.key for j in jobs]
    configs = {j.config_name for j in jobs}
    assert "rrt_star_informed[energy] iterations=600" in configs
    assert "dijkstra[distance]" in configs
    # Changing one thing that decides a result changes the keys.
    for old, new in [("seed = 3", "seed = 4"), ("max_slope = 30.0", "max_slope = 31.0"),
                     ("[4.5, 4.0]", "[4.5, 4.25]"), ("seeds = [0, 1]", "seeds = [0, 5]")]:
        other = {j.key for j in bench.expand(bench.parse_spec(SMALL.replace(old, new)))}
        assert other != {j.key for j in jobs}, old


def test_resolution_lists_make_terrain_variants():
    spec = bench.parse_spec(SMALL.replace("resolution = 0.25", "resolution = [0.25, 0.5]"))
    assert [t.name for t in spec.terrains] == ["hills@0.25", "hills@0.5"]
    assert len(bench.expand(spec)) == 2 * 2 * 7 * 2 * 2


@pytest.mark.parametrize("old,new,message", [
    ('type = "astar"', 'type = "prm"', "unknown planner type 'prm'"),
    ('iterations = [300, 600]', 'iterations = [300, -1]', "iterations must be an integer >= 1"),
    ('max_slope = 30.0', 'max_slope = 95.0', "max_slope must be an angle in degrees in (0, 90), got 95.0"),
    ('metrics = ["distance", "energy"]', 'metrics = ["distance", "speed"]', "unknown metric 'speed'"),
    ('seeds = [0, 1]', 'seeds = [0, 0]', "seeds must not repeat"),
    ('min_distance = 5.0', 'min_distance = -1.0', "min_distance must be a number of metres >= 0"),
    ('resolution = 0.25', 'resolution = 0.0', "resolution must be a number > 0"),
    ('synthetic = "hills"', 'synthetic = "hills"\nfile = "x.pcd"', "exactly one of synthetic"),
    ('informed = [false, true]', 'informed = [false, true]\nspeed = 3', "unknown key(s) 'speed'"),
    ('[[planners]]\ntype = "dijkstra"', '[[planners]]\ntype = "dijkstra"\niterations = 5', "unknown key(s) 'iterations'"),
    ('name = "small"', 'name = "small"\nname2 = 1', "unknown key(s) 'name2'"),
    ('name = "small"', 'name = "my sweep"', "name must be a non-empty string without spaces"),
    ('name = "hills"', 'name = "a/b"', "name must be a non-empty string without spaces"),
    ('pairs = [[[-4.5, -4.5], [4.5, 4.0]]]', 'pairs = [[[-4.5, -4.5], [4.5]]]', "expected a point [x, y]"),
    ('max_slope = 30.0', 'max_slope = 30.0\nrobot = "yes"', "limits.robot must be true, false or a table"),
    ('max_slope = 30.0', 'max_slope = 30.0\nrobot = { wheels = 8 }', "limits.robot: unknown field(s) 'wheels'"),
    ('max_slope = 30.0', 'max_slope = 30.0\nrobot = { max_step = true }', "limits.robot.max_step must be a number"),
    ('max_slope = 30.0', 'max_slope = 30.0\nrobot = { max_roll_deg = -5.0 }', "invalid max_roll_deg = -5"),
])
def test_bad_specs_name_the_value_and_what_was_expected(old, new, message):
    assert old in SMALL
    with pytest.raises(bench.SpecError) as e:
        bench.parse_spec(SMALL.replace(old, new, 1))
    assert message in str(e.value)


def test_a_robot_in_the_limits_is_kept_by_every_planner_and_decides_the_keys():
    """``[limits] robot``: the jobs carry the whole robot (defaults filled in), their keys change
    with it (and not for a spec without one), every planner keeps its limits (each stored path's
    segments pass ``Limits.check``, an independent check), and the results are the direct
    calls' with the same limits."""
    tilt = "max_roll_deg = 15.0, max_pitch_up_deg = 15.0, max_pitch_down_deg = 15.0"
    text = SMALL.replace("max_slope = 30.0", f"max_slope = 30.0\nrobot = {{ {tilt} }}", 1)
    spec = bench.parse_spec(text)
    robot = rp.Robot(max_roll_deg=15.0, max_pitch_up_deg=15.0, max_pitch_down_deg=15.0)
    assert spec.robot == tuple(sorted(robot.to_dict().items()))
    jobs = bench.expand(spec)
    plain = {j.key for j in bench.expand(small_spec())}
    assert {j.key for j in jobs}.isdisjoint(plain)
    assert {j.key for j in bench.expand(bench.parse_spec(SMALL.replace("max_slope = 30.0",
                                                                       "max_slope = 30.0\nrobot = false")))} == plain
    default = bench.parse_spec(SMALL.replace("max_slope = 30.0", "max_slope = 30.0\nrobot = true", 1))
    assert default.robot == tuple(sorted(rp.Robot().to_dict().items()))
    assert {j.key for j in bench.expand(default)}.isdisjoint({j.key for j in jobs})
    # One query, distance only, the grid planners, Lazy Theta* and one RRT* point: a quick run.
    text = text.replace("random = 1", "random = 0").replace('metrics = ["distance", "energy"]', 'metrics = ["distance"]')
    text = text.replace("iterations = [300, 600]\ninformed = [false, true]", "iterations = 300")
    spec = bench.parse_spec(text)
    records = bench.run(spec, progress=False, threads=2)
    t = rp.Terrain.synthetic("hills", size=(12.0, 12.0), resolution=0.25, seed=3)
    lim = rp.Limits(max_slope=30.0, robot=robot)
    grid = {"dijkstra": rp.dijkstra, "astar": rp.astar, "theta_star": rp.theta_star}
    solved = set()
    for job, rec in zip(bench.expand(spec), records):
        assert job.robot == spec.robot and rec["job_key"] == job.key
        if job.planner.type == "rrt_star":
            r = rp.rrt_star(t, job.start, job.goal, limits=lim, iterations=300, seed=job.seed)
        else:
            r = grid[job.planner.type](t, job.start, job.goal, limits=lim)
        assert rec["solved"] == r.found
        np.testing.assert_array_equal(rec["path"], r.path)
        if r.found:
            solved.add(job.planner.type)
            xy = rec["path"][:, :2]
            for a, b in zip(xy[:-1], xy[1:]):
                assert lim.check(t, a, b) is None
    assert {"dijkstra", "astar", "theta_star"} <= solved
    # The robot binds here: the grid path under its limits costs more than under the slope limit alone.
    d = next(rec for job, rec in zip(bench.expand(spec), records) if job.planner.type == "dijkstra")
    assert d["cost"] > rp.dijkstra(t, d["path"][0, :2], d["path"][-1, :2], limits=rp.Limits(max_slope=30.0)).cost


def test_bad_toml_and_missing_file():
    with pytest.raises(bench.SpecError, match="not valid TOML"):
        bench.parse_spec("name = ")
    with pytest.raises(OSError, match="cannot read the spec"):
        bench.load_spec("/nonexistent/spec.toml")
    with pytest.raises(OSError, match="no such file"):
        bench.run(bench.parse_spec(SMALL.replace('synthetic = "hills"', 'file = "missing.pcd"')
                                   .replace("seed = 3\n", "").replace("size = [12.0, 12.0]\n", "")), progress=False)


def test_random_queries_are_seeded_far_apart_and_connected():
    t = rp.Terrain.synthetic("hills", size=(12.0, 12.0), resolution=0.25, seed=3)
    lim = rp.Limits(max_slope=30.0)
    a = bench.random_queries(t, 4, 5.0, seed=9, limits=lim)
    assert a == bench.random_queries(t, 4, 5.0, seed=9, limits=lim)
    assert a != bench.random_queries(t, 4, 5.0, seed=10, limits=lim)
    for s, g in a:
        assert math.hypot(g[0] - s[0], g[1] - s[1]) >= 5.0
        assert np.isfinite(t.height([s, g])).all()
        assert rp.dijkstra(t, s, g, limits=lim).found  # an independent check of "connected"


# --------------------------------------------------------------------------- results


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    records = bench.run(small_spec(), out, threads=2, progress=False, plots=True)
    return out, records


def test_results_equal_direct_planner_calls(small_run):
    """Each stored cost and path is what the planner gives when called directly on the terrain
    built directly from the same parameters (not through the bench's terrain data)."""
    _, records = small_run
    jobs = bench.expand(small_spec())
    assert len(records) == len(jobs)
    t = rp.Terrain.synthetic("hills", size=(12.0, 12.0), resolution=0.25, seed=3)
    lim = rp.Limits(max_slope=30.0)
    metrics = {"distance": rp.Distance(), "energy": rp.Energy()}
    checked = set()
    for job, rec in zip(jobs, records):
        assert rec["job_key"] == job.key and rec["experiment"] == job.experiment
        m = metrics[job.metric.name]
        p = dict(job.planner.params)
        if job.planner.type == "rrt_star":
            r = rp.rrt_star(t, job.start, job.goal, metric=m, limits=lim, iterations=p["iterations"],
                            seed=job.seed, informed=p["informed"])
            assert rec["iterations"] == p["iterations"]
            hist = r.cost_history
            every = max(1, p["iterations"] // bench.PROGRESS_SAMPLES)
            assert [c for _, _, c in rec["progress"]] == [
                float(c) if np.isfinite(c) else None for c in hist[every - 1::every]]
        else:
            grid = {"dijkstra": rp.dijkstra, "astar": rp.astar, "theta_star": rp.theta_star}[job.planner.type]
            r = grid(t, job.start, job.goal, metric=m, limits=lim)
        assert rec["solved"] == r.found
        np.testing.assert_array_equal(rec["path"], r.path)
        if r.found:
            assert rec["cost"] == r.cost
            ev = rp.evaluate(r.path, t, step=0.1, metrics=[m])
            assert rec["solution_length"] == ev.distance
            assert rec["energy_j"] == ev.energy_j
            assert rec["evaluated_cost"] == ev.costs[0][1]
            assert rec["solution_segments"] == len(r.path) - 1
            checked.add(job.planner.type)
    assert checked == {"dijkstra", "astar", "theta_star", "rrt_star"}
    # Dijkstra and A* agree on the optimal grid cost (an independent oracle of each other).
    by = {(rec["experiment"], rec["metric"], rec["seed"], rec["planner"].split("[")[0]): rec for rec in records}
    for (e, m, s, p), rec in by.items():
        if p == "dijkstra" and rec["solved"]:
            assert by[(e, m, s, "astar")]["cost"] == pytest.approx(rec["cost"], rel=1e-9)


def test_an_unreachable_goal_is_stored_as_unsolved(tmp_path):
    """A goal walled in by no-go zones: the grid planner proves it infeasible (status 9), RRT*
    runs out of iterations (status 4); no cost, no path, and OMPL's NULLs in the logs."""
    spec = bench.parse_spec("""
name = "walled"
[limits]
no_go = [[[6.5, 6.5], [9.5, 6.5], [9.5, 7.0], [6.5, 7.0]], [[6.5, 9.0], [9.5, 9.0], [9.5, 9.5], [6.5, 9.5]],
         [[6.5, 6.5], [7.0, 6.5], [7.0, 9.5], [6.5, 9.5]], [[9.0, 6.5], [9.5, 6.5], [9.5, 9.5], [9.0, 9.5]]]
[[terrains]]
synthetic = "flat"
size = [10.0, 10.0]
resolution = 0.5
[queries]
pairs = [[[1.0, 1.0], [8.0, 8.0]]]
[[planners]]
type = "dijkstra"
[[planners]]
type = "rrt_star"
iterations = 200
""")
    recs = bench.run(spec, tmp_path, progress=False)
    assert [(r["planner"], r["solved"], r["status"], r["cost"], len(r["path"])) for r in recs] == [
        ("dijkstra[distance]", False, 9, None, 0), ("rrt_star[distance] iterations=200", False, 4, None, 0)]
    assert all(c is None for _, _, c in recs[1]["progress"])
    log = read_ompl_log(next((tmp_path / "logs").glob("*.log")))
    cols = [bench.column(n) for n, _ in log["planners"][0]["properties"]]
    assert log["planners"][0]["runs"][0][cols.index("cost")] == ""


# --------------------------------------------------------------------------- OMPL's schema and logs

# The tables and columns as OMPL's ompl_benchmark_statistics.py creates them, with the
# declared types, and the run/progress columns it adds for OMPL's standard properties.
OMPL_TABLES = {
    "experiments": [("id", "INTEGER"), ("name", "VARCHAR(512)"), ("totaltime", "REAL"), ("timelimit", "REAL"),
                    ("memorylimit", "REAL"), ("runcount", "INTEGER"), ("version", "VARCHAR(128)"),
                    ("hostname", "VARCHAR(1024)"), ("cpuinfo", "TEXT"), ("date", "DATETIME"),
                    ("seed", "VARCHAR(24)"), ("setup", "TEXT")],
    "plannerConfigs": [("id", "INTEGER"), ("name", "VARCHAR(512)"), ("settings", "TEXT")],
    "enums": [("name", "VARCHAR(512)"), ("value", "INTEGER"), ("description", "TEXT")],
    "runs": [("id", "INTEGER"), ("experimentid", "INTEGER"), ("plannerid", "INTEGER")],
    "progress": [("runid", "INTEGER"), ("time", "REAL")],
}
OMPL_RUN_COLUMNS = [("time", "REAL"), ("status", "ENUM"), ("solved", "BOOLEAN"),
                    ("approximate_solution", "BOOLEAN"), ("solution_length", "REAL"),
                    ("solution_segments", "INTEGER"), ("graph_states", "INTEGER"), ("graph_motions", "INTEGER")]
OMPL_PROGRESS_COLUMNS = [("iterations", "INTEGER"), ("best_cost", "REAL")]


def test_the_database_has_ompls_schema(small_run):
    out, records = small_run
    conn = sqlite3.connect(out / "results.db")
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    assert set(OMPL_TABLES) <= tables
    for table, cols in OMPL_TABLES.items():
        info = [(r[1], r[2]) for r in conn.execute(f"PRAGMA table_info({table})")]
        assert info[: len(cols)] == cols, table
    runs = {(r[1], r[2]) for r in conn.execute("PRAGMA table_info(runs)")}
    assert set(OMPL_RUN_COLUMNS) <= runs
    progress = [(r[1], r[2], r[5]) for r in conn.execute("PRAGMA table_info(progress)")]
    assert {(n, t) for n, t, _ in progress} >= set(OMPL_PROGRESS_COLUMNS)
    assert [n for n, _, pk in sorted(progress, key=lambda x: x[2]) if pk] == ["runid", "time"]
    enums = conn.execute("SELECT value, description FROM enums WHERE name = 'status' ORDER BY value").fetchall()
    assert enums[6] == (6, "Exact solution") and enums[4] == (4, "Timeout") and len(enums) == 10
    # Planner Arena's queries: runs joined to their configurations and experiments.
    n = conn.execute("SELECT COUNT(*) FROM runs JOIN plannerConfigs ON plannerConfigs.id = runs.plannerid "
                     "JOIN experiments ON experiments.id = runs.experimentid").fetchone()[0]
    assert n == len(records)
    assert conn.execute("SELECT COUNT(*) FROM experiments").fetchone()[0] == 2
    assert conn.execute("SELECT DISTINCT runcount FROM experiments").fetchall() == [(2,)]
    solved = conn.execute("SELECT COUNT(*) FROM runs WHERE solved = 1 AND status = 6").fetchone()[0]
    assert solved == sum(r["solved"] for r in records) > 0
    rrt_runs = sum(1 for r in records if r["planner"].startswith("rrt_star"))
    assert conn.execute("SELECT COUNT(DISTINCT runid) FROM progress").fetchone()[0] == rrt_runs
    conn.close()


def read_ompl_log(path: Path) -> Dict[str, Any]:
    """A reader written from OMPL's documented log grammar (doc/markdown/benchmark.md), strict:
    every line must be what the grammar says comes next."""
    lines = path.read_text().split("\n")
    assert lines[-1] == ""
    it = iter(lines[:-1])

    def take(suffix: str = "", prefix: str = "") -> str:
        line = next(it)
        assert line.endswith(suffix) and line.startswith(prefix), (line, prefix, suffix)
        return line[len(prefix): len(line) - len(suffix)] if suffix else line[len(prefix):]

    def multiline() -> str:
        assert next(it) == "<<<|"
        body = []
        for line in it:
            if line == "|>>>":
                return "\n".join(body)
            body.append(line)
        raise AssertionError("unterminated <<<|")

    log: Dict[str, Any] = {}
    first = next(it)
    lib, word, version = first.split(" ")
    assert word == "version"
    log["version"] = f"{lib} {version}"
    log["experiment"] = take(prefix="Experiment ")
    nprops = int(take(" experiment properties"))
    log["properties"] = {}
    for _ in range(nprops):
        left, value = take().split(" = ")
        name, ptype = left.rsplit(" ", 1)
        log["properties"][name] = (ptype, value)
    log["host"] = take(prefix="Running on ")
    log["date"] = take(prefix="Starting at ")
    log["setup"] = multiline()
    log["cpuinfo"] = multiline()
    log["seed"] = int(take(" is the random seed"))
    log["timelimit"] = float(take(" seconds per run"))
    log["memorylimit"] = float(take(" MB per run"))
    log["runcount"] = int(take(" runs per planner"))
    log["totaltime"] = float(take(" seconds spent to collect the data"))
    nenums = int(take(" enum type"))
    log["enums"] = [take().split("|") for _ in range(nenums)]
    nplanners = int(take(" planners"))
    log["planners"] = []
    for _ in range(nplanners):
        p: Dict[str, Any] = {"name": take()}
        ncommon = int(take(" common properties"))
        p["common"] = [tuple(take().split(" = ")) for _ in range(ncommon)]
        nprops = int(take(" properties for each run"))
        p["properties"] = [tuple(take().rsplit(" ", 1)) for _ in range(nprops)]
        assert all(t in ("BOOLEAN", "INTEGER", "REAL", "ENUM", "TEXT") for _, t in p["properties"])
        nruns = int(take(" runs"))
        p["runs"] = []
        for _ in range(nruns):
            line = take()
            assert line.endswith("; ")
            values = line.split("; ")[:-1]
            assert len(values) == nprops
            p["runs"].append(values)
        line = take()
        p["progress"] = None
        if line != ".":
            assert line.endswith(" progress properties for each run")
            nprog = int(line.split()[0])
            names = [tuple(take().rsplit(" ", 1)) for _ in range(nprog)]
            assert int(take(" runs")) == nruns
            series = []
            for _ in range(nruns):
                samples = take().split(";")
                assert samples[-1] == ""
                rows = []
                for s in samples[:-1]:
                    parts = s.split(",")
                    assert parts[-1] == "" and len(parts) == nprog + 1
                    rows.append(parts[:-1])
                series.append(rows)
            p["progress"] = (names, series)
            assert take() == "."
        log["planners"].append(p)
    assert next(it, None) is None
    return log


def _num(text: str) -> Any:
    if text in ("", "nan", "inf"):
        return None
    return float(text)


def test_ompl_logs_follow_the_documented_format_and_hold_the_database(small_run):
    out, records = small_run
    logs = sorted((out / "logs").glob("*.log"))
    assert len(logs) == 2
    conn = sqlite3.connect(out / "results.db")
    seen = 0
    for path in logs:
        log = read_ompl_log(path)
        assert log["version"].startswith("roughplan ")
        exp = conn.execute("SELECT id, runcount, seed FROM experiments WHERE name = ?",
                           (log["experiment"],)).fetchone()
        assert exp is not None and log["runcount"] == exp[1]
        assert log["enums"][0][0] == "status" and log["enums"][0][7] == "Exact solution"
        assert log["properties"]["start_x"][0] == "REAL"
        for p in log["planners"]:
            cols = [bench.column(n) for n, _ in p["properties"]]
            assert cols == list(bench.RUN_COLUMNS)
            rows = conn.execute(
                f"SELECT {', '.join(cols)} FROM runs JOIN plannerConfigs ON plannerConfigs.id = runs.plannerid "
                "WHERE runs.experimentid = ? AND plannerConfigs.name = ? ORDER BY runs.id",
                (exp[0], p["name"])).fetchall()
            assert len(rows) == len(p["runs"]) > 0
            for row, values in zip(rows, p["runs"]):
                for (name, ptype), db_value, text in zip(p["properties"], row, values):
                    if ptype in ("TEXT",):
                        assert text == (db_value or "")
                    elif db_value is None:
                        assert _num(text) is None
                    else:
                        assert _num(text) == float(db_value), name
                seen += 1
            if p["name"].startswith("rrt_star"):
                names, series = p["progress"]
                assert [n for n, _ in names] == ["time", "iterations", "best cost"]
                for row, s in zip(rows, series):
                    key = row[cols.index("job_key")]
                    rec = next(r for r in records if r["job_key"] == key)
                    assert [(_num(a), int(b), _num(c)) for a, b, c in s] == [
                        (t, i, c) for t, i, c in rec["progress"]]
            else:
                assert p["progress"] is None
    assert seen == len(records)
    conn.close()


# --------------------------------------------------------------------------- plots


def test_plot_data_matches_the_records_and_plots_are_pngs(small_run):
    out, records = small_run
    data = bench.plot_data(out / "results.db")
    assert set(data) == {r["experiment"] for r in records}
    for exp, e in data.items():
        mine = [r for r in records if r["experiment"] == exp]
        for p in {r["planner"] for r in mine}:
            runs = [r for r in mine if r["planner"] == p]
            assert sorted(e["time"][p]) == sorted(r["time"] for r in runs)
            assert sorted(e["cost"][p]) == sorted(r["cost"] for r in runs if r["solved"])
            assert e["success"][p] == sum(r["solved"] for r in runs) / len(runs)
            if p.startswith("rrt_star"):
                its, med = e["convergence"][p]
                last = [r["progress"][-1][2] for r in runs if r["progress"][-1][2] is not None]
                assert its[-1] == runs[0]["iterations"]
                assert med[-1] == pytest.approx(float(np.median(last)))
                assert np.all(np.diff(med[np.isfinite(med)]) <= 1e-12) or len(runs) > 1
    pngs = sorted((out / "plots").glob("*.png"))
    assert len(pngs) == len(data)
    for p in pngs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000


def test_plotting_leaves_the_users_matplotlib_backend_alone(small_run, tmp_path):
    out, _ = small_run
    code = ("import sys, matplotlib; matplotlib.use('svg'); from roughplan import bench; "
            f"files = bench.plot({str(out / 'results.db')!r}, {str(tmp_path)!r}); "
            "print(len(files), matplotlib.get_backend(), 'matplotlib.pyplot' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.split() == ["2", "svg", "False"]


# --------------------------------------------------------------------------- resuming


def test_a_rerun_skips_stored_jobs_and_runs_only_missing_ones(tmp_path):
    spec = small_spec()
    first = bench.run(spec, tmp_path, progress=False)
    conn = sqlite3.connect(tmp_path / "results.db")
    ids = conn.execute("SELECT id, job_key FROM runs ORDER BY id").fetchall()
    again = bench.run(spec, tmp_path, progress=False)
    assert conn.execute("SELECT id, job_key FROM runs ORDER BY id").fetchall() == ids
    assert comparable(again) == comparable(first)
    # Times come from the database, not from new runs.
    assert [r["time"] for r in again] == [r["time"] for r in first]
    # Delete three runs: only those three are run again.
    gone = [k for _, k in ids[5:8]]
    conn.execute("PRAGMA foreign_keys = ON")  # their paths and progress go with them
    conn.executemany("DELETE FROM runs WHERE job_key = ?", [(k,) for k in gone])
    conn.commit()
    third = bench.run(spec, tmp_path, progress=False)
    after = conn.execute("SELECT id, job_key FROM runs ORDER BY id").fetchall()
    assert len(after) == len(ids)
    assert sorted(k for _, k in after[-3:]) == sorted(gone)  # new rows for exactly the deleted jobs
    assert after[:-3] == [row for row in ids if row[1] not in gone]
    assert comparable(third) == comparable(first)
    conn.close()


KILL_SPEC = """
name = "kill"
runs = 24
metrics = ["distance"]
[[terrains]]
name = "hills"
synthetic = "hills"
size = [16.0, 16.0]
resolution = 0.25
seed = 5
[queries]
pairs = [[[-6.0, -6.0], [6.0, 6.0]]]
[[planners]]
type = "rrt_star"
iterations = 10000
[[planners]]
type = "dijkstra"
"""


def _bench_cmd(spec: Path, out: Path, *extra: str) -> List[str]:
    return [sys.executable, "-m", "roughplan.cli", "bench", str(spec), "--out", str(out), "--no-plots", *extra]


def _stored(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return int(conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
        finally:
            conn.close()
    except sqlite3.OperationalError:
        return 0


def _wait_for_runs(proc: subprocess.Popen, db: Path, n: int, timeout: float = 120.0) -> int:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        got = _stored(db)
        if got >= n:
            return got
        assert proc.poll() is None, "the run ended before it could be interrupted"
        time.sleep(0.02)
    raise AssertionError(f"fewer than {n} runs stored after {timeout} s")


def test_sigkill_at_any_moment_then_rerun_loses_and_duplicates_nothing(tmp_path):
    spec = tmp_path / "kill.toml"
    spec.write_text(KILL_SPEC)
    jobs = bench.expand(bench.load_spec(spec))
    out = tmp_path / "out"
    db = out / "results.db"
    killed_at = []
    # Kill twice, at different points, while RRT* jobs are still to run (the 24 Dijkstra jobs
    # take a millisecond each: killing among them could land after the run has finished).
    for target in (3, 12):
        proc = subprocess.Popen(_bench_cmd(spec, out, "--quiet", "--threads", "2"), cwd=tmp_path)
        _wait_for_runs(proc, db, target)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        killed_at.append(_stored(db))
    assert killed_at[0] < len(jobs) and killed_at[-1] < len(jobs)
    conn = sqlite3.connect(db)
    assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    before = conn.execute("SELECT job_key, time FROM runs").fetchall()
    conn.close()
    r = subprocess.run(_bench_cmd(spec, out, "--quiet"), cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    conn = sqlite3.connect(db)
    keys = [k for (k,) in conn.execute("SELECT job_key FROM runs")]
    assert sorted(keys) == sorted(j.key for j in jobs)  # every job once: none lost, none twice
    # What was stored before the kills is kept as it was (not run again).
    assert set(before) <= set(conn.execute("SELECT job_key, time FROM runs").fetchall())
    # Every run has its path and (RRT*) its progress: no half-written job.
    assert conn.execute("SELECT COUNT(*) FROM runs LEFT JOIN paths ON paths.runid = runs.id "
                        "WHERE paths.runid IS NULL").fetchone()[0] == 0
    conn.close()
    # And the results equal an uninterrupted run's.
    clean = bench.run(bench.load_spec(spec), tmp_path / "clean", progress=False)
    assert comparable(bench.load_records(db, [j.key for j in jobs])) == comparable(clean)


def test_ctrl_c_stops_after_storing_finished_jobs(tmp_path):
    spec = tmp_path / "kill.toml"
    spec.write_text(KILL_SPEC)
    jobs = bench.expand(bench.load_spec(spec))
    out = tmp_path / "out"
    db = out / "results.db"
    proc = subprocess.Popen(_bench_cmd(spec, out, "--threads", "2"), cwd=tmp_path, stderr=subprocess.PIPE,
                            text=True)
    _wait_for_runs(proc, db, 4)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "resume" in err
    n = _stored(db)
    assert 4 <= n < len(jobs)
    # The logs were written for what finished.
    assert list((out / "logs").glob("*.log"))
    r = subprocess.run(_bench_cmd(spec, out, "--quiet"), cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    conn = sqlite3.connect(db)
    assert sorted(k for (k,) in conn.execute("SELECT job_key FROM runs")) == sorted(j.key for j in jobs)
    conn.close()


# --------------------------------------------------------------------------- engines


def test_results_are_identical_across_thread_counts():
    spec = small_spec()
    one = bench.run(spec, threads=1, progress=False)
    two = bench.run(spec, threads=2, progress=False)
    assert comparable(one) == comparable(two)


def test_dask_chunks_take_about_a_second_shrink_as_the_sweep_ends_and_never_mix_terrains():
    two_terrains = SMALL.replace("[queries]", """[[terrains]]
name = "hills2"
synthetic = "hills"
size = [12.0, 12.0]
resolution = 0.5
seed = 4

[queries]""")
    jobs = bench.expand(bench.parse_spec(two_terrains))
    assert len({j.terrain.key for j in jobs}) == 2
    def cut(workers, chunk, job_seconds):
        chunker = bench._Chunker(jobs, workers, chunk)
        chunks = []
        while (c := chunker.next()) is not None:
            chunks.append(c)
            for _ in c:
                chunker.finished(job_seconds)
        return chunks

    for workers in (1, 2, 5):
        for job_seconds in (0.001, 0.02, 0.3, 5.0):
            chunks = cut(workers, None, job_seconds)
            # Every job once, in submission order; each chunk of one terrain.
            assert [j.key for c in chunks for j in c] == [j.key for j in jobs]
            assert all(len({j.terrain.key for j in c}) == 1 for c in chunks)
            sizes = [len(c) for c in chunks]
            # One job until a job's time is known; then about CHUNK_SECONDS of jobs, and at
            # most half the fair share of what remains (guided), but never fewer than take
            # TAIL_SECONDS, except where a terrain's jobs run out.
            assert sizes[0] == 1 and min(sizes) >= 1
            by_time = max(1, int(bench.CHUNK_SECONDS / job_seconds))
            floor = max(1, int(bench.TAIL_SECONDS / job_seconds))
            remaining = len(jobs) - 1
            left = {k: sum(j.terrain.key == k for j in jobs) for k in {j.terrain.key for j in jobs}}
            left[chunks[0][0].terrain.key] -= 1
            for c in chunks[1:]:
                n, k = len(c), c[0].terrain.key
                assert n <= max(floor, min(by_time, remaining // (2 * workers)))
                # The smallest chunk (give or take the rounding of a mean), or a terrain's last jobs.
                assert n >= floor - 1 or n == left[k]
                remaining -= n
                left[k] -= n
            if job_seconds >= bench.TAIL_SECONDS:
                assert sizes[-1] == 1  # the sweep ends on single jobs
            if job_seconds >= bench.CHUNK_SECONDS:
                assert max(sizes) == 1  # long jobs go one per task: each stored as it finishes
            elif workers == 1 and job_seconds <= 0.02:
                assert max(sizes) > 1  # short ones share a task's cost
            if job_seconds <= bench.TAIL_SECONDS / 4:
                # Short jobs do not end the sweep one per task.
                assert sum(n < floor - 1 for n in sizes[1:]) <= len(left)
    # A fixed size is kept (except where a terrain's jobs run out).
    fixed = cut(2, 3, 0.01)
    for key in {j.terrain.key for j in jobs}:
        sizes = [len(c) for c in fixed if c[0].terrain.key == key]
        n = sum(j.terrain.key == key for j in jobs)
        assert sizes == [3] * (n // 3) + ([n % 3] if n % 3 else [])


def test_dask_chunks_are_sized_by_the_jobs_cpu_time():
    # A loaded machine stretches a job's wall time, not the CPU it needs, nor the CPU a Dask
    # task costs: chunks sized by wall time would shrink under load into more tasks.
    spec = small_spec()
    jobs = bench.expand(spec)
    data = bench.terrain_data(spec.terrains[0])
    rrt = next(j for j in jobs if j.planner.type == "rrt_star")
    r = bench.run_job(rrt, data)
    assert 0.0 < r["cpu_time"] <= r["values"]["wall_time"] + 1e-3
    assert "cpu_time" not in bench.RUN_COLUMNS  # not stored: the database keeps OMPL's columns
    assert bench._job_seconds({"cpu_time": 0.02, "values": {"wall_time": 0.5}}) == 0.02
    # A worker of a roughplan without the field reports its wall time only.
    assert bench._job_seconds({"values": {"wall_time": 0.5}}) == 0.5
    busy = bench._Chunker(jobs, 2, None)
    busy.finished(bench._job_seconds({"cpu_time": 0.01, "values": {"wall_time": 0.2}}))
    assert busy.size() == min(int(bench.CHUNK_SECONDS / 0.01), len(jobs) // 4)


@contextlib.contextmanager
def _dask_cluster(n_workers: int) -> Iterator[Tuple[Any, Any]]:
    """A Dask LocalCluster of ``n_workers`` single-thread worker processes and a client of it."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        yield cluster, client


def test_results_are_identical_on_a_two_worker_dask_cluster(tmp_path):
    pytest.importorskip("distributed", reason="the Dask engine needs the dask extra (pip install '.[dask]')")

    spec = small_spec()
    local = bench.run(spec, threads=2, progress=False)
    with _dask_cluster(2) as (cluster, client):
        on_dask = bench.run(spec, tmp_path / "dask", dask=client, progress=False)
        # Both workers did jobs, and each built each terrain once from the scattered heights.
        built = client.run(lambda: sorted(bench._TERRAIN_CACHE))
        assert len(built) == 2
        assert all(v == sorted({t.key for t in spec.terrains}) for v in built.values())
        # One job per task gives the same results as the default chunks.
        one_per_task = bench.run(spec, dask=client, chunk=1, progress=False)
        # A running cluster reached by its scheduler's address.
        via_address = bench.run(spec, dask=cluster.scheduler_address, progress=False)
    assert comparable(on_dask) == comparable(local)
    assert comparable(via_address) == comparable(local)
    assert comparable(one_per_task) == comparable(local)
    # "local:N" starts (and closes) its own cluster; an address reaches a running one.
    via_local = bench.run(spec, tmp_path / "local2", dask="local:2", progress=False)
    assert comparable(via_local) == comparable(local)
    with pytest.raises(bench.SpecError, match="needs N >= 1"):
        bench.run(spec, dask="local:0", progress=False)
    with pytest.raises(bench.SpecError, match="scheduler address"):
        bench.run(spec, dask="somewhere", progress=False)


def test_the_local_cluster_is_set_up_for_planner_jobs(monkeypatch):
    # What dask="local:N" starts: single-thread workers without Dask's profiler or its
    # MALLOC_TRIM_THRESHOLD_, with Dask's other worker variables kept; no active memory
    # manager, no dashboard.
    pytest.importorskip("distributed", reason="the Dask engine needs the dask extra (pip install '.[dask]')")
    import dask.config
    from distributed import Client

    def settings() -> tuple:
        return (os.environ.get("MALLOC_TRIM_THRESHOLD_"), os.environ.get("OMP_NUM_THREADS"),
                dask.config.get("distributed.worker.profile.enabled"))

    # A nanny of Dask's own settings leaves MALLOC_TRIM_THRESHOLD_ in this process's
    # environment, where later workers would inherit it.
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_",
                       str(dask.config.get("distributed.nanny.pre-spawn-environ")["MALLOC_TRIM_THRESHOLD_"]))
    with bench.local_cluster(2) as cluster, Client(cluster) as client:
        info = client.scheduler_info()["workers"]
        assert len(info) == 2 and all(w["nthreads"] == 1 for w in info.values())
        assert set(client.run(settings).values()) == {(None, "1", False)}
        # No active memory manager (it would drop the replicas of the broadcast terrains) and
        # no dashboard.
        assert client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.extensions["amm"].running) is False
        assert cluster.scheduler_spec["options"]["dashboard"] is False
        spec = bench.parse_spec(SMALL.replace("seeds = [0, 1]", "seeds = [0]"))
        assert comparable(bench.run(spec, dask=client, progress=False)) == comparable(
            bench.run(spec, threads=1, progress=False))
    # The configuration and the environment of this process are left as they were.
    assert dask.config.get("distributed.worker.profile.enabled") is True
    assert os.environ["MALLOC_TRIM_THRESHOLD_"] == "65536"


def test_the_dask_engine_waits_on_its_own_client_not_the_default_one():
    # The engines benchmark keeps two clients; distributed's as_completed (used before) tracked
    # the first client's futures on the default client's event loop (the newest client's),
    # and that cross-thread gather now and then lost a chunk: the run waited forever. With the
    # default client's event loop held up, such a run cannot finish; the engine must.
    pytest.importorskip("distributed", reason="the Dask engine needs the dask extra (pip install '.[dask]')")
    import threading

    from distributed import Client, LocalCluster

    spec = bench.parse_spec(SMALL.replace("seeds = [0, 1]", "seeds = [0]"))
    local = bench.run(spec, threads=1, progress=False)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster) as mine:
        other = Client(cluster.scheduler_address)  # the newest client: the default one
        hold = threading.Event()
        out: Dict[str, Any] = {}
        try:
            other.loop.add_callback(hold.wait, 120)  # blocks the other client's event loop
            worker = threading.Thread(target=lambda: out.setdefault("records", bench.run(spec, dask=mine,
                                                                                           progress=False)))
            worker.start()
            worker.join(90)
            finished = not worker.is_alive()
        finally:
            hold.set()
            worker.join(120)
            other.close()
    assert finished, "the Dask engine waited on another client's event loop"
    assert comparable(out["records"]) == comparable(local)


def _stored_once(db: Path, spec: bench.Spec) -> None:
    with sqlite3.connect(db) as conn:
        keys = [k for (k,) in conn.execute("SELECT job_key FROM runs")]
    assert sorted(keys) == sorted(j.key for j in bench.expand(spec))  # every job once: none lost, none twice


def _on_store(monkeypatch: Any, n: int, action: Any) -> List[str]:
    """Calls ``action()`` once, in the engine's thread, right after the n-th job is stored."""
    add = bench.Store.add
    stored: List[str] = []

    def add_then_act(self: Any, job: Any, result: Any, runcount: int) -> bool:
        out = add(self, job, result, runcount)
        stored.append(job.key)
        if len(stored) == n:
            action()
        return out

    monkeypatch.setattr(bench.Store, "add", add_then_act)
    return stored


def test_the_dask_engine_runs_the_chunks_of_a_killed_worker_elsewhere(tmp_path, monkeypatch, caplog):
    # A worker killed mid-run (SIGKILL: its connections close) takes its chunks in flight with
    # it; they run on the other worker, and every job is stored exactly once with the results
    # of the in-process engine.
    pytest.importorskip("distributed", reason="the Dask engine needs the dask extra (pip install '.[dask]')")
    import logging


    spec = small_spec()
    local = bench.run(spec, threads=2, progress=False)
    with _dask_cluster(2) as (cluster, client):
        pids = client.run(os.getpid)
        victim = sorted(pids)[0]
        _on_store(monkeypatch, 3, lambda: os.kill(pids[victim], signal.SIGKILL))
        with caplog.at_level(logging.WARNING, logger="roughplan.bench"):
            on_dask = bench.run(spec, tmp_path / "dask", dask=client, chunk=1, progress=False)
    assert any(f"worker {victim} is lost" in r.getMessage() for r in caplog.records)
    assert comparable(on_dask) == comparable(local)
    _stored_once(tmp_path / "dask" / "results.db", spec)


def test_the_dask_engine_makes_a_new_actor_when_a_worker_loses_its_own(tmp_path, monkeypatch, caplog):
    # A worker that still runs but no longer has the run's actor (a restart at the same
    # address, say) fails the calls to it: it gets a new actor and the chunks run again.
    pytest.importorskip("distributed", reason="the Dask engine needs the dask extra (pip install '.[dask]')")
    import logging


    spec = small_spec()
    local = bench.run(spec, threads=2, progress=False)
    with _dask_cluster(2) as (cluster, client):
        victim = sorted(client.scheduler_info()["workers"])[0]

        def forget(dask_worker: Any) -> int:
            n = len(dask_worker.state.actors)
            dask_worker.state.actors.clear()
            return n

        forgot: List[int] = []
        _on_store(monkeypatch, 3, lambda: forgot.append(client.run(forget, workers=[victim])[victim]))
        with caplog.at_level(logging.WARNING, logger="roughplan.bench"):
            on_dask = bench.run(spec, tmp_path / "dask", dask=client, chunk=1, progress=False)
        # Both workers ran jobs after that: the victim through its new actor.
        assert forgot == [1]
    lost = [r.getMessage() for r in caplog.records if f"worker {victim} is lost" in r.getMessage()]
    assert lost and "KeyError" in lost[0]
    assert comparable(on_dask) == comparable(local)
    _stored_once(tmp_path / "dask" / "results.db", spec)


def test_the_dask_engine_goes_through_the_scheduler_to_workers_it_cannot_reach(tmp_path, monkeypatch, caplog):
    # Calls go straight to the workers; a worker this process cannot reach (a firewall, a
    # private network) but the scheduler can is called through the scheduler instead.
    pytest.importorskip("distributed", reason="the Dask engine needs the dask extra (pip install '.[dask]')")
    import logging


    spec = small_spec()
    local = bench.run(spec, threads=2, progress=False)
    with _dask_cluster(2) as (cluster, client):
        workers = set(client.scheduler_info()["workers"])
        pool = client.rpc
        refused: List[str] = []

        class Unreachable:
            """This client's connection pool, except that it cannot call the workers' actors."""

            def __call__(self, address: str, **kwargs: Any) -> Any:
                rpc = pool(address, **kwargs)
                if address not in workers:
                    return rpc

                class Call:
                    def __getattr__(self, op: str) -> Any:
                        if op != "actor_execute":
                            return getattr(rpc, op)

                        async def refuse(**msg: Any) -> Any:
                            refused.append(address)
                            raise OSError(f"no route to {address}")
                        return refuse
                return Call()

            def __getattr__(self, name: str) -> Any:
                return getattr(pool, name)

        monkeypatch.setattr(client, "rpc", Unreachable())
        with caplog.at_level(logging.WARNING, logger="roughplan.bench"):
            on_dask = bench.run(spec, tmp_path / "dask", dask=client, chunk=1, progress=False)
        monkeypatch.undo()
        # A client told not to go to the workers goes through the scheduler from the start.
        client.direct_to_workers = False
        via_scheduler = bench.run(spec, dask=client, progress=False)
    # Each worker refused the calls that were in flight when the first one failed, no more.
    assert set(refused) == workers and all(refused.count(w) <= 2 for w in workers)
    assert sum("directly" in r.getMessage() for r in caplog.records) == 2
    assert not any("is lost" in r.getMessage() for r in caplog.records)
    assert comparable(on_dask) == comparable(local)
    assert comparable(via_scheduler) == comparable(local)
    _stored_once(tmp_path / "dask" / "results.db", spec)


def test_the_dask_engine_raises_a_jobs_error_and_stops_without_workers(tmp_path, monkeypatch):
    pytest.importorskip("distributed", reason="the Dask engine needs the dask extra (pip install '.[dask]')")

    spec = small_spec()
    jobs = bench.expand(spec)
    bad = jobs[5].key

    def plant(key: str) -> None:
        import roughplan.bench as b

        run_job = b.__dict__.setdefault("_run_job_unplanted", b.run_job)

        def failing(job: Any, data: Any) -> Any:
            if job.key == key:
                raise ValueError(f"planted failure in job {key}")
            return run_job(job, data)

        b.run_job = failing  # type: ignore[assignment]

    with _dask_cluster(1) as (cluster, client):
        client.run(plant, bad)
        # An error inside a job is raised, as the in-process engine raises it; the jobs of the
        # chunks that came back before it are kept.
        with pytest.raises(ValueError, match=f"planted failure in job {bad}"):
            bench.run(spec, tmp_path / "err", dask=client, chunk=1, progress=False)
        assert 1 <= _stored(tmp_path / "err" / "results.db") < len(jobs)
        # A cluster left without workers mid-run ends the run with an error, not a wait.
        monkeypatch.setattr(bench, "_DASK_WATCH_SECONDS", 0.2)
        monkeypatch.setattr(bench, "_DASK_NO_WORKER_SECONDS", 1.0)
        client.run(plant, "none")
        _on_store(monkeypatch, 2, lambda: cluster.scale(0))
        t0 = time.monotonic()
        with pytest.raises(RuntimeError, match="no worker"):
            bench.run(spec, tmp_path / "gone", dask=client, chunk=1, progress=False)
        assert time.monotonic() - t0 < 60


def test_ctrl_c_stops_a_dask_run_after_storing_what_came_back(tmp_path):
    pytest.importorskip("distributed", reason="the Dask engine needs the dask extra (pip install '.[dask]')")
    spec = tmp_path / "kill.toml"
    spec.write_text(KILL_SPEC.replace("runs = 24", "runs = 160"))
    jobs = bench.expand(bench.load_spec(spec))
    out = tmp_path / "out"
    db = out / "results.db"
    proc = subprocess.Popen(_bench_cmd(spec, out, "--dask", "local:2"), cwd=tmp_path, stderr=subprocess.PIPE,
                            text=True)
    _wait_for_runs(proc, db, 4)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=90)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "resume" in err
    n = _stored(db)
    assert 4 <= n < len(jobs)
    r = subprocess.run(_bench_cmd(spec, out, "--quiet", "--dask", "local:2"), cwd=tmp_path, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    with sqlite3.connect(db) as conn:
        assert sorted(k for (k,) in conn.execute("SELECT job_key FROM runs")) == sorted(j.key for j in jobs)


# --------------------------------------------------------------------------- command line


def test_cli_bench_runs_a_spec_and_reports(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL.replace("iterations = [300, 600]", "iterations = 300"))
    assert main(["bench", str(spec), "--out", str(tmp_path / "o"), "--no-plots"]) == 0
    cap = capsys.readouterr()
    n = len(bench.expand(bench.load_spec(spec)))
    assert f"{n} jobs" in cap.out
    # Not a terminal: plain progress lines on stderr, ending at all jobs.
    assert f"bench: {n} jobs, 0 already stored, {n} to run" in cap.err
    assert f"bench: {n}/{n} jobs (100%)" in cap.err
    assert main(["bench", str(spec), "--out", str(tmp_path / "o"), "--no-plots"]) == 0
    assert f"bench: {n} jobs, {n} already stored, 0 to run" in capsys.readouterr().err


def test_on_a_terminal_progress_is_a_bar_with_eta(tmp_path):
    import pty

    spec = tmp_path / "s.toml"
    spec.write_text(SMALL.replace("iterations = [300, 600]", "iterations = 300"))
    n = len(bench.expand(bench.load_spec(spec)))
    import fcntl
    import struct
    import termios

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 30, 120, 0, 0))  # a 120-column terminal
    proc = subprocess.Popen(_bench_cmd(spec, tmp_path / "o"), stderr=slave, stdout=subprocess.DEVNULL)
    os.close(slave)
    chunks = []
    while True:
        try:
            b = os.read(master, 4096)
        except OSError:  # the other end closed
            break
        if not b:
            break
        chunks.append(b)
    os.close(master)
    assert proc.wait(timeout=120) == 0
    text = b"".join(chunks).decode("utf-8", "replace")
    assert f"{n}/{n}" in text and "job/s" in text and "<" in text  # tqdm: count, rate, elapsed<remaining
    assert "bench: " not in text  # not the plain lines


def test_cli_bench_bad_spec_is_one_line_error(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL.replace('type = "astar"', 'type = "prm"'))
    assert main(["bench", str(spec), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("roughplan: error:") and "unknown planner type 'prm'" in err
    assert main(["bench", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 1
    assert "cannot read the spec" in capsys.readouterr().err
    good = tmp_path / "good.toml"
    good.write_text(SMALL)
    (tmp_path / "file").write_text("x")
    assert main(["bench", str(good), "--out", str(tmp_path / "file")]) == 1
    assert "exists and is not a folder" in capsys.readouterr().err
    assert (tmp_path / "file").read_text() == "x"  # nothing the user gave is overwritten


def test_the_quick_spec_exercises_every_planner():
    spec = bench.load_spec(REPO / "benches" / "specs" / "quick.toml")
    jobs = bench.expand(spec)
    kinds = {(j.planner.type, dict(j.planner.params).get("informed", False)) for j in jobs}
    assert kinds == {("dijkstra", False), ("astar", False), ("theta_star", False), ("rrt_star", False),
                     ("rrt_star", True)}
    for name in ("paper.toml", "field.toml"):
        bench.load_spec(REPO / "benches" / "specs" / name)  # parses
