//! The `closedchain` binary end to end: output on the shipped arms, exit codes and messages on
//! bad input, never a panic.

// A test reports failure by panicking.
#![allow(clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cc_core::{ArmModel, UrdfOptions};

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

fn closedchain(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_closedchain")).args(args).output();
    let out = out.unwrap_or_else(|e| panic!("cannot run closedchain: {e}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "closedchain {args:?} panicked:\n{stderr}");
    out
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A file under cargo's per-test temporary folder.
fn temp_file(name: &str, text: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    path
}

/// The value after `key` on the line that starts with it (`dof 6`, `total mass 16.99 kg`).
fn field(text: &str, key: &str) -> f64 {
    let line = text.lines().find(|l| l.starts_with(key)).unwrap_or_else(|| panic!("no '{key}' line in:\n{text}"));
    let value = line[key.len()..].split_whitespace().next().unwrap_or("");
    value.parse().unwrap_or_else(|_| panic!("'{key}' is followed by '{value}', not a number"))
}

fn path_str(p: &Path) -> String {
    p.display().to_string()
}

const ARMS: [(&str, &str, f64); 2] = [("ur5.urdf", "tool0", 6.0), ("panda.urdf", "panda_hand_tcp", 7.0)];

#[test]
fn info_prints_dof_and_total_mass_of_shipped_arms() {
    for (file, tip, dof) in ARMS {
        let path = models().join(file);
        let model =
            ArmModel::from_urdf_file(&path, tip, &UrdfOptions::default()).unwrap_or_else(|e| panic!("{file}: {e}"));
        for args in [vec!["info", &path_str(&path), "--tip", tip], vec!["info", &path_str(&path)]]
            .iter()
            .map(|a| a.iter().map(|s| s.to_string()).collect::<Vec<_>>())
        {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let out = closedchain(&args);
            assert!(out.status.success(), "{args:?}: {}", stderr(&out));
            let text = stdout(&out);
            assert_eq!(field(&text, "dof"), dof, "{text}");
            let mass = field(&text, "total mass");
            assert!((mass - model.total_mass()).abs() <= 1e-5 * model.total_mass(), "{mass} vs {}", model.total_mass());
            assert!(text.contains(&format!("tip {tip}")), "{text}");
            for joint in model.joint_names() {
                assert!(text.contains(joint), "joint {joint} missing from:\n{text}");
            }
        }
    }
}

#[test]
fn info_without_tip_on_a_branching_urdf_lists_the_leaves() {
    let urdf = r#"<robot name="forked">
      <link name="base"/>
      <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="left"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="right"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j0" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
      <joint name="jl" type="continuous"><parent link="a"/><child link="left"/><axis xyz="0 1 0"/></joint>
      <joint name="jr" type="continuous"><parent link="a"/><child link="right"/><axis xyz="0 1 0"/></joint>
    </robot>"#;
    let path = temp_file("forked.urdf", urdf);
    let out = closedchain(&["info", &path_str(&path)]);
    assert_eq!(out.status.code(), Some(1));
    let msg = stderr(&out);
    assert!(msg.contains("--tip") && msg.contains("left") && msg.contains("right"), "{msg}");

    // With one branch locked the other is the chain; with --tip either works.
    let out = closedchain(&["info", &path_str(&path), "--locked", "jr=0.5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("tip left"), "{}", stdout(&out));
    let out = closedchain(&["info", &path_str(&path), "--tip", "right"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(field(&stdout(&out), "dof"), 2.0);
}

#[test]
fn bench_json_has_the_six_calls() {
    for (file, tip, _) in ARMS {
        let path = models().join(file);
        let out = closedchain(&["bench", "--urdf", &path_str(&path), "--tip", tip, "--iterations", "200", "--json"]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = stdout(&out);
        let doc: serde_json::Value =
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("stdout is not one JSON document ({e}):\n{text}"));
        let obj = doc.as_object().unwrap_or_else(|| panic!("not an object: {text}"));
        let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
        keys.sort_unstable();
        assert_eq!(keys, ["crba", "fk", "jacobian", "jdot_qdot", "rnea", "rnea_derivatives"]);
        for (name, v) in obj {
            let min = v["min_ns"].as_f64().unwrap_or(f64::NAN);
            let median = v["median_ns"].as_f64().unwrap_or(f64::NAN);
            assert!(min > 0.0 && min <= median, "{name}: min {min}, median {median}");
        }
    }
}

#[test]
fn bench_table_names_every_call() {
    let path = models().join("ur5.urdf");
    let out = closedchain(&["bench", "--urdf", &path_str(&path), "--tip", "tool0", "--iterations", "100"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for call in ["fk", "rnea", "crba", "jacobian", "jdot_qdot", "rnea_derivatives"] {
        assert!(text.lines().any(|l| l.starts_with(call)), "no {call} row in:\n{text}");
    }
}

#[test]
fn unknown_tip_fails_naming_the_link() {
    let path = models().join("ur5.urdf");
    for cmd in ["info", "bench"] {
        let args: Vec<String> = match cmd {
            "info" => vec!["info".into(), path_str(&path), "--tip".into(), "no_such_link".into()],
            _ => vec!["bench".into(), "--urdf".into(), path_str(&path), "--tip".into(), "no_such_link".into()],
        };
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = closedchain(&args);
        assert_eq!(out.status.code(), Some(1), "{cmd}");
        let msg = stderr(&out);
        assert!(msg.contains("no_such_link") && msg.contains("ur5.urdf"), "{cmd}: {msg}");
        assert!(stdout(&out).is_empty());
    }
}

#[test]
fn bad_urdf_files_fail_naming_the_file() {
    let garbage = temp_file("garbage.urdf", "<robot name='x'><link name='a'></robot");
    let missing = Path::new(env!("CARGO_TARGET_TMPDIR")).join("does_not_exist.urdf");
    let not_a_tree = temp_file("two_roots.urdf", r#"<robot name="x"><link name="a"/><link name="b"/></robot>"#);
    for path in [&garbage, &missing, &not_a_tree] {
        for args in [
            vec!["info".to_string(), path_str(path)],
            vec!["info".to_string(), path_str(path), "--tip".into(), "a".into()],
            vec!["bench".to_string(), "--urdf".into(), path_str(path), "--tip".into(), "a".into()],
        ] {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let out = closedchain(&args);
            assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
            assert!(stderr(&out).contains(&path_str(path)), "{args:?}: {}", stderr(&out));
        }
    }
}

#[test]
fn usage_errors_exit_2() {
    let path = models().join("ur5.urdf");
    let p = path_str(&path);
    for args in [
        vec!["bench", "--urdf", &p],
        vec!["bench", "--urdf", &p, "--tip", "tool0", "--iterations", "0"],
        vec!["info", &p, "--locked", "elbow_joint"],
        vec!["info", &p, "--locked", "elbow_joint=wide"],
        vec!["frobnicate"],
        vec![],
    ] {
        let out = closedchain(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    }
    let out = closedchain(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
}

#[test]
fn locked_joint_values_are_checked_by_the_core() {
    let path = models().join("ur5.urdf");
    let out = closedchain(&["info", &path_str(&path), "--tip", "tool0", "--locked", "nope_joint=1"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("nope_joint"), "{}", stderr(&out));
    // Locking a path joint removes it from the chain.
    let out = closedchain(&["info", &path_str(&path), "--tip", "tool0", "--locked", "elbow_joint=0.3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(field(&stdout(&out), "dof"), 5.0);
}

// ---------------------------------------------------------------------------------------------
// Scenarios: simulate, check, bench SCENARIO.

/// The topics every log has (DESIGN §6), one message per sample.
const TOPICS: [&str; 7] = ["/tf", "/scene", "/joint_states", "/object", "/wrenches", "/diagnostics", "/joints"];
/// The topics with one message per log: each arm's URDF.
const DESCRIPTIONS: [&str; 2] = ["/robot_description/arm1", "/robot_description/arm2"];

/// A fresh folder under cargo's per-test temporary folder.
fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    dir
}

/// The shipped default scenario with its URDF paths made absolute, so it runs from anywhere,
/// with `edit` applied (`(from, to)`, each `from` must occur).
fn default_scenario_with(edits: &[(&str, &str)]) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/default.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut text = text.replace("../models/", &format!("{}/", path_str(&models())));
    for (from, to) in edits {
        assert!(text.contains(from), "'{from}' is not in the default scenario");
        text = text.replacen(from, to, 1);
    }
    text
}

/// What a log holds, read back with the reference reader.
struct LogContents {
    /// Messages per topic.
    counts: std::collections::BTreeMap<String, usize>,
    /// Attachment names.
    attachments: Vec<String>,
    /// Whether the file has a summary section with statistics (it was finished).
    finished: bool,
    /// The scenario metadata's `toml` entry.
    scenario_text: Option<String>,
}

impl LogContents {
    fn total(&self) -> usize {
        self.counts.values().sum()
    }
}

fn read_log(path: &Path) -> LogContents {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    assert!(!bytes.is_empty(), "{} is empty", path.display());
    let mut counts = std::collections::BTreeMap::new();
    let stream = mcap::MessageStream::new(&bytes).unwrap_or_else(|e| panic!("{}: not MCAP: {e}", path.display()));
    for message in stream {
        let message = message.unwrap_or_else(|e| panic!("{}: unreadable message: {e}", path.display()));
        let text = std::str::from_utf8(&message.data).unwrap_or_else(|e| panic!("message is not UTF-8: {e}"));
        serde_json::from_str::<serde_json::Value>(text)
            .unwrap_or_else(|e| panic!("{} message is not JSON ({e}): {text}", message.channel.topic));
        *counts.entry(message.channel.topic.clone()).or_insert(0) += 1;
    }
    let summary = mcap::Summary::read(&bytes).unwrap_or_else(|e| panic!("{}: bad summary: {e}", path.display()));
    let finished = summary.as_ref().is_some_and(|s| s.stats.is_some());
    let attachments =
        summary.as_ref().map(|s| s.attachment_indexes.iter().map(|a| a.name.clone()).collect()).unwrap_or_default();
    let scenario_text = summary.as_ref().and_then(|s| {
        let index = s.metadata_indexes.iter().find(|m| m.name == "scenario")?;
        let record = mcap::read::metadata(&bytes, index).ok()?;
        record.metadata.get("toml").cloned()
    });
    LogContents { counts, attachments, finished, scenario_text }
}

#[test]
fn simulate_writes_a_log_with_every_topic() {
    let dir = temp_dir("simulate_default");
    let log = dir.join("x.mcap");
    let out = closedchain(&["simulate", "--duration", "0.5", "-o", &path_str(&log), "--no-progress"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    for row in ["simulated", "tracking error, position", "max grasp drift", "wall time"] {
        assert!(text.contains(row), "summary row '{row}' missing from:\n{text}");
    }
    assert!(text.contains("0.500 s"), "{text}");
    assert!(!text.contains("STOPPED EARLY"), "{text}");
    assert!(text.contains(&path_str(&log)), "the output path is not printed:\n{text}");
    let size = std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
    assert!(size > 0);
    assert!(text.contains(&format!("{size} bytes")), "the size is not printed:\n{text}");

    let contents = read_log(&log);
    assert!(contents.finished, "the log has no summary section");
    // 0.5 s at 100 Hz: 50 samples and the final instant (t = 0.5 s), each on every topic.
    for topic in TOPICS {
        assert_eq!(contents.counts.get(topic), Some(&51), "{topic}: {:?}", contents.counts);
    }
    for topic in DESCRIPTIONS {
        assert_eq!(contents.counts.get(topic), Some(&1), "{topic}: {:?}", contents.counts);
    }
    assert_eq!(contents.counts.len(), TOPICS.len() + DESCRIPTIONS.len(), "{:?}", contents.counts);
    let mut names = contents.attachments.clone();
    names.sort();
    assert_eq!(names, ["panda.urdf", "ur5.urdf"]);
    assert!(contents.scenario_text.is_some_and(|t| t.contains("[[arms]]")));
}

#[test]
fn simulate_names_its_log_after_the_scenario() {
    let dir = temp_dir("simulate_named");
    let scenario = dir.join("carry.toml");
    std::fs::write(&scenario, default_scenario_with(&[])).unwrap_or_else(|e| panic!("{e}"));
    let out = Command::new(env!("CARGO_BIN_EXE_closedchain"))
        .args(["simulate", &path_str(&scenario), "--duration", "0.1"])
        .current_dir(&dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot run closedchain: {e}"));
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let log = dir.join("carry.mcap");
    assert!(read_log(&log).finished);
    // Not a terminal: no progress bar.
    assert!(!stderr(&out).contains('\r'), "{:?}", stderr(&out));
}

#[test]
fn bad_scenarios_fail_naming_the_key() {
    let dir = temp_dir("bad_scenarios");
    // (file name, edits of the default scenario, what the message must contain)
    type Case = (&'static str, Vec<(&'static str, &'static str)>, &'static [&'static str]);
    let cases: [Case; 5] = [
        ("wrong_type", vec![("mass = 3.0", "mass = \"heavy\"")], &["mass", "heavy", "expected f64"]),
        ("unknown_link", vec![("tip = \"tool0\"", "tip = \"no_such_link\"")], &["arms[0]", "no_such_link"]),
        ("unknown_key", vec![("mass = 3.0", "mass = 3.0\nfrobnicate = 1")], &["frobnicate"]),
        ("bad_value", vec![("kind = \"example2\"", "kind = \"example9\"")], &["distribution.kind", "example9"]),
        ("bad_duration", vec![("duration = 6.0", "duration = -1.0")], &["simulation.duration"]),
    ];
    for (name, edits, expected) in cases {
        let scenario = dir.join(format!("{name}.toml"));
        std::fs::write(&scenario, default_scenario_with(&edits)).unwrap_or_else(|e| panic!("{e}"));
        let log = dir.join(format!("{name}.mcap"));
        for args in [
            vec!["simulate".to_string(), path_str(&scenario), "-o".into(), path_str(&log)],
            vec!["check".to_string(), path_str(&scenario)],
            vec!["bench".to_string(), path_str(&scenario), "--iterations".into(), "10".into()],
        ] {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let out = closedchain(&args);
            assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
            let msg = stderr(&out);
            assert!(msg.starts_with("closedchain: error: "), "{msg}");
            assert!(msg.contains(&path_str(&scenario)), "{args:?}: the file is not named: {msg}");
            for e in expected {
                assert!(msg.contains(e), "{args:?}: '{e}' missing from: {msg}");
            }
            assert!(stdout(&out).is_empty(), "{args:?}: {}", stdout(&out));
        }
        assert!(!log.exists(), "{name}: a log was written for a bad scenario");
    }
    let missing = dir.join("missing.toml");
    let out = closedchain(&["simulate", &path_str(&missing)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains(&path_str(&missing)), "{}", stderr(&out));
    // A log that cannot be created is named too.
    let nowhere = dir.join("no_such_folder").join("x.mcap");
    let out = closedchain(&["simulate", "--duration", "0.1", "-o", &path_str(&nowhere)]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains(&path_str(&nowhere)), "{}", stderr(&out));
}

#[test]
fn a_diverging_run_exits_1_and_keeps_its_log() {
    let dir = temp_dir("diverging");
    let scenario = dir.join("coarse.toml");
    // A 0.1 s step is far too coarse for this chain: the grasp tears within a few steps.
    std::fs::write(&scenario, default_scenario_with(&[("dt = 0.002", "dt = 0.1")])).unwrap_or_else(|e| panic!("{e}"));
    let log = dir.join("coarse.mcap");
    let out = closedchain(&["simulate", &path_str(&scenario), "-o", &path_str(&log)]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let msg = stderr(&out);
    assert!(msg.contains("stopped early") && msg.contains("diverged"), "{msg}");
    assert!(stdout(&out).contains("STOPPED EARLY"), "{}", stdout(&out));
    let contents = read_log(&log);
    assert!(contents.finished && contents.total() > 0, "{:?}", contents.counts);
}

#[test]
fn check_prints_the_initial_state() {
    let out = closedchain(&["check"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    let line = text.lines().find(|l| l.starts_with("grasp residual")).unwrap_or_else(|| panic!("{text}"));
    // `grasp residual 2.9e-13 m, 6.0e-14 rad`: assembled to 1e-10 or better.
    let numbers: Vec<f64> =
        line.trim_start_matches("grasp residual").split([',', ' ']).filter_map(|w| w.parse().ok()).collect();
    assert_eq!(numbers.len(), 2, "{line}");
    assert!(numbers.iter().all(|r| *r >= 0.0 && *r < 1e-10), "{line}");
    assert!(field(&text, "cond(A D⁻¹ Aᵀ)") >= 1.0, "{text}");
    for key in ["arm 1 ur5: 6 dof", "arm 2 panda: 7 dof", "object 3 kg", "grasp 1:", "grasp 2:"] {
        assert!(text.contains(key), "'{key}' missing from:\n{text}");
    }
    for key in ["distribution", "initial q", "torques to hold", "warnings"] {
        assert!(text.lines().any(|l| l.starts_with(key)), "no '{key}' line in:\n{text}");
    }

    // The same scenario from a file prints the same state.
    let dir = temp_dir("check_file");
    let scenario = dir.join("carry.toml");
    std::fs::write(&scenario, default_scenario_with(&[])).unwrap_or_else(|e| panic!("{e}"));
    let out = closedchain(&["check", &path_str(&scenario)]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let from_file = stdout(&out);
    let tail = |t: &str| t.lines().skip(1).map(str::to_owned).collect::<Vec<_>>();
    assert_eq!(tail(&from_file), tail(&text));
}

#[test]
fn check_reports_the_moore_penrose_warning() {
    let dir = temp_dir("check_warning");
    let scenario = dir.join("mp.toml");
    // Grasps off-centre: the CoM is 0.1 m from the grasp centroid.
    let text = default_scenario_with(&[
        ("kind = \"example2\"\nshares = [0.5, 0.5]", "kind = \"example3\""),
        ("xyz = [0.15, 0.0, 0.0]", "xyz = [0.15, 0.0, 0.1]"),
        ("xyz = [-0.15, 0.0, 0.0]", "xyz = [-0.15, 0.0, 0.1]"),
    ]);
    std::fs::write(&scenario, text).unwrap_or_else(|e| panic!("{e}"));
    let out = closedchain(&["check", &path_str(&scenario)]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("Moore–Penrose") && text.contains("off the grasp centroid"), "{text}");
}

#[test]
fn bench_json_for_a_scenario_has_the_four_calls() {
    let out = closedchain(&["bench", "--json", "--iterations", "50"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    let doc: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("stdout is not one JSON document ({e}):\n{text}"));
    let obj = doc.as_object().unwrap_or_else(|| panic!("not an object: {text}"));
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "control_step",
            "forward_dynamics",
            "forward_dynamics_derivatives",
            "optimal_distribution",
            "optimal_distribution_rigid_warm",
            "optimal_distribution_warm",
            "sim_step"
        ]
    );
    for (name, v) in obj {
        let min = v["min_ns"].as_f64().unwrap_or(f64::NAN);
        let median = v["median_ns"].as_f64().unwrap_or(f64::NAN);
        assert!(min > 0.0 && min <= median, "{name}: min {min}, median {median}");
    }

    let dir = temp_dir("bench_scenario");
    let scenario = dir.join("carry.toml");
    std::fs::write(&scenario, default_scenario_with(&[])).unwrap_or_else(|e| panic!("{e}"));
    let out = closedchain(&["bench", &path_str(&scenario), "--iterations", "20"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    for call in [
        "forward_dynamics",
        "control_step",
        "sim_step",
        "optimal_distribution",
        "optimal_distribution_warm",
        "optimal_distribution_rigid_warm",
    ] {
        assert!(text.lines().any(|l| l.starts_with(call)), "no {call} row in:\n{text}");
    }
}

#[test]
fn bench_forms_do_not_mix() {
    let urdf = path_str(&models().join("ur5.urdf"));
    for args in [
        vec!["bench", "some.toml", "--urdf", &urdf, "--tip", "tool0"],
        vec!["bench", "--tip", "tool0"],
        vec!["bench", "--base", "base_link"],
        vec!["simulate", "--duration", "0"],
        vec!["simulate", "--duration", "nan"],
        vec!["check", "a.toml", "b.toml"],
    ] {
        let out = closedchain(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    }
}

/// Sends `signal` (`INT`, `TERM`, `HUP`, `KILL`) to `pid` with the system's `kill` (the
/// workspace denies the unsafe libc call).
fn send(signal: &str, pid: u32) {
    let status = Command::new("kill").args([&format!("-{signal}"), &pid.to_string()]).status();
    assert!(status.as_ref().is_ok_and(|s| s.success()), "kill -{signal} {pid} failed: {status:?}");
}

/// Starts a one-hour `simulate` writing `log` and waits until the run is under way (its
/// temporary log exists beside `log`: the handler is installed by then).
#[cfg(unix)]
fn start_long_run(log: &Path) -> std::process::Child {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    // Long enough that no build of the run finishes it in the second it is given.
    let child = Command::new(env!("CARGO_BIN_EXE_closedchain"))
        .args(["simulate", "--duration", "3600", "-o", &path_str(log), "--no-progress"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run closedchain: {e}"));
    let dir = log.parent().unwrap_or_else(|| panic!("{} has no folder", log.display()));
    let t0 = Instant::now();
    let started = || std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_some());
    while !started() && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(1000));
    child
}

/// Interrupts a long run with `signal`: exit 130, the summary printed, the log finished.
#[cfg(unix)]
fn a_signal_finishes_the_log_and_exits_130(signal: &str) {
    let dir = temp_dir(&format!("interrupted_{signal}"));
    let log = dir.join("long.mcap");
    let child = start_long_run(&log);
    assert!(!log.exists(), "the target appears before the log is finished");
    send(signal, child.id());
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    let msg = stderr(&out);
    assert!(!msg.contains("panicked"), "{msg}");
    assert_eq!(out.status.code(), Some(130), "SIG{signal}: {msg}\n{}", stdout(&out));
    assert!(msg.contains("interrupted") && msg.contains("the log up to then is complete"), "{msg}");
    let text = stdout(&out);
    assert!(text.contains("STOPPED EARLY") && text.contains(&path_str(&log)), "{text}");

    let contents = read_log(&log);
    assert!(contents.finished, "an interrupted log must still be finished (SIG{signal})");
    let full_run = 3600 * 100 * TOPICS.len() + DESCRIPTIONS.len();
    let total = contents.total();
    assert!(total > 0 && total < full_run, "{total} messages; a full run has {full_run}");
    // Every sample was written whole: each topic has the same count.
    let counts: Vec<usize> =
        contents.counts.iter().filter(|(t, _)| !DESCRIPTIONS.contains(&t.as_str())).map(|(_, &c)| c).collect();
    assert_eq!(counts.len(), TOPICS.len(), "{:?}", contents.counts);
    assert!(counts.windows(2).all(|w| w[0] == w[1]), "{:?}", contents.counts);
    // Only the log is left in the folder: the temporary file was renamed into place.
    assert_eq!(std::fs::read_dir(&dir).map(|d| d.count()).unwrap_or(0), 1, "a temporary file is left");
}

#[cfg(unix)]
#[test]
fn ctrl_c_finishes_the_log_and_exits_130() {
    a_signal_finishes_the_log_and_exits_130("INT");
}

#[cfg(unix)]
#[test]
fn sigterm_finishes_the_log_and_exits_130() {
    a_signal_finishes_the_log_and_exits_130("TERM");
}

#[cfg(unix)]
#[test]
fn sighup_finishes_the_log_and_exits_130() {
    a_signal_finishes_the_log_and_exits_130("HUP");
}

#[cfg(unix)]
#[test]
fn sigkill_leaves_the_previous_log_whole() {
    let dir = temp_dir("killed");
    let log = dir.join("run.mcap");
    let out = closedchain(&["simulate", "--duration", "0.2", "-o", &path_str(&log), "--no-progress"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let first = std::fs::read(&log).unwrap_or_else(|e| panic!("{e}"));
    let mut child = start_long_run(&log);
    send("KILL", child.id());
    let _ = child.wait();
    // The first run's log is untouched; the killed run's is the `.partial` file beside it.
    assert_eq!(std::fs::read(&log).unwrap_or_else(|e| panic!("{e}")), first, "the first log was lost");
    let partial: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{e}"))
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        .collect();
    assert_eq!(partial.len(), 1, "the killed run's partial log");
    assert!(partial[0].metadata().map(|m| m.len()).unwrap_or(0) > 0);
}

#[test]
fn a_log_over_its_own_scenario_is_refused() {
    let dir = temp_dir("same_file");
    let scenario = dir.join("my.toml");
    let text = default_scenario_with(&[]);
    std::fs::write(&scenario, &text).unwrap_or_else(|e| panic!("{e}"));
    // The same file however it is spelled: the path, `./`, a symbolic link; a URDF too.
    let spelled = dir.join(".").join("my.toml");
    let link = dir.join("link.mcap");
    #[cfg(unix)]
    std::os::unix::fs::symlink(&scenario, &link).unwrap_or_else(|e| panic!("{e}"));
    let urdf = models().join("ur5.urdf");
    let urdf_text = std::fs::read(&urdf).unwrap_or_else(|e| panic!("{e}"));
    let mut outputs = vec![scenario.clone(), spelled, urdf.clone()];
    if cfg!(unix) {
        outputs.push(link);
    }
    for output in outputs {
        let out = closedchain(&["simulate", &path_str(&scenario), "-o", &path_str(&output), "--duration", "0.1"]);
        assert_eq!(out.status.code(), Some(1), "{}: {}", output.display(), stderr(&out));
        assert!(stderr(&out).contains("refused") && stderr(&out).contains("input file"), "{}", stderr(&out));
    }
    assert_eq!(std::fs::read_to_string(&scenario).unwrap_or_default(), text, "the scenario was damaged");
    assert_eq!(std::fs::read(&urdf).unwrap_or_default(), urdf_text, "the URDF was damaged");
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_gives_the_os_error_and_no_false_complete() {
    let out = closedchain(&["simulate", "--duration", "0.2", "-o", "/dev/full", "--no-progress"]);
    let msg = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{msg}");
    assert!(msg.contains("/dev/full") && msg.contains("No space left on device"), "{msg}");
    assert!(!msg.contains("is complete"), "a log without its footer is called complete: {msg}");
}

#[test]
fn runs_too_long_or_too_short_are_refused_before_any_log() {
    let dir = temp_dir("run_length");
    for (name, edit, needle) in [
        ("tiny_dt", ("dt = 0.002", "dt = 1e-12"), "simulation.max_steps"),
        ("substeps", ("substeps = 1", "substeps = 1000000"), "simulation.max_steps"),
        ("big_dt", ("dt = 0.002", "dt = 10.0"), "simulation.dt"),
    ] {
        let scenario = dir.join(format!("{name}.toml"));
        std::fs::write(&scenario, default_scenario_with(&[edit])).unwrap_or_else(|e| panic!("{e}"));
        for command in ["check", "simulate"] {
            let t0 = std::time::Instant::now();
            let out = closedchain(&[command, &path_str(&scenario)]);
            assert_eq!(out.status.code(), Some(1), "{command} {name}: {}", stderr(&out));
            assert!(stderr(&out).contains(needle), "{command} {name}: {}", stderr(&out));
            assert!(t0.elapsed().as_secs() < 20, "{command} {name} took {:?}", t0.elapsed());
        }
    }
    // `--duration` shorter than dt, on the command line.
    let out = closedchain(&["simulate", "--duration", "0.001", "-o", &path_str(&dir.join("x.mcap"))]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("less than one step"), "{}", stderr(&out));
    assert!(!dir.join("x.mcap").exists());
    // A long run the user allows: a warning with the step count.
    let scenario = dir.join("allowed.toml");
    let edit = ("substeps = 1", "substeps = 500\nmax_steps = 2_000_000");
    std::fs::write(&scenario, default_scenario_with(&[edit])).unwrap_or_else(|e| panic!("{e}"));
    let out = closedchain(&["check", &path_str(&scenario)]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stdout(&out).contains("1500000 integration steps"), "{}", stdout(&out));
    assert!(stdout(&out).contains("a long run"), "{}", stdout(&out));
}

#[test]
fn control_characters_in_names_are_escaped() {
    let dir = temp_dir("ansi");
    let scenario = dir.join("ansi.toml");
    let text = default_scenario_with(&[("name = \"default carry", "name = \"\\u001b[2J\\u001b[31mred\\rcarry")]);
    std::fs::write(&scenario, text).unwrap_or_else(|e| panic!("{e}"));
    for args in [vec!["check".to_string(), path_str(&scenario)], {
        let log = path_str(&dir.join("ansi.mcap"));
        vec!["simulate".into(), path_str(&scenario), "--duration".into(), "0.05".into(), "-o".into(), log]
    }] {
        let out = closedchain(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(out.status.code(), Some(0), "{args:?}: {}", stderr(&out));
        let all = format!("{}{}", stdout(&out), stderr(&out));
        assert!(!all.contains('\u{1b}') && !all.contains('\r'), "a raw control character: {all:?}");
        assert!(all.contains("\\u{1b}[31mred\\u{d}carry"), "the name is not shown escaped: {all}");
    }
}

#[test]
fn hostile_urdfs_exit_1_with_a_place_never_a_signal() {
    let deep = format!("<robot name=\"d\">{}{}<link name=\"a\"/></robot>", "<x>".repeat(20_000), "</x>".repeat(20_000));
    let path = temp_file("deep.urdf", &deep);
    let out = closedchain(&["info", &path_str(&path), "--tip", "a"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("deep.urdf:1: document: nests elements more than 256 deep"), "{}", stderr(&out));
    // The same file named in a scenario: check and simulate refuse it the same way.
    let dir = temp_dir("hostile_scenario");
    std::fs::write(dir.join("deep.urdf"), &deep).unwrap_or_else(|e| panic!("{e}"));
    let ur5 = format!("urdf = \"{}/ur5.urdf\"", path_str(&models()));
    let toml = default_scenario_with(&[(&ur5, "urdf = \"deep.urdf\"")]);
    std::fs::write(dir.join("s.toml"), toml).unwrap_or_else(|e| panic!("{e}"));
    let (scenario, log) = (path_str(&dir.join("s.toml")), path_str(&dir.join("s.mcap")));
    for args in [vec!["check", scenario.as_str()], vec!["simulate", scenario.as_str(), "-o", log.as_str()]] {
        let cmd = args[0];
        let out = closedchain(&args);
        assert_eq!(out.status.code(), Some(1), "{cmd}: {}", stderr(&out));
        assert!(stderr(&out).contains("deep.urdf:1: document: nests elements"), "{cmd}: {}", stderr(&out));
    }
    let out = closedchain(&["info", "/dev/zero", "--tip", "a"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("/dev/zero: file: cannot be read: it is not a regular file"), "{}", stderr(&out));
}

#[test]
fn the_inertia_policy_is_chosen_with_a_flag() {
    let bad = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/urdfs/bad/inertia_triangle.urdf");
    let out = closedchain(&["info", &path_str(&bad), "--tip", "tool"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("triangle inequality") && stderr(&out).contains("'fix'"), "{}", stderr(&out));
    for policy in ["warn", "fix"] {
        let out = closedchain(&["info", &path_str(&bad), "--tip", "tool", "--inertia", policy]);
        assert!(out.status.success(), "{policy}: {}", stderr(&out));
        assert!(
            stderr(&out).starts_with("warning: ") && stderr(&out).contains(&format!("'{policy}'")),
            "{}",
            stderr(&out)
        );
    }
    let out = closedchain(&["info", &path_str(&bad), "--tip", "tool", "--inertia", "balance"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}
