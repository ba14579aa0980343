"""Control and simulation from Python: the decoupled controller (eq. 66–69), the simulator
(eq. 48 with stabilisation, energy, divergence), minimum-jerk paths, scenarios (loading, bad
input, pickling) and ``simulate`` — its arrays, its summary, and the MCAP log it writes, read
back with the ``mcap`` package (topics, schemas, counts, /tf against forward kinematics,
metadata, attachments), including a run killed by SIGINT.
"""

from __future__ import annotations

import ast
import errno
import json
import os
import pickle
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import closedchain as cc
from conftest import REPO_ROOT, chain_geometry, make_chain, nominal_object_pose, pose, random_states, rot_rpy, shipped_arm

DEFAULT_SCENARIO = REPO_ROOT / "scenarios" / "default.toml"
TOPICS = {
    "/tf": "foxglove.FrameTransforms",
    "/scene": "foxglove.SceneUpdate",
    "/joint_states": "closedchain.JointStates",
    "/object": "closedchain.ObjectState",
    "/wrenches": "closedchain.Wrenches",
    "/diagnostics": "closedchain.Diagnostics",
    "/joints": "foxglove.JointStates",
}
#: Published once per log: each arm's URDF.
DESCRIPTIONS = {f"/robot_description/arm{i}": "foxglove.RobotDescription" for i in (1, 2)}


def rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.linalg.norm(a - b) / max(1.0, np.linalg.norm(b)))


@pytest.fixture(scope="module")
def chain() -> cc.ClosedChain:
    """ur5 + panda (N = 13, one redundant degree of freedom), Example 2 with equal shares."""
    return make_chain(["ur5", "panda"], distribution=cc.Distribution.example2([0.5, 0.5]))


@pytest.fixture(scope="module")
def states(chain):
    return random_states(chain, 4, seed=21, qd_scale=0.5)


@pytest.fixture(scope="module")
def scenario() -> cc.Scenario:
    return cc.load_scenario()


@pytest.fixture(scope="module")
def logged_run(scenario, tmp_path_factory):
    """The default scenario for 1 s, with its MCAP log."""
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    return cc.simulate(scenario, duration=1.0, log=path), path


def per_sample_counts(summary) -> set:
    """The distinct message counts of the per-sample topics (not the robot descriptions)."""
    counts = summary.statistics.channel_message_counts.items()
    return {c for i, c in counts if summary.channels[i].topic not in DESCRIPTIONS}


