"""cost_to_come(..., out=array): the field written in place, bit for bit the fresh array's."""

import gc
import weakref

import numpy as np
import pytest

import roughplan as rp


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint64)


@pytest.fixture(scope="module")
def hills():
    # 40 x 30 nodes, not square, so that a transposed shape is wrong.
    return rp.Terrain.synthetic("hills", size=(11.7, 8.7), resolution=0.3, seed=3)


def cases(t):
    x0, x1, y0, y1 = t.bounds
    return [
        ((x0 + 0.3, y0 + 0.3), rp.Distance(), None),
        ((x0 + 1.17, y0 + 2.05), rp.Energy(), None),  # off-node start
        ((0.5 * (x0 + x1), 0.5 * (y0 + y1)), rp.Distance(), rp.Limits(max_slope=20.0)),
        ((x1 - 0.4, y1 - 0.9), rp.Combined().for_terrain(t), rp.Limits(max_slope=25.0)),
    ]


def test_out_is_filled_in_place_with_the_fresh_fields_bits(hills):
    ny, nx = hills.shape
    out = np.full((ny, nx), -7.25)
    out[3, 4] = np.nan
    fields = []
    for start, metric, limits in cases(hills):
        fresh = rp.cost_to_come(hills, start, metric=metric, limits=limits)
        got = rp.cost_to_come(hills, start, metric=metric, limits=limits, out=out)
        assert got is out
        assert got.shape == (ny, nx) and got.dtype == np.float64
        np.testing.assert_array_equal(bits(got), bits(fresh))
        # Some nodes reached, and with a slope limit some not: the comparison is not empty.
        assert np.isfinite(fresh).sum() > 100
        fields.append(fresh)
    # Each call left the previous case's field in `out`, which differs from the next one's.
    for a, b in zip(fields, fields[1:]):
        assert not np.array_equal(bits(a), bits(b))
    assert np.isinf(fields[2]).any()


def test_a_view_of_rows_is_written_and_nothing_else(hills):
    ny, nx = hills.shape
    big = np.full((ny + 4, nx), 3.5)
    view = big[2:2 + ny]
    assert view.flags.c_contiguous and view.base is big
    start, metric, limits = cases(hills)[2]
    got = rp.cost_to_come(hills, start, metric=metric, limits=limits, out=view)
    assert got is view
    np.testing.assert_array_equal(bits(big[2:2 + ny]), bits(rp.cost_to_come(hills, start, metric=metric, limits=limits)))
    assert (big[:2] == 3.5).all() and (big[2 + ny:] == 3.5).all()


def test_no_reference_to_out_is_kept(hills):
    out = np.zeros(hills.shape)
    ref = weakref.ref(out)
    x0, _, y0, _ = hills.bounds
    got = rp.cost_to_come(hills, (x0 + 0.3, y0 + 0.3), out=out)
    del got, out
    gc.collect()
    assert ref() is None


@pytest.mark.parametrize("n", [330, 520])
def test_big_grids_long_calls_and_batches_match(n):
    # 330^2 runs on the worker thread (a long grid), 520^2 also with Dijkstra's batches.
    t = rp.Terrain.synthetic("hills", size=((n - 1) * 0.1, (n - 1) * 0.1), resolution=0.1, seed=1)
    x0, x1, y0, y1 = t.bounds
    out = np.empty(t.shape)
    for start in [(x0 + 0.1, y0 + 0.1), (x1 - 3.33, y0 + 7.77)]:
        fresh = rp.cost_to_come(t, start, metric=rp.Distance())
        np.testing.assert_array_equal(bits(rp.cost_to_come(t, start, metric=rp.Distance(), out=out)), bits(fresh))
        assert np.isfinite(fresh).all()


def fortran(shape):
    return np.asfortranarray(np.zeros(shape))


def unaligned(shape):
    raw = np.zeros(8 * shape[0] * shape[1] + 1, dtype=np.uint8)
    a = raw[1:].view(np.float64).reshape(shape)
    assert not a.flags.aligned
    return a


def read_only(shape):
    a = np.zeros(shape)
    a.setflags(write=False)
    return a


def strided(shape):
    return np.zeros((shape[0], 2 * shape[1]))[:, ::2]


BAD = [
    ("list", lambda s: np.zeros(s).tolist(), "is a list"),
    ("float32", lambda s: np.zeros(s, dtype=np.float32), "dtype float32"),
    ("int64", lambda s: np.zeros(s, dtype=np.int64), "dtype int64"),
    ("big-endian", lambda s: np.zeros(s, dtype=">f8"), "dtype >f8"),
    ("transposed", lambda s: np.zeros(s[::-1]), "shape (40, 30)"),
    ("flat", lambda s: np.zeros(s[0] * s[1]), "shape (1200,)"),
    ("3-d", lambda s: np.zeros((1,) + s), "shape (1, 30, 40)"),
    ("fortran", fortran, "not C-contiguous"),
    ("strided", strided, "not C-contiguous"),
    ("unaligned", unaligned, "not aligned"),
    ("read-only", read_only, "read-only"),
    ("masked", lambda s: np.ma.masked_array(np.zeros(s)), "masked array"),
]


@pytest.mark.parametrize("name,make,said", BAD, ids=[b[0] for b in BAD])
def test_a_bad_out_is_refused_naming_it_and_left_alone(hills, name, make, said):
    shape = hills.shape
    assert shape == (30, 40)
    out = make(shape)
    before = np.array(out, copy=True)
    x0, _, y0, _ = hills.bounds
    with pytest.raises(ValueError) as e:
        rp.cost_to_come(hills, (x0 + 0.3, y0 + 0.3), out=out)
    msg = str(e.value)
    assert said in msg, msg
    assert "float64" in msg and "(30, 40)" in msg and "C-contiguous" in msg, msg
    if isinstance(out, np.ndarray):
        np.testing.assert_array_equal(np.asarray(out), before)


def test_a_bad_query_with_out_is_the_usual_error(hills):
    out = np.zeros(hills.shape)
    with pytest.raises(ValueError, match="start"):
        rp.cost_to_come(hills, (float("nan"), 0.0), out=out)
    with pytest.raises(ValueError, match="start"):
        rp.cost_to_come(hills, (-100.0, 0.0), out=out)
    # The query is refused before the search writes anything: what `out` held is kept.
    np.testing.assert_array_equal(out, np.zeros(hills.shape))
