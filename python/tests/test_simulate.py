"""Driving paths from Python: roughplan.simulate and simulate_batch."""

import numpy as np
import pytest

import roughplan as rp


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
