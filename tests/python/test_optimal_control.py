"""Issue 14, items 3–5 from Python: the ``optimal`` internal-force reference of a scenario, the
friction margins of declared contacts, and the summary fields that report them."""

from __future__ import annotations

import re

import numpy as np
import pytest

import closedchain as cc
from conftest import REPO_ROOT

PADS = REPO_ROOT / "scenarios" / "heavy_box_pads.toml"
DURATION = 0.5


@pytest.fixture(scope="module")
def pads():
    return cc.load_scenario(PADS)


@pytest.fixture(scope="module")
def logged(pads, tmp_path_factory):
    path = tmp_path_factory.mktemp("pads") / "pads.mcap"
    return cc.simulate(pads, duration=DURATION, log=path), path


def squeezed(text: str, newtons: float) -> str:
    return re.sub(r"(?ms)^\[internal_force\]\n.*?(?=^\[trajectory\])", f"[internal_force]\nsqueeze = {newtons}\n\n", text)


def test_the_pads_scenario_is_optimal_with_urdf_limits(pads):
    f = pads.internal_force
    assert f["optimal"] == "torque"
    limits = np.concatenate([arm.limits["effort"] for arm in pads.truth.arms])
    np.testing.assert_array_equal(f["torque_limits"], limits)


def test_the_summary_reports_margins_torque_ratio_and_infeasible_steps(logged):
    r, _ = logged
    s = r.summary
    assert r.stopped is None
    assert r.friction_margins.shape == (r.samples, 8)
    assert s["friction_margin_min"] == pytest.approx(float(np.min(r.friction_margins)), rel=1e-12)
    assert s["friction_margin_min"] > 0.0  # the optimal squeeze holds
    assert s["optimal_infeasible_steps"] == 0
    np.testing.assert_array_equal(r.optimal_infeasible_steps, 0)
    assert 0.0 < s["torque_ratio_max"] <= 1.0
    assert s["torque_ratio_max"] == pytest.approx(max(ratio for _, ratio in s["torque_peaks"]), rel=1e-12)
    assert s["torque_ratio_max"] >= np.max(r.torque_ratio)
    assert "smallest friction margin" in r.summary_text and "holds" in r.summary_text
    assert "smallest friction margin" in str(r)


def test_the_margins_round_trip_through_the_log(logged):
    r, path = logged
    back = cc.read_log(path)
    np.testing.assert_array_equal(back.friction_margins, r.friction_margins)
    np.testing.assert_array_equal(back.torque_ratio, r.torque_ratio)
    np.testing.assert_array_equal(back.optimal_infeasible_steps, r.optimal_infeasible_steps)
    s = back.summary
    assert s["friction_margin_min"] == r.summary["friction_margin_min"]
    assert s["optimal_infeasible_steps"] == 0
    assert s["torque_ratio_max"] == pytest.approx(np.max(r.torque_ratio))
    df = r.to_dataframe()
    np.testing.assert_array_equal(df["friction_margin[7]"], r.friction_margins[:, 7])


def test_a_fixed_20_newton_squeeze_would_slip(pads):
    sc = cc.load_scenario_string(squeezed(pads.text, 20.0), base_dir=PADS.parent)
    assert sc.internal_force == {"squeeze": 20.0, "between": (1, 2)}
    r = cc.simulate(sc, duration=DURATION)
    assert r.summary["friction_margin_min"] < 0.0
    assert r.summary["optimal_infeasible_steps"] == 0
    assert "would slip" in r.summary_text


def test_bad_contacts_and_optimal_keys_raise_model_error_naming_the_key(pads):
    bad_mu = pads.text.replace("mu = 0.5", "mu = -0.1", 1)
    with pytest.raises(cc.ModelError, match=r"grasps\[0\]\.contacts\[0\]\.mu: is -0\.1; must be finite and ≥ 0"):
        cc.load_scenario_string(bad_mu, base_dir=PADS.parent)
    bad_limits = pads.text.replace('torque_limits = "urdf"', "torque_limits = [1.0]")
    with pytest.raises(cc.ModelError, match=r"internal_force\.torque_limits: needs 13 numbers, got 1"):
        cc.load_scenario_string(bad_limits, base_dir=PADS.parent)


def test_the_scenarios_python_controller_steps_with_the_optimal_reference(pads):
    ctrl = pads.controller()
    zero = np.zeros(pads.truth.dof)
    tau = ctrl.step(pads.q0, zero, pads.start_pose, optimal=True, dt=pads.dt)
    assert tau.shape == (pads.truth.dof,) and np.all(np.isfinite(tau))
    # The squeeze that holds 6 kg on μ = 0.4 (planned) pads: ≈ 100 N along the grasp line.
    assert np.linalg.norm(ctrl.eps_desired) > 50.0
    assert ctrl.optimal_infeasible_steps == 0
    with pytest.raises(ValueError, match="not both"):
        ctrl.step(pads.q0, zero, pads.start_pose, optimal=True, eps_d=np.zeros(6))
    plain = cc.Controller(pads.controller_chain)
    with pytest.raises(cc.DynamicsError, match="optimal problem"):
        plain.step(pads.q0, zero, pads.start_pose, optimal=True)
