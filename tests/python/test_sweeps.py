"""Parallel and cluster sweeps: ``simulate_many`` against a loop of ``simulate``, its speed-up on
the machine's cores, pickling of every model and result type, and the Dask Monte-Carlo example
on a local cluster."""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import closedchain as cc
from closedchain._sweep import simulate_many

from conftest import MODELS_DIR, REPO_ROOT, make_chain, nominal_object_pose

#: Signals and summary fields that are wall-clock measurements, not results.
TIMING_SIGNALS = {"control_step_ns"}
TIMING_SUMMARY = {"wall_time", "real_time_factor", "control_step_ns_mean", "control_step_ns_max"}


@pytest.fixture(scope="module")
def scenario() -> cc.Scenario:
    return cc.load_scenario()


def varied(base: cc.Scenario, mass_scales):
    """The default scenario with the controller's payload mass scaled (one per entry)."""
    return [
        cc.load_scenario_string(base.text + f"\n[controller.model_error]\nmass_scale = {m!r}\n", base_dir=None)
        for m in mass_scales
    ]


def assert_same_run(a: cc.SimulationResult, b: cc.SimulationResult) -> None:
    for name, x in a.signals().items():
        if name in TIMING_SIGNALS:
            continue
        y = getattr(b, name)
        assert x.shape == y.shape, name
        assert np.array_equal(x, y), name
    for key, value in a.summary.items():
        if key not in TIMING_SUMMARY:
            assert b.summary[key] == value, key
    assert a.joint_names == b.joint_names


def test_simulate_many_equals_a_loop_of_simulate_in_order(scenario):
    scenarios = varied(scenario, [0.8, 1.0, 1.2, 0.9, 1.1])
    loop = [cc.simulate(s, duration=0.3) for s in scenarios]
    many = simulate_many(scenarios, duration=0.3)
    assert len(many) == len(loop)
    for a, b in zip(loop, many):
        assert_same_run(a, b)
    # The runs differ from each other, so the order is really checked.
    assert not np.array_equal(many[0].tau_commanded, many[2].tau_commanded)


def test_workers_1_gives_the_same_results(scenario):
    scenarios = varied(scenario, [0.8, 1.2])
    one = simulate_many(scenarios, workers=1, duration=0.2)
    two = simulate_many(scenarios, workers=2, duration=0.2)
    for a, b in zip(one, two):
        assert_same_run(a, b)


def test_simulate_many_of_nothing_is_an_empty_list():
    assert simulate_many([]) == []


def test_simulate_many_uses_each_scenarios_own_duration_by_default(scenario):
    short = cc.load_scenario_string(scenario.text.replace("duration = 6.0\ndt", "duration = 0.1\ndt"), base_dir=None)
    (r,) = simulate_many([short])
    assert r.summary["sim_time"] == pytest.approx(0.1)
    assert np.array_equal(r.t, cc.simulate(short).t)


def test_simulate_many_is_faster_than_a_loop_on_the_cores(scenario):
    if (os.cpu_count() or 1) < 2:
        pytest.skip("needs 2 cores")
    # Eight whole default runs (≈ 30 ms each): long enough that starting the pool's threads and
    # collecting the results do not hide the speed-up of running two at a time.
    runs = [scenario] * 8
    loop_times, many_times = [], []
    for _ in range(3):  # best of 3: the machine is shared
        t0 = time.perf_counter()
        for s in runs:
            cc.simulate(s)
        loop_times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        simulate_many(runs)
        many_times.append(time.perf_counter() - t0)
    speed_up = min(loop_times) / min(many_times)
    print(f"\nsimulate_many speed-up over a loop of simulate (8 default runs, best of 3): {speed_up:.2f}×")
    if speed_up <= 1.2:
        # Two plain processes side by side show what the machine gives right now; on a shared
        # machine whose second core is taken, no thread pool can be faster, so say so and skip.
        capacity = machine_parallelism()
        if capacity < 1.5:
            pytest.skip(
                f"the machine is busy: 2 processes run only {capacity:.2f}× faster than 1 "
                f"(simulate_many: {speed_up:.2f}×)"
            )
    assert speed_up > 1.2, (loop_times, many_times)


def machine_parallelism() -> float:
    """Wall time of 2 CPU-bound processes one after the other over side by side."""
    burn = [sys.executable, "-c", "s = 0\nfor i in range(3_000_000): s += i"]
    t0 = time.perf_counter()
    for _ in range(2):
        subprocess.run(burn, check=True)
    serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    ps = [subprocess.Popen(burn) for _ in range(2)]
    for p in ps:
        p.wait()
    return serial / (time.perf_counter() - t0)


