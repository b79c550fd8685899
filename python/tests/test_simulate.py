"""Driving paths from Python: roughplan.simulate and simulate_batch."""

from pathlib import Path

import numpy as np
import pytest

import roughplan as rp

PAPER_FIELD = Path(__file__).resolve().parents[3] / "shared" / "data" / "campinhoremaster3.pcd"


@pytest.fixture(scope="module")
def flat():
    return rp.Terrain.synthetic("flat", size=(20.0, 20.0), resolution=0.25)


def test_straight_path_on_flat_ground_reaches_the_goal_closely(flat):
    s = rp.simulate(flat, [[1.0, 2.0], [12.0, 2.0]], max_time=60.0)
    assert s.outcome == "goal_reached"
    assert s.max_cross_track_error < 0.05
    assert s.columns[:4] == ["t", "x", "y", "z"]
    traj = s.trajectory
    assert traj.shape[1] == len(s.columns)
    assert np.all(np.diff(traj[:, 0]) > 0)
    assert np.hypot(traj[-1, 1] - 12.0, traj[-1, 2] - 2.0) < 0.5
    assert s.progress == pytest.approx(s.path_length, abs=0.5)
    driven = s.driven_path_resampled(0.1)
    e = rp.evaluate(driven, flat, step=0.1)
    assert e.distance == pytest.approx(10.0, abs=1.0)


def test_kinematic_model_and_determinism(flat):
    path = np.array([[1.0, 1.0], [10.0, 1.0], [10.0, 10.0]])
    a = rp.simulate(flat, path, model="kinematic", max_time=120.0)
    b = rp.simulate(flat, path, model="kinematic", max_time=120.0)
    assert a.outcome == "goal_reached" and a.model == "kinematic"
    np.testing.assert_array_equal(a.trajectory, b.trajectory)


def test_too_steep_a_climb_does_not_reach_the_goal():
    steep = rp.Terrain.synthetic("incline:55", size=(12.0, 6.0), resolution=0.25)
    s = rp.simulate(steep, [[4.0, 3.0], [11.0, 3.0]], max_time=40.0)
    # Friction 1 holds at most 45 degrees: the robot slides back down (possibly off the terrain).
    assert s.outcome in ("stuck", "tipped_over", "timeout", "left_terrain")
    assert s.progress < 0.5 * s.path_length


def test_batch_keeps_the_input_order(flat):
    paths = [np.array([[1.0, 1.0], [6.0, 1.0]]), np.array([[1.0, 5.0], [1.0, 12.0]])]
    runs = rp.simulate_batch(flat, paths, model="kinematic", threads=2)
    singles = [rp.simulate(flat, p, model="kinematic") for p in paths]
    for r, s in zip(runs, singles):
        np.testing.assert_array_equal(r.trajectory, s.trajectory)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(dt=0.0), "dt"),
        (dict(max_time=-1.0), "max_time"),
        (dict(model="teleport"), "model"),
        (dict(robot={"mass": -3.0}), "mass"),
        (dict(robot={"colour": 1.0}), "unknown robot parameter"),
        (dict(controller={"speed": float("nan")}), "speed"),
    ],
)
def test_bad_parameters_are_value_errors(flat, kwargs, match):
    with pytest.raises(ValueError, match=match):
        rp.simulate(flat, [[1.0, 1.0], [5.0, 1.0]], **kwargs)


def test_bad_paths_are_value_errors(flat):
    for path in [[[1.0, 1.0]], [[1.0, 1.0], [50.0, 1.0]], np.zeros((0, 2)), [[np.nan, 1.0], [2.0, 2.0]]]:
        with pytest.raises(ValueError):
            rp.simulate(flat, path)
    with pytest.raises(ValueError, match="threads"):
        rp.simulate_batch(flat, [[[1.0, 1.0], [5.0, 1.0]]], threads=0)


STALL_KEYS = ("stall_time", "stall_distance", "stall_yaw_deg", "stall_heading_deg", "recovery_yaw_rate",
              "recovery_exit_deg")


def test_a_run_without_a_stall_is_the_same_with_the_stall_recovery_off(flat):
    path = np.array([[2.0, 2.0], [12.0, 2.0], [12.0, 12.0]])
    on = rp.simulate(flat, path, max_time=90.0)
    off = rp.simulate(flat, path, max_time=90.0, controller={"stall_time": 0.0})
    assert on.outcome == "goal_reached" and on.recoveries == 0 and off.recoveries == 0
    np.testing.assert_array_equal(on.trajectory, off.trajectory)
    # Every setting of the recovery is a controller key; settings that cannot fire change nothing.
    late = rp.simulate(flat, path, max_time=90.0, controller={"stall_time": 50.0, "stall_distance": 0.01,
                                                              "stall_yaw_deg": 3.0, "stall_heading_deg": 30.0,
                                                              "recovery_yaw_rate": 1.0, "recovery_exit_deg": 2.0})
    np.testing.assert_array_equal(late.trajectory, on.trajectory)
    assert "recoveries=0" in repr(on)


