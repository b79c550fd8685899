"""scripts/robot_stuck.py's directed step against exact answers: a kerb under the wheels in front
of the rear axle is a step up ahead, the same footprint turned round a step down, and the larger
of the two is always the pose's step."""

import importlib.util
from pathlib import Path

import numpy as np

import roughplan as rp

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "robot_stuck.py"


def load():
    spec = importlib.util.spec_from_file_location("robot_stuck", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_kerb_is_a_step_up_ahead_and_a_step_down_turned_round():
    m = load()
    robot = rp.Robot()
    res, n, x0, h = 0.01, 301, 1.5, 0.1
    x = np.arange(n) * res
    X, _ = np.meshgrid(x, x)
    terrain = rp.Terrain.from_heights(np.where(X >= x0, h, 0.0), res, (0.0, 0.0))
    # The middle and front wheels on the kerb, the rear one 5 cm and more in front of it.
    centre = np.array([[x0 + 0.08, 1.5]])
    ahead = terrain.pose(centre, [0.0], robot)
    up, down = m.directed_steps(ahead, robot)
    assert abs(ahead.step[0] - h) < 1e-3
    assert abs(up[0] - h) < 1e-3 and down[0] < 1e-3
    turned = terrain.pose(centre, [np.pi], robot)
    up, down = m.directed_steps(turned, robot)
    assert abs(down[0] - h) < 1e-3 and up[0] < 1e-3


def test_the_larger_directed_step_is_the_pose_step_and_a_half_turn_swaps_them():
    m = load()
    robot = rp.Robot()
    terrain = rp.Terrain.synthetic("motocross", size=(12.0, 12.0), resolution=0.1, seed=3)
    rng = np.random.default_rng(0)
    x0, x1, y0, y1 = terrain.bounds
    xy = np.column_stack([rng.uniform(x0 + 1.0, x1 - 1.0, 200), rng.uniform(y0 + 1.0, y1 - 1.0, 200)])
    yaw = rng.uniform(-np.pi, np.pi, size=200)
    a = terrain.pose(xy, yaw, robot)
    b = terrain.pose(xy, yaw + np.pi, robot)
    assert a.known.all() and b.known.all()
    up_a, down_a = m.directed_steps(a, robot)
    up_b, down_b = m.directed_steps(b, robot)
    assert np.allclose(np.maximum(up_a, down_a), a.step, atol=1e-12)
    assert np.allclose(up_a, down_b, atol=1e-9) and np.allclose(down_a, up_b, atol=1e-9)
    assert np.max(up_a) > 0.02 and np.max(down_a) > 0.02  # the terrain has steps both ways