def test_a_failed_run_returns_its_partial_result_and_does_not_stop_the_others(scenario):
    # A payload the controller believes 1000× heavier than it is throws the chain apart.
    bad = varied(scenario, [1000.0])[0]
    results = simulate_many([scenario, bad, scenario], duration=0.5)
    with pytest.raises(cc.SimulationError):
        cc.simulate(bad, duration=0.5)
    assert results[0].stopped is None and results[2].stopped is None
    assert results[1].stopped is not None
    assert 0 < results[1].samples < results[0].samples
    assert_same_run(results[0], results[2])


def test_progress_reports_the_batch_fraction(scenario):
    seen = []
    simulate_many([scenario] * 2, duration=0.5, progress=seen.append)
    assert seen and seen[-1] == 1.0
    assert all(0.0 <= f <= 1.0 for f in seen)
    assert seen == sorted(seen)


def test_an_exception_from_progress_stops_the_batch_with_the_partial_results(scenario):
    def boom(fraction: float) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt) as info:
        simulate_many([scenario] * 2, duration=60.0, progress=boom)
    results = info.value.results
    assert len(results) == 2
    assert all(r.stopped is not None for r in results)
    assert all(r.t[-1] < 60.0 for r in results)


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"workers": 0}, ValueError, "workers: expected an int ≥ 1"),
        ({"workers": 1.5}, TypeError, "workers: expected an int"),
        ({"duration": -1.0}, ValueError, "duration"),
        ({"duration": "1"}, TypeError, "duration"),
        ({"progress": 3}, TypeError, "progress"),
    ],
)
def test_bad_arguments_raise_with_what_was_expected(scenario, kwargs, error, message):
    with pytest.raises(error, match=message):
        simulate_many([scenario], **kwargs)


def test_a_non_scenario_names_its_index(scenario):
    with pytest.raises(TypeError, match=r"scenarios\[1\]: expected a closedchain.Scenario, got 'str'"):
        simulate_many([scenario, "default.toml"])


# ----------------------------------------------------------------------------------- pickling


def round_trip(x):
    return pickle.loads(pickle.dumps(x, protocol=pickle.HIGHEST_PROTOCOL))


def test_an_arm_pickles_as_its_urdf_and_computes_the_same():
    x_w_base = np.eye(4)
    x_w_base[:3, 3] = (0.1, -0.2, 0.3)
    arm = cc.Arm.from_urdf(
        MODELS_DIR / "panda.urdf", "panda_hand_tcp", base_pose=x_w_base, locked_joints={"panda_joint7": 0.2}
    )
    copy = round_trip(arm)
    assert repr(copy) == repr(arm)
    q = np.linspace(-0.5, 0.5, arm.dof)
    qd = np.linspace(0.3, -0.2, arm.dof)
    assert np.array_equal(copy.base_pose, arm.base_pose)
    assert np.array_equal(copy.crba(q), arm.crba(q))
    assert np.array_equal(copy.rnea(q, qd, qd), arm.rnea(q, qd, qd))
    assert np.array_equal(copy.jacobian(q), arm.jacobian(q))
    from_string = cc.Arm.from_urdf_string((MODELS_DIR / "ur5.urdf").read_text(), "tool0")
    assert np.array_equal(round_trip(from_string).crba(q[:6]), from_string.crba(q[:6]))


def test_a_rigid_object_pickles():
    box = cc.RigidObject.box(3.0, (0.3, 0.3, 0.2))
    assert round_trip(box) == box
    odd = cc.RigidObject(2.0, [[0.1, 0.01, 0.0], [0.01, 0.2, 0.0], [0.0, 0.0, 0.25]])
    assert round_trip(odd) == odd and round_trip(odd).box_size is None
    assert round_trip(odd) != box


@pytest.mark.parametrize(
    "distribution",
    [
        cc.Distribution.example1(),
        cc.Distribution.example2([0.3, 0.7]),
        cc.Distribution.example3(),
        cc.Distribution.moore_penrose(psi="eq21"),
        cc.Distribution.non_squeezing(),
        cc.Distribution.non_squeezing([0.4, 0.6]),
        cc.Distribution.weighted([1.0, 2.0], [np.eye(3), 2 * np.eye(3)]),
        cc.Distribution.beta(np.full((6, 6), 0.01)),
        cc.Distribution.example2([0.5, 0.5], psi_post=2.0 * np.eye(6)),
    ],
    ids=repr,
)
def test_every_distribution_pickles(distribution):
    copy = round_trip(distribution)
    assert copy == distribution
    assert repr(copy) == repr(distribution)


