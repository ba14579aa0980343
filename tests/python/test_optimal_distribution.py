"""The optimal load distribution (issue 14) against independent solvers.

cvxpy with HiGHS (QPs) and ECOS (SOCPs) — not Clarabel, which the core uses — solves the same
problems posed over the wrenches f directly: L f = Y, τ = RNEA_i(q̈_i) + J_iᵀ f_i, the contact
forces' sum per grasp and the exact cones ‖f − (n·f)n‖ ≤ μ n·f, on random consistent states of
2- and 3-arm chains with q̈ and Y from forward dynamics.

Torques are compared at 1e-7 relative with the exact solution of the KKT equations (numpy, over
f) on the active set the reference solver found, and the KKT multipliers' signs are checked.
The reference solvers' own answers are accurate to ~1e-6 in τ (an interior point's solution
error is about the square root of its objective error), so against them the tests compare the
objective (1e-9 relative), where they are accurate, and the constraints.
"""

import numpy as np
import pytest

import closedchain as cc
from conftest import make_chain, random_states

cp = pytest.importorskip("cvxpy")
pytest.importorskip("ecos")

SOCP = dict(solver="ECOS", abstol=1e-9, reltol=1e-9, feastol=1e-9, max_iters=500)
QP = dict(solver="HIGHS")
REL = 1e-7
OBJ = 1e-9


def chains():
    return [
        ("ur5+panda", make_chain(["ur5", "panda"], cc.Distribution.example2([0.5, 0.5]))),
        ("ur5+panda+ur5", make_chain(["ur5", "panda", "ur5"], cc.Distribution.example3())),
    ]


CHAINS = chains()


def states(chain, count, seed):
    """(q, q̇, q̈, Y): q̈ and Y from forward dynamics under random torques (consistent)."""
    rng = np.random.default_rng(seed)
    out = []
    for q, qd in random_states(chain, count, seed):
        fd = chain.forward_dynamics(q, qd, rng.uniform(-5, 5, chain.dof))
        out.append((q, qd, fd.qdd, fd.Y))
    return out


def arm_terms(chain, q, qd, qdd):
    """τ0 = blockdiag(D_i) q̈ + C (each arm's RNEA), J and L at q."""
    m = chain.matrices(q, qd, reduced=False)
    tau0 = []
    for arm, off in zip(chain.arms, chain.offsets):
        s = slice(off, off + arm.dof)
        tau0.append(arm.rnea(q[s], qd[s], qdd[s]))
    return np.concatenate(tau0), m.J, m.L


def pads(mu, min_normal=0.0):
    """Two parallel-jaw pads at tool y = ±4 cm pushing towards each other, four corners each."""
    out = []
    for side in (1.0, -1.0):
        for dx, dz in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            out.append(cc.Contact([0.015 * dx, 0.04 * side, 0.015 * dz], [0.0, -side, 0.0], mu, min_normal))
    return out


