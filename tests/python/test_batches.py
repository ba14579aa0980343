"""Batch calls: ClosedChain.forward_dynamics_batch and Arm.rnea_batch / crba_batch /
jacobian_batch. Each row is bit for bit the single call's result, whatever the number of
threads; arguments are checked like the single calls', with the row named."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import closedchain as cc
from conftest import make_chain, random_states, shipped_arm


@pytest.fixture(scope="module")
def chain():
    return make_chain(["ur5", "panda"])


@pytest.fixture(scope="module")
def states(chain):
    rng = np.random.default_rng(7)
    qs, qds = zip(*random_states(chain, 40, seed=11))
    q, qd = np.array(qs), np.array(qds)
    tau = rng.uniform(-20.0, 20.0, q.shape)
    return q, qd, tau


@pytest.mark.parametrize("workers", [None, 1, 2, 3])
def test_forward_dynamics_batch_is_a_loop_of_single_calls_bit_for_bit(chain, states, workers):
    q, qd, tau = states
    batch = chain.forward_dynamics_batch(q, qd, tau, workers=workers)
    assert len(batch) == len(q)
    for b in range(len(q)):
        one = chain.forward_dynamics(q[b], qd[b], tau[b])
        for name in ["qdd", "eps", "wrenches", "motion_wrenches", "internal_wrenches", "object_acceleration", "Y"]:
            got, want = getattr(batch, name)[b], getattr(one, name)
            assert got.shape == want.shape and np.array_equal(got, want), (name, b)
        assert batch.schur_condition[b] == one.schur_condition
    assert batch.qdd.shape == (40, 13) and batch.wrenches.shape == (40, 2, 6) and batch.eps.shape == (40, 6)
    assert not batch.qdd.flags.writeable
    assert repr(batch).startswith("DynamicsBatch(B=40, qdd=(40, 13)")


@pytest.mark.parametrize("workers", [None, 1, 2])
def test_arm_batches_are_loops_of_single_calls_bit_for_bit(workers):
    arm = shipped_arm("panda")
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.uniform(-1.5, 1.5, (33, arm.dof)) for _ in range(3))
    tau = arm.rnea_batch(q, qd, qdd, workers=workers)
    d = arm.crba_batch(q, workers=workers)
    j = arm.jacobian_batch(q, workers=workers)
    assert tau.shape == (33, 7) and d.shape == (33, 7, 7) and j.shape == (33, 6, 7)
    for b in range(33):
        assert np.array_equal(tau[b], arm.rnea(q[b], qd[b], qdd[b]))
        assert np.array_equal(d[b], arm.crba(q[b]))
        assert np.array_equal(j[b], arm.jacobian(q[b]))


def test_an_empty_batch_gives_empty_arrays(chain):
    arm = shipped_arm("ur5")
    z = np.zeros((0, arm.dof))
    assert arm.rnea_batch(z, z, z).shape == (0, 6)
    assert arm.crba_batch(z).shape == (0, 6, 6) and arm.jacobian_batch(z).shape == (0, 6, 6)
    zc = np.zeros((0, chain.dof))
    r = chain.forward_dynamics_batch(zc, zc, zc)
    assert len(r) == 0 and r.qdd.shape == (0, 13) and r.wrenches.shape == (0, 2, 6)


def test_bad_batches_are_value_errors_naming_the_argument_and_the_row(chain, states):
    q, qd, tau = states
    with pytest.raises(ValueError, match=r"q: expected shape \(B, 13\) \(one state a row\), got \(13,\)"):
        chain.forward_dynamics_batch(q[0], qd, tau)
    with pytest.raises(ValueError, match=r"tau: expected shape \(B, 13\)"):
        chain.forward_dynamics_batch(q, qd, tau[:, :12])
    with pytest.raises(ValueError, match="qd: has 39 rows, q has 40"):
        chain.forward_dynamics_batch(q, qd[1:], tau)
    bad = qd.copy()
    bad[5, 3] = np.nan
    with pytest.raises(ValueError, match=r"qd\[5, 3\] is NaN"):
        chain.forward_dynamics_batch(q, bad, tau)
    with pytest.raises(ValueError, match="workers: expected a number of threads ≥ 1"):
        chain.forward_dynamics_batch(q, qd, tau, workers=0)
    with pytest.raises(TypeError, match="complex"):
        chain.forward_dynamics_batch(q.astype(complex), qd, tau)
    arm = shipped_arm("ur5")
    with pytest.raises(ValueError, match=r"q\[0, 1\] is inf"):
        arm.crba_batch(np.array([[0.0, np.inf, 0, 0, 0, 0]]))


def test_a_row_without_an_answer_raises_its_error_with_the_row(chain, states):
    c = make_chain(["ur5", "ur5"])
    rng = np.random.default_rng(5)
    q = rng.uniform(-1.0, 1.0, (6, 12))
    q[4] = 0.0  # both UR5s stretched out: A D⁻¹ Aᵀ is singular (eq. 50)
    z = np.zeros_like(q)
    with pytest.raises(cc.DynamicsError, match=r"^row 4: .*eq. 50"):
        c.forward_dynamics_batch(q, z, z, workers=2)
    huge = np.zeros((3, 6))
    huge[1] = 1e200
    with pytest.raises(ValueError, match=r"^row 1: .*not finite"):
        shipped_arm("ur5").rnea_batch(np.zeros((3, 6)), huge, np.zeros((3, 6)))


def test_a_batch_releases_the_gil(chain, states):
    """Another Python thread keeps running while a long batch runs."""
    q, qd, tau = (np.repeat(x, 200, axis=0) for x in states)  # 8 000 states
    ticks, done = [], threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    start = time.perf_counter()
    chain.forward_dynamics_batch(q, qd, tau, workers=1)
    end = time.perf_counter()
    done.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    # At 1 ms per tick the other thread ticks through the batch, not only before and after.
    assert len(during) >= max(2, int(0.2 * (end - start) / 0.001)), (len(during), end - start)
