"""Analytic derivatives of the dynamics (issue 15) against Pinocchio and finite differences.

Per arm: ``Arm.rnea_derivatives(q, qd, qdd, f_tool)`` against Pinocchio's
``computeRNEADerivatives`` on every case of ``test_single_arm_vs_pinocchio`` (the shipped arms,
the edge-case URDFs of ``tests/urdfs``, locked joints, posed bases), at random states, to

    ‖ours − pinocchio‖ ≤ 1e-10 · max(1, ‖pinocchio‖)   (Frobenius).

Pinocchio's external forces are given in the joint's local frame and turn with the body,
while our ``f_tool`` is held fixed in world axes; the two derivatives differ by the rotation of
the wrench, ``Jᵀ [[f]×; [n]×] J_ω`` (f, n at the tool point, J_ω the angular rows of the tool
Jacobian), which the comparison adds to Pinocchio's.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest

import closedchain as cc

pin = pytest.importorskip("pinocchio")

from test_single_arm_vs_pinocchio import CASES, Case, PinArm, rel_err  # noqa: E402
from test_single_arm_vs_pinocchio import random_states as arm_states  # noqa: E402

N_STATES = 20
RTOL = 1e-10


def skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def pin_rnea_derivatives(o: PinArm, q, qd, qdd, f_tool=None):
    """Pinocchio's ∂τ/∂q, ∂τ/∂q̇ in our joint order, with our f_tool fixed in world axes."""
    m, d = o.model, o.data
    qp, vp, ap = o.q(q), o.v(qd), o.v(qdd)
    if f_tool is None:
        pin.computeRNEADerivatives(m, d, qp, vp, ap)
    else:
        pin.framesForwardKinematics(m, d, qp)
        x_w_toolpoint = pin.SE3(np.eye(3), d.oMf[o.tool].translation)
        f_world = x_w_toolpoint.act(pin.Force(np.asarray(f_tool)))
        fext = [pin.Force.Zero() for _ in range(m.njoints)]
        fext[o.tool_joint] = -d.oMi[o.tool_joint].actInv(f_world)
        pin.computeRNEADerivatives(m, d, qp, vp, ap, fext)
    dq = np.array(d.dtau_dq)[np.ix_(o.iv, o.iv)]
    dv = np.array(d.dtau_dv)[np.ix_(o.iv, o.iv)]
    if f_tool is not None:
        # Pinocchio's fext turns with the tool: add back the derivative of that rotation.
        j = o.jacobian(q)
        f, n = np.asarray(f_tool[:3]), np.asarray(f_tool[3:])
        dq = dq + j.T @ np.vstack([skew(f), skew(n)]) @ j[3:]
    return dq, dv


@pytest.fixture(scope="module", params=CASES, ids=[c.id for c in CASES])
def arm_pair(request):
    case: Case = request.param
    arm = cc.Arm.from_urdf(
        case.path, case.tip, base_link=case.base_link, base_pose=case.base_pose, locked_joints=case.locked or None
    )
    return case, arm, PinArm(case, arm), arm_states(arm, zlib.crc32(case.id.encode()) + 15, N_STATES)


def test_rnea_derivatives_match_pinocchio(arm_pair, worst_errors):
    case, arm, o, states = arm_pair
    worst = 0.0
    for q, qd, qdd, f in states:
        for f_tool in (None, f):
            ours = arm.rnea_derivatives(q, qd, qdd, f_tool)
            ref = pin_rnea_derivatives(o, q, qd, qdd, f_tool)
            assert ours[0].shape == ours[1].shape == (arm.dof, arm.dof)
            worst = max(worst, rel_err(ours[0], ref[0]), rel_err(ours[1], ref[1]))
    worst_errors.record("rnea_derivatives", case.id, worst)
    assert worst <= RTOL, f"rnea_derivatives on {case.id}: relative error {worst:.3e}"


def test_rnea_derivatives_equal_finite_differences_in_python(arm_pair):
    """The binding returns rows = τ_i, columns = q_k: central differences of ``Arm.rnea``."""
    _, arm, _, states = arm_pair
    q, qd, qdd, f = states[0]
    dq, dqd = arm.rnea_derivatives(q, qd, qdd, f)
    h = 1e-6
    eye = np.eye(arm.dof)
    fd_q = np.column_stack([(arm.rnea(q + h * e, qd, qdd, f) - arm.rnea(q - h * e, qd, qdd, f)) / (2 * h) for e in eye])
    fd_qd = np.column_stack([(arm.rnea(q, qd + h * e, qdd, f) - arm.rnea(q, qd - h * e, qdd, f)) / (2 * h) for e in eye])
    assert rel_err(dq, fd_q) < 1e-6
    assert rel_err(dqd, fd_qd) < 1e-6


