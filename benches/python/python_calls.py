"""closedchain's forward dynamics from Python against Pinocchio's, in one process, alternated.

    python benches/python/python_calls.py [--rounds 7] [--batch 1000]

Times, per state, on the UR5 + Panda pair of the tests (tests/python/test_closed_chain_vs_
pinocchio.py builds Pinocchio's loop model: arm 1 carries the object, one 6-D constraint):
  - ``ClosedChain.forward_dynamics`` (one call, arrays in, a result object out),
  - ``pin.constraintDynamics`` (one call, Pinocchio's arrays laid out beforehand),
  - ``ClosedChain.forward_dynamics_batch`` over B states (GIL released, all cores), per state;
  - ``ClosedChain.forward_dynamics_derivatives`` against ``pin.constraintDynamics`` +
    ``pin.computeConstraintDynamicsDerivatives``, each side's three q̈ Jacobians read out.
Each round times every side once, in turn; the medians over rounds are printed as JSON lines
with the ratios ours / Pinocchio and the CPU.
"""

from __future__ import annotations

import os

# numpy's OpenBLAS threads spin for a while after each BLAS call and take the second core from
# the batch's worker threads (measured: 0.72× → 0.41× per state); one BLAS thread, as a batch
# user should set too.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "python"))

from conftest import make_chain, random_states  # noqa: E402
from test_closed_chain_vs_pinocchio import COM_OFFSET, PinChain, the_object  # noqa: E402


def cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def per_call(f, states, repeat: int) -> float:
    t0 = time.perf_counter()
    for _ in range(repeat):
        for s in states:
            f(*s)
    return (time.perf_counter() - t0) / (repeat * len(states))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument(
        "--distribution",
        choices=["example3", "example2"],
        default="example3",
        help="the chain's load distribution: Moore–Penrose (the default of ClosedChain) or equal shares",
    )
    args = ap.parse_args()

    import closedchain as cc

    dist = cc.Distribution.example2([0.5, 0.5]) if args.distribution == "example2" else None
    chain = make_chain(["ur5", "panda"], distribution=dist, obj=the_object(), com_offset=COM_OFFSET)
    pc = PinChain(("ur5", "panda"), chain)
    rng = np.random.default_rng(1)
    states = [(q, qd, rng.uniform(-10, 10, chain.dof)) for q, qd in random_states(chain, 50, seed=2)]
    m, d = pc.model, pc.data
    pin_states = [(pc.vec(q, m.nq, pc.iq), pc.vec(qd, m.nv, pc.iv), pc.vec(t, m.nv, pc.iv)) for q, qd, t in states]
    # The same answer on both sides (else the timing compares different work).
    for (q, qd, t), (qp, vp, tp) in zip(states, pin_states):
        a = pin.constraintDynamics(m, d, qp, vp, tp, pc.cmodels, pc.cdatas, pc.prox)
        assert np.allclose(a[pc.iv], chain.forward_dynamics(q, qd, t).qdd, rtol=1e-7, atol=1e-7)

    reps = max(1, args.batch // len(states))
    bq, bqd, bt = (np.array([s[i] for s in states] * reps) for i in range(3))

    def pin_fd(qp, vp, tp):
        pin.constraintDynamics(m, d, qp, vp, tp, pc.cmodels, pc.cdatas, pc.prox)

    def ours_fdd(q, qd, t):
        r = chain.forward_dynamics_derivatives(q, qd, t)
        return r.dqdd_dq, r.dqdd_dqd, r.dqdd_dtau

    def pin_fdd(qp, vp, tp):
        pin.constraintDynamics(m, d, qp, vp, tp, pc.cmodels, pc.cdatas, pc.prox)
        pin.computeConstraintDynamicsDerivatives(m, d, pc.cmodels, pc.cdatas, pc.prox)
        return d.ddq_dq, d.ddq_dv, d.ddq_dtau

    sides = {
        "ours_forward_dynamics": lambda: per_call(chain.forward_dynamics, states, 20),
        "pin_constraintDynamics": lambda: per_call(pin_fd, pin_states, 20),
        # The derivatives, each side's three q̈ Jacobians read out (issue 15).
        "ours_forward_dynamics_derivatives": lambda: per_call(ours_fdd, states, 5),
        "pin_constraintDynamicsDerivatives": lambda: per_call(pin_fdd, pin_states, 5),
        "ours_forward_dynamics_batch": lambda: per_call(
            lambda: chain.forward_dynamics_batch(bq, bqd, bt), [()], 5
        )
        / len(bq),
    }
    times = {k: [] for k in sides}
    for _ in range(args.rounds):
        for k, f in sides.items():
            times[k].append(f())
    med = {k: statistics.median(v) * 1e9 for k, v in times.items()}
    pin_ns = med["pin_constraintDynamics"]
    out = {
        "cpu": cpu(),
        "pair": "ur5+panda",
        "distribution": args.distribution,
        "batch": len(bq),
        **{f"{k}_ns": round(v, 1) for k, v in med.items()},
        "ratio_single": round(med["ours_forward_dynamics"] / pin_ns, 3),
        "ratio_batch_per_state": round(med["ours_forward_dynamics_batch"] / pin_ns, 3),
        "ratio_derivatives": round(
            med["ours_forward_dynamics_derivatives"] / med["pin_constraintDynamicsDerivatives"], 3
        ),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
