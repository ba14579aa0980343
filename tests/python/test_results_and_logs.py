"""Results and logs: ``SimulationResult.to_dataframe`` (pandas) and ``closedchain.read_log``,
which loads an MCAP log written by ``simulate(..., log=)`` or by the command-line program into
the same ``SimulationResult`` — equal arrays, the scenario rebuilt from the metadata, and the
summary recomputed from the logged samples."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import closedchain as cc
from closedchain._simulation import SIGNALS, summary_table

from conftest import REPO_ROOT

DURATION = 0.6


@pytest.fixture(scope="module")
def scenario():
    return cc.load_scenario()


@pytest.fixture(scope="module")
def logged(scenario, tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    return cc.simulate(scenario, duration=DURATION, log=path), path


def assert_same_signals(a: cc.SimulationResult, b: cc.SimulationResult) -> None:
    for name in SIGNALS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and x.dtype == y.dtype, name
        if name == "t":  # log time is integer ns
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-9)
        elif name == "desired_acceleration":  # not logged: resampled from the trajectory
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12)
        else:
            np.testing.assert_array_equal(x, y, err_msg=name)


def test_read_log_gives_the_arrays_simulate_returned(logged):
    r, path = logged
    back = cc.read_log(path)
    assert isinstance(back, cc.SimulationResult)
    assert_same_signals(r, back)
    assert back.joint_names == r.joint_names
    assert back.log == path and back.samples == r.samples
    for name in SIGNALS:
        assert not getattr(back, name).flags.writeable, name


def test_read_log_rebuilds_the_scenario_from_the_metadata(logged, scenario):
    _, path = logged
    back = cc.read_log(path)
    assert back.scenario is not None
    assert back.scenario.text == scenario.text and back.scenario.name == scenario.name
    assert back.scenario.urdfs == scenario.urdfs
    assert back.scenario.base_dir is None  # the attachments are the embedded models
    np.testing.assert_allclose(back.scenario.q0, scenario.q0, atol=1e-12)
    assert cc.scenario_from_log(path).text == scenario.text


def test_every_signal_of_the_core_is_an_array_of_the_result_and_of_its_log(logged):
    """The signals are one list, in the core (``_native.SIGNALS``): a run's result and the log
    read back have each, with the same shape."""
    r, path = logged
    back = cc.read_log(path)
    assert cc._simulation.SIGNALS == cc._native.SIGNALS
    for name in cc._native.SIGNALS:
        assert getattr(r, name).shape == getattr(back, name).shape, name
        assert getattr(r, name).shape[0] == r.t.shape[0], name
        assert not getattr(r, name).flags.writeable, name


def test_read_log_recomputes_the_summary_from_the_logged_samples(logged):
    r, path = logged
    s = cc.read_log(path).summary
    assert s["source"] == "recomputed from the logged samples"
    # Every field of a run's summary, in the core's order, then where it came from.
    assert tuple(s) == (*cc._native.SUMMARY_FIELDS, "source") and tuple(r.summary) == cc._native.SUMMARY_FIELDS
    assert s["name"] == r.summary["name"] and s["stopped"] is None
    ep = np.linalg.norm(r.pose_error[:, :3], axis=1)
    assert s["position_error_max"] == pytest.approx(np.max(ep))
    assert s["position_error_rms"] == pytest.approx(np.sqrt(np.mean(ep**2)))
    # The samples are a subset of the control steps: never above the run's own maxima.
    for key in ["position_error_max", "rotation_error_max", "eps_error_max", "grasp_drift_m", "grasp_drift_rad"]:
        assert s[key] <= r.summary[key] * (1 + 1e-12), key
    assert s["energy_balance_final"] == r.energy_balance[-1]
    assert len(s["torque_peaks"]) == 2
    for (peak, ratio), (rpeak, rratio) in zip(s["torque_peaks"], r.summary["torque_peaks"]):
        assert 0.0 < peak <= rpeak * (1 + 1e-12) and 0.0 < ratio <= rratio * (1 + 1e-12)
    assert "recomputed from the logged samples" in cc.read_log(path).summary_text


def test_the_summary_table_is_the_cores_one_for_a_run_and_for_its_log(logged):
    """One summary table (cc-core's ``io::run::summary_table``): a run's ``summary_text`` (what
    the command-line program prints) is ``summary_table`` of its summary, and a log's recomputed
    summary is tabled by the same function: the same rows but the wall time (not known), no step
    count (not logged), and a row that says where its numbers come from."""
    r, path = logged
    assert summary_table(r.summary) == r.summary_text
    assert summary_table(dict(r.summary)) == r.summary_text
    back = cc.read_log(path)
    assert back.summary_text == summary_table(back.summary)

    def labels(text: str) -> list:
        return [line[:31].strip() for line in text.splitlines()[1:]]

    assert back.summary_text.splitlines()[0] == r.summary_text.splitlines()[0] == r.summary["name"]
    assert [x for x in labels(r.summary_text) if x != "wall time"] == [x for x in labels(back.summary_text) if x != "summary"]
    assert back.summary_text.splitlines()[1] == f"  simulated                    {DURATION:.3f} s"
    assert back.summary_text.splitlines()[-1] == "  summary                      recomputed from the logged samples"
    # A partial summary: what is missing reads n/a.
    partial = summary_table({"name": "partial", "sim_time": 1.0})
    assert partial.splitlines()[:3] == ["partial", "  simulated                    1.000 s", "  tracking error, position     RMS n/a m, max n/a m"]


def test_the_log_fields_are_the_cores_tables_and_read_log_reads_each(logged):
    """The log's fields that hold a signal are one table per topic in the core
    (``_native.LOG_FIELDS``), from which the log is written and by which ``read_log`` reads it:
    every message has each of its topic's keys, and every signal but the log time and the
    reference's acceleration is one field."""
    from mcap.reader import make_reader

    _, path = logged
    fields = cc._native.LOG_FIELDS
    topics = {topic for topic, *_ in fields}
    assert topics == {"/joint_states", "/object", "/wrenches", "/diagnostics"}
    first = {}
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=sorted(topics)):
            first.setdefault(channel.topic, json.loads(message.data))
    for topic, key, signal, kind, optional in fields:
        assert key in first[topic], (topic, key)
        assert kind in ("number", "count", "row", "per_arm", "quaternion") and isinstance(optional, bool)
    signals = [signal for _, _, signal, _, _ in fields]
    assert sorted(signals) == sorted(set(SIGNALS) - {"t", "desired_acceleration"})


