"""Runs and logs that hold up (issue 13, items 4, 6, 7): an unfinished log (killed, cut) is read
back with what it holds and says so; a log is never written over its scenario; run lengths are
bounded and long native runs honour Ctrl-C; the final instant is logged; small things a user
trips on (a raising last progress call, complex arrays, restarts=0, escaped names)."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import closedchain as cc
from closedchain._sweep import simulate_many
from conftest import REPO_ROOT, make_chain, nominal_object_pose


def cli_binary():
    for build in ("release", "debug"):
        exe = REPO_ROOT / "target" / build / ("closedchain.exe" if os.name == "nt" else "closedchain")
        if exe.exists():
            return exe
    return None


needs_cli = pytest.mark.skipif(cli_binary() is None, reason="the closedchain binary is not built")


@pytest.fixture(scope="module")
def scenario() -> cc.Scenario:
    return cc.load_scenario()


def with_edits(base: cc.Scenario, *edits) -> cc.Scenario:
    text = base.text
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    return cc.load_scenario_string(text, base_dir=None)


# ---------------------------------------------------------------------------------------------
# Unfinished logs.


@pytest.fixture(scope="module")
def finished(scenario, tmp_path_factory):
    path = tmp_path_factory.mktemp("finished") / "run.mcap"
    r = cc.simulate(scenario, duration=3.0, log=path)
    return path, r


def test_a_log_cut_at_random_bytes_gives_the_samples_before_the_cut(finished, tmp_path):
    path, full = finished
    data = path.read_bytes()
    rng = random.Random(13)
    offsets = sorted(rng.randrange(len(data)) for _ in range(40)) + [len(data) - 1]
    recovered = []
    for offset in offsets:
        cut = tmp_path / f"cut_{offset}.mcap"
        cut.write_bytes(data[:offset])
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            try:
                r = cc.read_log(cut)
            except ValueError as e:
                # Nothing whole before the cut: a clean error that says so.
                assert "incomplete" in str(e) and str(cut) in str(e), e
                recovered.append(0)
                continue
        assert [w.category for w in seen] == [cc.LogIncompleteWarning], [str(w.message) for w in seen]
        assert str(seen[0].message) == f"{cut}: {r.incomplete}"
        assert r.incomplete is not None and r.incomplete == r.stopped
        assert r.incomplete.startswith(f"log is incomplete: {r.samples} samples recovered up to t = ")
        assert f"t = {r.t[-1]:g} s" in r.incomplete
        assert 0 < r.samples <= full.samples
        # What is recovered is the run's beginning, exactly.
        np.testing.assert_allclose(r.t, full.t[: r.samples], rtol=0, atol=1e-9)  # ns in the log
        for name in ["q", "qd", "tau_applied", "object_position", "wrenches", "eps", "energy"]:
            np.testing.assert_array_equal(getattr(r, name), getattr(full, name)[: r.samples], err_msg=name)
        recovered.append(r.samples)
    # The later the cut, the more is recovered; the last cuts recover most of the run.
    assert recovered == sorted(recovered)
    assert recovered[-1] > 0.8 * full.samples, recovered
    assert cc.read_log(path).incomplete is None


@needs_cli
def test_a_log_of_a_killed_run_is_read_and_plotted_with_a_notice(tmp_path):
    log = tmp_path / "killed.mcap"
    p = subprocess.Popen(
        [str(cli_binary()), "simulate", "--duration", "3600", "-o", str(log), "--no-progress"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        partial = []
        # Until the run has written a few chunks (each ~1 MB of JSON before compression).
        while time.monotonic() < deadline:
            partial = [f for f in tmp_path.iterdir() if f.name.endswith(".partial")]
            if partial and partial[0].stat().st_size > 200_000:
                break
            time.sleep(0.05)
        p.send_signal(signal.SIGKILL)
    finally:
        p.wait()
    assert not log.exists(), "the target must appear only when the log is finished"
    assert len(partial) == 1, list(tmp_path.iterdir())
    with pytest.warns(cc.LogIncompleteWarning) as w:
        r = cc.read_log(partial[0])
    assert r.samples > 0 and r.incomplete is not None
    assert f"log is incomplete: {r.samples} samples recovered up to t = " in str(w[0].message)
    assert r.scenario is not None, "the scenario is rebuilt from the metadata at the start"
    out = tmp_path / "killed.png"
    q = subprocess.run(
        [sys.executable, "-m", "closedchain", "plot", str(partial[0]), "-o", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert q.returncode == 0, q.stderr
    assert "log is incomplete" in q.stderr and out.exists()


def test_a_log_over_its_own_scenario_or_urdf_is_refused(tmp_path):
    toml = REPO_ROOT / "scenarios" / "default.toml"
    mine = tmp_path / "my.toml"
    text = toml.read_text().replace("../models/", f"{(REPO_ROOT / 'models').as_posix()}/")
    mine.write_text(text)
    sc = cc.load_scenario(mine)
    for target in [mine, tmp_path / "." / "my.toml", REPO_ROOT / "models" / "ur5.urdf"]:
        with pytest.raises(OSError, match="refused: it is the input file"):
            cc.simulate(sc, duration=0.05, log=target)
    assert mine.read_text() == text
    # A scenario from text with a base_dir: its URDFs are inputs too.
    sc2 = cc.load_scenario_string(toml.read_text(), base_dir=REPO_ROOT / "scenarios")
    with pytest.raises(OSError, match="input file"):
        cc.simulate(sc2, duration=0.05, log=REPO_ROOT / "models" / "panda.urdf")


def test_a_log_on_a_full_disk_gives_the_os_error(scenario):
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    with pytest.raises(OSError, match="No space left on device"):
        cc.simulate(scenario, duration=0.1, log="/dev/full")


# ---------------------------------------------------------------------------------------------
# Run length, the final instant, Ctrl-C.


@pytest.mark.parametrize(
    "edit, key",
    [
        (("dt = 0.002", "dt = 1e-12"), "simulation.max_steps"),
        (("substeps = 1", "substeps = 1000000"), "simulation.max_steps"),
        (("dt = 0.002", "dt = 7.0"), "simulation.dt"),
    ],
)
def test_runs_that_would_never_end_or_not_start_are_refused(scenario, edit, key):
    with pytest.raises(cc.ModelError, match=key):
        with_edits(scenario, edit)


def test_a_duration_argument_is_checked_against_the_step_bound_and_warned_about(scenario):
    with pytest.raises(cc.ModelError, match="simulation.dt.*less than one step"):
        cc.simulate(scenario, duration=0.001)
    bounded = with_edits(scenario, ("substeps = 1", "substeps = 1000\nmax_steps = 3_000_000"))
    with pytest.raises(cc.ModelError, match=r"scenarios\[1\]: simulation.max_steps"):
        simulate_many([scenario, bounded], duration=10.0)
    long = with_edits(scenario, ("substeps = 1", "substeps = 400\nmax_steps = 2_000_000"))

    def enough(fraction: float) -> None:
        raise RuntimeError("enough")

    with pytest.warns(RuntimeWarning, match="1200000 integration steps"):
        with pytest.raises(RuntimeError, match="enough"):
            cc.simulate(long, progress=enough)


def test_the_final_instant_is_in_the_result_and_the_log(scenario, tmp_path):
    path = tmp_path / "half.mcap"
    r = cc.simulate(scenario, duration=0.5, log=path)
    assert r.samples == 51 and r.t[-1] == pytest.approx(0.5, abs=1e-12)
    assert r.summary["steps"] == 250
    back = cc.read_log(path)
    assert back.samples == 51 and back.t[-1] == pytest.approx(0.5, abs=1e-9)


def test_ctrl_c_is_honoured_between_control_periods_of_a_long_native_call(scenario):
    # 100 substeps per control period: the progress fraction moves by 1 % only every ~15 s of
    # wall time; Ctrl-C must still stop the run within about one control period.
    slow = with_edits(scenario, ("substeps = 1", "substeps = 100\nmax_steps = 200_000_000"))
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        t0 = time.monotonic()
        timer.start()
        with pytest.raises(KeyboardInterrupt) as e:
            cc.simulate(slow, duration=3600.0)
    elapsed = time.monotonic() - t0
    assert elapsed < 3.0, f"Ctrl-C took {elapsed:.1f} s to stop the run"
    assert e.value.result.stopped is not None and "interrupted" in e.value.result.stopped


# ---------------------------------------------------------------------------------------------
# Small things.


def test_a_progress_callback_raising_on_its_last_call_keeps_the_results(scenario):
    def boom_at_the_end(fraction: float) -> None:
        if fraction >= 1.0:
            raise RuntimeError("the bar broke at 100 %")

    with pytest.raises(RuntimeError, match="the bar broke") as e:
        simulate_many([scenario] * 2, duration=0.2, progress=boom_at_the_end)
    results = e.value.results
    assert len(results) == 2 and all(r.stopped is None and r.samples == 21 for r in results)


def test_complex_arrays_are_a_type_error_not_a_silent_real_part():
    chain = make_chain(["ur5", "panda"])
    arm = chain.arms[0]
    q = np.zeros(arm.dof, dtype=complex)
    with pytest.raises(TypeError, match="q: expected real numbers.*complex"):
        arm.gravity(q)
    with pytest.raises(TypeError, match="complex"):
        chain.assemble(nominal_object_pose().astype(np.complex64))
    # Real arrays of other dtypes still convert.
    assert np.all(np.isfinite(arm.gravity(np.zeros(arm.dof, dtype=np.float32))))


def test_assembly_without_restarts_says_why():
    chain = make_chain(["ur5", "panda"])
    with pytest.raises(cc.ModelError, match="restarts must be ≥ 1") as e:
        chain.assemble(nominal_object_pose(), restarts=0)
    assert "assembly of arm 1" in str(e.value)


def test_squeeze_messages_count_grasps_from_1(scenario):
    chain = make_chain(["ur5", "panda"])
    q = chain.assemble(nominal_object_pose())
    with pytest.raises(ValueError, match=r"got 1 and 1"):
        chain.squeeze_wrenches(q, 10.0, 0, 0)


def test_control_characters_in_a_scenario_name_are_escaped_in_the_summary(scenario):
    sc = with_edits(scenario, ('name = "default carry', 'name = "\\u001b[31mred\\rcarry'))
    r = cc.simulate(sc, duration=0.02)
    assert "\x1b" not in r.summary_text and "\r" not in r.summary_text
    assert "\\u{1b}[31mred\\u{d}carry" in r.summary_text
