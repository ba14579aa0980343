//! Scenario files and whole runs: the embedded default carries its box, and bad scenarios say
//! what is wrong and where.

#![allow(clippy::unwrap_used)]

use std::sync::atomic::AtomicBool;

use cc_core::io::run::run;
use cc_core::io::scenario::{DEFAULT_SCENARIO, InternalForce, Scenario};

fn from_text(text: &str) -> Result<Scenario, String> {
    cc_tests::scenario_from_text(text)
}

#[test]
fn default_scenario_loads_and_assembles() {
    let s = Scenario::default_scenario().unwrap();
    assert_eq!(s.truth.k(), 2);
    assert_eq!(s.truth.dof(), 13);
    assert!(matches!(s.internal_force, InternalForce::Squeeze { newtons, .. } if newtons == 20.0));
    assert_eq!(s.urdfs.len(), 2);
    // The assembly satisfies the grasps.
    let mut data = cc_core::ClosedChainData::new(&s.truth);
    cc_core::chain::joint_space_model(&s.truth, &mut data, &s.q0, &vec![0.0; 13]).unwrap();
    let g = cc_core::sim::grasp_error_of(&s.truth, &data);
    assert!(g.translation < 1e-10 && g.rotation < 1e-10, "{g:?}");
}

#[test]
fn default_scenario_tracks_and_squeezes() {
    let s = Scenario::default_scenario().unwrap();
    let summary = run(&s, None, None, &AtomicBool::new(false), &mut |_| {});
    eprintln!("{summary}");
    assert!(summary.stopped.is_none(), "{:?}", summary.stopped);
    assert!((summary.sim_time - s.duration).abs() < 1e-9);
    assert!(summary.position_error_max < 5e-3, "position error {:.3e}", summary.position_error_max);
    assert!(summary.rotation_error_max < 2e-2, "rotation error {:.3e}", summary.rotation_error_max);
    assert!(summary.eps_error_rms < 0.5, "ε error RMS {:.3e}", summary.eps_error_rms);
    assert!(summary.grasp_drift_m < 1e-6, "grasp drift {:.3e}", summary.grasp_drift_m);
}

#[test]
fn an_interrupted_run_stops_and_says_so() {
    let s = Scenario::default_scenario().unwrap();
    let summary = run(&s, Some(1.0), None, &AtomicBool::new(true), &mut |_| {});
    let stop = summary.stopped.expect("the run says why it stopped");
    assert_eq!((stop.is_interrupt(), stop.step(), stop.time()), (true, Some(0), Some(0.0)), "{stop:?}");
    assert_eq!(stop.to_string(), "interrupted at step 0 (t = 0.000 s)");
}

#[test]
fn bad_scenarios_name_the_key_and_the_reason() {
    let cases: Vec<(String, &str)> = vec![
        (DEFAULT_SCENARIO.replace("mass = 3.0", "mass = \"heavy\""), "mass"),
        (DEFAULT_SCENARIO.replace("tip = \"tool0\"", "tip = \"nope\""), "arms[0]"),
        (DEFAULT_SCENARIO.replace("tip = \"tool0\"", "tip = \"nope\""), "tip link 'nope'"),
        (DEFAULT_SCENARIO.replace("urdf = \"../models/ur5.urdf\"", "urdf = \"missing.urdf\""), "arms[0].urdf"),
        (DEFAULT_SCENARIO.replace("kind = \"example2\"", "kind = \"magic\""), "distribution.kind"),
        (DEFAULT_SCENARIO.replace("kp_position = 100.0", "kp_position = -1.0"), "controller.kp_position"),
        (DEFAULT_SCENARIO.replace("squeeze = 20.0", "squeeze = 20.0\nbetween = [1, 1]"), "internal_force.between"),
        // A squeeze between two grasps at one tool point has no line to act along.
        (DEFAULT_SCENARIO.replace("xyz = [0.15, 0.0, 0.0]", "xyz = [-0.15, 0.0, 0.0]"), "have the same tool point"),
        (DEFAULT_SCENARIO.replace("integrator = \"rk4\"", "integrator = \"leapfrog\""), "simulation.integrator"),
        (DEFAULT_SCENARIO.replace("rate = 100.0", "rate = 0.0"), "log.rate"),
        (DEFAULT_SCENARIO.replace("[log]", "[log]\ncolour = 1"), "unknown field `colour`"),
        (DEFAULT_SCENARIO.replace("duration = 1.5", "duration = -1.5"), "trajectory.waypoints[0]"),
        // The run's length: less than one step, or beyond the step bound.
        (DEFAULT_SCENARIO.replace("duration = 6.0", "duration = 0.001"), "simulation.dt"),
        (DEFAULT_SCENARIO.replace("dt = 0.002", "dt = 1e-12"), "simulation.max_steps"),
        (DEFAULT_SCENARIO.replace("substeps = 1", "substeps = 1000000"), "simulation.max_steps"),
        (DEFAULT_SCENARIO.replace("substeps = 1", "substeps = 1000000"), "3.000e9 integration steps"),
        (
            DEFAULT_SCENARIO.replace("duration = 6.0", "duration = 1e308"),
            "more than 1.8e308 integration steps (duration 1e308 s",
        ),
        // Gravity and the object: named by their own keys.
        (
            DEFAULT_SCENARIO.replace(
                "name = ",
                "gravity = [0.0, nan, -9.81]
name = ",
            ),
            "gravity",
        ),
        (DEFAULT_SCENARIO.replace("mass = 3.0", "mass = 1e12"), "object.mass"),
        (
            DEFAULT_SCENARIO.replace("box = [0.3, 0.3, 0.2]", "inertia = [[1e12, 0, 0], [0, 1e12, 0], [0, 0, 1e12]]"),
            "object.inertia",
        ),
        (DEFAULT_SCENARIO.replace("box = [0.3, 0.3, 0.2]", "box = [1e4, 1, 1]"), "object.box"),
        // A grasp no arm can reach: the assembly fails with the residual.
        (DEFAULT_SCENARIO.replace("xyz = [0.15, 0.0, 0.0]", "xyz = [2.5, 0.0, 0.0]"), "residual"),
    ];
    for (text, needle) in cases {
        let err = from_text(&text).expect_err(needle);
        assert!(err.contains(needle), "expected '{needle}' in: {err}");
        assert!(err.contains("test.toml"), "the file is named: {err}");
    }
    // A missing table.
    let no_object = DEFAULT_SCENARIO.replace("[object]", "[objekt]");
    let err = from_text(&no_object).unwrap_err();
    assert!(err.contains("objekt") || err.contains("object"), "{err}");
}