def test_tool_motion_derivatives_match_pinocchio_frame_acceleration_derivatives(arm_pair):
    """``tool_motion_derivatives``: central differences of the tool twist and classical
    acceleration computed by Pinocchio (its kinematics as the oracle)."""
    _, arm, o, states = arm_pair
    q, qd, qdd, _ = states[1]

    def motion(q, qd):
        m, d = o.model_no_gravity, o.data_no_gravity
        pin.forwardKinematics(m, d, o.q(q), o.v(qd), o.v(qdd))
        pin.updateFramePlacements(m, d)
        t = pin.getFrameVelocity(m, d, o.tool, pin.LOCAL_WORLD_ALIGNED).vector
        a = pin.getFrameClassicalAcceleration(m, d, o.tool, pin.LOCAL_WORLD_ALIGNED).vector
        return np.concatenate([t, a])

    dtwist_dq, dacc_dq, dacc_dqd = arm.tool_motion_derivatives(q, qd, qdd)
    h = 1e-4
    eye = np.eye(arm.dof)

    def rich(f):
        d1 = (f(h) - f(-h)) / (2 * h)
        d2 = (f(h / 2) - f(-h / 2)) / h
        return (4 * d2 - d1) / 3

    fd_q = np.column_stack([rich(lambda t, e=e: motion(q + t * e, qd)) for e in eye])
    fd_qd = np.column_stack([rich(lambda t, e=e: motion(q, qd + t * e)) for e in eye])
    assert rel_err(dtwist_dq, fd_q[:6]) < 1e-8
    assert rel_err(dacc_dq, fd_q[6:]) < 1e-8
    assert rel_err(dacc_dqd, fd_qd[6:]) < 1e-8
    assert rel_err(arm.jacobian(q), fd_qd[:6]) < 1e-8


def test_rnea_derivatives_refuse_bad_input():
    arm = cc.Arm.from_urdf(CASES[1].path, CASES[1].tip)
    z = np.zeros(arm.dof)
    with pytest.raises(ValueError):
        arm.rnea_derivatives(z[:-1], z, z)
    with pytest.raises(ValueError):
        arm.rnea_derivatives(z, z, np.full(arm.dof, np.nan))
    with pytest.raises(ValueError):
        arm.rnea_derivatives(z, z, z, np.zeros(5))


# --------------------------------------------------------------------------------------------
# Closed chain: ClosedChain.forward_dynamics_derivatives and linearize.

from test_closed_chain_vs_pinocchio import COM_OFFSET, PAIRS, PinChain, the_object  # noqa: E402

from conftest import make_chain, random_states  # noqa: E402

CHAIN_RTOL = 1e-9
CHAIN_STATES = 6


CHAIN_DISTRIBUTIONS = {
    "example2": lambda: cc.Distribution.example2([0.4, 0.6]),
    "example3": cc.Distribution.example3,
    "example1": cc.Distribution.example1,
}
CHAIN_CASES = [(p, d) for p in PAIRS for d in CHAIN_DISTRIBUTIONS]


@pytest.fixture(scope="module", params=CHAIN_CASES, ids=["+".join(p) + "/" + d for p, d in CHAIN_CASES])
def chain_case(request):
    names, dist = request.param
    chain = make_chain(names, distribution=CHAIN_DISTRIBUTIONS[dist](), obj=the_object(), com_offset=COM_OFFSET)
    seed = zlib.crc32(("d" + "+".join(names)).encode())
    rng = np.random.default_rng(seed)
    states = [(q, qd, rng.uniform(-15.0, 15.0, chain.dof)) for q, qd in random_states(chain, CHAIN_STATES, seed)]
    return names, chain, PinChain(names, chain), states


def null_basis(a: np.ndarray) -> np.ndarray:
    _, s, vt = np.linalg.svd(a)
    rank = int(np.sum(s > 1e-10 * s[0]))
    return vt[rank:].T


def pin_constraint_derivatives(o: PinChain, q, qd, tau):
    m, d = o.model, o.data
    qp, vp, tp = o.vec(q, m.nq, o.iq), o.vec(qd, m.nv, o.iv), o.vec(tau, m.nv, o.iv)
    a = pin.constraintDynamics(m, d, qp, vp, tp, o.cmodels, o.cdatas, o.prox)
    pin.computeConstraintDynamicsDerivatives(m, d, o.cmodels, o.cdatas, o.prox)
    ix = np.ix_(o.iv, o.iv)
    return a[o.iv], np.array(d.ddq_dq)[ix], np.array(d.ddq_dv)[ix], np.array(d.ddq_dtau)[ix]


