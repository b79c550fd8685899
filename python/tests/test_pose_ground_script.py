"""scripts/pose_ground.py's NumPy pose against ``Terrain.pose``: an independent implementation
of the model that checks the Rust pose rests on the nodes' bilinear surface (also on a bicubic
field, where the field's own heights differ), and that the script's other grounds differ."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import roughplan as rp

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "pose_ground.py"


def load():
    spec = importlib.util.spec_from_file_location("pose_ground", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def rough(interpolation):
    rng = np.random.default_rng(3)
    n, res = 40, 0.3
    x = np.arange(n) * res
    X, Y = np.meshgrid(x, x)
    h = 0.15 * X + 0.3 * np.sin(0.7 * Y) + rng.uniform(-0.1, 0.1, X.shape)
    return rp.Terrain.from_heights(h, res, (0.0, 0.0), interpolation=interpolation)


@pytest.mark.parametrize("interpolation", ["bicubic", "bilinear"])
def test_the_numpy_pose_on_the_bilinear_ground_is_terrain_pose(interpolation):
    m = load()
    terrain = rough(interpolation)
    robot = rp.Robot()
    rng = np.random.default_rng(4)
    xy = rng.uniform(1.0, 10.7, (400, 2))
    yaw = rng.uniform(-np.pi, np.pi, 400)
    want = terrain.pose(xy, yaw, robot)
    assert bool(np.all(want.known))
    got = m.poses(m.Ground(terrain), xy, yaw, robot)
    for name in ("roll_deg", "pitch_deg", "step", "clearance"):
        np.testing.assert_allclose(got[name], np.asarray(getattr(want, name)), rtol=0, atol=1e-9)
    # not vacuous: on the bicubic patches the same poses come out otherwise
    other = m.poses(m.Ground(terrain), xy, yaw, robot, m.VARIANTS["bicubic"])
    if interpolation == "bicubic":
        assert np.max(np.abs(other["step"] - np.asarray(want.step))) > 0.01
        assert np.max(np.abs(other["clearance"] - np.asarray(want.clearance))) > 0.01
    else:
        np.testing.assert_allclose(other["step"], np.asarray(want.step), rtol=0, atol=1e-9)


def test_the_triangles_are_the_nodes_and_linear_between_them():
    m = load()
    terrain = rough("bicubic")
    g = m.Ground(terrain)
    res = terrain.resolution
    nodes = np.array([[3 * res, 5 * res], [7 * res, 2 * res]])
    np.testing.assert_allclose(g.height(nodes, "triangles"), [g.nodes[5, 3], g.nodes[2, 7]], atol=1e-12)
    # on the diagonal from node (ix + 1, iy) to (ix, iy + 1) both triangles agree: the mean
    mid = np.array([[3.5 * res, 5.5 * res]])
    np.testing.assert_allclose(g.height(mid, "triangles"), 0.5 * (g.nodes[5, 4] + g.nodes[6, 3]), atol=1e-12)