def reference(chain, q, qd, qdd, Y, *, weights=None, limits=None, contacts=None, max_force=None,
              wrench_length=None, relaxed=False, solver=None):
    """The problem over f in cvxpy; with `relaxed`, its phase 1 (the least total violation)."""
    k, n = len(chain.arms), chain.dof
    tau0, J, L = arm_terms(chain, q, qd, qdd)
    f = cp.Variable(6 * k)
    tau = tau0 + J.T @ f
    cons = [L @ f == Y]
    slacks = []

    def soft_le(expr, bound):  # expr ≤ bound (+ σ when relaxed)
        if relaxed:
            s = cp.Variable(expr.shape, nonneg=True)
            slacks.append(s)
            return [expr <= bound + s]
        return [expr <= bound]

    if limits is not None:
        lim = np.asarray(limits, float)
        fin = np.isfinite(lim)
        cons += soft_le(tau[fin], lim[fin]) + soft_le(-tau[fin], lim[fin])
    xs = []
    for i in range(k):
        cs = contacts[i] if contacts is not None else None
        if cs is None:
            if max_force is not None:
                cons += soft_le(cp.norm(f[6 * i:6 * i + 3]), max_force)
            xs.append(None)
            continue
        R = chain.arms[i].tool_pose(q[chain.offsets[i]:chain.offsets[i] + chain.arms[i].dof])[:3, :3]
        x = cp.Variable((len(cs), 3))
        force, moment = 0, 0
        for j, c in enumerate(cs):
            p, nw = R @ c.point, R @ c.normal
            force = force + x[j]
            moment = moment + cp.hstack([p[1] * x[j, 2] - p[2] * x[j, 1], p[2] * x[j, 0] - p[0] * x[j, 2],
                                         p[0] * x[j, 1] - p[1] * x[j, 0]])
            fn = nw @ x[j]
            cons += soft_le(cp.norm(x[j] - fn * nw), c.mu * fn)
            if c.min_normal > 0:
                cons += soft_le(-fn, -c.min_normal)
        balance = cp.hstack([force, moment]) - f[6 * i:6 * i + 6]
        cons += soft_le(balance, 0) + soft_le(-balance, 0) if relaxed else [balance == 0]
        xs.append(x)
    if relaxed:
        obj = cp.Minimize(sum(cp.sum(s) for s in slacks))
    elif wrench_length is not None:
        w = np.tile([1, 1, 1] + [1 / wrench_length ** 2] * 3, k)
        obj = cp.Minimize(0.5 * cp.sum(cp.multiply(w, cp.square(f))))
    else:
        w = np.ones(n) if weights is None else np.asarray(weights)
        obj = cp.Minimize(0.5 * cp.sum(cp.multiply(w, cp.square(tau))))
    prob = cp.Problem(obj, cons)
    prob.solve(**(solver or SOCP))
    return prob, f, tau, xs, tau0, J, L


def rel(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1.0)


def check_feasible(chain, res, q, Y, L, tau0, J, limits=None, contacts=None):
    f = res.wrenches.reshape(-1)
    assert rel(L @ f, Y) < 1e-10
    assert rel(res.tau, tau0 + J.T @ f) < 1e-10
    if limits is not None:
        assert np.all(np.abs(res.tau) <= np.asarray(limits) * (1 + 1e-7))
    for i, cs in enumerate(contacts or []):
        if cs is None:
            assert res.contact_forces[i].shape == (0, 3)
            continue
        R = chain.arms[i].tool_pose(q[chain.offsets[i]:chain.offsets[i] + chain.arms[i].dof])[:3, :3]
        total = np.zeros(6)
        for c, x in zip(cs, res.contact_forces[i]):
            nw = R @ c.normal
            fn = nw @ x
            assert np.linalg.norm(x - fn * nw) <= c.mu * fn + 1e-7 * max(fn, 1.0)
            assert fn >= c.min_normal * (1 - 1e-7)
            total += np.concatenate([x, np.cross(R @ c.point, x)])
        assert rel(total, f[6 * i:6 * i + 6]) < 1e-8


def kkt_solution(tau0, J, L, Y, w, active, limits):
    """The exact minimiser of ½τᵀWτ, τ = τ0 + Jᵀf, s.t. L f = Y and the `active` torque limits
    (joint, sign) as equalities: the KKT equations solved by numpy. Returns f and the multipliers
    of the active limits (≥ 0 at the optimum)."""
    W = np.diag(w)
    JA = np.array([s * J[:, j] for j, s in active]).reshape(-1, J.shape[0]).T
    a, k6 = len(active), J.shape[0]
    K = np.block([
        [J @ W @ J.T, L.T, JA],
        [L, np.zeros((6, 6)), np.zeros((6, a))],
        [JA.T, np.zeros((a, 6)), np.zeros((a, a))],
    ])
    rhs = np.concatenate([-J @ W @ tau0, Y, [limits[j] - s * tau0[j] for j, s in active]])
    sol = np.linalg.solve(K, rhs)
    return sol[:k6], sol[k6 + 6:]


