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
