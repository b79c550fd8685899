"""A short version of benches/soak.py: random mixed queries from 4 Python threads give exactly
the serial run's results, and resident memory does not grow after a warm-up."""

import importlib.util
from pathlib import Path

SOAK = Path(__file__).resolve().parents[2] / "benches" / "soak.py"


def load():
    spec = importlib.util.spec_from_file_location("soak", SOAK)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_threaded_queries_equal_the_serial_run_and_memory_stays_flat():
    soak = load()
    r = soak.soak(queries=300, threads=4, seed=1)
    assert r["mismatches"] == []
    assert all(v > 0 for v in r["planners"].values())
    # After the warm-up the resident memory may move by a few pages, not grow with the queries.
    assert r["rss_growth"] <= 0.05, r["rss"]


def test_the_digest_tells_results_apart():
    """The comparison can fail: different queries give different digests."""
    soak = load()
    t = soak.terrain()
    a, b = soak.make_queries(2, 3, t)
    assert soak.run_query(t, a) == soak.run_query(t, a)
    assert soak.run_query(t, a) != soak.run_query(t, b)