#[test]
fn the_step_bound_is_a_key_and_long_runs_are_warned_about() {
    // 3e9 integration steps: refused by default, accepted when the user raises the bound.
    let long = DEFAULT_SCENARIO.replace("substeps = 1", "substeps = 1000000\nmax_steps = 4_000_000_000");
    let s = from_text(&long).unwrap();
    let length = s.run_length(None).unwrap();
    assert_eq!((length.control_steps, length.substeps, length.integration_steps()), (3000, 1_000_000, 3_000_000_000));
    let warning = length.warning().expect("a warning for a run of 3e9 steps");
    assert!(warning.contains("3000000000 integration steps"), "{warning}");
    // A shorter `--duration` is checked too, and the default run has no warning.
    let s = Scenario::default_scenario().unwrap();
    assert!(s.run_length(None).unwrap().warning().is_none());
    let err = s.run_length(Some(0.0005)).unwrap_err().to_string();
    assert!(err.contains("simulation.dt") && err.contains("less than one step"), "{err}");
    let summary = run(&s, Some(0.0005), None, &AtomicBool::new(false), &mut |_| {});
    match &summary.stopped {
        Some(cc_core::io::run::RunStop::Refused(e)) => assert!(e.element.contains("simulation.dt"), "{e:?}"),
        other => panic!("refused before the first step, with the key: {other:?}"),
    }
    assert_eq!(summary.steps, 0);
}

/// Records the time of every sample.
struct Times(Vec<f64>);

impl cc_core::io::sample::SampleSink for Times {
    fn record(
        &mut self,
        _: &cc_core::ClosedChainModel,
        s: &cc_core::io::sample::Sample<'_>,
    ) -> Result<(), cc_core::io::log::LogError> {
        self.0.push(s.time);
        Ok(())
    }
    fn finish(&mut self) -> Result<(), cc_core::io::log::LogError> {
        Ok(())
    }
}

#[test]
fn the_final_instant_is_logged() {
    let s = Scenario::default_scenario().unwrap();
    // dt = 2 ms, 100 Hz: a sample every 5 steps, then the final instant when it is not one.
    for (duration, samples) in [(0.5, 51), (0.503, 52)] {
        let mut times = Times(Vec::new());
        let summary = run(&s, Some(duration), Some(&mut times), &AtomicBool::new(false), &mut |_| {});
        assert!(summary.stopped.is_none(), "{:?}", summary.stopped);
        let steps = (duration / s.sim.dt).round();
        assert_eq!(summary.steps, steps as usize);
        let last = *times.0.last().unwrap();
        assert!((last - steps * s.sim.dt).abs() < 1e-9, "{duration} s: the last sample is at {last} s");
        assert_eq!(times.0.len(), samples, "{:?}", times.0);
        assert!(times.0.windows(2).all(|w| w[1] > w[0]), "{:?}", times.0);
    }
}

#[test]
fn model_error_moves_only_the_controllers_model() {
    let text = format!(
        "{DEFAULT_SCENARIO}\n[controller.model_error]\nmass_scale = 0.8\ngrasp_offset = [[0.003, 0.0, -0.002], [0.0, 0.0, 0.0]]\n"
    );
    let s = from_text(&text).unwrap();
    assert!((s.controller_model.object().mass() - 0.8 * s.truth.object().mass()).abs() < 1e-12);
    let truth_tool = s.truth.grasps()[0].x_tool_object.inverse().translation;
    let believed_tool = s.controller_model.grasps()[0].x_tool_object.inverse().translation;
    assert!((believed_tool - truth_tool - nalgebra::Vector3::new(0.003, 0.0, -0.002)).norm() < 1e-12);
    assert_eq!(s.truth.grasps()[1], s.controller_model.grasps()[1]);
    let bad = format!("{DEFAULT_SCENARIO}\n[controller.model_error]\ngrasp_offset = [[0.0, 0.0, 0.0]]\n");
    let err = from_text(&bad).unwrap_err();
    assert!(err.contains("controller.model_error.grasp_offset"), "{err}");
}
