"""closedchain — dynamics and control of robot arms that rigidly hold one object together.

The method is M. A. Unseren's (ORNL/TM-13429, 1997): dynamic load distribution, the
closed-chain joint-space and reduced-order models, and decoupled position / internal-force
control. This package is the Python face of the Rust core ``cc-core``.

Single arm::

    import numpy as np
    import closedchain as cc

    arm = cc.Arm.from_urdf("models/panda.urdf", "panda_hand_tcp")
    q = np.zeros(arm.dof)
    tau = arm.rnea(q, np.zeros(arm.dof), np.zeros(arm.dof))   # gravity torques, (N,)
    D = arm.crba(q)                                            # D(q), (N, N)
    J = arm.jacobian(q)                                        # J_iw, (6, N), world axes

Two arms holding a box::

    arms = [cc.Arm.from_urdf("models/ur5.urdf", "tool0", base_pose=X_W_base1),
            cc.Arm.from_urdf("models/ur5.urdf", "tool0", base_pose=X_W_base2)]
    box = cc.RigidObject.box(3.0, (0.3, 0.3, 0.2))
    chain = cc.ClosedChain(arms, box, grasps=[X_tool1_obj, X_tool2_obj],
                           distribution=cc.Distribution.non_squeezing())
    q = chain.assemble(X_W_obj)                          # IK: both tools at their grasps
    qd = chain.consistent_velocity(q, qd0)               # projection onto null(A), eq. 38
    r = chain.forward_dynamics(q, qd, tau)               # eq. 48–50
    r.qdd, r.eps, r.wrenches                             # (N,), (6(k−1),), (k, 6)
    m = chain.matrices(q, qd)                            # m.L, m.Phi, m.Psi, m.D, m.A, m.Gamma …

Control and simulation::

    sc = cc.load_scenario()                              # the embedded default (UR5 + Panda)
    r = cc.simulate(sc, duration=2.0, log="run.mcap")    # every signal at the log rate
    r.t, r.q, r.object_position, r.wrenches              # (T,), (T, N), (T, 3), (T, k, 6)
    print(r.summary_text)

    ctrl = cc.Controller(sc.controller_chain, gains={"kp_force": 0.5})  # eq. 66–69
    sim = cc.Simulator(sc.truth, sc.q0, dt=sc.dt)                       # eq. 48, RK4, Baumgarte
    path = cc.MinimumJerk(sc.start_pose, [(X_W_goal, 2.0)])
    for i in range(1000):
        pose, twist, acc = path.sample(sim.time)
        sim.step(ctrl.step(sim.q, sim.qd, pose, twist, acc, dt=sim.dt))

Results, logs and plots::

    df = r.to_dataframe()                                # pandas (extra closedchain[pandas])
    r2 = cc.read_log("run.mcap")                         # the same SimulationResult, from a log
    cc.plot(r).savefig("run.png")                        # overview (extra closedchain[plot])
    cc.plot_frame(r, t=1.0).savefig("frame.png")         # arms, object, wrenches in 3-D
    cc.view(r).save("run.html")                          # 3-D replay in the browser (meshcat's three.js)
    # shell: python -m closedchain plot run.mcap -o run.png
    #        python -m closedchain view run.mcap -o run.html

Conventions (``docs/notation.md``): SI units; 6-vectors linear first (twist ``[v; ω]``,
wrench ``[f; n]``); Jacobians in world axes at the tool point (Pinocchio's
LOCAL_WORLD_ALIGNED); gravity a world vector, default ``(0, 0, -9.81)``; arrays are float64.

Errors: a wrong length, shape or a NaN/inf, or a distribution that does not fit, raises
``ValueError`` saying what was expected and what was given; a URDF or model that cannot be
built (or an unreachable assembly) raises :class:`ModelError`; a singular state (an arm at a
kinematic singularity, eq. 50) raises :class:`DynamicsError`; a diverging simulation raises
:class:`SimulationError` (with the step, the time and the reason); all subclass
:class:`ClosedChainError`.
"""

from closedchain._native import (
    Arm,
    ChainMatrices,
    ClosedChain,
    ClosedChainError,
    Contact,
    Controller,
    Distribution,
    DynamicsBatch,
    DynamicsError,
    DynamicsDerivatives,
    DynamicsResult,
    Gains,
    MinimumJerk,
    ModelError,
    OptimalDistributionResult,
    RigidObject,
    Scenario,
    SimulationError,
    Simulator,
    __version__,
    load_scenario,
    load_scenario_string,
)
from closedchain._simulation import SimulationResult, simulate
from closedchain._log import LogIncompleteWarning, read_log, scenario_from_log
from closedchain.plot import plot, plot_frame
from closedchain._sweep import simulate_many
from closedchain.view import View, view

__all__ = [
    "Arm",
    "ChainMatrices",
    "ClosedChain",
    "ClosedChainError",
    "Contact",
    "Controller",
    "Distribution",
    "DynamicsBatch",
    "DynamicsError",
    "DynamicsDerivatives",
    "DynamicsResult",
    "Gains",
    "LogIncompleteWarning",
    "MinimumJerk",
    "ModelError",
    "OptimalDistributionResult",
    "RigidObject",
    "Scenario",
    "SimulationError",
    "SimulationResult",
    "Simulator",
    "View",
    "__version__",
    "load_scenario",
    "load_scenario_string",
    "plot",
    "plot_frame",
    "read_log",
    "scenario_from_log",
    "simulate",
    "simulate_many",
    "view",
]