def read_log(path: Path):
    """(summary, {topic: [(log_time, decoded message)]}, metadata {name: dict}, attachments)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = {}
        for schema, channel, message in reader.iter_messages():
            assert schema is not None
            assert channel.message_encoding == "json"
            messages.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = {a.name: bytes(a.data) for a in reader.iter_attachments()}
    return summary, messages, metadata, attachments


def homogeneous(translation, rotation) -> np.ndarray:
    x, y, z, w = (rotation[k] for k in "xyzw")
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    return pose(r, [translation[k] for k in "xyz"])


def world_poses(tf_message) -> dict:
    """X_W_frame of every frame of one /tf message, by composing parent → child transforms."""
    parent = {}
    for t in tf_message["transforms"]:
        parent[t["child_frame_id"]] = (t["parent_frame_id"], homogeneous(t["translation"], t["rotation"]))
    out = {"world": np.eye(4)}

    def resolve(frame):
        if frame not in out:
            p, x = parent[frame]
            out[frame] = resolve(p) @ x
        return out[frame]

    for frame in parent:
        resolve(frame)
    return out


# --------------------------------------------------------------------------------------------
# Package surface

CLASSES = ["Gains", "Controller", "Simulator", "MinimumJerk", "Scenario"]


def test_stubs_name_exactly_the_public_members_of_the_new_classes_with_docstrings():
    tree = ast.parse((Path(cc.__file__).parent / "_native.pyi").read_text())
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    for name in CLASSES:
        members = [n for n in classes[name].body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")]
        assert {n.name for n in members} == {m for m in dir(getattr(cc, name)) if not m.startswith("_")}, name
        for n in members:
            assert ast.get_docstring(n), f"{name}.{n.name} has no docstring in the stub"
        assert ast.get_docstring(classes[name]), name
    for name in ["load_scenario", "load_scenario_string", "_simulate"]:
        assert ast.get_docstring(functions[name]), name
    assert ast.get_docstring(classes["SimulationError"])


def test_new_names_are_exported_and_simulation_error_is_a_closed_chain_error():
    for name in CLASSES + ["SimulationError", "SimulationResult", "simulate", "load_scenario", "load_scenario_string"]:
        assert name in cc.__all__ and hasattr(cc, name), name
    assert issubclass(cc.SimulationError, cc.ClosedChainError)
    assert cc.SimulationError.__module__ == "closedchain"
    assert cc.SimulationError.step is None and cc.SimulationError.result is None
    for name in CLASSES:
        assert getattr(cc, name).__module__ == "closedchain._native"


# --------------------------------------------------------------------------------------------
# Gains and the controller


def test_gains_default_to_the_cores_and_pickle(scenario):
    g = cc.Gains()
    assert g.as_dict() == {
        "kp_position": 100.0,
        "kd_position": 20.0,
        "kp_orientation": 100.0,
        "kd_orientation": 20.0,
        "k_null": 10.0,
        "k_posture": 0.0,
        "kp_force": 0.0,
        "ki_force": 0.0,
    }
    # A scenario without [controller] takes the core's defaults: the same numbers.
    text = re.sub(r"\[controller\][^\[]*", "", scenario.text)
    assert cc.load_scenario_string(text, base_dir=None).gains == g
    h = g.replace(kp_force=0.5, ki_force=20.0)
    assert (h.kp_force, h.ki_force, h.kp_position) == (0.5, 20.0, 100.0)
    assert pickle.loads(pickle.dumps(h)) == h
    assert "kp_force=0.5" in repr(h)
    assert scenario.gains == cc.Gains(k_posture=4.0, kp_force=0.5, ki_force=20.0)


@pytest.mark.parametrize(
    "gains, error, match",
    [
        ({"kp": 1.0}, ValueError, "unknown gain 'kp'"),
        ({"kp_position": -1.0}, ValueError, "kp_position is -1"),
        ({"kd_position": float("nan")}, ValueError, "kd_position is NaN"),
        ([1.0, 2.0], TypeError, "gains: expected a closedchain.Gains, a dict or None"),
    ],
)
def test_bad_gains_are_rejected(chain, gains, error, match):
    with pytest.raises(error, match=re.escape(match)):
        cc.Controller(chain, gains=gains)


def test_perfect_model_decouples_object_motion_and_internal_force(chain, states):
    """With the controller's model equal to the truth, ν̇ = B q̈ + Ḃ q̇ = τ_pˢ (eq. 68) and
    ε = τ_fˢ (eq. 69) to rounding, for an arbitrary reference and ε_d."""
    rng = np.random.default_rng(3)
    ctrl = cc.Controller(chain, gains={"k_posture": 2.0}, posture=states[0][0])
    for q, qd in states:
        ctrl.reset()  # a fresh null-space basis, as matrices() picks one
        x_d = pose(rot_rpy(*rng.uniform(-0.1, 0.1, 3)), nominal_object_pose()[:3, 3] + rng.uniform(-0.02, 0.02, 3))
        twist, acc = rng.uniform(-0.2, 0.2, 6), rng.uniform(-1.0, 1.0, 6)
        eps_d = rng.uniform(-10.0, 10.0, chain.constraint_dim)
        tau = ctrl.step(q, qd, x_d, twist, acc, eps_d=eps_d, dt=1e-3)
        assert tau.shape == (chain.dof,)
        r = chain.forward_dynamics(q, qd, tau)
        m = chain.matrices(q, qd)
        nu_dot = m.B @ r.qdd + m.Bdot_qdot
        assert rel(nu_dot, ctrl.tau_p) < 1e-9
        assert rel(r.eps, ctrl.tau_f) < 1e-9
        assert rel(ctrl.eps_desired, eps_d) == 0.0
        # The object servo: a_d + K_d (ν_d − ν) + K_p e, with ν the object twist.
        e = ctrl.pose_error
        assert e.shape == (6,)
        assert rel(ctrl.tau_p[:6], acc + 20.0 * (twist - m.nu[:6]) + 100.0 * e) < 1e-12


def test_internal_wrench_reference_is_commanded_as_m_f(chain, states):
    q, qd = states[1]
    f_d = chain.squeeze_wrenches(q, 20.0)
    ctrl = cc.Controller(chain)
    tau = ctrl.step(q, qd, nominal_object_pose(), internal_wrenches=f_d)
    m = chain.matrices(q, qd, reduced=False)
    assert rel(ctrl.eps_desired, m.M @ f_d.ravel()) < 1e-12
    r = chain.forward_dynamics(q, qd, tau)
    # The true internal wrenches are the commanded squeeze (a perfect model).
    assert rel(r.internal_wrenches, f_d) < 1e-9


def test_force_feedback_acts_on_the_measured_eps(chain, states):
    q, qd = states[2]
    ctrl = cc.Controller(chain, gains={"kp_force": 0.5, "ki_force": 10.0})
    eps_d = np.zeros(chain.constraint_dim)
    f_m = chain.squeeze_wrenches(q, 5.0)
    ctrl.step(q, qd, nominal_object_pose(), eps_d=eps_d, measured_wrenches=f_m, dt=0.01)
    eps_m = chain.matrices(q, qd, reduced=False).M @ f_m.ravel()
    assert rel(ctrl.eps_measured, eps_m) < 1e-12
    err = eps_d - eps_m
    assert rel(ctrl.tau_f, eps_d + 0.5 * err + 10.0 * err * 0.01) < 1e-12
    ctrl.reset()
    ctrl.step(q, qd, nominal_object_pose(), eps_d=eps_d)
    assert np.all(ctrl.eps_measured == 0.0) and rel(ctrl.tau_f, eps_d) == 0.0


def test_saturation_clamps_to_the_effort_limits(chain, states):
    q, qd = states[0]
    far = pose(np.eye(3), nominal_object_pose()[:3, 3] + [0.0, 0.0, 0.5])
    effort = np.concatenate([a.limits["effort"] for a in chain.arms])
    loose = cc.Controller(chain, gains={"kp_position": 1e5})
    tau = loose.step(q, qd, far)
    assert loose.limit_violations > 0 and loose.max_effort_ratio > 1.0
    tight = cc.Controller(chain, gains={"kp_position": 1e5}, saturate=True)
    tau_sat = tight.step(q, qd, far)
    assert np.all(np.abs(tau_sat) <= effort * (1 + 1e-12))
    assert np.allclose(tau_sat, np.clip(tau, -effort, effort))
    assert tight.saturate and not loose.saturate


@pytest.mark.parametrize(
    "change, match",
    [
        ({"q": np.zeros(12)}, "q: expected length 13, got 12"),
        ({"qd": [np.nan] * 13}, "qd[0] is NaN"),
        ({"pose": np.eye(3)}, "pose: expected shape (4, 4), got (3, 3)"),
        ({"pose": np.diag([2.0, 1.0, 1.0, 1.0])}, "pose: expected a rigid transform"),
        ({"twist": np.zeros(5)}, "twist: expected length 6, got 5"),
        ({"eps_d": np.zeros(6), "internal_wrenches": np.zeros((2, 6))}, "not both"),
        ({"eps_d": np.zeros(12)}, "eps_d: expected length 6, got 12"),
        ({"measured_wrenches": np.zeros((3, 6))}, "measured_wrenches: expected shape (2, 6)"),
        ({"dt": 0.0}, "dt is 0"),
    ],
)
def test_controller_step_rejects_bad_arguments(chain, states, change, match):
    q, qd = states[0]
    args = {"q": q, "qd": qd, "pose": nominal_object_pose(), **change}
    with pytest.raises(ValueError, match=re.escape(match)):
        cc.Controller(chain).step(**args)


def test_after_a_step_that_raised_the_last_steps_values_are_none(chain, states):
    """A step that raises (here at the UR5's wrist singularity, found half-way) leaves no value
    of a last step, never one of two states; the next step that succeeds has them all."""
    q, qd = states[0]
    ctrl = cc.Controller(chain)
    ctrl.step(q, qd, nominal_object_pose())
    names = ("tau_p", "tau_f", "eps_desired", "eps_measured", "pose_error", "limit_violations", "max_effort_ratio")
    assert all(getattr(ctrl, name) is not None for name in names)
    singular = np.array(q, dtype=float)
    singular[4] = 0.0
    with pytest.raises(cc.DynamicsError, match="singular"):
        ctrl.step(singular, qd, nominal_object_pose())
    assert [name for name in names if getattr(ctrl, name) is not None] == []
    ctrl.step(q, qd, nominal_object_pose())
    assert ctrl.tau_p.shape == (7,) and ctrl.limit_violations is not None


def test_controller_properties(chain):
    ctrl = cc.Controller(chain, posture=np.zeros(13))
    assert (ctrl.dof, ctrl.k) == (13, 2)
    assert ctrl.tau_p.shape == (7,) and ctrl.tau_f.shape == (6,)
    assert ctrl.posture is not None and ctrl.posture.shape == (13,)
    assert ctrl.gains == cc.Gains() and ctrl.integral_limit == 1000.0
    assert "Controller(k=2, dof=13" in repr(ctrl)
    with pytest.raises(ValueError, match=re.escape("posture: expected length 13, got 3")):
        cc.Controller(chain, posture=np.zeros(3))


# --------------------------------------------------------------------------------------------
# Simulator


def zero_gravity_chain() -> cc.ClosedChain:
    bases, grasps = chain_geometry(2)
    arms = [shipped_arm(n, b) for n, b in zip(["ur5", "panda"], bases)]
    return cc.ClosedChain(arms, cc.RigidObject.box(3.0, (0.3, 0.3, 0.2)), grasps, gravity=np.zeros(3))


@pytest.mark.parametrize("baumgarte", [None, (20.0, 1.0)])
def test_passive_zero_gravity_chain_conserves_energy(baumgarte):
    """No gravity, no torque: E = T is constant; RK4 at 1 ms keeps it to ~1e-15 relative over
    0.5 s, and stabilisation (which only acts on the ~1e-13 grasp drift) changes little."""
    chain = zero_gravity_chain()
    q0 = chain.assemble(nominal_object_pose(), restarts=40)
    qd0 = chain.consistent_velocity(q0, np.random.default_rng(1).uniform(-1.0, 1.0, chain.dof))
    sim = cc.Simulator(chain, q0, qd0, dt=1e-3, baumgarte=baumgarte)
    e0 = sim.energy
    assert e0 > 0.1
    tau = np.zeros(chain.dof)
    worst = 0.0
    for _ in range(500):
        sim.step(tau)
        worst = max(worst, abs(sim.energy - e0))
    assert sim.steps == 500 and sim.time == pytest.approx(0.5, abs=1e-12)
    assert sim.work == 0.0
    assert sim.energy_balance == pytest.approx(sim.energy - e0, abs=1e-12)
    assert worst / e0 < 1e-10, worst / e0
    m, rad = sim.grasp_error
    assert m < 1e-10 and rad < 1e-10
    # reset: back to the start, the same trajectory again.
    q_end = sim.q
    sim.reset(q0, qd0)
    assert (sim.time, sim.steps, sim.work) == (0.0, 0, 0.0)
    assert sim.energy_balance == pytest.approx(0.0, abs=1e-15)
    for _ in range(500):
        sim.step(tau)
    assert np.array_equal(sim.q, q_end)


def test_rk4_drifts_less_than_semi_implicit_euler():
    chain = zero_gravity_chain()
    q0 = chain.assemble(nominal_object_pose(), restarts=40)
    qd0 = chain.consistent_velocity(q0, np.random.default_rng(2).uniform(-0.5, 0.5, chain.dof))
    drift = {}
    for integrator in ["rk4", "semi_implicit_euler"]:
        sim = cc.Simulator(chain, q0, qd0, dt=2e-3, integrator=integrator, baumgarte=None)
        assert sim.integrator == integrator
        e0 = sim.energy
        for _ in range(200):
            sim.step(np.zeros(chain.dof))
        drift[integrator] = abs(sim.energy - e0) / e0
    assert drift["rk4"] < 1e-3 * drift["semi_implicit_euler"], drift


def test_evaluate_is_the_forward_dynamics_at_a_consistent_state(chain, states):
    q, qd = states[0]
    tau = np.random.default_rng(4).uniform(-5.0, 5.0, chain.dof)
    sim = cc.Simulator(chain, q, qd, baumgarte=None)
    r = sim.evaluate(tau)
    ref = chain.forward_dynamics(q, qd, tau)
    assert rel(r.qdd, ref.qdd) < 1e-9
    assert rel(r.wrenches, ref.wrenches) < 1e-9
    assert r.wrenches.shape == (2, 6) and r.eps.shape == (6,)


def test_torque_driven_divergence_raises_simulation_error(chain, states):
    q, qd = states[0]
    sim = cc.Simulator(chain, q, qd)
    with pytest.raises(cc.SimulationError) as info:
        for _ in range(1000):
            sim.step(np.full(chain.dof, 1e4))
    e = info.value
    assert isinstance(e, cc.ClosedChainError)
    assert isinstance(e.step, int) and e.step >= 1
    assert isinstance(e.time, float) and e.time > 0.0
    assert e.reason
    message = str(e)
    assert f"step {e.step}" in message and "t = " in message and e.reason in message


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"integrator": "euler4"}, "integrator: expected 'rk4' or 'semi_implicit_euler'"),
        ({"dt": 0.0}, "simulation dt"),
        ({"dt": float("inf")}, "dt is inf"),
        ({"substeps": 0}, "substeps"),
        ({"baumgarte": (-1.0, 1.0)}, "baumgarte"),
        ({"max_joint_rate": 0.0}, "max_joint_rate is 0"),
        ({"q0": np.zeros(12)}, "q0: expected length 13, got 12"),
        ({"qd0": np.full(13, np.inf)}, "qd0[0] is inf"),
    ],
)
def test_simulator_rejects_bad_arguments(chain, states, kwargs, match):
    args = {"q0": states[0][0], **kwargs}
    with pytest.raises(ValueError, match=re.escape(match)):
        cc.Simulator(chain, **args)


def test_simulator_rejects_bad_torques(chain, states):
    sim = cc.Simulator(chain, states[0][0])
    with pytest.raises(ValueError, match=re.escape("tau: expected length 13, got 2")):
        sim.step([0.0, 0.0])
    assert "Simulator(dof=13" in repr(sim) and sim.baumgarte == (20.0, 1.0)


# --------------------------------------------------------------------------------------------
# Minimum-jerk paths


def test_minimum_jerk_passes_its_waypoints_at_rest_and_its_twist_is_the_derivative():
    start = nominal_object_pose()
    goal = pose(rot_rpy(0.1, -0.2, 0.3), [0.1, 0.05, 0.6])
    path = cc.MinimumJerk(start, [(goal, 2.0), (start, 1.0)])
    assert path.duration == 3.0
    assert np.allclose(path.start_pose, start)
    for t, x in [(0.0, start), (2.0, goal), (3.0, start), (10.0, start)]:
        p, v, a = path.sample(t)
        assert np.allclose(p, x, atol=1e-12) and np.allclose(v, 0.0, atol=1e-12), t
    h = 1e-6
    for t in [0.3, 1.1, 2.4]:
        (p0, _, _), (p, v, a), (p1, _, _) = path.sample(t - h), path.sample(t), path.sample(t + h)
        assert np.allclose((p1[:3, 3] - p0[:3, 3]) / (2 * h), v[:3], atol=1e-7)
        w = (p1[:3, :3] - p0[:3, :3]) / (2 * h) @ p[:3, :3].T  # [ω]×
        assert np.allclose([w[2, 1], w[0, 2], w[1, 0]], v[3:], atol=1e-7)
        (_, v0, _), (_, v1, _) = path.sample(t - h), path.sample(t + h)
        assert np.allclose((v1 - v0) / (2 * h), a, atol=1e-6)


def test_minimum_jerk_rejects_bad_waypoints():
    start = nominal_object_pose()
    with pytest.raises(ValueError, match=re.escape("waypoints[0] duration is 0")):
        cc.MinimumJerk(start, [(start, 0.0)])
    with pytest.raises(TypeError, match=re.escape("waypoints[1]: expected a (pose (4, 4), duration s) pair")):
        cc.MinimumJerk(start, [(start, 1.0), start])
    with pytest.raises(ValueError, match=re.escape("start_pose: expected shape (4, 4)")):
        cc.MinimumJerk(np.eye(3))


# --------------------------------------------------------------------------------------------
# Scenarios


def test_default_scenario_properties(scenario):
    assert scenario.name.startswith("default carry")
    assert scenario.label == "<embedded default>" and scenario.base_dir is None
    assert (scenario.truth.k, scenario.truth.dof) == (2, 13)
    assert scenario.controller_chain.dof == 13
    assert scenario.q0.shape == (13,)
    assert (scenario.duration, scenario.dt, scenario.log_rate) == (6.0, 0.002, 100.0)
    assert (scenario.substeps, scenario.integrator, scenario.baumgarte) == (1, "rk4", (20.0, 1.0))
    assert scenario.internal_force == {"squeeze": 20.0, "between": (1, 2)}
    assert set(scenario.urdfs) == {"ur5.urdf", "panda.urdf"}
    assert scenario.trajectory.duration == pytest.approx(5.5)
    assert np.allclose(scenario.start_pose, nominal_object_pose())
    assert scenario.truth.distribution == cc.Distribution.example2([0.5, 0.5])
    assert "Scenario(name='default carry" in repr(scenario)
    # q0 is assembled: every grasp holds.
    m, rad = scenario.simulator().grasp_error
    assert m < 1e-10 and rad < 1e-10
    assert scenario.controller().posture is not None


def test_scenario_file_resolves_urdfs_next_to_it_and_pickles_from_anywhere(tmp_path, monkeypatch):
    sc = cc.load_scenario(DEFAULT_SCENARIO)
    assert sc.label == str(DEFAULT_SCENARIO)
    assert Path(sc.base_dir) == DEFAULT_SCENARIO.parent
    monkeypatch.chdir(tmp_path)
    again = pickle.loads(pickle.dumps(sc))
    assert (again.text, again.label, again.base_dir, again.name) == (sc.text, sc.label, sc.base_dir, sc.name)
    assert np.array_equal(again.q0, sc.q0)


def test_pickling_a_scenario_round_trips(scenario):
    again = pickle.loads(pickle.dumps(scenario))
    assert isinstance(again, cc.Scenario)
    assert (again.text, again.name, again.label, again.base_dir) == (
        scenario.text,
        scenario.name,
        scenario.label,
        scenario.base_dir,
    )
    assert np.array_equal(again.q0, scenario.q0)
    assert again.gains == scenario.gains
    s = cc.load_scenario_string(DEFAULT_SCENARIO.read_text(), base_dir=DEFAULT_SCENARIO.parent)
    assert np.array_equal(pickle.loads(pickle.dumps(s)).q0, s.q0)


def edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


@pytest.mark.parametrize(
    "old, new, key",
    [
        ('integrator = "rk4"', 'integrator = "leapfrog"', "simulation.integrator"),
        ("rate = 100.0", "rate = -1.0", "log.rate"),
        ('kind = "example2"', 'kind = "bogus"', "distribution.kind"),
        ("kp_position = 100.0", "kp_position = -5.0", "controller.kp_position"),
        ('urdf = "../models/ur5.urdf"', 'urdf = "../models/nope.urdf"', "arms[0].urdf"),
        ('tip = "tool0"', 'tip = "no_such_link"', "arms[0]"),
        ("duration = 1.5", "duration = 0.0", "trajectory.waypoints[0].duration"),
        ("squeeze = 20.0", "squeeze = 20.0\nbetween = [1, 3]", "internal_force.between"),
        ("mass = 3.0", "mass = 3.0\ncolour = 1", "scenario"),
        ("xyz = [0.0, 0.0, 0.45]", "xyz = [0.0, 0.0, 5.0]", "initial assembly"),
    ],
)
def test_bad_scenarios_raise_model_error_naming_the_key(old, new, key):
    text = edit(DEFAULT_SCENARIO.read_text(), old, new)
    with pytest.raises(cc.ModelError) as info:
        cc.load_scenario_string(text, base_dir=DEFAULT_SCENARIO.parent)
    assert str(info.value).startswith(f"<string>: {key}"), str(info.value)


def test_missing_scenario_file_raises_model_error(tmp_path):
    with pytest.raises(cc.ModelError, match="cannot be read"):
        cc.load_scenario(tmp_path / "missing.toml")
    with pytest.raises(cc.ModelError, match=re.escape("no embedded URDF named 'nope.urdf'")):
        cc.load_scenario_string(edit(DEFAULT_SCENARIO.read_text(), "ur5.urdf", "nope.urdf"), base_dir=None)


# --------------------------------------------------------------------------------------------
# simulate


def test_simulate_returns_every_signal_with_consistent_shapes(logged_run, scenario):
    r, _ = logged_run
    t = r.samples
    assert t == 101  # 1 s at 100 Hz, and the final instant t = 1 s
    assert np.allclose(r.t, np.arange(t) / scenario.log_rate, atol=1e-9)
    assert r.t[-1] == pytest.approx(1.0, abs=1e-12)
    n, k = 13, 2
    shapes = {
        "q": (t, n),
        "qd": (t, n),
        "tau_commanded": (t, n),
        "tau_applied": (t, n),
        "object_position": (t, 3),
        "object_orientation": (t, 4),
        "object_twist": (t, 6),
        "desired_position": (t, 3),
        "desired_orientation": (t, 4),
        "desired_twist": (t, 6),
        "desired_acceleration": (t, 6),
        "pose_error": (t, 6),
        "wrenches": (t, k, 6),
        "motion_wrenches": (t, k, 6),
        "internal_wrenches": (t, k, 6),
        "eps": (t, 6 * (k - 1)),
        "eps_desired": (t, 6 * (k - 1)),
        "friction_margins": (t, 0),  # the default scenario declares no contacts
    }
    signals = r.signals()
    assert list(signals)[0] == "t" and len(signals) == 29
    for name, a in signals.items():
        assert a.shape == shapes.get(name, (t,)), name
        assert not a.flags.writeable, name
        assert np.all(np.isfinite(a)), name
    assert r.torque_limit_violations.dtype == np.int64
    assert r.optimal_infeasible_steps.dtype == np.int64
    assert len(r.joint_names) == n and r.joint_names[0].startswith("arm1/") and r.joint_names[-1].startswith("arm2/")
    # Quaternions are unit with w ≥ 0; wrenches split into their parts.
    assert np.allclose(np.linalg.norm(r.object_orientation, axis=1), 1.0)
    assert np.all(r.object_orientation[:, 3] >= 0.0)
    assert np.allclose(r.motion_wrenches + r.internal_wrenches, r.wrenches, atol=1e-9)
    assert np.allclose(r.desired_position[0], scenario.start_pose[:3, 3])
    # The object pose is arm 1's tool pose times its grasp (up to the grasp drift).
    arm1 = scenario.truth.arms[0]
    for i in [0, 50, 99]:
        x = arm1.tool_pose(r.q[i, :6]) @ scenario.truth.grasps[0]
        assert np.allclose(x[:3, 3], r.object_position[i], atol=1e-9)


def test_simulate_tracks_the_path_and_summarises_the_run(logged_run):
    r, path = logged_run
    assert r.stopped is None and r.log == path
    assert np.max(np.linalg.norm(r.pose_error[:, :3], axis=1)) < 5e-3
    assert np.max(np.linalg.norm(r.pose_error[:, 3:], axis=1)) < 2e-2
    assert np.max(r.grasp_error_m) < 1e-6
    s = r.summary
    assert set(s) == {
        "name", "steps", "sim_time", "wall_time", "real_time_factor", "position_error_rms",
        "position_error_max", "rotation_error_rms", "rotation_error_max", "eps_error_rms",
        "eps_error_max", "grasp_drift_m", "grasp_drift_rad", "energy_balance_final",
        "energy_balance_max", "work", "torque_peaks", "steps_over_limit", "torque_ratio_max",
        "friction_margin_min", "optimal_infeasible_steps", "control_step_ns_mean",
        "control_step_ns_max", "stopped",
    }  # fmt: skip
    # The one list of them, in the core, in its order.
    assert tuple(s) == cc._native.SUMMARY_FIELDS
    assert s["steps"] == 500 and s["sim_time"] == pytest.approx(1.0)
    assert s["position_error_max"] >= np.max(np.linalg.norm(r.pose_error[:, :3], axis=1)) - 1e-12
    assert len(s["torque_peaks"]) == 2
    assert s["torque_ratio_max"] == pytest.approx(max(ratio for _, ratio in s["torque_peaks"]), rel=1e-12)
    assert s["friction_margin_min"] is None and s["optimal_infeasible_steps"] == 0
    assert str(r) == r.summary_text and "tracking error, position" in r.summary_text
    assert "SimulationResult(name='default carry" in repr(r)


def test_log_has_the_topics_schemas_and_one_message_per_sample(logged_run, scenario):
    r, path = logged_run
    summary, messages, metadata, attachments = read_log(path)
    assert summary is not None
    channels = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert channels == {**TOPICS, **DESCRIPTIONS}
    counts = {summary.channels[i].topic: c for i, c in summary.statistics.channel_message_counts.items()}
    assert counts == {**{topic: r.samples for topic in TOPICS}, **{topic: 1 for topic in DESCRIPTIONS}}
    for topic in TOPICS:
        times = [lt for lt, _ in messages[topic]]
        assert np.allclose(np.array(times) * 1e-9, r.t, atol=1e-9), topic
    assert metadata["scenario"]["toml"] == scenario.text
    assert attachments == {n: t.encode() for n, t in scenario.urdfs.items()}


def test_logged_signals_equal_the_returned_arrays(logged_run):
    r, path = logged_run
    _, messages, _, _ = read_log(path)
    for i, (_, m) in enumerate(messages["/joint_states"]):
        assert np.allclose(m["position"], r.q[i], rtol=0, atol=1e-12)
        assert np.allclose(m["effort_applied"], r.tau_applied[i], rtol=0, atol=1e-9)
    assert messages["/joint_states"][0][1]["name"] == r.joint_names
    xyzw = lambda q: [q[k] for k in "xyzw"]  # noqa: E731
    for i, (_, m) in enumerate(messages["/object"]):
        assert np.allclose(m["position"], r.object_position[i], atol=1e-12)
        assert np.allclose(xyzw(m["orientation"]), r.object_orientation[i], atol=1e-12)
        assert np.allclose(m["twist"], r.object_twist[i], atol=1e-12)
        assert np.allclose(m["desired_position"], r.desired_position[i], atol=1e-12)
        assert np.allclose(xyzw(m["desired_orientation"]), r.desired_orientation[i], atol=1e-12)
        assert np.allclose(m["desired_twist"], r.desired_twist[i], atol=1e-12)
        assert np.allclose(m["pose_error"], r.pose_error[i], atol=1e-12)
    for i, (_, m) in enumerate(messages["/wrenches"]):
        assert np.allclose(m["total"], r.wrenches[i].ravel(), atol=1e-9)
        assert np.allclose(m["motion"], r.motion_wrenches[i].ravel(), atol=1e-9)
        assert np.allclose(m["internal"], r.internal_wrenches[i].ravel(), atol=1e-9)
        assert np.allclose(m["eps"], r.eps[i], atol=1e-9)
        assert np.allclose(m["eps_desired"], r.eps_desired[i], atol=1e-9)
    for i, (_, m) in enumerate(messages["/diagnostics"]):
        for name in ["grasp_error_m", "grasp_error_rad", "a_qdot_norm", "energy_balance", "energy"]:
            assert m[name] == pytest.approx(getattr(r, name)[i], rel=1e-12, abs=1e-15), name
        assert m["schur_condition"] == pytest.approx(r.schur_condition[i], rel=1e-12)
        assert m["control_step_ns"] == pytest.approx(r.control_step_ns[i])
        assert m["torque_limit_violations"] == r.torque_limit_violations[i]
        assert m["torque_ratio"] == pytest.approx(r.torque_ratio[i], rel=1e-12)
        assert m["friction_margins"] == [] and r.friction_margins.shape[1] == 0
        assert m["optimal_infeasible_steps"] == r.optimal_infeasible_steps[i] == 0


def test_logged_tf_is_the_forward_kinematics_of_the_logged_q(logged_run, scenario):
    r, path = logged_run
    _, messages, _, _ = read_log(path)
    arms = scenario.truth.arms
    offsets = scenario.truth.offsets
    for i in [0, 37, r.samples - 1]:
        x_w = world_poses(messages["/tf"][i][1])
        for a, (arm, off) in enumerate(zip(arms, offsets)):
            q = r.q[i, off : off + arm.dof]
            prefix = f"arm{a + 1}/"
            assert np.allclose(x_w[prefix + arm.tip_link], arm.tool_pose(q), atol=1e-9)
            for link, x in arm.link_poses(q).items():
                assert np.allclose(x_w[prefix + link], x, atol=1e-9), (i, prefix + link)
        q_obj = dict(zip("xyzw", r.object_orientation[i]))
        t_obj = dict(zip("xyz", r.object_position[i]))
        assert np.allclose(x_w["object"], homogeneous(t_obj, q_obj), atol=1e-9)


def test_an_exception_from_progress_stops_the_run_and_keeps_a_valid_log(scenario, tmp_path):
    calls = []

    def progress(fraction):
        calls.append(fraction)
        if len(calls) == 5:
            raise RuntimeError("stop here")

    path = tmp_path / "stopped.mcap"
    with pytest.raises(RuntimeError, match="stop here") as info:
        cc.simulate(scenario, duration=2.0, log=path, progress=progress)
    r = info.value.result
    assert isinstance(r, cc.SimulationResult)
    assert r.stopped is not None and "interrupted" in r.stopped
    assert 0 < r.samples < 200
    assert calls == sorted(calls) and len(calls) == 5
    summary, _, _, _ = read_log(path)
    assert per_sample_counts(summary) == {r.samples}


def test_progress_true_draws_a_bar_on_stderr(scenario, capsys):
    cc.simulate(scenario, duration=0.1, progress=True)
    err = capsys.readouterr().err
    assert "100.0 %" in err


def test_a_diverging_run_raises_with_the_partial_result_or_returns_it(tmp_path):
    text = edit(DEFAULT_SCENARIO.read_text(), "kp_position = 100.0", "kp_position = 1e7")
    sc = cc.load_scenario_string(text, base_dir=DEFAULT_SCENARIO.parent)
    path = tmp_path / "diverged.mcap"
    with pytest.raises(cc.SimulationError) as info:
        cc.simulate(sc, duration=2.0, log=path)
    e = info.value
    assert e.result is not None and e.result.stopped == str(e)
    assert isinstance(e.step, int) and isinstance(e.time, float) and e.reason
    assert f"step {e.step}" in str(e)
    # The attributes are the core's values, not a parse of the text: the reason is the
    # divergence itself, and the time the step's (to the message's six digits).
    assert e.reason in str(e) and not e.reason.startswith("simulation")
    assert f"(t = {e.time:.6f} s)" in str(e)
    summary, _, _, _ = read_log(path)
    assert per_sample_counts(summary) == {e.result.samples}
    r = cc.simulate(sc, duration=2.0, check=False)
    assert r.stopped == str(e) and r.samples == e.result.samples


def test_simulate_rejects_bad_arguments(scenario, tmp_path):
    with pytest.raises(ValueError, match="duration is -1"):
        cc.simulate(scenario, duration=-1.0)
    with pytest.raises(OSError, match="cannot create the file") as info:
        cc.simulate(scenario, duration=0.1, log=tmp_path / "no" / "such" / "dir.mcap")
    assert info.value.errno == errno.ENOENT, "the OS error number reaches Python"
    with pytest.raises(TypeError, match="progress"):
        cc.simulate(scenario, duration=0.1, progress="yes")  # type: ignore[arg-type]


def test_simulate_releases_the_gil(scenario):
    """Another Python thread keeps running while a simulation runs."""
    done = threading.Event()
    out = {}

    def work():
        out["r"] = cc.simulate(scenario, duration=12.0)
        done.set()

    thread = threading.Thread(target=work)
    ticks, worst, last = 0, 0.0, time.perf_counter()
    thread.start()
    while not done.is_set():
        now = time.perf_counter()
        worst, last = max(worst, now - last), now
        ticks += 1
    thread.join()
    wall = out["r"].summary["wall_time"]
    # Holding the GIL would stall this loop for the whole run (worst ≈ wall).
    assert worst < max(0.05, 0.5 * wall), (worst, wall)
    assert ticks > 1000


def test_sigint_stops_a_run_and_leaves_a_readable_log(tmp_path):
    script = (
        "import sys, closedchain\n"
        "sc = closedchain.load_scenario()\n"
        "print('running', flush=True)\n"
        "closedchain.simulate(sc, duration=600, log='x.mcap')\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "running"
    time.sleep(1.5)
    assert proc.poll() is None, "the run ended before the signal"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert "KeyboardInterrupt" in err
    summary, messages, metadata, _ = read_log(tmp_path / "x.mcap")
    per_topic = {summary.channels[i].topic: c for i, c in summary.statistics.channel_message_counts.items()}
    counts = {c for t, c in per_topic.items() if t not in DESCRIPTIONS}
    assert len(counts) == 1 and counts.pop() > 10
    assert all(per_topic[t] == 1 for t in DESCRIPTIONS)
    assert set(messages) == set(TOPICS) | set(DESCRIPTIONS)
    assert "default carry" in metadata["scenario"]["toml"]
