"""The closed-chain Python API: RigidObject, Distribution, ClosedChain and its results —
shapes, argument checks, messages, reprs, warnings, the report's identities at the binding
(eq. 9–14, 36–38, 51, 54), invariance of the physical outputs under the load distribution,
and the internal-force helpers (split, null-space projection, squeeze).

Everything here is closedchain against itself; ``test_closed_chain_vs_pinocchio.py`` is the
independent oracle.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import closedchain as cc
from conftest import (
    BOX_MASS,
    BOX_SIZE,
    URDF_DIR,
    chain_geometry,
    make_chain,
    nominal_object_pose,
    pose,
    random_states,
    rot_rpy,
    shipped_arm,
)

COM_OFFSET = (0.02, -0.01, 0.015)  # CoM off the grasp centroid (and off the grasp line)


@pytest.fixture(scope="module")
def chain() -> cc.ClosedChain:
    """ur5 + panda (N = 13), CoM off the grasp centroid, Moore–Penrose (the default)."""
    return make_chain(["ur5", "panda"], com_offset=COM_OFFSET)


@pytest.fixture(scope="module")
def states(chain):
    return random_states(chain, 6, seed=11)


@pytest.fixture(scope="module")
def state(states):
    rng = np.random.default_rng(5)
    q, qd = states[0]
    return q, qd, rng.uniform(-10.0, 10.0, q.size)


def rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.linalg.norm(a - b) / max(1.0, np.linalg.norm(b)))


# --------------------------------------------------------------------------------------------
# Package surface


CLASSES = [
    "RigidObject",
    "Distribution",
    "ClosedChain",
    "DynamicsResult",
    "DynamicsBatch",
    "ChainMatrices",
    "Contact",
    "OptimalDistributionResult",
]


def test_stubs_name_exactly_the_public_members_of_the_chain_classes_with_docstrings():
    tree = ast.parse((Path(cc.__file__).parent / "_native.pyi").read_text())
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    for name in CLASSES:
        members = [n for n in classes[name].body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")]
        assert {n.name for n in members} == {m for m in dir(getattr(cc, name)) if not m.startswith("_")}, name
        for n in members:
            assert ast.get_docstring(n), f"{name}.{n.name} has no docstring in the stub"
        assert ast.get_docstring(classes[name]), name


def test_stubs_pass_mypy_stubtest():
    """The hand-written stubs agree with the module (signatures, defaults, members)."""
    pytest.importorskip("mypy")
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "closedchain._native"], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_exceptions_live_under_closed_chain_error():
    assert issubclass(cc.DynamicsError, cc.ClosedChainError)
    assert cc.DynamicsError.__module__ == "closedchain"
    for name in CLASSES:
        assert getattr(cc, name).__module__ == "closedchain._native"


# --------------------------------------------------------------------------------------------
# RigidObject


def test_box_has_the_solid_box_inertia_and_its_size():
    o = cc.RigidObject.box(3.0, (0.3, 0.3, 0.2))
    assert o.mass == 3.0
    np.testing.assert_allclose(o.inertia, np.diag([0.0325, 0.0325, 0.045]), rtol=1e-15)
    np.testing.assert_array_equal(o.box_size, [0.3, 0.3, 0.2])
    assert repr(o) == "RigidObject(mass=3, inertia=diag(0.0325, 0.0325, 0.045), box_size=(0.3, 0.3, 0.2))"


def test_object_from_mass_and_inertia_keeps_them():
    r = rot_rpy(0.3, -0.2, 0.5)
    inertia = r @ np.diag([0.01, 0.02, 0.025]) @ r.T
    o = cc.RigidObject(2.0, inertia)
    np.testing.assert_array_equal(o.inertia, inertia)
    assert o.box_size is None
    assert repr(o).startswith("RigidObject(mass=2, inertia=[[")
    o2 = cc.RigidObject(2, [[1, 0, 0], [0, 1, 0], [0, 0, 1]], box_size=[1, 2, 3])
    np.testing.assert_array_equal(o2.box_size, [1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    "make, error, match",
    [
        (lambda: cc.RigidObject(0.0, np.eye(3)), cc.ModelError, "object mass"),
        (lambda: cc.RigidObject(-1.0, np.eye(3)), cc.ModelError, "object mass"),
        (lambda: cc.RigidObject(float("nan"), np.eye(3)), ValueError, "mass is NaN"),
        (lambda: cc.RigidObject(1.0, np.eye(2)), ValueError, r"inertia: expected shape \(3, 3\), got \(2, 2\)"),
        (lambda: cc.RigidObject(1.0, -np.eye(3)), cc.ModelError, "object inertia"),
        (lambda: cc.RigidObject(1.0, np.diag([1.0, np.inf, 1.0])), ValueError, r"inertia\[1, 1\] is inf"),
        (lambda: cc.RigidObject(1.0, np.eye(3), box_size=(1, 2)), ValueError, "box_size: expected length 3"),
        (lambda: cc.RigidObject.box(1.0, (0.1, -0.1, 0.1)), cc.ModelError, "box size"),
    ],
)
def test_bad_object_is_rejected_with_a_reason(make, error, match):
    with pytest.raises(error, match=match):
        make()


# --------------------------------------------------------------------------------------------
# Distribution


def test_distribution_constructors_name_their_rule():
    d = cc.Distribution
    cases = [
        (d.example1(), "example1", "eq21", "Distribution.example1()"),
        (d.example1(psi="eq13"), "example1", "eq13", "Distribution.example1(psi='eq13')"),
        (d.example2([0.3, 0.7]), "example2", "eq13", "Distribution.example2([0.3, 0.7])"),
        (d.example3(), "example3", "eq13", "Distribution.example3()"),
        (d.moore_penrose(psi="eq21"), "moore_penrose", "eq21", "Distribution.moore_penrose(psi='eq21')"),
        (d.non_squeezing(), "non_squeezing", "eq13", "Distribution.non_squeezing()"),
        (d.non_squeezing([0.25, 0.75]), "non_squeezing", "eq13", "Distribution.non_squeezing([0.25, 0.75])"),
        (d.weighted([1, 2], [np.eye(3), 2 * np.eye(3)]), "weighted", "eq13", None),
        (d.beta(np.zeros((6, 6)), "eq21"), "beta", "eq21", "Distribution.beta(beta=<6×6>, psi='eq21')"),
        (d.example3(psi_post=2 * np.eye(6)), "example3", "eq13", "Distribution.example3(psi_post=<6×6>)"),
    ]
    for dist, kind, psi, text in cases:
        assert dist.kind == kind
        assert dist.psi == psi
        if text is not None:
            assert repr(dist) == text
    assert d.example2([0.3, 0.7]) == d.example2([0.3, 0.7])
    assert d.example2([0.3, 0.7]) != d.example2([0.7, 0.3])
    np.testing.assert_array_equal(d.example2([0.3, 0.7]).parameters["shares"], [0.3, 0.7])
    w = d.weighted([1, 2], [np.eye(3), 2 * np.eye(3)]).parameters
    assert w["inertias"].shape == (2, 3, 3)
    np.testing.assert_array_equal(d.example3(psi_post=2 * np.eye(6)).psi_post, 2 * np.eye(6))
    assert d.example3().psi_post is None and d.example3().parameters == {}


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: cc.Distribution.example2([0.3, 0.6]), r"must sum to 1 \(eq. 25\)"),
        (lambda: cc.Distribution.example2([1.0]), "length ≥ 2"),
        (lambda: cc.Distribution.example2([0.5, np.nan, 0.5]), r"shares\[1\] is NaN"),
        (lambda: cc.Distribution.non_squeezing([1.2, -0.2]), "every share must be > 0"),
        (lambda: cc.Distribution.non_squeezing([0.2, 0.2]), "must sum to 1"),
        (lambda: cc.Distribution.weighted([1, 1], [np.eye(3), -np.eye(3)]), "virtual inertia 1: must be symmetric positive definite"),
        (lambda: cc.Distribution.weighted([1, 0], [np.eye(3), np.eye(3)]), "virtual masses must be finite and > 0"),
        (lambda: cc.Distribution.weighted([1, 1], [np.eye(3)]), "one inertia per mass"),
        (lambda: cc.Distribution.beta(np.zeros((5, 6))), r"beta: expected shape \(6\(k−1\), 6\)"),
        (lambda: cc.Distribution.beta(np.zeros((6, 5))), r"beta: expected shape \(n, 6\)"),
        (lambda: cc.Distribution.example3(psi="eq14"), "psi: expected 'eq13'"),
        (lambda: cc.Distribution.example3(psi_post=np.zeros((6, 6))), "Ψ post-multiplier: is singular"),
        (lambda: cc.Distribution.example3(psi_post=np.eye(5)), "psi_post: expected a 6"),
        (lambda: cc.Distribution.example2([0.5, 0.5], psi_post=np.eye(12)), r"psi_post: expected a 6×6 matrix"),
    ],
)
def test_bad_distribution_raises_value_error_with_the_reason(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_distribution_for_another_number_of_arms_is_rejected_by_the_chain():
    with pytest.raises(ValueError, match="are for 3 arms, the chain has 2"):
        make_chain(["ur5", "ur5"], cc.Distribution.example2([0.2, 0.3, 0.5]))
    with pytest.raises(ValueError, match="Ψ post-multiplier"):
        make_chain(["ur5", "ur5"], cc.Distribution.example1(psi_post=np.eye(12)))


# --------------------------------------------------------------------------------------------
# ClosedChain: construction, properties, repr, errors


def test_chain_properties(chain):
    assert (chain.k, chain.dof, chain.constraint_dim) == (2, 13, 6)
    assert chain.offsets == [0, 6]
    assert [a.name for a in chain.arms] == ["ur5", "panda"]
    assert [a.dof for a in chain.arms] == [6, 7]
    assert chain.object.mass == BOX_MASS
    np.testing.assert_array_equal(chain.object.box_size, BOX_SIZE)
    _, grasps = chain_geometry(2, COM_OFFSET)
    for ours, given in zip(chain.grasps, grasps):
        np.testing.assert_allclose(ours, given, atol=1e-15)
    np.testing.assert_array_equal(chain.gravity, [0.0, 0.0, -9.81])
    assert chain.distribution == cc.Distribution.example3()


def test_repr_shows_arms_object_and_distribution(chain):
    text = repr(chain)
    assert text.startswith("ClosedChain(k=2, dof=13, arms=[Arm(name='ur5', dof=6), Arm(name='panda', dof=7)]")
    assert "object=RigidObject(mass=3, " in text
    assert text.endswith("distribution=Distribution.example3())")


def test_arms_are_copied_with_the_chain_gravity():
    bases, grasps = chain_geometry(2)
    arms = [shipped_arm("ur5", b) for b in bases]
    g = (0.0, 0.0, -1.62)
    c = cc.ClosedChain(arms, cc.RigidObject.box(1.0, (0.3, 0.3, 0.2)), grasps, gravity=g)
    np.testing.assert_array_equal(c.gravity, g)
    for ours, original in zip(c.arms, arms):
        np.testing.assert_array_equal(ours.gravity_vector, g)
        np.testing.assert_array_equal(original.gravity_vector, [0.0, 0.0, -9.81])
        np.testing.assert_array_equal(ours.base_pose, original.base_pose)
        assert ours is not original


def test_bad_chain_arguments_are_rejected():
    bases, grasps = chain_geometry(2)
    arms = [shipped_arm("ur5", b) for b in bases]
    box = cc.RigidObject.box(1.0, (0.3, 0.3, 0.2))
    with pytest.raises(ValueError, match="at least 2 arms, got 1"):
        cc.ClosedChain(arms[:1], box, grasps[:1])
    with pytest.raises(ValueError, match=r"grasps: expected one per arm \(2\), got 1"):
        cc.ClosedChain(arms, box, grasps[:1])
    with pytest.raises(TypeError, match=r"arms\[1\]: expected a closedchain.Arm, got 'str'"):
        cc.ClosedChain([arms[0], "ur5"], box, grasps)
    not_rigid = grasps[1].copy()
    not_rigid[:3, :3] *= 1.01
    with pytest.raises(ValueError, match=r"grasps\[1\]: expected a rigid transform"):
        cc.ClosedChain(arms, box, [grasps[0], not_rigid])
    with pytest.raises(ValueError, match=r"grasps\[0\]: expected shape \(4, 4\), got \(3, 4\)"):
        cc.ClosedChain(arms, box, [grasps[0][:3], grasps[1]])
    nan = grasps[1].copy()
    nan[0, 3] = np.nan
    with pytest.raises(ValueError, match=r"grasps\[1\]\[0, 3\] is NaN"):
        cc.ClosedChain(arms, box, [grasps[0], nan])
    with pytest.raises(ValueError, match="gravity: expected length 3"):
        cc.ClosedChain(arms, box, grasps, gravity=(0, -9.81))
    short = cc.Arm.from_urdf(URDF_DIR / "prismatic.urdf", "tool")
    assert short.dof < 6
    with pytest.raises(cc.ModelError, match="a rigid grasp needs N_i ≥ 6"):
        cc.ClosedChain([arms[0], short], box, grasps)


def test_moore_penrose_warns_when_the_com_is_off_the_grasp_centroid():
    centred = make_chain(["ur5", "ur5"])
    assert centred.warnings == []
    off = make_chain(["ur5", "ur5"], com_offset=COM_OFFSET)
    assert len(off.warnings) == 1
    assert "Moore–Penrose" in off.warnings[0] and "length unit" in off.warnings[0]
    assert make_chain(["ur5", "ur5"], cc.Distribution.example2([0.5, 0.5]), com_offset=COM_OFFSET).warnings == []


def test_non_squeezing_takes_lever_rule_shares_from_the_grasps():
    # CoM on the grasp line at 1/3 of the way from grasp 1 to grasp 2: shares 2/3, 1/3.
    c = make_chain(["ur5", "ur5"], cc.Distribution.non_squeezing(), com_offset=(-0.05, 0.0, 0.0))
    np.testing.assert_allclose(c.distribution.parameters["shares"], [2.0 / 3.0, 1.0 / 3.0], rtol=1e-8)
    assert repr(c.distribution).startswith("Distribution.non_squeezing([0.666667, 0.333333]")
    assert c.warnings == []
    # CoM off the grasp line: no shares reach it; the chain says so.
    off = make_chain(["ur5", "ur5"], cc.Distribution.non_squeezing(), com_offset=COM_OFFSET)
    assert any("non-squeezing" in w for w in off.warnings)
    # CoM outside the grasp points' hull: no positive shares; give them explicitly.
    with pytest.raises(ValueError, match="outside the hull of the grasp points"):
        make_chain(["ur5", "ur5"], cc.Distribution.non_squeezing(), com_offset=(0.3, 0.0, 0.0))


def test_three_arms_hold_the_object_too():
    c = make_chain(["ur5", "panda", "ur5"], cc.Distribution.example1())
    assert (c.k, c.dof, c.constraint_dim) == (3, 19, 12)
    (q, qd), = random_states(c, 1, seed=4)
    tau = np.random.default_rng(4).uniform(-10, 10, 19)
    r = c.forward_dynamics(q, qd, tau)
    assert r.wrenches.shape == (3, 6) and r.eps.shape == (12,)
    assert rel(r.eps, r.wrenches[1:].reshape(-1)) < 1e-12  # Example 1: ε = [f_c2; f_c3]
    other = c.with_distribution(cc.Distribution.non_squeezing()).forward_dynamics(q, qd, tau)
    assert rel(other.qdd, r.qdd) < 1e-9 and rel(other.wrenches, r.wrenches) < 1e-9
    m = c.matrices(q, qd)
    assert m.Psi.shape == (18, 12) and m.Gamma.shape == (19, 7)
    assert abs(c.squeeze_of(q, c.squeeze_wrenches(q, 7.0, 2, 1), 2, 1) - 7.0) < 1e-12


# --------------------------------------------------------------------------------------------
# Forward dynamics


def test_forward_dynamics_shapes_and_read_only_arrays(chain, state):
    r = chain.forward_dynamics(*state)
    assert isinstance(r, cc.DynamicsResult)
    shapes = {
        "qdd": (13,),
        "eps": (6,),
        "wrenches": (2, 6),
        "motion_wrenches": (2, 6),
        "internal_wrenches": (2, 6),
        "object_acceleration": (6,),
        "Y": (6,),
    }
    for name, shape in shapes.items():
        a = getattr(r, name)
        assert a.shape == shape and a.dtype == np.float64, name
        assert not a.flags.writeable, name
    assert np.isfinite(r.schur_condition) and r.schur_condition >= 1.0
    assert repr(r).startswith("DynamicsResult(N=13, k=2, eps=(6,), schur_condition=")
    assert float(repr(r)[len("DynamicsResult(N=13, k=2, eps=(6,), schur_condition=") : -1]) == pytest.approx(
        r.schur_condition, rel=1e-5
    )
    with pytest.raises(AttributeError):
        r.qdd = np.zeros(13)


def test_forward_dynamics_wrenches_obey_eq14_and_newton_euler(chain, state):
    q, qd, tau = state
    r = chain.forward_dynamics(q, qd, tau)
    m = chain.matrices(q, qd)
    f = r.wrenches.reshape(-1)
    assert rel(r.motion_wrenches + r.internal_wrenches, r.wrenches) < 1e-14
    assert rel(m.L @ f, r.Y) < 1e-12  # the net wrench at the CoM is Y (eq. 4, 7)
    assert rel(m.Phi @ r.Y, r.motion_wrenches.reshape(-1)) < 1e-12  # ΦY
    assert rel(m.Psi @ r.eps, r.internal_wrenches.reshape(-1)) < 1e-12  # Ψε
    assert rel(m.M @ f, r.eps) < 1e-10  # ε = M f (eq. 9)
    # The arms' equations (eq. 2): τ = blockdiag(D_i) q̈ + C + Jᵀ f.
    d_arms = np.zeros((13, 13))
    for arm, off in zip(chain.arms, chain.offsets):
        s = slice(off, off + arm.dof)
        d_arms[s, s] = arm.crba(q[s])
    assert rel(d_arms @ r.qdd + m.C + m.J.T @ f, tau) < 1e-10
    # The grasps stay rigid: A q̈ + Ȧq̇ = 0 (eq. 47).
    assert np.abs(m.A @ r.qdd + m.Adot_qdot).max() < 1e-10


@pytest.mark.parametrize(
    "which, value, match",
    [
        ("q", np.zeros(12), "q: expected length 13, got 12"),
        ("qd", np.zeros((1, 13)), r"qd: expected shape \(13,\), got \(1, 13\)"),
        ("tau", np.r_[np.zeros(3), np.nan, np.zeros(9)], r"tau\[3\] is NaN; every entry must be finite"),
        ("q", [np.inf] + [0.0] * 12, r"q\[0\] is inf"),
    ],
)
def test_forward_dynamics_rejects_bad_arguments(chain, state, which, value, match):
    args = dict(zip(("q", "qd", "tau"), state))
    args[which] = value
    with pytest.raises(ValueError, match=match):
        chain.forward_dynamics(args["q"], args["qd"], args["tau"])


def test_singular_state_raises_dynamics_error():
    c = make_chain(["ur5", "ur5"])
    z = np.zeros(12)  # both UR5s stretched out: J_iw has lost rank
    assert issubclass(cc.DynamicsError, cc.ClosedChainError)
    with pytest.raises(cc.DynamicsError, match="arm 0's Jacobian J_iw has lost rank"):
        c.matrices(z, z)
    m = c.matrices(z, z, reduced=False)
    assert m.B is None and m.Gamma is None and m.reduced_mass is None
    assert np.linalg.matrix_rank(m.A) == 5


def test_forward_dynamics_with_rank_deficient_a_raises_dynamics_error():
    c = make_chain(["ur5", "ur5"])
    z = np.zeros(12)
    with pytest.raises(cc.DynamicsError, match=r"eq. 50"):
        c.forward_dynamics(z, z, z)


def test_calls_from_several_threads_agree_with_serial_calls(chain, states):
    rng = np.random.default_rng(3)
    jobs = [(q, qd, rng.uniform(-10, 10, q.size)) for q, qd in states]
    serial = [chain.forward_dynamics(*j).qdd for j in jobs]
    out = [[None] * len(jobs) for _ in range(4)]

    def work(t):
        for _ in range(20):
            for i, j in enumerate(jobs):
                out[t][i] = chain.forward_dynamics(*j).qdd

    threads = [threading.Thread(target=work, args=(t,)) for t in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for t in range(4):
        for a, b in zip(out[t], serial):
            np.testing.assert_array_equal(a, b)


# --------------------------------------------------------------------------------------------
# Matrices (eq. 7–14, 36–38, 43–47, 51–64)


def test_matrices_have_the_report_shapes(chain, state):
    q, qd, _ = state
    m = chain.matrices(q, qd)
    n, p = 13, 7
    shapes = {
        "L": (6, 12), "L_dot": (6, 12), "Phi": (12, 6), "Phi_dot": (12, 6), "Psi": (12, 6),
        "Psi_dot": (12, 6), "M": (6, 12), "S": (12, 12), "J": (12, n), "J_qdot": (12,),
        "Jdot_qdot": (12,), "Lambda": (6, 6), "K_c": (3, 3), "D": (n, n), "C": (n,), "Hm_qdot": (n,),
        "Hv": (n,), "A": (6, n), "Adot_qdot": (6,), "object_pose": (4, 4), "object_twist": (6,),
        "B": (p, n), "Bdot_qdot": (p,), "Gamma": (n, p), "Upsilon": (n, 6), "nu": (p,),
        "reduced_mass": (p, p),
    }  # fmt: skip
    d = m.as_dict()
    assert set(d) == set(shapes)
    for name, shape in shapes.items():
        assert getattr(m, name).shape == shape, name
        assert d[name] is getattr(m, name)
    assert "Gamma: 13×7" in repr(m)


def test_matrices_satisfy_the_report_identities(chain, state):
    q, qd, _ = state
    m = chain.matrices(q, qd)
    i6, i12 = np.eye(6), np.eye(12)
    assert rel(m.S, np.vstack([m.L, m.M])) == 0.0
    s_inv = np.hstack([m.Phi, m.Psi])
    assert rel(m.S @ s_inv, i12) < 1e-12 and rel(s_inv @ m.S, i12) < 1e-12  # eq. 12
    assert rel(m.L @ m.Phi, i6) < 1e-12 and np.abs(m.L @ m.Psi).max() < 1e-12
    assert rel(m.A, m.Psi.T @ m.J) < 1e-14  # eq. 38
    assert np.abs(m.A @ qd).max() < 1e-12
    assert rel(m.J_qdot, m.J @ qd) < 1e-12
    assert rel(m.object_twist, m.Phi.T @ m.J @ qd) < 1e-12  # eq. 36
    assert rel(m.D, m.D.T) < 1e-14 and np.all(np.linalg.eigvalsh(m.D) > 0)
    x = m.object_pose
    assert rel(x[:3, :3] @ x[:3, :3].T, np.eye(3)) < 1e-12 and rel(x[3], [0, 0, 0, 1]) == 0.0
    assert rel(m.K_c, x[:3, :3] @ chain.object.inertia @ x[:3, :3].T) < 1e-14
    assert rel(m.Lambda[:3, :3], chain.object.mass * np.eye(3)) == 0.0
    # Reduced order (eq. 53–58, 64): [A; B]⁻¹ = [Υ Γ], q̇ = Γν, ν = [object twist; self-motion].
    u = np.vstack([m.A, m.B])
    assert rel(u @ np.hstack([m.Upsilon, m.Gamma]), np.eye(13)) < 1e-10
    assert rel(m.Gamma @ m.nu, qd) < 1e-10
    assert rel(m.nu[:6], m.object_twist) < 1e-12
    assert rel(m.reduced_mass, m.Gamma.T @ m.D @ m.Gamma) < 1e-12


def test_phi_dot_and_psi_dot_are_time_derivatives(chain, state):
    """Φ̇, Ψ̇, L̇ against central differences along q(t) = q + t q̇."""
    q, qd, _ = state
    h = 1e-6
    m = chain.matrices(q, qd)
    plus, minus = chain.matrices(q + h * qd, qd), chain.matrices(q - h * qd, qd)
    for name in ("L", "Phi", "Psi"):
        fd = (getattr(plus, name) - getattr(minus, name)) / (2 * h)
        assert rel(getattr(m, name + "_dot"), fd) < 1e-7, name


def test_delta_is_idempotent_with_rank_n_minus_6(chain, state):
    q, qd, _ = state
    delta = chain.delta(q, qd)
    assert delta.shape == (13, 13)
    assert rel(delta @ delta, delta) < 1e-10
    assert np.linalg.matrix_rank(delta, tol=1e-8) == 13 - 6
    np.testing.assert_array_equal(chain.delta(q), delta)  # Δ depends on q only
    m = chain.matrices(q, qd)
    assert np.abs(delta @ m.A.T).max() < 1e-9  # Δ removes the constraint forces: Δ Aᵀ = 0


# --------------------------------------------------------------------------------------------
# Invariance under the load distribution (DESIGN §3)


def distributions():
    rng = np.random.default_rng(17)
    d = cc.Distribution
    return [
        d.example1(),
        d.example1(psi="eq13"),
        d.example2([0.3, 0.7]),
        d.example3(),
        d.example3(psi="eq21"),
        d.moore_penrose(psi_post=np.eye(6) + 0.3 * rng.normal(size=(6, 6))),
        d.non_squeezing(),
        d.non_squeezing([0.2, 0.8]),
        d.weighted([1.0, 4.0], [np.diag([0.01, 0.02, 0.03]), 0.05 * np.eye(3)]),
        d.beta(rng.normal(size=(6, 6)), "eq21"),
    ]


def test_qdd_and_wrenches_do_not_depend_on_the_distribution(chain, states):
    rng = np.random.default_rng(23)
    chains = [chain.with_distribution(d) for d in distributions()]
    for q, qd in states:
        tau = rng.uniform(-10, 10, q.size)
        ref = chains[0].forward_dynamics(q, qd, tau)
        eps = []
        for c in chains:
            r = c.forward_dynamics(q, qd, tau)
            assert rel(r.qdd, ref.qdd) < 1e-9, c.distribution
            assert rel(r.wrenches, ref.wrenches) < 1e-9, c.distribution
            assert rel(r.Y, ref.Y) < 1e-9, c.distribution
            eps.append(r.eps)
        assert max(rel(e, eps[0]) for e in eps) > 1e-3  # only ε changes


def test_example1_with_eq21_makes_eps_the_wrench_of_arm_2(chain, state):
    r = chain.with_distribution(cc.Distribution.example1()).forward_dynamics(*state)
    assert rel(r.eps, r.wrenches[1]) < 1e-12  # eq. 21–24
    assert np.abs(r.motion_wrenches[1]).max() < 1e-12  # arm 1 carries the motion part


# --------------------------------------------------------------------------------------------
# Internal loads: split, null-space projection, squeeze


def test_squeeze_round_trip(chain, state):
    q, _, _ = state
    w = chain.squeeze_wrenches(q, 20.0)
    assert w.shape == (2, 6)
    assert abs(chain.squeeze_of(q, w) - 20.0) < 1e-12
    assert abs(chain.squeeze_of(q, w.reshape(-1), 1, 0) - 20.0) < 1e-12  # symmetric in i, j
    assert abs(chain.squeeze_of(q, chain.squeeze_wrenches(q, -5.0)) + 5.0) < 1e-12
    np.testing.assert_array_equal(w[:, 3:], 0.0)  # no moments
    # Pushing tool 1 toward tool 2: f_c1 along u = (p_2 − p_1)/‖p_2 − p_1‖.
    p = [a.tool_pose(q[o : o + a.dof])[:3, 3] for a, o in zip(chain.arms, chain.offsets)]
    u = (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])
    assert rel(w[0, :3], 20.0 * u) < 1e-12 and rel(w[1, :3], -20.0 * u) < 1e-12
    # A squeeze is internal: in null(L), untouched by the projection, all "internal" in a split.
    # L f = 0 to rounding: 20 N on ~0.2 m levers (5e-13 relative).
    assert np.abs(chain.matrices(q, np.zeros(13), reduced=False).L @ w.reshape(-1)).max() < 1e-11
    assert rel(chain.null_space_projection(q, w), w) < 1e-12
    motion, internal = chain.split(q, w)
    assert np.abs(motion).max() < 1e-12 and rel(internal, w) < 1e-12


def test_a_commanded_squeeze_changes_only_the_internal_force(chain, state):
    """τ + Jᵀ f_s with f_s a squeeze: the same motion, the wrenches grow by f_s (eq. 2, 14)."""
    q, qd, tau = state
    f_s = chain.squeeze_wrenches(q, 20.0)
    j = chain.matrices(q, qd, reduced=False).J
    r0 = chain.forward_dynamics(q, qd, tau)
    r1 = chain.forward_dynamics(q, qd, tau + j.T @ f_s.reshape(-1))
    assert rel(r1.qdd, r0.qdd) < 1e-10
    assert rel(r1.wrenches, r0.wrenches + f_s) < 1e-10
    assert abs(chain.squeeze_of(q, r1.wrenches) - chain.squeeze_of(q, r0.wrenches) - 20.0) < 1e-9


def test_split_recovers_the_forward_dynamics_parts(chain, state):
    q, qd, tau = state
    r = chain.forward_dynamics(q, qd, tau)
    motion, internal = chain.split(q, r.wrenches)
    assert rel(motion, r.motion_wrenches) < 1e-10 and rel(internal, r.internal_wrenches) < 1e-10
    # The projection does not depend on the distribution; the split does.
    other = chain.with_distribution(cc.Distribution.example1())
    np.testing.assert_allclose(other.null_space_projection(q, r.wrenches), chain.null_space_projection(q, r.wrenches), atol=1e-12)
    assert rel(other.split(q, r.wrenches)[1], internal) > 1e-3


def test_internal_load_helpers_reject_bad_arguments(chain, state):
    q = state[0]
    w = np.zeros((2, 6))
    with pytest.raises(ValueError, match=r"wrenches: expected shape \(2, 6\) \(one wrench \[f; n\] per grasp\) or \(12,\), got \(3, 6\)"):
        chain.split(q, np.zeros((3, 6)))
    with pytest.raises(ValueError, match=r"wrenches\[1, 2\] is NaN"):
        bad = w.copy()
        bad[1, 2] = np.nan
        chain.null_space_projection(q, bad)
    with pytest.raises(ValueError, match=r"needs two different grasps out of 1\.\.=2 \(counted from 1\), got 2 and 2"):
        chain.squeeze_wrenches(q, 1.0, 1, 1)
    with pytest.raises(ValueError, match="got 1 and 3"):
        chain.squeeze_of(q, w, 0, 2)
    with pytest.raises(ValueError, match="a grasp index must be ≥ 0, got -1"):
        chain.squeeze_of(q, w, -1, 0)
    with pytest.raises(ValueError, match="s is NaN"):
        chain.squeeze_wrenches(q, float("nan"))


# --------------------------------------------------------------------------------------------
# Assembly and consistent velocities


def test_assemble_puts_every_tool_at_its_grasp(chain):
    x = pose(rot_rpy(0.1, -0.15, 0.2), (0.03, -0.02, 0.47))
    q = chain.assemble(x)
    assert q.shape == (13,)
    for arm, off, g in zip(chain.arms, chain.offsets, chain.grasps):
        assert rel(arm.tool_pose(q[off : off + arm.dof]) @ g, x) < 1e-10
    assert rel(chain.matrices(q, np.zeros(13), reduced=False).object_pose, x) < 1e-10
    # From a nearby solution as the initial guess, without restarts.
    q2 = chain.assemble(nominal_object_pose(), q0=q, restarts=0)
    assert rel(chain.matrices(q2, np.zeros(13), reduced=False).object_pose, nominal_object_pose()) < 1e-10


def test_unreachable_assembly_names_the_arm_and_the_residual(chain):
    far = pose(np.eye(3), (3.0, 0.0, 0.45))
    with pytest.raises(cc.ModelError, match=r"assembly of arm 1 \('ur5'\).*residual"):
        chain.assemble(far, restarts=2)
    with pytest.raises(ValueError, match="q0: expected length 13, got 12"):
        chain.assemble(nominal_object_pose(), q0=np.zeros(12))
    with pytest.raises(ValueError, match="restarts: must be ≥ 0"):
        chain.assemble(nominal_object_pose(), restarts=-1)
    with pytest.raises(ValueError, match="object_pose: expected a rigid transform"):
        chain.assemble(np.diag([2.0, 1.0, 1.0, 1.0]))


def test_consistent_velocity_is_the_projection_onto_null_a(chain, states):
    q = states[1][0]
    rng = np.random.default_rng(9)
    v0 = rng.normal(size=13)
    v = chain.consistent_velocity(q, v0)
    a = chain.matrices(q, np.zeros(13), reduced=False).A
    assert np.abs(a @ v).max() < 1e-12
    assert rel(chain.consistent_velocity(q, v), v) < 1e-12  # a projection
    # v0 − v ∈ range(Aᵀ): orthogonal to null(A).
    coeff, *_ = np.linalg.lstsq(a.T, v0 - v, rcond=None)
    assert rel(a.T @ coeff, v0 - v) < 1e-10
    with pytest.raises(ValueError, match="qd0: expected length 13"):
        chain.consistent_velocity(q, v0[:5])
