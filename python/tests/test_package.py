"""The package's shape: each module imports on its own, the library never imports the command
line, plotting leaves matplotlib's global state alone, and library errors are ValueErrors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import roughplan
from roughplan import problem

LIBRARY_MODULES = ["roughplan", "roughplan.problem", "roughplan.plot", "roughplan.report", "roughplan.reproduce",
                   "roughplan.bench", "roughplan.progress", "roughplan.view"]
ALL_MODULES = LIBRARY_MODULES + ["roughplan.cli"]


def fresh_import(module: str) -> dict:
    """Imports ``module`` alone in a new interpreter; reports what got imported and the
    matplotlib backend state."""
    code = textwrap.dedent(f"""
        import json, os, sys
        os.environ.pop("MPLBACKEND", None)
        import {module}
        mpl = sys.modules.get("matplotlib")
        chosen = False
        if mpl is not None:
            getter = getattr(mpl.rcParams, "_get_backend_or_none", None)
            chosen = None if getter is None else getter() is not None
        print(json.dumps({{
            "modules": sorted(m for m in sys.modules if m == "roughplan" or m.startswith("roughplan.")
                              or m == "matplotlib.pyplot"),
            "backend_chosen": chosen,
        }}))
    """)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("module", ALL_MODULES)
def test_each_module_imports_alone(module):
    got = fresh_import(module)
    assert module in got["modules"]


@pytest.mark.parametrize("module", LIBRARY_MODULES)
def test_no_library_module_imports_the_command_line(module):
    got = fresh_import(module)
    assert "roughplan.cli" not in got["modules"], f"{module} pulls in the command line"


def test_only_the_command_line_uses_argparse_or_usage_errors():
    root = os.path.dirname(roughplan.__file__)
    for name in sorted(os.listdir(root)):
        if not name.endswith(".py") or name == "cli.py":
            continue
        text = open(os.path.join(root, name), encoding="utf-8").read()
        assert "argparse" not in text, name
        assert "UsageError" not in text, name


@pytest.mark.parametrize("module", LIBRARY_MODULES)
def test_importing_sets_no_matplotlib_backend(module):
    got = fresh_import(module)
    assert "matplotlib.pyplot" not in got["modules"], f"{module} imports pyplot"
    if got["backend_chosen"] is not None:
        assert not got["backend_chosen"], f"{module} chose a matplotlib backend"


def test_figures_save_without_pyplot(tmp_path):
    from roughplan import plot

    t = roughplan.Terrain.synthetic("hills", size=(8.0, 6.0), resolution=0.25)
    fig = plot.terrain_figure(t, title="hills", start=(-3.0, -2.0), goal=(3.0, 2.0))
    out = plot.save(fig, str(tmp_path / "t.png"))
    import matplotlib.image as mpimg

    img = mpimg.imread(out)
    assert img.shape[0] > 300 and img.shape[1] > 600
    assert float(np.std(img[..., :3])) > 0.05  # not a blank canvas


def test_terrain_node_grid_and_slope_map_are_methods():
    t = roughplan.Terrain.synthetic("incline:20", size=(6.0, 4.0), resolution=0.5)
    x, y = t.node_grid()
    assert x.shape == y.shape == t.shape
    ox, oy = t.origin
    ex, ey = np.meshgrid(ox + 0.5 * np.arange(t.shape[1]), oy + 0.5 * np.arange(t.shape[0]))
    np.testing.assert_array_equal(x, ex)
    np.testing.assert_array_equal(y, ey)
    s = t.slope_map()
    assert s.shape == t.shape
    np.testing.assert_allclose(s, 20.0, atol=1e-9)
    np.testing.assert_allclose(t.slope_map(degrees=False), np.radians(20.0), atol=1e-11)
    # Against the point query at the same nodes.
    h = roughplan.Terrain.synthetic("hills", size=(8.0, 6.0), resolution=0.25)
    hx, hy = h.node_grid()
    direct = h.slope(np.column_stack([hx.ravel(), hy.ravel()]), strict=False).reshape(h.shape)
    np.testing.assert_array_equal(h.slope_map(), direct)


def test_slope_map_is_nan_only_where_the_terrain_is_unknown():
    z = np.zeros((6, 7))
    z[:, 0] = np.nan  # a column of unknown nodes: the cells beside it are unknown
    t = roughplan.Terrain.from_heights(z, 1.0)
    s = t.slope_map()
    assert np.isnan(s[:, 0]).all()
    assert np.isfinite(s[:, 2:]).all()


def test_problem_errors_are_value_errors_naming_the_value():
    t = roughplan.Terrain.synthetic("hills", size=(10.0, 6.0), resolution=0.25)
    with pytest.raises(ValueError, match=r"^start 100,0 is outside the terrain \(x -5.00..5.00 m"):
        problem.check_point(t, (100.0, 0.0), "start")
    with pytest.raises(ValueError, match="unknown metric 'speed'"):
        problem.make_metric("speed", "dijkstra", t)
    with pytest.raises(ValueError, match="unknown planner 'bfs'"):
        problem.make_metric("distance", "bfs", t)
    with pytest.raises(ValueError, match="preprocess must be one of 'paper', 'clean', 'none', got 'smooth'"):
        problem.file_options(0.3, "smooth")
    with pytest.raises(FileNotFoundError, match="no/such.pcd"):
        problem.load_terrain("no/such.pcd")
    z = np.full((4, 4), np.nan)
    z[0, 0] = 1.0
    lonely = roughplan.Terrain.from_heights(z, 1.0)
    with pytest.raises(ValueError, match="no point of the terrain has a height"):
        problem.default_query(lonely)


def test_unknown_start_is_a_value_error():
    z = np.zeros((6, 6))
    z[:3, :3] = np.nan
    t = roughplan.Terrain.from_heights(z, 1.0)
    with pytest.raises(ValueError, match="goal 0.5,0.5 lies on a part of the terrain without data"):
        problem.check_point(t, (0.5, 0.5), "goal")
    problem.check_point(t, (4.5, 4.5), "goal")


def test_sparse_file_warns(tmp_path):
    pts = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [10.0, 10.0, 1.0], [5.0, 5.0, 0.5]])
    f = tmp_path / "sparse.xyz"
    np.savetxt(f, pts)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t = problem.load_terrain(str(f), 0.5, "none")
    assert t.known_fraction < 0.25
    assert [w.category for w in caught] == [problem.SparseTerrainWarning]
    message = str(caught[0].message)
    assert "sparser than its 0.5 m binning grid" in message
    assert "try resolution 'auto'" in message


def test_the_sparse_hint_under_the_paper_preprocessing_names_the_real_binning(tmp_path):
    # A coarser final resolution still bins at 0.1 m under the paper's pipeline: the hint says
    # so and offers what works.
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 20, size=(2000, 2))  # 5 points/m^2
    f = tmp_path / "thin.xyz"
    np.savetxt(f, np.column_stack([xy, 0.1 * xy[:, 0]]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t = problem.load_terrain(str(f), 0.5, "paper")
    assert t.binning_resolution == pytest.approx(0.1) and t.resolution == pytest.approx(0.5)
    message = str(caught[0].message)
    assert "bins at 0.1 m whatever the final resolution" in message
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        auto = problem.load_terrain(str(f), "auto", "paper")
    assert caught == []
    assert auto.binning_resolution == pytest.approx(auto.resolution)
    assert 0.6 < auto.resolution < 1.0  # sqrt(ln 20 / 5) = 0.77
    assert auto.point_density == pytest.approx(5.0, rel=0.1)
    assert auto.known_fraction > 0.9
