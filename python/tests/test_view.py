"""The 3D view: the figure's numbers against the terrain (an inclined plane's slope is its angle),
the self-contained HTML file, the command line, bad input, and the page rendered by a real
headless browser (Debian's chromium) with the network disabled."""

import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import roughplan
from roughplan import cli

plotly = pytest.importorskip("plotly", reason="the 3D view needs plotly (pip install '.[test]' installs it)")
from roughplan import view  # noqa: E402

MAGENTA = "#FF00FF"


@pytest.fixture(scope="module")
def incline():
    # 20 m x 12 m rising 10 degrees along x
    return roughplan.Terrain.synthetic("incline:10", size=(20.0, 12.0), resolution=0.25)


@pytest.fixture(scope="module")
def hills():
    return roughplan.Terrain.synthetic("hills", size=(24.0, 18.0), resolution=0.2, seed=1)


def traces(fig, kind):
    return [t for t in fig.data if t.type == kind]


def test_surface_is_the_terrain_and_hover_shows_its_slope(incline):
    fig = view.figure(incline, color_by="slope")
    (surface,) = traces(fig, "surface")
    np.testing.assert_array_equal(np.asarray(surface.z, dtype=float), incline.heights)
    ny, nx = incline.shape
    ox, oy = incline.origin
    np.testing.assert_allclose(surface.x, ox + 0.25 * np.arange(nx))
    np.testing.assert_allclose(surface.y, oy + 0.25 * np.arange(ny))
    # an inclined plane's slope is its angle everywhere: in the colour and in the hover data
    slope = np.asarray(surface.customdata, dtype=float)[:, :, 0]
    np.testing.assert_allclose(slope, 10.0, atol=1e-6)
    np.testing.assert_allclose(np.asarray(surface.surfacecolor, dtype=float), 10.0, atol=1e-6)
    assert "slope %{customdata[0]" in surface.hovertemplate and "x %{x" in surface.hovertemplate
    assert surface.colorbar.title.text == "slope (deg)"
    by_height = traces(view.figure(incline, color_by="height"), "surface")[0]
    np.testing.assert_array_equal(np.asarray(by_height.surfacecolor, dtype=float), incline.heights)
    assert by_height.colorbar.title.text == "height (m)"


def test_paths_are_draped_on_the_terrain(incline):
    # a straight segment 14 m long: drawn with points at most half a cell apart, heights
    # re-read from the plane (z rises tan 10 deg per metre of x), the vertices kept
    path = np.array([[2.0, 3.0, 99.0], [16.0, 9.0, -99.0]])
    fig = view.figure(incline, [view.ViewPath("p", path, color=MAGENTA)], start=(2.0, 3.0), goal=(16.0, 9.0))
    line = traces(fig, "scatter3d")[0]
    x, y, z = (np.asarray(v, dtype=float) for v in (line.x, line.y, line.z))
    assert (x[0], y[0]) == (2.0, 3.0) and (x[-1], y[-1]) == (16.0, 9.0)
    assert np.hypot(np.diff(x), np.diff(y)).max() <= 0.125 + 1e-9
    true_z = np.asarray(incline.height(np.column_stack([x, y])), dtype=float)
    np.testing.assert_allclose(np.diff(true_z) / np.diff(x), np.tan(np.radians(10.0)), rtol=1e-6)
    lift = z - true_z
    assert np.all(lift > 0) and np.ptp(lift) < 1e-9  # drawn just above the surface
    hover = np.asarray(line.customdata, dtype=float)
    np.testing.assert_allclose(hover[:, 0], true_z)  # hover: the true height, not the lifted one
    np.testing.assert_allclose(hover[:, 1], 10.0, atol=1e-6)
    assert line.line.color == MAGENTA
    names = [t.name for t in fig.data]
    assert names == ["terrain", "p", "start", "goal"]


def test_paths_in_every_accepted_form(hills):
    a = np.array([[-10.0, -7.0], [-5.0, -3.0]])
    b = np.array([[-9.0, 5.0], [-2.0, -6.0], [3.0, 3.0]])
    for paths, names in (({"one": a, "two": b}, ["one", "two"]), ([("one", a), b], ["one", "path 2"]),
                         (a, ["path 1"]), (None, [])):
        fig = view.figure(hills, paths)
        assert [t.name for t in traces(fig, "scatter3d")] == names
    colours = [t.line.color for t in traces(view.figure(hills, [a, b]), "scatter3d")]
    assert colours == list(view.PATH_COLOURS[:2])


def test_large_grids_are_drawn_every_kth_node(hills):
    ny, nx = hills.shape
    fig = view.figure(hills, max_nodes=1000)
    (surface,) = traces(fig, "surface")
    k = int(np.ceil(np.sqrt(nx * ny / 1000)))
    z = np.asarray(surface.z, dtype=float)
    assert z.size <= 1000 * 1.1 and z.shape == hills.heights[::k, ::k].shape
    np.testing.assert_array_equal(z, hills.heights[::k, ::k])