def cli_binary():
    for build in ("release", "debug"):
        exe = REPO_ROOT / "target" / build / ("closedchain.exe" if os.name == "nt" else "closedchain")
        if exe.exists():
            return exe
    return None


@pytest.mark.skipif(cli_binary() is None, reason="the closedchain binary is not built (cargo build -p cc-cli)")
def test_read_log_loads_a_log_of_the_command_line_program(tmp_path, scenario):
    out = tmp_path / "cli.mcap"
    p = subprocess.run(
        [str(cli_binary()), "simulate", "-o", str(out), "--duration", "0.3"],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    back = cc.read_log(out)
    assert back.scenario is not None and back.scenario.name == scenario.name
    r = cc.simulate(scenario, duration=0.3)
    assert back.samples == r.samples
    np.testing.assert_allclose(back.t, r.t, atol=1e-9)
    # Same scenario, same core: the same run (up to the wall-clock control_step_ns).
    for name in ["q", "qd", "tau_applied", "object_position", "wrenches", "eps", "eps_desired", "energy"]:
        np.testing.assert_allclose(getattr(back, name), getattr(r, name), rtol=1e-9, atol=1e-9, err_msg=name)


def test_read_log_of_a_stopped_run_gives_the_samples_up_to_the_stop(scenario, tmp_path):
    calls = []

    def progress(f: float) -> None:
        calls.append(f)
        if len(calls) == 20:
            raise RuntimeError("stop here")

    path = tmp_path / "stopped.mcap"
    with pytest.raises(RuntimeError) as e:
        cc.simulate(scenario, duration=2.0, log=path, progress=progress)
    partial = e.value.result
    back = cc.read_log(path)
    assert 0 < back.samples == partial.samples < 200
    assert_same_signals(partial, back)


def test_read_log_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        cc.read_log(tmp_path / "no-such.mcap")
    empty = tmp_path / "empty.mcap"
    from mcap.writer import Writer

    with open(empty, "wb") as f:
        w = Writer(f)
        w.start()
        w.finish()
    with pytest.raises(ValueError, match="no /joint_states messages"):
        cc.read_log(empty)
    with pytest.raises(ValueError, match="no 'scenario' metadata"):
        cc.scenario_from_log(empty)


def test_read_log_without_mcap_says_what_to_install(logged, monkeypatch):
    _, path = logged
    monkeypatch.setitem(sys.modules, "mcap", None)
    monkeypatch.setitem(sys.modules, "mcap.reader", None)
    with pytest.raises(ImportError, match=r"closedchain\[log\]"):
        cc.read_log(path)


def test_to_dataframe_has_a_time_index_and_one_named_column_per_scalar(logged):
    pd = pytest.importorskip("pandas")
    r, _ = logged
    df = r.to_dataframe()
    assert isinstance(df, pd.DataFrame) and df.index.name == "t"
    np.testing.assert_array_equal(df.index.to_numpy(), r.t)
    n, k, c = r.q.shape[1], r.wrenches.shape[1], r.eps.shape[1]
    # 4 joint signals; object + desired (3 + 4 + 6 each), desired acceleration, pose error;
    # 3 wrench sets; eps and eps_desired; m friction margins (none here); 10 diagnostics.
    m = r.friction_margins.shape[1]
    assert df.shape == (r.samples, 4 * n + 2 * 13 + 6 + 6 + 3 * 6 * k + 2 * c + m + 10)
    assert not df.columns.duplicated().any()
    np.testing.assert_array_equal(df["q[arm1/shoulder_pan_joint]"], r.q[:, 0])
    np.testing.assert_array_equal(df["tau_applied[arm2/panda_joint7]"], r.tau_applied[:, -1])
    np.testing.assert_array_equal(df["object.position.z"], r.object_position[:, 2])
    np.testing.assert_array_equal(df["object.orientation.w"], r.object_orientation[:, 3])
    np.testing.assert_array_equal(df["object.twist.omega.z"], r.object_twist[:, 5])
    np.testing.assert_array_equal(df["desired.acceleration.v.z"], r.desired_acceleration[:, 2])
    np.testing.assert_array_equal(df["pose_error.r.x"], r.pose_error[:, 3])
    np.testing.assert_array_equal(df["wrench.grasp1.f.x"], r.wrenches[:, 0, 0])
    np.testing.assert_array_equal(df["wrench.grasp2.n.z"], r.wrenches[:, 1, 5])
    np.testing.assert_array_equal(df["internal_wrench.grasp2.f.y"], r.internal_wrenches[:, 1, 1])
    np.testing.assert_array_equal(df["motion_wrench.grasp1.n.y"], r.motion_wrenches[:, 0, 4])
    np.testing.assert_array_equal(df["eps[0]"], r.eps[:, 0])
    np.testing.assert_array_equal(df[f"eps_desired[{c - 1}]"], r.eps_desired[:, -1])
    np.testing.assert_array_equal(df["diagnostics.grasp_error_m"], r.grasp_error_m)
    np.testing.assert_array_equal(df["diagnostics.torque_limit_violations"], r.torque_limit_violations)
    assert df["diagnostics.torque_limit_violations"].dtype == np.int64
    np.testing.assert_array_equal(df["diagnostics.torque_ratio"], r.torque_ratio)
    assert df["diagnostics.optimal_infeasible_steps"].dtype == np.int64


def test_to_dataframe_without_pandas_says_what_to_install(logged, monkeypatch):
    r, _ = logged
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"closedchain\[pandas\]"):
        r.to_dataframe()


def test_a_result_with_its_scenario_pickles(logged):
    r, path = logged
    for res in (r, cc.read_log(path)):
        back = pickle.loads(pickle.dumps(res))
        assert_same_signals(res, back)
        assert back.summary == res.summary or back.summary.keys() == res.summary.keys()
        assert back.scenario is not None and back.scenario.text == res.scenario.text
