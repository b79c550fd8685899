"""Progress bars: the batches give the same results with and without ``progress`` (and the same
errors), count every run, draw a bar on a terminal and print nothing elsewhere."""

import io

import numpy as np
import pytest

import roughplan
from roughplan import _native
from roughplan.progress import StageProgress, default_threads


class FakeTerminal(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture(scope="module")
def hills():
    return roughplan.Terrain.synthetic("hills", size=(16.0, 16.0), resolution=0.25, seed=3)


def same_rrt(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.seed == y.seed
        assert x.found == y.found
        assert x.cost == y.cost
        assert x.nodes == y.nodes and x.iterations == y.iterations
        np.testing.assert_array_equal(x.path, y.path)
        np.testing.assert_array_equal(x.cost_history, y.cost_history)


@pytest.mark.parametrize("threads", [None, 1, 3])
def test_rrt_batch_with_progress_equals_without(hills, threads):
    seeds = [0, 5, 1, 9, 2, 7, 3]
    opts = dict(seeds=seeds, threads=threads, iterations=600, metric=roughplan.Slope(),
                limits=roughplan.Limits(max_slope=30.0))
    plain = roughplan.rrt_star_batch(hills, (-7.0, -7.0), (7.0, 6.0), **opts)
    counted = []
    shown = roughplan.rrt_star_batch(hills, (-7.0, -7.0), (7.0, 6.0), progress=counted.append, **opts)
    same_rrt(plain, shown)
    assert [r.seed for r in shown] == seeds
    # counted chunk by chunk: at most `threads` runs (all cores when None) at a time
    size = threads or default_threads()
    assert sum(counted) == len(seeds) and all(1 <= n <= size for n in counted)
    assert len(counted) == -(-len(seeds) // size)
    # the default seeds (0..4) too, and the native batch itself is what runs without progress
    same_rrt(roughplan.rrt_star_batch(hills, (-7.0, -7.0), (7.0, 6.0), iterations=300),
             roughplan.rrt_star_batch(hills, (-7.0, -7.0), (7.0, 6.0), iterations=300, progress=True))
    same_rrt(plain, _native.rrt_star_batch(hills, (-7.0, -7.0), (7.0, 6.0), **opts))


def test_simulate_batch_with_progress_equals_without(hills):
    a = roughplan.dijkstra(hills, (-7.0, -7.0), (7.0, 6.0), metric=roughplan.Slope()).path
    b = roughplan.dijkstra(hills, (-6.0, 6.0), (6.0, -6.0)).path
    c = np.array([[-5.0, -5.0], [0.0, -4.0], [4.0, 1.0]])
    paths = [a, b, c, a[::-1]]
    plain = roughplan.simulate_batch(hills, paths, max_time=30.0)
    counted = []
    shown = roughplan.simulate_batch(hills, paths, max_time=30.0, progress=counted.append, threads=2)
    assert counted == [2, 2]
    for x, y in zip(plain, shown):
        assert x.outcome == y.outcome
        np.testing.assert_array_equal(x.trajectory, y.trajectory)
        assert x.max_tilt == y.max_tilt and x.distance_driven == y.distance_driven


def message(fn):
    with pytest.raises(ValueError) as e:
        fn()
    return str(e.value)


@pytest.mark.parametrize("bad", [
    dict(seeds=[0, 1, -4]),
    dict(seeds=[0, 2**64]),
    dict(threads=0),
    dict(threads=-2),
    dict(iterations=-1),
    dict(goal_radius=-1.0),
])
def test_rrt_batch_errors_are_the_same_with_progress(hills, bad):
    opts = {"iterations": 200, **bad}
    without = message(lambda: roughplan.rrt_star_batch(hills, (-7.0, -7.0), (7.0, 6.0), **opts))
    with_bar = message(lambda: roughplan.rrt_star_batch(hills, (-7.0, -7.0), (7.0, 6.0), progress=True, **opts))
    assert without == with_bar
    assert without  # a message naming the value


def test_rrt_batch_start_off_the_terrain_is_the_same_error(hills):
    f = lambda p: roughplan.rrt_star_batch(hills, (-20.0, 1.0), (7.0, 6.0), iterations=100, progress=p)  # noqa: E731
    assert message(lambda: f(False)) == message(lambda: f(True))


def test_simulate_batch_bad_path_names_its_index_with_progress(hills):
    good = np.array([[-6.0, -6.0], [-2.0, -2.0]])
    paths = [good, good, np.zeros((3, 4))]
    without = message(lambda: roughplan.simulate_batch(hills, paths, max_time=5.0))
    with_bar = message(lambda: roughplan.simulate_batch(hills, paths, max_time=5.0, progress=True))
    assert without == with_bar and "paths[2]" in with_bar
    assert message(lambda: roughplan.simulate_batch(hills, [good], threads=0, progress=True)) == \
        message(lambda: roughplan.simulate_batch(hills, [good], threads=0))


def test_no_bar_when_stderr_is_not_a_terminal(hills, capsys):
    roughplan.rrt_star_batch(hills, (-7.0, -7.0), (7.0, 6.0), seeds=[0, 1], iterations=200, progress=True)
    roughplan.simulate_batch(hills, [np.array([[-6.0, -6.0], [-3.0, -3.0]])], max_time=5.0, progress=True)
    out, err = capsys.readouterr()
    assert out == "" and err == ""


def test_bar_on_a_terminal(hills, monkeypatch):
    term = FakeTerminal()
    monkeypatch.setattr("sys.stderr", term)
    roughplan.rrt_star_batch(hills, (-7.0, -7.0), (7.0, 6.0), seeds=[0, 1, 2], iterations=200, progress=True)
    text = term.getvalue()
    assert "RRT*" in text and "3/3" in text and "\r" in text


def test_stage_progress_on_a_terminal_counts_runs():
    term = FakeTerminal()
    bar = StageProgress(5, stream=term, desc="reproduce")
    assert bar.interactive and bar.callback() is not None
    bar.stage("Fig. 7")
    bar.callback()(2)
    bar.advance(9)  # never beyond the total
    assert bar.done == 5
    bar.close("done")
    text = term.getvalue()
    assert "reproduce" in text and "5/5" in text and "Fig. 7" in text


def test_stage_progress_disabled_prints_nothing():
    s = FakeTerminal()
    bar = StageProgress(3, stream=s, enabled=False)
    bar.stage("a")
    bar.advance(1)
    bar.close()
    assert s.getvalue() == "" and bar.callback() is None


def test_default_threads_follows_rayon(monkeypatch):
    monkeypatch.setenv("RAYON_NUM_THREADS", "3")
    assert default_threads() == 3
    monkeypatch.delenv("RAYON_NUM_THREADS")
    assert default_threads() >= 1