def test_unknown_cells_are_gaps():
    h = np.full((20, 30), 1.0)
    h[5:9, 10:14] = np.nan
    t = roughplan.Terrain.from_heights(h, 0.5, interpolation="bilinear")
    (surface,) = traces(view.figure(t), "surface")
    z = np.asarray(surface.z, dtype=float)
    assert np.isnan(z[5:9, 10:14]).all() and np.isfinite(z[:5]).all()
    slope = np.asarray(surface.customdata, dtype=float)[:, :, 0]
    assert np.isnan(slope[5:9, 10:14]).all()


def test_bad_input_names_the_value(hills, tmp_path):
    with pytest.raises(ValueError, match="color_by.*'depth'"):
        view.figure(hills, color_by="depth")
    with pytest.raises(ValueError, match=r"path 'wide'.*shape \(3, 4\)"):
        view.figure(hills, [view.ViewPath("wide", np.zeros((3, 4)))])
    with pytest.raises(ValueError, match="path 'nan'.*finite"):
        view.figure(hills, [("nan", np.array([[1.0, np.nan], [2.0, 2.0]]))])
    with pytest.raises(ValueError, match="start must be two finite numbers"):
        view.figure(hills, start=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="vertical_exaggeration.*-1"):
        view.figure(hills, vertical_exaggeration=-1.0)
    with pytest.raises(ValueError, match="max_nodes"):
        view.figure(hills, max_nodes=0)
    with pytest.raises(ValueError, match="is a folder"):
        view.write_html(hills, out=str(tmp_path))


def test_html_is_one_offline_file(hills, tmp_path):
    out = view.write_html(hills, [np.array([[-11.0, -8.0], [10.0, 7.0]])], out=str(tmp_path / "sub" / "v.html"),
                          start=(-11.0, -8.0), goal=(10.0, 7.0))
    html = open(out).read()
    # plotly's JavaScript is inside the file, and no script is loaded from anywhere
    assert len(html) > 1_000_000 and "Plotly.newPlot" in html
    assert not re.search(r"<script[^>]*\bsrc\s*=\s*[\"']?(https?:)?//", html, re.I)
    assert not re.search(r"<link[^>]*\bhref\s*=\s*[\"']?(https?:)?//", html, re.I)
    assert "x %{x:.2f} m" in html  # the hover text travels with the data


def test_read_path_formats(tmp_path, hills):
    path = roughplan.dijkstra(hills, (-11.0, -8.0), (10.0, 7.0)).path
    csv_file, json_file = cli.write_path(path, str(tmp_path), {"planner": "Dijkstra"})
    np.testing.assert_array_equal(view.read_path(csv_file), path[:, :3])
    np.testing.assert_array_equal(view.read_path(json_file), path[:, :3])
    (tmp_path / "plain.xyz").write_text("1 2 3\n4 5 6\n")
    np.testing.assert_array_equal(view.read_path(str(tmp_path / "plain.xyz")), [[1, 2, 3], [4, 5, 6]])
    (tmp_path / "yx.csv").write_text("y,x\n2,1\n5,4\n")
    np.testing.assert_array_equal(view.read_path(str(tmp_path / "yx.csv")), [[1, 2], [4, 5]])
    (tmp_path / "list.json").write_text(json.dumps([[1, 2], [3, 4]]))
    np.testing.assert_array_equal(view.read_path(str(tmp_path / "list.json")), [[1, 2], [3, 4]])
    for name, text, match in (("h.csv", "a,b\n1,2\n", "names no 'x' and 'y'"), ("e.csv", "", "no points"),
                              ("w.csv", "x,y\n1,zz\n", "rows of 2 or 3 numbers"), ("bad.json", "{", "not valid JSON"),
                              ("obj.json", '{"a": 1}', "lists 'x' and 'y'")):
        (tmp_path / name).write_text(text)
        with pytest.raises(ValueError, match=match):
            view.read_path(str(tmp_path / name))