def test_forward_dynamics_derivatives_match_pinocchio_constraint_dynamics_derivatives(chain_case, worst_errors):
    """Only what does not depend on how the constraint is written: ∂q̈/∂τ whole, ∂q̈/∂q̇ on
    null(A), and ∂q̈/∂q δq + ∂q̈/∂q̇ δq̇ along consistent directions (δq ∈ null(A),
    δq̇ = −A⁺ ∂(Aq̇)/∂q δq, keeping A q̇ = 0 to first order)."""
    names, chain, o, states = chain_case
    err = {"chain_dqdd_dtau": [], "chain_dqdd_dqd_null": [], "chain_dqdd_consistent": []}
    for q, qd, tau in states:
        ours = chain.forward_dynamics_derivatives(q, qd, tau)
        qdd, ddq_dq, ddq_dv, ddq_dtau = pin_constraint_derivatives(o, q, qd, tau)
        assert rel_err(ours.qdd, qdd) < 1e-8
        a = chain.matrices(q, qd, reduced=False).A
        nb = null_basis(a)
        assert nb.shape == (chain.dof, chain.dof - a.shape[0])
        err["chain_dqdd_dtau"].append(rel_err(ours.dqdd_dtau, ddq_dtau))
        err["chain_dqdd_dqd_null"].append(rel_err(ours.dqdd_dqd @ nb, ddq_dv @ nb))
        h = 1e-6
        a_pinv = np.linalg.pinv(a)
        ours_dir, ref_dir = [], []
        for dq in nb.T:
            d_aqd = (chain.matrices(q + h * dq, qd, reduced=False).A @ qd - chain.matrices(q - h * dq, qd, reduced=False).A @ qd) / (2 * h)
            dqd = -a_pinv @ d_aqd
            ours_dir.append(ours.dqdd_dq @ dq + ours.dqdd_dqd @ dqd)
            ref_dir.append(ddq_dq @ dq + ddq_dv @ dqd)
        err["chain_dqdd_consistent"].append(rel_err(np.array(ours_dir), np.array(ref_dir)))
    case_id = "+".join(names) + "/" + chain.distribution.kind
    for quantity, errors in err.items():
        worst = max(errors)
        worst_errors.record(quantity, case_id, worst)
        assert worst <= CHAIN_RTOL, f"{quantity} on {case_id}: relative error {worst:.3e}"


def test_forward_dynamics_derivatives_equal_finite_differences_in_python(chain_case):
    """Orientation and shapes of every matrix: central differences of ``forward_dynamics``
    at an off-manifold state (q perturbed, q̇ not in null(A))."""
    _, chain, _, states = chain_case
    rng = np.random.default_rng(3)
    q, qd, tau = states[0]
    q = q + rng.uniform(-0.02, 0.02, chain.dof)
    qd = qd + rng.uniform(-0.2, 0.2, chain.dof)
    d = chain.forward_dynamics_derivatives(q, qd, tau)
    n, k = chain.dof, len(chain.arms)
    assert d.qdd.shape == (n,) and d.eps.shape == (6 * (k - 1),) and d.wrenches.shape == (k, 6)
    for name in ("dqdd", "deps", "dwrenches"):
        for x in ("dq", "dqd", "dtau"):
            rows = {"dqdd": n, "deps": 6 * (k - 1), "dwrenches": 6 * k}[name]
            assert getattr(d, f"{name}_{x}").shape == (rows, n)

    def out(q, qd, tau):
        r = chain.forward_dynamics(q, qd, tau)
        return np.concatenate([r.qdd, r.eps, r.wrenches.ravel()])

    base = out(q, qd, tau)
    np.testing.assert_allclose(np.concatenate([d.qdd, d.eps, d.wrenches.ravel()]), base, rtol=1e-13, atol=1e-12)
    for x, h, shift in (("dq", 1e-5, 0), ("dqd", 1e-3, 1), ("dtau", 1.0, 2)):
        fd = []
        for e in np.eye(n):
            args_p, args_m = [q, qd, tau], [q, qd, tau]
            args_p[shift] = args_p[shift] + h * e
            args_m[shift] = args_m[shift] - h * e
            fd.append((out(*args_p) - out(*args_m)) / (2 * h))
        fd = np.array(fd).T
        ours = np.vstack([getattr(d, f"dqdd_{x}"), getattr(d, f"deps_{x}"), getattr(d, f"dwrenches_{x}")])
        assert rel_err(ours, fd) < 1e-7, x


def test_linearize_stacks_the_derivatives(chain_case):
    _, chain, _, states = chain_case
    q, qd, tau = states[1]
    n = chain.dof
    a, b = chain.linearize(q, qd, tau)
    d = chain.forward_dynamics_derivatives(q, qd, tau)
    assert a.shape == (2 * n, 2 * n) and b.shape == (2 * n, n)
    np.testing.assert_array_equal(a[:n, :n], np.zeros((n, n)))
    np.testing.assert_array_equal(a[:n, n:], np.eye(n))
    np.testing.assert_array_equal(a[n:, :n], d.dqdd_dq)
    np.testing.assert_array_equal(a[n:, n:], d.dqdd_dqd)
    np.testing.assert_array_equal(b[:n], np.zeros((n, n)))
    np.testing.assert_array_equal(b[n:], d.dqdd_dtau)


def test_unsupported_distribution_raises_value_error(chain_case):
    _, chain, _, states = chain_case
    q, qd, tau = states[0]
    with pytest.raises(ValueError, match="not supported"):
        chain.with_distribution(cc.Distribution.non_squeezing()).forward_dynamics_derivatives(q, qd, tau)