@pytest.mark.parametrize(
    "key, value, match",
    [
        ("stall_time", -1.0, r"controller.stall_time = -1\b"),
        ("stall_distance", 0.0, r"controller.stall_distance = 0\b"),
        ("stall_yaw_deg", float("nan"), "controller.stall_yaw_deg = NaN"),
        ("stall_heading_deg", 200.0, r"controller.stall_heading_deg = 200\b"),
        ("recovery_exit_deg", 30.0, "controller.recovery_exit_deg = 30.*less than controller.stall_heading_deg"),
        ("recovery_yaw_rate", 5.0, "controller.recovery_yaw_rate = 5.*max_yaw_rate"),
    ],
)
def test_bad_stall_recovery_settings_name_the_value(flat, key, value, match):
    assert key in STALL_KEYS
    with pytest.raises(ValueError, match=match):
        rp.simulate(flat, [[1.0, 1.0], [5.0, 1.0]], controller={key: value})


def test_a_stall_at_a_corner_on_a_bumpy_side_slope_is_recovered():
    """An 11.6 degree side slope with bumps of up to 13 cm (found by a seeded search for a corner
    where the plain follower stands for good): turning left by 48 degrees, the robot stands with
    the left side's wheels commanded still until the run is stuck; the stall recovery turns it on
    the spot and it reaches the goal. Smooth side slopes (8-31 degrees, corners of 45 and 90
    degrees) never stall the plain follower."""
    res, n = 0.1, 101
    x = np.arange(n) * res
    X, Y = np.meshgrid(x, x)
    deg, amp, wl = 11.641364268321125, 0.0871905216825127, 0.7585462933693583
    ph = (3.218599972139158, 4.74409030852372, 0.9319088254452262, 5.163648330451445)
    h = (np.tan(np.radians(deg)) * Y + amp * np.sin(2 * np.pi * X / wl + ph[0]) * np.sin(2 * np.pi * Y / wl + ph[1])
         + 0.5 * amp * np.sin(2 * np.pi * X / (0.6 * wl) + ph[2]) * np.cos(2 * np.pi * Y / (0.7 * wl) + ph[3]))
    terrain = rp.Terrain.from_heights(h, resolution=res, origin=(0.0, 0.0))
    path = np.array([[7.78095626124929, 3.2852608497776052], [5.160355380520524, 4.745552267243178],
                     [2.3264472372255707, 3.7611922541552048]])
    off = rp.simulate(terrain, path, controller={"stall_time": 0.0}, max_time=40.0)
    on = rp.simulate(terrain, path, max_time=40.0)
    corner = np.hypot(*(path[1] - path[0]))
    assert off.outcome == "stuck" and off.recoveries == 0
    assert corner - 1.0 < off.progress < corner + 0.2, off.progress
    cols = off.columns
    standing = off.trajectory[off.trajectory[:, 0] >= off.duration - 4.0][:-1]
    inner, outer = standing[:, cols.index("cmd_left")], standing[:, cols.index("cmd_right")]
    assert np.all(np.abs(inner) < 0.1 * outer), (inner, outer)
    assert on.outcome == "goal_reached" and on.recoveries >= 1


@pytest.mark.skipif(not PAPER_FIELD.is_file(), reason=f"the paper's field is not at {PAPER_FIELD} (../shared/data)")
def test_a_stall_at_a_corner_on_the_paper_field_is_recovered():
    """A piece of the Dijkstra distance path under the defaults with max_step 0.22 m, through the
    corner at (11.15, -4.95) on a side slope of about 14 degrees: the follower's braked pivot
    stands there for good, the turn on the spot gets through."""
    terrain = rp.Terrain.from_file(str(PAPER_FIELD), **rp.PAPER)
    piece = np.array([[13.25, -4.35], [12.95, -4.65], [12.65, -4.95], [12.35, -4.95], [12.05, -4.95],
                      [11.75, -4.95], [11.45, -4.95], [11.15, -4.95], [10.85, -4.65], [10.55, -4.65],
                      [10.25, -4.65], [9.95, -4.65], [9.65, -4.65], [9.35, -4.65], [9.05, -4.65],
                      [8.75, -4.65]])
    robot = rp.Robot()
    off = rp.simulate(terrain, piece, robot=robot, controller={"stall_time": 0.0}, max_time=60.0)
    on = rp.simulate(terrain, piece, robot=robot, max_time=60.0)
    assert off.outcome == "stuck" and off.recoveries == 0
    # it stood at the corner, the inner (right) side's wheels commanded still
    tr, cols = off.trajectory, off.columns
    last = tr[-1]
    assert np.hypot(last[cols.index("x")] - 11.15, last[cols.index("y")] + 4.95) < 0.5
    standing = tr[tr[:, 0] >= tr[-1, 0] - 4.0][:-1]
    assert np.all(np.abs(standing[:, cols.index("cmd_right")]) < 0.2)
    assert np.all(standing[:, cols.index("cmd_left")] > 3.0)
    assert on.outcome == "goal_reached" and on.recoveries >= 1
    # the recovery turned on the spot: v = 0, the two sides in opposite directions
    spin = on.trajectory[np.abs(on.trajectory[:, cols.index("cmd_v")]) < 1e-12][:-1]
    assert len(spin) > 0
    assert np.all(spin[:, cols.index("cmd_left")] * spin[:, cols.index("cmd_right")] < 0)