def run_main(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_view_plans_draws_and_drives(tmp_path, capsys):
    out = tmp_path / "v.html"
    code, text, err = run_main(["view", "--terrain", "synthetic:hills", "--metric", "distance", "--metric", "slope",
                                "--simulate", "--color-by", "slope", "--out", str(out)], capsys)
    assert code == 0, err
    assert "wrote" in text and out.is_file()
    html = out.read_text()
    for name in ("Dijkstra distance", "Dijkstra slope", "driven distance", "driven slope", "start", "goal"):
        assert name in html


def test_cli_view_of_a_path_file_and_plan_html(tmp_path, capsys):
    plan = tmp_path / "plan"
    code, _, err = run_main(["plan", "--terrain", "synthetic:hills", "--out", str(plan), "--html",
                             str(plan / "plan.html")], capsys)
    assert code == 0, err
    assert (plan / "plan.html").is_file() and "Dijkstra path (distance)" in (plan / "plan.html").read_text()
    code, _, err = run_main(["view", "--terrain", "synthetic:hills", "--path", str(plan / "path.csv"),
                             "--out", str(tmp_path / "f.html")], capsys)
    assert code == 0, err
    assert "path.csv" in (tmp_path / "f.html").read_text()


@pytest.mark.parametrize("argv, message", [
    (["view", "--out", "{tmp}"], "is a folder"),
    (["view", "--out", "{tmp}/v.txt"], "must end in .html"),
    (["view", "--weights", "0.2,0.3,0.5", "--out", "{tmp}/v.html"], "--weights only applies when planning"),
    (["view", "--simulate", "--out", "{tmp}/v.html"], "--simulate only applies when planning"),
    (["view", "--metric", "slope", "--iterations", "5", "--out", "{tmp}/v.html"], "--planner rrtstar"),
    (["view", "--path", "{tmp}/none.csv", "--out", "{tmp}/v.html"], "No such file"),
    (["view", "--path", "{tmp}/v.html", "--out", "{tmp}/v.html"], "would be overwritten"),
    (["view", "--start", "500,1", "--metric", "slope", "--out", "{tmp}/v.html"], "outside the terrain"),
    (["plan", "--html", "{tmp}", "--out", "{tmp}/p"], "is a folder"),
    (["reproduce", "--quick", "--html", "{tmp}/r.png", "--out", "{tmp}/r"], "must end in .html"),
])
def test_cli_view_bad_arguments(tmp_path, capsys, argv, message):
    code, _, err = run_main([a.replace("{tmp}", str(tmp_path)) for a in argv], capsys)
    assert code in (1, 2)
    assert err.startswith("roughplan: error:") and message in err
    assert "Traceback" not in err


# --------------------------------------------------------------------------- the real browser


def find_chromium():
    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(html, png, profile):
    """Opens the page in headless chromium with every network request sent to a closed port
    and WebGL on the SwiftShader software renderer; returns the screenshot's RGB pixels."""
    import matplotlib.image as mpimg

    cmd = [find_chromium(), "--headless=new", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
           "--proxy-server=127.0.0.1:9", "--no-first-run", "--disable-extensions", f"--user-data-dir={profile}",
           "--window-size=1200,900", "--virtual-time-budget=15000", f"--screenshot={png}",
           "file://" + os.path.abspath(html)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert os.path.isfile(png), f"chromium wrote no screenshot (exit {proc.returncode}): {proc.stderr[-2000:]}"
    return mpimg.imread(png)[:, :, :3]


def magenta(pixels):
    r, g, b = pixels[:, :, 0], pixels[:, :, 1], pixels[:, :, 2]
    return (r > 0.85) & (g < 0.3) & (b > 0.85)


@pytest.mark.skipif(find_chromium() is None,
                    reason="no chromium on PATH (scripts/test.sh installs Debian's chromium when apt-get is available)")
def test_the_page_renders_in_a_headless_browser(tmp_path, hills):
    start, goal = (-11.0, -8.0), (11.0, 8.0)
    path = roughplan.dijkstra(hills, start, goal, metric=roughplan.Slope()).path
    with_path = view.write_html(hills, [view.ViewPath("slope path", path, color=MAGENTA, width=9)],
                                out=str(tmp_path / "path.html"), start=start, goal=goal)
    bare = view.write_html(hills, out=str(tmp_path / "bare.html"), start=start, goal=goal)

    px = screenshot(with_path, str(tmp_path / "path.png"), str(tmp_path / "profile1"))
    h, w = px.shape[:2]
    assert (h, w) == (900, 1200)
    # the WebGL canvas drew the surface: a good part of the page is not the white background, in many shades
    not_white = np.any(px < 0.96, axis=2)
    assert not_white.mean() > 0.08, f"only {100 * not_white.mean():.1f}% of the page is not white"
    shades = np.unique((px * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(shades) > 500
    # the path's colour is on the canvas: many pixels, spread over the scene (the legend's
    # sample line alone is a few dozen pixels)
    m = magenta(px)
    ys, xs = np.nonzero(m)
    assert m.sum() > 800, f"{m.sum()} magenta pixels"
    assert np.ptp(xs) > 250 and np.ptp(ys) > 100

    # the same page without the path has no such pixels: the count measures the path
    px0 = screenshot(bare, str(tmp_path / "bare.png"), str(tmp_path / "profile2"))
    assert magenta(px0).sum() < 20
    assert np.any(px0 < 0.96, axis=2).mean() > 0.08
