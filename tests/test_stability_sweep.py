"""spintether_fmu.cosim.sweep: continuation along chains, the local process pool's per-point reporting of
failures, crashes and hangs, and the Dask backend (a LocalCluster; dask[distributed] is
in the test extra)."""

from __future__ import annotations

import math
import os
import signal
import time

import numpy as np
import pytest

from spintether_fmu.cosim.sweep import grid_chains, sweep
from spintether_fmu.cosim.tether_stability import PROSEDS, two_bar_problem


class Toy:
    """A cheap problem: returns the point's x squared, and misbehaves at ``bad`` x:
    "raise" (an exception), "crash" (SIGSEGV: the worker dies) or "hang" (sleeps)."""

    def __init__(self, bad=None, how="raise"):
        self.bad, self.how = bad, how

    def __call__(self, point, seed):
        x = point["x"]
        if x == self.bad:
            if self.how == "raise":
                raise RuntimeError(f"no solution at x = {x}")
            if self.how == "crash":
                import faulthandler
                faulthandler.disable()          # an expected crash: no traceback dump
                os.kill(os.getpid(), signal.SIGSEGV)
            if self.how == "hang":
                time.sleep(600)
        count = (seed or {}).get("count", 0) + 1
        return {"value": x * x, "pid": os.getpid(), "count": count}, {"count": count}


def test_grid_chains_run_along_the_continuation_axis():
    chains = grid_chains({"a": [1, 2], "x": [0, 1, 2]}, along="x")
    assert chains == [[{"a": 1, "x": 0}, {"a": 1, "x": 1}, {"a": 1, "x": 2}],
                      [{"a": 2, "x": 0}, {"a": 2, "x": 1}, {"a": 2, "x": 2}]]


def test_every_point_is_reported_and_chains_pass_their_seed():
    result = sweep(Toy(), {"a": [0, 1, 2], "x": [1.0, 2.0, 3.0]}, along="x", workers=2)
    assert all(r["status"] == "ok" for r in result.records)
    assert result.values("value") == [1.0, 4.0, 9.0] * 3
    assert result.values("count") == [1, 2, 3] * 3          # the seed went down each chain
    assert len({r["pid"] for r in result.records}) == 2      # both workers took chains


@pytest.mark.parametrize("how, status", [("raise", "failed"), ("crash", "crashed"),
                                         ("hang", "timeout")])
def test_a_bad_point_is_reported_and_the_sweep_continues(how, status):
    """An exception, a worker crash (SIGSEGV) or a hang (beyond ``timeout``) at one point
    gives that point a status and an error; every other point is computed, the rest of
    the bad point's chain continues from its last good point."""
    result = sweep(Toy(bad=2.0, how=how), [[{"x": v} for v in (1.0, 2.0, 3.0, 4.0)],
                                           [{"x": v} for v in (5.0, 6.0)]],
                   workers=2, timeout=5.0)
    statuses = [r["status"] for r in result.records]
    assert statuses == ["ok", status, "ok", "ok", "ok", "ok"]
    bad = result.records[1]
    assert bad["error"]
    if how == "crash":
        assert "signal 11" in bad["error"]
    assert [r.get("value") for i, r in enumerate(result.records) if i != 1] == \
        [1.0, 9.0, 16.0, 25.0, 36.0]
    # continuation resumed after the bad point: the seed count went on from x = 1
    assert result.records[2]["count"] == 2


def test_continuation_gives_the_same_multipliers_as_independent_points():
    """Along an ε chain (ProSEDS, i = 30°) continuation (extrapolated guess and Jacobian,
    Broyden updates) reproduces the multipliers of independent solves from zero (to 1e-8,
    the accuracy of the difference monodromy), with fewer Co-Simulation runs."""
    problem = two_bar_problem(PROSEDS, labels=False)
    points = [{"inclination": math.radians(30), "eps1": e} for e in (0.0, 0.3, 0.6, 0.9)]
    chained = sweep(problem, [points], workers=0)
    alone = sweep(problem, [[p] for p in points], workers=2)
    for a, b in zip(chained.records, alone.records):
        assert a["status"] == b["status"] == "ok"
        assert np.max(np.abs(a["multipliers"] - b["multipliers"])) < 1e-8
    assert sum(chained.values("runs")[1:]) < sum(alone.values("runs")[1:])


@pytest.mark.parametrize("step, newton_steps", [(0.01, 1), (0.05, 2)])
def test_quadratic_continuation_needs_few_newton_steps_inside_a_chain(step, newton_steps):
    """PeriodicOrbitProblem extrapolates guess and shooting Jacobian through the chain's
    last three points: on a uniform ε chain (ProSEDS, i = 45°) every point from the fourth
    on converges to 1e-11 in one Newton step at Δε = 0.01 and in two at Δε = 0.05, i.e.
    2 or 3 runs before the 16 of the final central differences (the secant predictor it
    replaced took 3 steps at Δε = 0.005)."""
    problem = two_bar_problem(PROSEDS, labels=False)
    chain = [{"inclination": math.radians(45), "eps1": step * k} for k in range(12)]
    result = sweep(problem, [chain], workers=0)
    assert all(r["status"] == "ok" for r in result.records)
    assert max(result.values("iterations")[3:]) == newton_steps
    assert max(result.values("runs")[3:]) == 17 + newton_steps
    assert max(result.values("residual")) < 1e-11


@pytest.fixture(scope="module")
def dask_client():
    # dask[distributed] is in the test extra, so these run in every test run; without it
    # only they are skipped, not the local-pool tests of this module
    pytest.importorskip("distributed", reason="dask[distributed] not installed")
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=40)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.mark.long
def test_dask_sweep_matches_the_local_pool(dask_client):
    """The same sweep on a Dask LocalCluster gives the local pool's results."""
    problem = two_bar_problem(PROSEDS, labels=False)
    chains = [[{"inclination": math.radians(d), "eps1": e} for e in (0.0, 0.2, 0.4)]
              for d in (20, 45)]
    on_dask = sweep(problem, chains, scheduler=dask_client)
    local = sweep(problem, chains, workers=0)
    assert on_dask.backend == "dask"
    for a, b in zip(on_dask.records, local.records):
        assert a["status"] == b["status"] == "ok"
        assert np.max(np.abs(a["multipliers"] - b["multipliers"])) < 1e-12


@pytest.mark.long
def test_dask_sweep_isolates_a_failing_point(dask_client):
    """A chain with a failing point on Dask: the point is reported, the others computed."""
    import cloudpickle
    import sys

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        result = sweep(Toy(bad=2.0), [[{"x": 1.0}, {"x": 2.0}, {"x": 3.0}]],
                       scheduler=dask_client, timeout=30)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert [r["status"] for r in result.records] == ["ok", "failed", "ok"]