def test_a_closed_chain_pickles_as_its_parts_and_computes_the_same():
    chain = make_chain(["ur5", "panda"], distribution=cc.Distribution.non_squeezing())
    copy = round_trip(chain)
    assert repr(copy) == repr(chain)
    q = chain.assemble(nominal_object_pose())
    rng = np.random.default_rng(3)
    qd = chain.consistent_velocity(q, rng.normal(size=chain.dof))
    tau = rng.normal(size=chain.dof)
    a, b = chain.forward_dynamics(q, qd, tau), copy.forward_dynamics(q, qd, tau)
    assert np.array_equal(a.qdd, b.qdd) and np.array_equal(a.eps, b.eps)
    assert np.array_equal(a.wrenches, b.wrenches)


def test_a_scenarios_chains_pickle_and_compute_the_same(scenario):
    mismatched = varied(scenario, [0.8])[0]
    for chain in (scenario.truth, mismatched.controller_chain):
        copy = round_trip(chain)
        assert repr(copy) == repr(chain)
        assert copy.distribution == chain.distribution and copy.object == chain.object
        q = mismatched.q0
        tau = np.linspace(-1.0, 1.0, chain.dof)
        a, b = chain.forward_dynamics(q, np.zeros(chain.dof), tau), copy.forward_dynamics(q, np.zeros(chain.dof), tau)
        assert np.array_equal(a.qdd, b.qdd) and np.array_equal(a.eps, b.eps)
    assert round_trip(mismatched.controller_chain).object.mass == pytest.approx(0.8 * scenario.truth.object.mass)
    arm = round_trip(scenario.truth.arms[1])
    assert np.array_equal(arm.crba(np.zeros(arm.dof)), scenario.truth.arms[1].crba(np.zeros(arm.dof)))


def test_gains_scenario_and_result_pickle(scenario):
    gains = cc.Gains(kp_force=0.7)
    assert round_trip(gains) == gains
    sc = round_trip(scenario)
    assert sc.text == scenario.text and repr(sc) == repr(scenario)
    result = cc.simulate(scenario, duration=0.2)
    copy = round_trip(result)
    assert_same_run(result, copy)
    assert copy.summary == result.summary and copy.summary_text == result.summary_text
    # The unpickled scenario runs the same.
    assert_same_run(cc.simulate(sc, duration=0.2), result)


# ----------------------------------------------------------------------------- Dask example


def test_the_dask_monte_carlo_example_runs_on_a_local_cluster(tmp_path: Path):
    pytest.importorskip("dask.distributed")
    example = REPO_ROOT / "examples" / "monte_carlo_dask.py"
    done = subprocess.run(
        [sys.executable, str(example), "--runs", "4"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0, done.stderr
    out = done.stdout
    print(out)
    assert "eps_rms mean" in out
    rows = [line for line in out.splitlines() if line.startswith(("with internal-force PI", "without"))]
    assert len(rows) == 2
    for row in rows:
        runs, stopped = row.split()[-5:-3]
        assert runs == "4" and stopped == "0"


def test_ctrl_c_stops_every_run_of_the_batch(tmp_path: Path):
    # A child process runs a long batch; SIGINT arrives while the GIL is released.
    script = tmp_path / "interrupt.py"
    script.write_text(
        "import sys, time\n"
        "import closedchain as cc\n"
        "from closedchain._sweep import simulate_many\n"
        "sc = cc.load_scenario()\n"
        "print('ready', flush=True)\n"
        "t0 = time.perf_counter()\n"
        "try:\n"
        "    simulate_many([sc] * 4, duration=600.0)\n"
        "except KeyboardInterrupt as e:\n"
        "    rs = e.results\n"
        "    print('interrupted', len(rs), all(r.stopped for r in rs), f'{time.perf_counter() - t0:.2f}')\n"
        "    sys.exit(0)\n"
        "sys.exit(1)\n"
    )
    child = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert child.stdout is not None
    assert child.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=60)
    assert child.returncode == 0, err
    words = out.split()
    assert words[:3] == ["interrupted", "4", "True"], out
    assert float(words[3]) < 30.0


def test_the_dask_example_runs_on_an_existing_scheduler(tmp_path: Path):
    distributed = pytest.importorskip("dask.distributed")
    example = REPO_ROOT / "examples" / "monte_carlo_dask.py"
    # Workers as threads of this process, reached over TCP like a remote cluster.
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=None
    )
    with cluster as c:
        done = subprocess.run(
            [sys.executable, str(example), "--runs", "2", "--scheduler", c.scheduler_address],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=180,
        )
    assert done.returncode == 0, done.stderr
    assert c.scheduler_address in done.stdout
    assert "with internal-force PI" in done.stdout