@pytest.mark.parametrize("name,chain", CHAINS, ids=[c[0] for c in CHAINS])
def test_torque_cost_under_limits_matches_the_kkt_solution_and_highs(name, chain):
    n = chain.dof
    bound = 0
    for q, qd, qdd, Y in states(chain, 3, 7):
        free = chain.optimal_distribution(q, qd, qdd, torque_weights=np.ones(n))
        # Tighten the limit of the two largest free torques to 85 %: active constraints.
        limits = np.full(n, 500.0)
        big = np.argsort(-np.abs(free.tau))[:2]
        limits[big] = 0.85 * np.abs(free.tau[big])
        res = chain.optimal_distribution(q, qd, qdd, torque_weights=np.ones(n), torque_limits=limits)
        prob, f, tau, _, tau0, J, L = reference(chain, q, qd, qdd, Y, weights=np.ones(n), limits=limits, solver=QP)
        assert prob.status == "optimal"
        assert res.status == "optimal"
        assert abs(res.cost - prob.value) <= OBJ * abs(prob.value)
        check_feasible(chain, res, q, Y, L, tau0, J, limits=limits)
        # The reference's active set (|τ_j| within 1e-6 of its limit), the exact KKT solution on it.
        t = tau.value
        active = [(j, float(np.sign(t[j]))) for j in range(n) if abs(abs(t[j]) - limits[j]) <= 1e-6 * limits[j]]
        bound += len(active)
        f_kkt, mu = kkt_solution(tau0, J, L, Y, np.ones(n), active, limits)
        tau_kkt = tau0 + J.T @ f_kkt
        assert np.all(mu >= 0), mu
        assert np.all(np.abs(tau_kkt) <= limits * (1 + 1e-9))
        assert rel(res.tau, tau_kkt) < REL, rel(res.tau, tau_kkt)
        assert rel(res.wrenches.reshape(-1), f_kkt) < REL
        names = sorted(res.active_constraints)
        assert names == sorted(f"torque_{'upper' if s > 0 else 'lower'}(joint={j})" for j, s in active)
    assert bound > 0, "the tightened limits bind"


@pytest.mark.parametrize("name,chain", CHAINS, ids=[c[0] for c in CHAINS])
def test_pad_contacts_match_cvxpy(name, chain):
    k = len(chain.arms)
    contacts = [pads(0.5, 2.0) for _ in range(k)]
    contacts[-1] = None  # the last grasp rigid, with a force bound
    for q, qd, qdd, Y in states(chain, 2, 17):
        for cost in ("torque", "wrench"):
            kw = dict(torque_weights=np.ones(chain.dof)) if cost == "torque" else dict(wrench_length=0.1)
            res = chain.optimal_distribution(q, qd, qdd, cost=cost, contacts=contacts, max_force=150.0,
                                             torque_limits="urdf", **kw)
            limits = np.concatenate([a.limits["effort"] for a in chain.arms])
            prob, f, tau, xs, tau0, J, L = reference(
                chain, q, qd, qdd, Y, limits=limits, contacts=contacts, max_force=150.0,
                weights=kw.get("torque_weights"), wrench_length=kw.get("wrench_length"))
            assert prob.status == "optimal" and res.status == "optimal"
            assert abs(res.cost - prob.value) <= OBJ * abs(prob.value), (cost, res.cost, prob.value)
            check_feasible(chain, res, q, Y, L, tau0, J, limits=limits, contacts=contacts)
            assert res.iterations > 0 and res.solve_time > 0


def test_default_torque_weights_are_inverse_squared_urdf_limits():
    name, chain = CHAINS[0]
    q, qd, qdd, Y = states(chain, 1, 27)[0]
    eff = np.concatenate([a.limits["effort"] for a in chain.arms])
    w = np.where(np.isfinite(eff), 1.0 / eff ** 2, 1.0)
    res = chain.optimal_distribution(q, qd, qdd)
    tau0, J, L = arm_terms(chain, q, qd, qdd)
    f_kkt, _ = kkt_solution(tau0, J, L, Y, w, [], None)
    assert rel(res.tau, tau0 + J.T @ f_kkt) < REL


