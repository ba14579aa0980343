"""An LQR gain for the default carry from the analytic derivatives of the closed chain's
forward dynamics (issue 15), and their speed-up over finite differences.

At the default scenario's start (the UR5 and the Panda holding the 3 kg box, at rest) the
holding torque τ₀ = −(∂q̈/∂τ)⁺ q̈(τ = 0) makes q̈ = 0. ``ClosedChain.linearize`` gives
δẋ = A δx + B δτ for x = [q; q̇]; on the grasp manifold the motion lives in null(A_c) (A_c the
constraint matrix of eq. 38, q̇ = 0 here so δq̇ stays in null(A_c) too), so with Z an
orthonormal basis of it the reduced model is s = Zᵀδq, ṡ = Zᵀδq̇ (the p = N − 6
pseudovelocities of §6). A discrete LQR (dt = 2 ms, Q = I, R = 1e-2 I) is solved by the
Riccati recursion and its closed loop checked stable. The same A, B by central differences of
``forward_dynamics`` cost 4N + 2N calls; the analytic route one.

    python examples/lqr_carry.py [--out DIR]
"""

import time

import numpy as np

import closedchain as cc
from _common import arguments

arguments(__doc__.split("\n\n")[0])
scenario = cc.load_scenario()
chain = scenario.truth
n = chain.dof
q = np.asarray(scenario.q0, dtype=float)
qd = np.zeros(n)

# Holding torque: q̈ is affine in τ, q̈(τ) = q̈(0) + (∂q̈/∂τ) τ.
d0 = chain.forward_dynamics_derivatives(q, qd, np.zeros(n))
# ∂q̈/∂τ = D⁻¹Δ has rank N − 6: a relative cut-off keeps its numerically zero singular values out.
tau0 = -np.linalg.pinv(d0.dqdd_dtau, rcond=1e-9) @ d0.qdd
qdd_hold = np.linalg.norm(chain.forward_dynamics(q, qd, tau0).qdd)
print(f"holding torque: |q̈| = {qdd_hold:.2e} rad/s²")
assert qdd_hold < 1e-8, "the holding torque must hold the chain"


def linearize_fd(h_q=1e-6, h_v=1e-4, h_t=1.0):
    """A, B by central differences of forward_dynamics (the 2N + 2N + 2N calls a user of a
    library without derivatives would make)."""
    a = np.zeros((2 * n, 2 * n))
    b = np.zeros((2 * n, n))
    a[:n, n:] = np.eye(n)
    for k, e in enumerate(np.eye(n)):
        a[n:, k] = (chain.forward_dynamics(q + h_q * e, qd, tau0).qdd - chain.forward_dynamics(q - h_q * e, qd, tau0).qdd) / (2 * h_q)
        a[n:, n + k] = (chain.forward_dynamics(q, qd + h_v * e, tau0).qdd - chain.forward_dynamics(q, qd - h_v * e, tau0).qdd) / (2 * h_v)
        b[n:, k] = (chain.forward_dynamics(q, qd, tau0 + h_t * e).qdd - chain.forward_dynamics(q, qd, tau0 - h_t * e).qdd) / (2 * h_t)
    return a, b


def best_of(f, repeats=30):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


t_an, (A, B) = best_of(lambda: chain.linearize(q, qd, tau0))
t_fd, (A_fd, B_fd) = best_of(linearize_fd)
err = max(np.abs(A - A_fd).max() / max(1.0, np.abs(A).max()), np.abs(B - B_fd).max() / max(1.0, np.abs(B).max()))
print(f"analytic linearize: {t_an * 1e6:.1f} µs; finite differences ({6 * n} calls): {t_fd * 1e6:.1f} µs; "
      f"speed-up {t_fd / t_an:.1f}x; max relative difference {err:.1e}")

# The reduced model on the grasp manifold.
a_c = chain.matrices(q, qd, reduced=False).A
_, s, vt = np.linalg.svd(a_c)
Z = vt[int(np.sum(s > 1e-10 * s[0])):].T  # N × p, orthonormal basis of null(A_c)
p = Z.shape[1]
Ar = np.block([[np.zeros((p, p)), np.eye(p)], [Z.T @ A[n:, :n] @ Z, Z.T @ A[n:, n:] @ Z]])
Br = np.vstack([np.zeros((p, n)), Z.T @ B[n:]])

# Discrete LQR by the Riccati recursion.
dt = 2e-3
Ad, Bd = np.eye(2 * p) + dt * Ar, dt * Br
Qw, Rw = np.eye(2 * p), 1e-2 * np.eye(n)
P = Qw.copy()
for it in range(20000):
    K = np.linalg.solve(Rw + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    P_next = Qw + Ad.T @ P @ (Ad - Bd @ K)
    if np.abs(P_next - P).max() <= 1e-9 * np.abs(P).max():
        P = P_next
        break
    P = P_next
K = np.linalg.solve(Rw + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
rho_open = max(abs(np.linalg.eigvals(Ad)))
rho = max(abs(np.linalg.eigvals(Ad - Bd @ K)))
print(f"reduced model: p = {p} pseudovelocities; Riccati converged in {it + 1} steps")
print(f"LQR gain K: {K.shape[0]}×{K.shape[1]}; spectral radius open loop {rho_open:.6f}, closed loop {rho:.6f}")
assert rho < 1.0, "the LQR closed loop must be stable"