@pytest.mark.parametrize("name,chain", CHAINS, ids=[c[0] for c in CHAINS])
def test_infeasible_cases_agree_and_give_the_least_violation(name, chain):
    q, qd, qdd, Y = states(chain, 1, 37)[0]
    limits = np.full(chain.dof, 0.5)
    res = chain.optimal_distribution(q, qd, qdd, torque_limits=limits)
    prob, *_ = reference(chain, q, qd, qdd, Y, limits=limits)
    assert prob.status == "infeasible"
    assert res.status == "infeasible"
    assert np.all(np.isfinite(res.tau)) and np.all(np.isfinite(res.eps))
    phase1, *_ = reference(chain, q, qd, qdd, Y, limits=limits, relaxed=True)
    assert abs(res.violation - phase1.value) <= 1e-6 * phase1.value, (res.violation, phase1.value)
    assert abs(np.sum(np.maximum(np.abs(res.tau) - limits, 0)) - res.violation) <= 1e-6 * res.violation
    # Frictionless pads cannot hold the box: infeasible in both.
    contacts = [pads(0.0) for _ in chain.arms]
    res = chain.optimal_distribution(q, qd, qdd, contacts=contacts)
    prob, *_ = reference(chain, q, qd, qdd, Y, contacts=contacts)
    # μ = 0 makes each cone a ray: ECOS (some versions) reaches its infeasibility certificate only
    # to reduced accuracy, which cvxpy reports as "infeasible_inaccurate" — still its verdict.
    assert prob.status in ("infeasible", "infeasible_inaccurate"), prob.status
    assert res.status == "infeasible"
    phase1, *_ = reference(chain, q, qd, qdd, Y, contacts=contacts, relaxed=True)
    assert abs(res.violation - phase1.value) <= 1e-6 * max(phase1.value, 1.0), (res.violation, phase1.value)


def test_internal_cost_and_eps_bounds():
    name, chain = CHAINS[0]
    q, qd, qdd, Y = states(chain, 1, 47)[0]
    ref = np.arange(6.0) - 2.5
    res = chain.optimal_distribution(q, qd, qdd, cost="internal", eps_ref=ref)
    assert rel(res.eps, ref) < 1e-8
    upper = np.full(6, np.inf)
    upper[2] = -1.0
    res = chain.optimal_distribution(q, qd, qdd, cost="internal", eps_ref=ref, eps_upper=upper)
    assert abs(res.eps[2] + 1.0) < 1e-7 and rel(np.delete(res.eps, 2), np.delete(ref, 2)) < 1e-7
    assert res.active_constraints == ["eps_upper(index=2)"]


def test_bad_input_raises_value_error_naming_the_entry():
    name, chain = CHAINS[0]
    q, qd, qdd, Y = states(chain, 1, 57)[0]
    with pytest.raises(ValueError, match="normal: has length 0"):
        cc.Contact([0, 0, 0], [0, 0, 0], 0.5)
    with pytest.raises(ValueError, match="mu: is -0.1"):
        cc.Contact([0, 0, 0], [0, 0, 1], -0.1)
    with pytest.raises(ValueError, match="point"):
        cc.Contact([np.nan, 0, 0], [0, 0, 1], 0.5)
    with pytest.raises(ValueError, match="max_normal"):
        cc.Contact([0, 0, 0], [0, 0, 1], 0.5, min_normal=2.0, max_normal=1.0)
    with pytest.raises(ValueError, match="qdd"):
        chain.optimal_distribution(q, qd, qdd[:-1])
    with pytest.raises(ValueError, match="torque_limits: expected length"):
        chain.optimal_distribution(q, qd, qdd, torque_limits=np.ones(3))
    with pytest.raises(ValueError, match="torque_limits"):
        chain.optimal_distribution(q, qd, qdd, torque_limits="effort")
    with pytest.raises(ValueError, match="cost"):
        chain.optimal_distribution(q, qd, qdd, cost="energy")
    with pytest.raises(ValueError, match="contacts: expected one entry per grasp"):
        chain.optimal_distribution(q, qd, qdd, contacts=[pads(0.5)])
    with pytest.raises(ValueError, match=r"contacts\[1\] 2|contacts\[1\]\[2\]"):
        chain.optimal_distribution(q, qd, qdd, contacts=[None, [pads(0.5)[0], pads(0.5)[1], "x"]])
    with pytest.raises(ValueError, match="grasp 0 contacts: is empty"):
        chain.optimal_distribution(q, qd, qdd, contacts=[[], None])
    with pytest.raises(ValueError, match="wrench cost length"):
        chain.optimal_distribution(q, qd, qdd, cost="wrench", wrench_length=-1.0)
    c = cc.Contact([0.1, 0, 0], [0, 0, 1], 0.5, max_normal=10.0)
    assert c.max_normal == 10.0 and c.mu == 0.5 and list(c.point) == [0.1, 0, 0]
    assert "Contact(" in repr(c)
