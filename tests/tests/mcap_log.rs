//! The MCAP log (DESIGN §6): every topic with its schema and encoding, every message valid
//! against its schema, sim time as log time and timestamp, the scenario and URDFs inside, `/tf`
//! equal to forward kinematics, a file that stays readable when the log is dropped unfinished or
//! a panic unwinds through it, and NaN refused with the topic and field named.

#![allow(clippy::unwrap_used, clippy::panic)]

use std::collections::{BTreeMap, HashMap};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::OnceLock;

use cc_core::arm::kinematics::update_frame_poses;
use cc_core::chain::{ClosedChainData, forward_dynamics};
use cc_core::control::trajectory::ObjectReference;
use cc_core::io::log::{
    FORCE_SCALE_M_PER_N, LogError, McapLog, ROBOT_DESCRIPTION_SCHEMA, ROBOT_DESCRIPTION_TOPIC, TOPICS,
};
use cc_core::io::sample::{Diagnostics, Sample, SampleSink, TruthState};
use cc_core::{ArmData, ClosedChainModel, DistributionSpec, Se3};
use cc_tests::chain::{chain_of, random_states};
use cc_tests::{assert_close, repo_root};
use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3, Vector6};
use serde_json::Value;

const SCENARIO: &str = "# test scenario\n[run]\nduration = 0.5\nlog_rate = 100.0\n";
const DT: f64 = 0.01;
const COUNT: usize = 50;
/// Messages once per log: the two arms' robot descriptions (when the URDFs are attached).
const DESCRIPTIONS: usize = 2;

/// The truth of one instant, owned: what a [`TruthState`] borrows, and ε.
#[derive(Clone)]
struct Truth {
    arms: Vec<ArmData>,
    object_pose: Se3,
    object_twist: Vector6<f64>,
    wrenches: DVector<f64>,
    motion_wrenches: DVector<f64>,
    internal_wrenches: DVector<f64>,
    eps: DVector<f64>,
}

impl Truth {
    fn state(&self) -> TruthState<'_> {
        TruthState {
            arms: &self.arms,
            object_pose: &self.object_pose,
            object_twist: &self.object_twist,
            wrenches: &self.wrenches,
            motion_wrenches: &self.motion_wrenches,
            internal_wrenches: &self.internal_wrenches,
        }
    }
}

/// Everything a [`Sample`] borrows, for one instant.
struct Instant {
    time: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    truth: Truth,
    reference: ObjectReference,
    eps_desired: Vec<f64>,
    diagnostics: Diagnostics,
    friction_margins: Vec<f64>,
}

impl Instant {
    fn sample(&self) -> Sample<'_> {
        Sample {
            time: self.time,
            q: &self.q,
            qd: &self.qd,
            tau_commanded: &self.tau,
            tau_applied: &self.tau,
            truth: self.truth.state(),
            reference: &self.reference,
            pose_error: self.truth.object_pose.error_to(&self.reference.pose),
            eps: self.truth.eps.as_slice(),
            eps_desired: &self.eps_desired,
            diagnostics: self.diagnostics,
            friction_margins: &self.friction_margins,
        }
    }
}

/// A UR5 and a Panda holding a box, and `COUNT` instants through five consistent states.
fn fixture() -> &'static (ClosedChainModel, Vec<Instant>) {
    static FIXTURE: OnceLock<(ClosedChainModel, Vec<Instant>)> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let model = chain_of(&["ur5", "panda"], DistributionSpec::example3());
        let states = random_states(&model, 5, 11);
        let m = model.constraint_dim();
        let instants = (0..COUNT)
            .map(|n| {
                let (q, qd) = states[n % states.len()].clone();
                let tau: Vec<f64> = (0..model.dof()).map(|i| 2.0 * ((n + 3 * i) as f64).sin()).collect();
                let mut data = ClosedChainData::new(&model);
                let fd = forward_dynamics(&model, &mut data, &q, &qd, &tau).unwrap();
                let (wrenches, motion_wrenches, internal_wrenches, eps, schur_condition) = (
                    fd.wrenches().clone(),
                    fd.motion_wrenches().clone(),
                    fd.internal_wrenches().clone(),
                    fd.eps().clone(),
                    fd.schur_condition_estimate(),
                );
                let js = data.joint_space().unwrap();
                let mut arms = js.arms().to_vec();
                for (arm, data) in model.arms().iter().zip(arms.iter_mut()) {
                    update_frame_poses(arm, data);
                }
                let (object_pose, object_twist) = (*js.object_pose(), *js.object_twist());
                let truth =
                    Truth { arms, object_pose, object_twist, wrenches, motion_wrenches, internal_wrenches, eps };
                let mut pose = truth.object_pose;
                pose.translation += Vector3::new(0.01, -0.02, 0.005 * n as f64);
                let reference = ObjectReference {
                    pose,
                    twist: Vector6::new(0.1, 0.0, -0.1, 0.0, 0.2, 0.0),
                    acceleration: Vector6::zeros(),
                };
                let diagnostics = Diagnostics {
                    grasp_error_m: 1e-9 * n as f64,
                    grasp_error_rad: 2e-9,
                    a_qdot_norm: 1e-12,
                    energy_balance: -1e-6,
                    energy: 12.5 + n as f64,
                    schur_condition,
                    control_step_ns: 3100.0,
                    torque_limit_violations: n % 3,
                    torque_ratio: 0.25 + 0.01 * n as f64,
                    optimal_infeasible_steps: n / 4,
                };
                let friction_margins = vec![0.5 - 0.1 * n as f64, 2.0, -1.25];
                Instant {
                    time: n as f64 * DT,
                    q,
                    qd,
                    tau,
                    truth,
                    reference,
                    eps_desired: vec![1.5; m],
                    diagnostics,
                    friction_margins,
                }
            })
            .collect();
        (model, instants)
    })
}

fn urdfs() -> Vec<(String, Vec<u8>)> {
    ["ur5.urdf", "panda.urdf"]
        .iter()
        .map(|f| (f.to_string(), std::fs::read(repo_root().join("models").join(f)).unwrap()))
        .collect()
}

fn tmp(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("mcap_log_{name}.mcap"))
}

/// Writes `count` instants of the fixture to a new log at `path` (not finished).
fn write(path: &PathBuf, count: usize) -> McapLog {
    let (model, instants) = fixture();
    let mut log = McapLog::create(path, model, SCENARIO, &urdfs()).unwrap();
    for inst in &instants[..count] {
        log.record(model, &inst.sample()).unwrap();
    }
    log
}

/// Every message of the file: `(topic, log_time, publish_time, JSON)`, in file order.
fn messages(bytes: &[u8]) -> Vec<(String, u64, u64, Value)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            (m.channel.topic.clone(), m.log_time, m.publish_time, v)
        })
        .collect()
}

/// A small JSON-schema check: types, `required`, `properties` (no other keys allowed: a typo in
/// a field name fails), `items`, `oneOf` of consts, `minimum`/`maximum`, `minItems`/`maxItems`.
fn validate(schema: &Value, v: &Value, path: &str) -> Result<(), String> {
    if let Some(t) = schema.get("type").and_then(Value::as_str) {
        let ok = match t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "number" => v.is_number(),
            "integer" => v.is_u64() || v.is_i64(),
            "string" => v.is_string(),
            "boolean" => v.is_boolean(),
            other => return Err(format!("{path}: unknown schema type {other}")),
        };
        if !ok {
            return Err(format!("{path}: expected {t}, got {v}"));
        }
    }
    if let Some(options) = schema.get("oneOf").and_then(Value::as_array)
        && !options.iter().any(|o| o.get("const") == Some(v))
    {
        return Err(format!("{path}: {v} is none of {options:?}"));
    }
    if let (Some(min), Some(x)) = (schema.get("minimum").and_then(Value::as_f64), v.as_f64())
        && x < min
    {
        return Err(format!("{path}: {x} < minimum {min}"));
    }
    if let (Some(max), Some(x)) = (schema.get("maximum").and_then(Value::as_f64), v.as_f64())
        && x > max
    {
        return Err(format!("{path}: {x} > maximum {max}"));
    }
    if let Some(obj) = v.as_object() {
        let props = schema.get("properties").and_then(Value::as_object);
        for r in schema.get("required").and_then(Value::as_array).into_iter().flatten() {
            let r = r.as_str().unwrap();
            if !obj.contains_key(r) {
                return Err(format!("{path}: required field {r} missing"));
            }
        }
        if let Some(props) = props {
            for (k, x) in obj {
                let sub = props.get(k).ok_or_else(|| format!("{path}: field {k} is not in the schema"))?;
                validate(sub, x, &format!("{path}.{k}"))?;
            }
        }
    }
    if let Some(xs) = v.as_array() {
        let len = xs.len() as u64;
        if let Some(n) = schema.get("minItems").and_then(Value::as_u64)
            && len < n
        {
            return Err(format!("{path}: {len} items < minItems {n}"));
        }
        if let Some(n) = schema.get("maxItems").and_then(Value::as_u64)
            && len > n
        {
            return Err(format!("{path}: {len} items > maxItems {n}"));
        }
        if let Some(items) = schema.get("items") {
            for (i, x) in xs.iter().enumerate() {
                validate(items, x, &format!("{path}[{i}]"))?;
            }
        }
    }
    Ok(())
}

fn time_ns(v: &Value) -> u64 {
    v["sec"].as_u64().unwrap() * 1_000_000_000 + v["nsec"].as_u64().unwrap()
}

fn se3_of(t: &Value) -> Se3 {
    let (p, r) = (&t["translation"], &t["rotation"]);
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
    let q = UnitQuaternion::from_quaternion(Quaternion::new(f(r, "w"), f(r, "x"), f(r, "y"), f(r, "z")));
    Se3::new(q.to_rotation_matrix().into_inner(), Vector3::new(f(p, "x"), f(p, "y"), f(p, "z")))
}

fn assert_pose_close(what: &str, a: &Se3, b: &Se3, tol: f64) {
    let e = a.error_to(b);
    assert!(e.norm() < tol, "{what}: pose error {:.3e} (translation {a:?} vs {b:?})", e.norm());
}

#[test]
fn log_has_every_topic_schema_metadata_and_attachment() {
    let path = tmp("complete");
    let mut log = write(&path, COUNT);
    log.finish().unwrap();
    assert!(log.is_finished());
    log.finish().unwrap(); // idempotent
    drop(log);

    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("the file has a summary section");
    assert!(!summary.chunk_indexes.is_empty(), "the file is chunked and indexed");
    let stats = summary.stats.as_ref().expect("statistics");
    assert_eq!(stats.message_count, (COUNT * TOPICS.len() + DESCRIPTIONS) as u64);
    assert_eq!(stats.message_end_time, ((COUNT - 1) as f64 * DT * 1e9).round() as u64);

    let mut by_topic = HashMap::new();
    for ch in summary.channels.values() {
        let schema = ch.schema.as_ref().expect("every channel has a schema");
        assert_eq!(ch.message_encoding, "json", "{}", ch.topic);
        assert_eq!(schema.encoding, "jsonschema", "{}", ch.topic);
        let json: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(json["title"], schema.name.as_str(), "schema title of {}", ch.topic);
        let once = ch.topic.starts_with(ROBOT_DESCRIPTION_TOPIC);
        assert_eq!(stats.channel_message_counts[&ch.id], if once { 1 } else { COUNT as u64 }, "{}", ch.topic);
        by_topic.insert(ch.topic.clone(), (schema.name.clone(), json));
    }
    for (topic, schema_name) in TOPICS {
        assert_eq!(by_topic.get(topic).map(|s| s.0.as_str()), Some(schema_name), "{topic}");
    }
    assert_eq!(TOPICS.map(|t| t.1)[..2], ["foxglove.FrameTransforms", "foxglove.SceneUpdate"]);
    for i in 1..=DESCRIPTIONS {
        let topic = format!("{ROBOT_DESCRIPTION_TOPIC}{i}");
        assert_eq!(by_topic.get(&topic).map(|s| s.0.as_str()), Some(ROBOT_DESCRIPTION_SCHEMA), "{topic}");
    }
    assert_eq!(by_topic.len(), TOPICS.len() + DESCRIPTIONS);

    // The scenario and the URDFs.
    let metas: Vec<_> = summary.metadata_indexes.iter().map(|i| mcap::read::metadata(&bytes, i).unwrap()).collect();
    let scenario = metas.iter().find(|m| m.name == "scenario").expect("scenario metadata");
    assert_eq!(scenario.metadata["toml"], SCENARIO);
    assert_eq!(scenario.metadata["closedchain_version"], env!("CARGO_PKG_VERSION"));
    assert!(scenario.metadata["arms"].contains("arm2/"), "{}", scenario.metadata["arms"]);
    let attachments: BTreeMap<_, _> = summary
        .attachment_indexes
        .iter()
        .map(|i| {
            let a = mcap::read::attachment(&bytes, i).unwrap();
            assert_eq!(a.media_type, "application/xml");
            (a.name.clone(), a.data.into_owned())
        })
        .collect();
    assert_eq!(attachments, urdfs().into_iter().collect::<BTreeMap<_, _>>());

    // Every message: valid against its schema, sim time everywhere, increasing.
    let msgs = messages(&bytes);
    assert_eq!(msgs.len(), COUNT * TOPICS.len() + DESCRIPTIONS);
    let mut last: HashMap<&str, u64> = HashMap::new();
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (topic, log_time, publish_time, v) in &msgs {
        validate(&by_topic[topic].1, v, topic).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(log_time, publish_time);
        if topic.starts_with(ROBOT_DESCRIPTION_TOPIC) {
            assert_eq!(*log_time, 0, "{topic}: published once, at the start");
            continue;
        }
        let n = seen.entry(topic.as_str()).or_default();
        assert_eq!(*log_time, (*n as f64 * DT * 1e9).round() as u64, "{topic} message {n}");
        *n += 1;
        if !topic.starts_with("/tf") && !topic.starts_with("/scene") {
            assert_eq!(time_ns(&v["timestamp"]), *log_time, "{topic}");
        }
        if let Some(prev) = last.insert(topic.as_str(), *log_time) {
            assert!(*log_time > prev, "{topic}: time went from {prev} to {log_time}");
        }
        // Nested timestamps too.
        for t in v["transforms"].as_array().into_iter().flatten() {
            assert_eq!(time_ns(&t["timestamp"]), *log_time);
        }
        for e in v["entities"].as_array().into_iter().flatten() {
            assert_eq!(time_ns(&e["timestamp"]), *log_time);
        }
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn tf_composes_to_forward_kinematics() {
    let (model, instants) = fixture();
    let path = tmp("tf");
    write(&path, COUNT).finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let tfs: Vec<Value> = messages(&bytes).into_iter().filter(|m| m.0 == "/tf").map(|m| m.3).collect();
    assert_eq!(tfs.len(), COUNT);
    for (n, msg) in tfs.iter().enumerate().step_by(7) {
        let inst = &instants[n];
        let mut parent_of: HashMap<String, (String, Se3)> = HashMap::new();
        for t in msg["transforms"].as_array().unwrap() {
            let child = t["child_frame_id"].as_str().unwrap().to_owned();
            let parent = t["parent_frame_id"].as_str().unwrap().to_owned();
            assert!(parent_of.insert(child.clone(), (parent, se3_of(t))).is_none(), "{child} published twice");
        }
        let world_pose = |frame: &str| {
            let mut x = Se3::identity();
            let mut f = frame.to_owned();
            while f != "world" {
                let (p, x_pf) = parent_of.get(&f).unwrap_or_else(|| panic!("frame {f} has no parent in /tf"));
                x = x_pf.compose(&x);
                f = p.clone();
            }
            x
        };
        for (i, arm) in model.arms().iter().enumerate() {
            let prefix = format!("arm{}/", i + 1);
            let data = &inst.truth.arms[i];
            assert_pose_close("base", &world_pose(&format!("{prefix}{}", arm.base_link())), arm.base_pose(), 1e-12);
            assert_pose_close(
                &format!("{prefix} tool at sample {n}"),
                &world_pose(&format!("{prefix}{}", arm.tip_link())),
                &data.o_m_tool,
                1e-9,
            );
            for (f, frame) in arm.frames().iter().enumerate() {
                let name = format!("{prefix}{}", frame.name);
                assert_pose_close(&name, &world_pose(&name), &data.frame_poses[f], 1e-9);
            }
        }
        assert_pose_close("object", &world_pose("object"), &inst.truth.object_pose, 1e-12);
        assert_eq!(parent_of.len(), model.arms().iter().map(|a| a.frames().len()).sum::<usize>() + 1);
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn wrench_scalars_and_scene_arrows_follow_the_sample() {
    let (model, instants) = fixture();
    let path = tmp("wrenches");
    write(&path, 3).finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let msgs = messages(&bytes);
    let get = |topic: &str, n: usize| &msgs.iter().filter(|m| m.0 == topic).nth(n).unwrap().3;
    for (n, inst) in instants[..3].iter().enumerate() {
        let w = get("/wrenches", n);
        let f = &inst.truth.wrenches;
        let total: Vec<f64> = w["total"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        // (serde_json's default parser may be 1 ulp off; the writer is exact, see log/json.rs.)
        assert_close("total", &total, f.as_slice(), 1e-15);
        let scene = get("/scene", n);
        let entities = scene["entities"].as_array().unwrap();
        let ids: Vec<&str> = entities.iter().map(|e| e["id"].as_str().unwrap()).collect();
        assert_eq!(ids, ["object", "desired", "wrenches"]);
        assert_eq!(entities[0]["frame_id"], "object");
        let size = &entities[0]["cubes"][0]["size"];
        assert_eq!([size["x"].as_f64(), size["y"].as_f64(), size["z"].as_f64()], [Some(0.3), Some(0.3), Some(0.2)]);
        let arrows = entities[2]["arrows"].as_array().unwrap();
        assert_eq!(arrows.len(), 2 * model.k());
        for i in 0..model.k() {
            let force = f.fixed_rows::<3>(6 * i).into_owned();
            let key = format!("grasp{}_force_norm", i + 1);
            assert!((w[&key].as_f64().unwrap() - force.norm()).abs() < 1e-12, "{key}");
            assert_close("force_z", &[w[format!("grasp{}_force_z", i + 1)].as_f64().unwrap()], &[force.z], 1e-15);
            // The arrow starts at the tool point and is ‖f‖·scale long, along f.
            let a = &arrows[2 * i];
            let len = a["shaft_length"].as_f64().unwrap() + a["head_length"].as_f64().unwrap();
            assert!((len - force.norm() * FORCE_SCALE_M_PER_N).abs() < 1e-12);
            let pose = &a["pose"];
            let t = Se3::new(
                se3_of(&serde_json::json!({"translation": pose["position"], "rotation": pose["orientation"]})).rotation,
                Vector3::zeros(),
            );
            let along = t.rotation * Vector3::x();
            assert!((along - force.normalize()).norm() < 1e-9, "grasp {i}: arrow along {along:?}, force {force:?}");
            let p = &pose["position"];
            let tool = inst.truth.arms[i].o_m_tool.translation;
            let xyz = |v: &Value| ["x", "y", "z"].map(|k| v[k].as_f64().unwrap());
            assert_close("arrow tail", &xyz(p), tool.as_slice(), 1e-15);
        }
        let eps_err = inst.truth.eps.iter().zip(&inst.eps_desired).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        assert!((w["eps_error_norm"].as_f64().unwrap() - eps_err).abs() < 1e-12);
        let o = get("/object", n);
        let e = inst.truth.object_pose.error_to(&inst.reference.pose);
        assert!((o["error_position_m"].as_f64().unwrap() - e.fixed_rows::<3>(0).norm()).abs() < 1e-15);
        let d = get("/diagnostics", n);
        assert_eq!(d["torque_limit_violations"].as_u64(), Some(inst.diagnostics.torque_limit_violations as u64));
        assert_eq!(d["torque_ratio"].as_f64(), Some(inst.diagnostics.torque_ratio));
        assert_eq!(d["optimal_infeasible_steps"].as_u64(), Some(inst.diagnostics.optimal_infeasible_steps as u64));
        let margins: Vec<f64> = d["friction_margins"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(margins, inst.friction_margins);
        let j = get("/joint_states", n);
        assert_eq!(j["name"].as_array().unwrap().len(), model.dof());
        assert!(j["name"][0].as_str().unwrap().starts_with("arm1/"));
        assert!(j["name"][model.dof() - 1].as_str().unwrap().starts_with("arm2/"));
    }
    std::fs::remove_file(&path).unwrap();
}

/// Standard base64 (with padding) → bytes.
fn base64_decode(s: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    assert_eq!(s.len() % 4, 0, "base64 length");
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let n = chunk[..4 - pad].iter().enumerate().fold(0u32, |n, (i, &c)| n | (u32::from(value(c)) << (18 - 6 * i)));
        out.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
    }
    out
}

/// The `name` attribute of every `<tag …>` start tag of `xml`, in order.
fn names_of(xml: &str, tag: &str) -> Vec<String> {
    let open = format!("<{tag} ");
    xml.match_indices(&open)
        .map(|(at, _)| {
            let rest = &xml[at..];
            let start = rest.find("name=\"").unwrap() + 6;
            rest[start..start + rest[start..].find('"').unwrap()].to_owned()
        })
        .collect()
}

#[test]
fn each_arm_urdf_is_published_prefixed_and_joints_follow_the_sample() {
    let (model, instants) = fixture();
    let path = tmp("robot_description");
    write(&path, 3).finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let msgs = messages(&bytes);
    let tf = &msgs.iter().find(|m| m.0 == "/tf").unwrap().3;
    let tf_frames: Vec<&str> =
        tf["transforms"].as_array().unwrap().iter().map(|t| t["child_frame_id"].as_str().unwrap()).collect();
    let files = urdfs();
    for (i, arm) in model.arms().iter().enumerate() {
        let prefix = format!("arm{}/", i + 1);
        let topic = format!("{ROBOT_DESCRIPTION_TOPIC}{}", i + 1);
        let found: Vec<_> = msgs.iter().filter(|m| m.0 == topic).collect();
        assert_eq!(found.len(), 1, "{topic}");
        let v = &found[0].3;
        assert_eq!((v["url"].as_str(), v["format"].as_str()), (Some(""), Some("urdf")), "{topic}");
        let urdf = String::from_utf8(base64_decode(v["data"].as_str().unwrap())).unwrap();
        // The URDF of this arm (UR5 first, then the Panda), every link and joint name prefixed
        // and nothing else changed.
        let original = std::str::from_utf8(&files[i].1).unwrap();
        let links = names_of(&urdf, "link");
        let joints = names_of(&urdf, "joint");
        assert!(!links.is_empty() && links.iter().chain(&joints).all(|n| n.starts_with(&prefix)), "{topic}: {links:?}");
        assert_eq!(
            links.iter().map(|n| &n[prefix.len()..]).collect::<Vec<_>>(),
            names_of(original, "link").iter().map(String::as_str).collect::<Vec<_>>()
        );
        let unprefixed = urdf.replace(&format!("\"{prefix}"), "\"");
        assert_eq!(unprefixed, original, "{topic}: only the names differ from the attached URDF");
        // Its links are the frames of /tf, its joints the names of /joints.
        for f in arm.frames() {
            let name = format!("{prefix}{}", f.name);
            assert!(links.contains(&name) && tf_frames.contains(&name.as_str()), "{name}");
        }
        for j in arm.joint_names() {
            assert!(joints.contains(&format!("{prefix}{j}")), "{prefix}{j}");
        }
    }
    let joints: Vec<_> = msgs.iter().filter(|m| m.0 == "/joints").collect();
    assert_eq!(joints.len(), 3);
    for (n, inst) in instants[..3].iter().enumerate() {
        let (_, log_time, _, v) = joints[n];
        assert_eq!(time_ns(&v["timestamp"]), *log_time);
        let js = v["joints"].as_array().unwrap();
        assert_eq!(js.len(), model.dof());
        let names: Vec<String> = model
            .arms()
            .iter()
            .enumerate()
            .flat_map(|(i, a)| a.joint_names().map(move |j| format!("arm{}/{j}", i + 1)))
            .collect();
        for (k, j) in js.iter().enumerate() {
            assert_eq!(j["name"].as_str(), Some(names[k].as_str()));
            let got = ["position", "velocity", "effort"].map(|f| j[f].as_f64().unwrap());
            assert_close(&names[k], &got, &[inst.q[k], inst.qd[k], inst.tau[k]], 1e-15);
        }
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_log_without_the_urdfs_has_no_robot_description() {
    let (model, instants) = fixture();
    let path = tmp("no_description");
    let mut log = McapLog::create(&path, model, SCENARIO, &[("notes.txt".to_owned(), b"not a URDF".to_vec())]).unwrap();
    log.record(model, &instants[0].sample()).unwrap();
    log.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let topics: Vec<String> = messages(&bytes).into_iter().map(|m| m.0).collect();
    assert_eq!(topics.len(), TOPICS.len());
    assert!(topics.iter().all(|t| !t.starts_with(ROBOT_DESCRIPTION_TOPIC)), "{topics:?}");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_second_log_on_the_same_path_replaces_the_first_only_when_finished() {
    let path = tmp("replaced");
    write(&path, 10).finish().unwrap();
    let mut second = write(&path, 3);
    // While the second run goes, the first run's log is whole at the path.
    let bytes = std::fs::read(&path).unwrap();
    assert!(mcap::Summary::read(&bytes).unwrap().is_some(), "the first log was damaged");
    assert_eq!(messages(&bytes).len(), 10 * TOPICS.len() + DESCRIPTIONS, "the first log was replaced too early");
    second.finish().unwrap();
    assert!(second.is_complete());
    assert_eq!(messages(&std::fs::read(&path).unwrap()).len(), 3 * TOPICS.len() + DESCRIPTIONS);
    // No temporary file is left beside it.
    let dir = path.parent().unwrap();
    let stem = path.file_name().unwrap().to_string_lossy().into_owned();
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(&format!(".{stem}")))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_log_dropped_without_finish_is_still_readable() {
    let path = tmp("dropped");
    drop(write(&path, 10));
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary written on drop");
    assert_eq!(summary.stats.unwrap().message_count, (10 * TOPICS.len() + DESCRIPTIONS) as u64);
    assert_eq!(messages(&bytes).len(), 10 * TOPICS.len() + DESCRIPTIONS);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_panic_while_logging_leaves_a_valid_file() {
    let path = tmp("panic");
    let result = catch_unwind(AssertUnwindSafe(|| {
        let (model, instants) = fixture();
        let mut log = McapLog::create(&path, model, SCENARIO, &[]).unwrap();
        for (n, inst) in instants.iter().enumerate() {
            if n == 7 {
                panic!("the simulation panicked");
            }
            log.record(model, &inst.sample()).unwrap();
        }
    }));
    assert!(result.is_err());
    let bytes = std::fs::read(&path).unwrap();
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
    assert_eq!(messages(&bytes).len(), 7 * TOPICS.len());
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn nan_is_refused_naming_topic_and_field_and_the_file_stays_valid() {
    let (model, instants) = fixture();
    let path = tmp("nan");
    let mut log = write(&path, 2);

    let mut tau = instants[2].tau.clone();
    tau[2] = f64::NAN;
    let mut s = instants[2].sample();
    s.tau_commanded = &tau;
    let err = log.record(model, &s).unwrap_err();
    assert!(matches!(&err, LogError::Instant { time, .. } if *time == s.time), "{err:?}");
    let err = err.to_string();
    let joint = format!("arm1/{}", model.arms()[0].joints()[2].name);
    for part in ["/joint_states", "effort_commanded[2]", joint.as_str(), "NaN", path.to_str().unwrap()] {
        assert!(err.contains(part), "error lacks {part:?}: {err}");
    }

    let mut s = instants[2].sample();
    s.diagnostics.energy = f64::INFINITY;
    let err = log.record(model, &s).unwrap_err().to_string();
    assert!(err.contains("/diagnostics") && err.contains("`energy`") && err.contains("inf"), "{err}");

    let mut s = instants[2].sample();
    s.pose_error[4] = f64::NAN;
    let err = log.record(model, &s).unwrap_err().to_string();
    assert!(err.contains("/object") && err.contains("pose_error[4]"), "{err}");

    // A body pose: the log places the frames from them; the first transform it spoils is that
    // of the first link on the body.
    let mut truth = instants[2].truth.clone();
    truth.arms[1].o_m_i[3].translation.y = f64::NAN;
    let mut s = instants[2].sample();
    s.truth = truth.state();
    let err = log.record(model, &s).unwrap_err().to_string();
    let frames = model.arms()[1].frames();
    let on_body = frames.iter().position(|f| f.body == Some(3)).expect("a link on body 3");
    let link = format!("arm2/{}", frames[on_body].name);
    assert!(err.contains("/tf") && err.contains(&link) && err.contains("translation"), "{err}");

    let mut s = instants[2].sample();
    s.time = f64::NAN;
    assert!(log.record(model, &s).unwrap_err().to_string().contains("time"));

    // A good instant after the errors is still logged; nothing of the bad ones is.
    log.record(model, &instants[2].sample()).unwrap();
    log.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let msgs = messages(&bytes);
    assert_eq!(msgs.len(), 3 * TOPICS.len() + DESCRIPTIONS);
    assert!(msgs.iter().all(|m| !m.3.to_string().contains("null")), "no null in any message");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let (model, instants) = fixture();
    let missing = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("no/such/dir/run.mcap");
    let err = McapLog::create(&missing, model, SCENARIO, &[]).unwrap_err();
    assert_eq!(err.os_code(), Some(2), "ENOENT is kept: {err:?}");
    let err = err.to_string();
    assert!(err.contains(missing.to_str().unwrap()) && err.contains("cannot create"), "{err}");

    let path = tmp("bad_input");
    let mut log = McapLog::create(&path, model, SCENARIO, &[]).unwrap();
    let short = vec![0.0; model.dof() - 1];
    let mut s = instants[0].sample();
    s.q = &short;
    let err = log.record(model, &s).unwrap_err().to_string();
    assert!(err.contains("sample.q") && err.contains(&format!("expected {}", model.dof())), "{err}");
    let other = chain_of(&["ur5", "ur5"], DistributionSpec::example3());
    assert!(log.record(&other, &instants[0].sample()).unwrap_err().to_string().contains("not the one"));
    log.finish().unwrap();
    assert!(log.record(model, &instants[0].sample()).unwrap_err().to_string().contains("already finished"));
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_full_disk_is_an_error_naming_the_file_not_a_panic() {
    // Linux's /dev/full accepts opening and seeking but fails every write with ENOSPC: the
    // writer thread's failure reaches `record` (or `finish`) as an error with the path.
    let full = PathBuf::from("/dev/full");
    if !full.exists() {
        return;
    }
    let (model, instants) = fixture();
    // The header and schemas may already fail (an error at creation), else a later write does.
    let mut log = match McapLog::create(&full, model, SCENARIO, &urdfs()) {
        Ok(log) => log,
        Err(err) => {
            assert_eq!(err.os_code(), Some(28), "ENOSPC is kept: {err:?}");
            let err = err.to_string();
            assert!(err.contains("/dev/full") && err.contains("cannot"), "{err}");
            assert!(err.contains("No space left on device"), "the OS error is lost: {err}");
            return;
        }
    };
    let mut first_error = None;
    for _ in 0..20 {
        first_error = instants.iter().find_map(|inst| log.record(model, &inst.sample()).err());
        if first_error.is_some() {
            break;
        }
    }
    let err = first_error.or_else(|| log.finish().err()).expect("writing to a full device fails");
    assert_eq!(err.os_code(), Some(28), "ENOSPC is kept: {err:?}");
    let err = err.to_string();
    assert!(err.contains("/dev/full") && err.contains("cannot"), "{err}");
    assert!(err.contains("No space left on device"), "the OS error is lost: {err}");
    // Once broken, every later call says so, and finishing is an error or a no-op, never a panic.
    if !log.is_finished() {
        assert!(log.record(model, &instants[0].sample()).is_err());
    }
    let _ = log.finish();
    assert!(log.is_finished());
}

/// The schema of every channel and the messages of three instants, as text: the schemas'
/// bytes (the version in `$comment` written as `VERSION`), then each message's topic, log time
/// and bytes in file order (a robot description by its length: its URDF is base64).
fn golden_text(bytes: &[u8]) -> String {
    let summary = mcap::Summary::read(bytes).unwrap().expect("the file has a summary section");
    let version = format!("closedchain {}", env!("CARGO_PKG_VERSION"));
    let mut out = String::new();
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|ch| ch.id);
    for ch in channels {
        let schema = ch.schema.as_ref().unwrap();
        let text = std::str::from_utf8(&schema.data).unwrap().replace(&version, "closedchain VERSION");
        out.push_str(&format!("schema {} of {} ({}):\n{text}\n", schema.name, ch.topic, schema.encoding));
    }
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let data = std::str::from_utf8(&m.data).unwrap();
        if m.channel.topic.starts_with(ROBOT_DESCRIPTION_TOPIC) {
            out.push_str(&format!("message {} at {} ns: {} bytes\n", m.channel.topic, m.log_time, data.len()));
        } else {
            out.push_str(&format!("message {} at {} ns:\n{data}\n", m.channel.topic, m.log_time));
        }
    }
    out
}

/// The log's bytes are pinned: the schemas and the messages of three instants of the fixture
/// are exactly `tests/golden/mcap_log.txt`. A deliberate change of the log (a new field) or of
/// the fixture's numbers rewrites it with `CC_BLESS=1 cargo test -p cc-tests --test mcap_log`;
/// review the diff.
/// Two lines of the golden text are the same when their text outside numbers is, and each pair
/// of numbers is written alike (a point, an exponent, the same sign) and equal to 1e-9
/// relative, or both within 1e-12 of zero: a change of the last digits from rounding elsewhere (an IK answer moved by
/// 1e-14) is not a change of the log; a field, its order or its format is.
fn same_but_rounding(a: &str, b: &str) -> bool {
    fn tokens(s: &str) -> Vec<(bool, &str)> {
        let bytes = s.as_bytes();
        let (mut out, mut start, mut i) = (Vec::new(), 0, 0);
        while i < bytes.len() {
            let starts_number =
                bytes[i].is_ascii_digit() || (bytes[i] == b'-' && bytes.get(i + 1).is_some_and(|c| c.is_ascii_digit()));
            if starts_number {
                if start < i {
                    out.push((false, &s[start..i]));
                }
                let mut j = i + 1;
                while j < bytes.len()
                    && (bytes[j].is_ascii_digit()
                        || bytes[j] == b'.'
                        || bytes[j] == b'e'
                        || ((bytes[j] == b'-' || bytes[j] == b'+') && bytes[j - 1] == b'e'))
                {
                    j += 1;
                }
                out.push((true, &s[i..j]));
                start = j;
                i = j;
            } else {
                i += 1;
            }
        }
        if start < bytes.len() {
            out.push((false, &s[start..]));
        }
        out
    }
    let (ta, tb) = (tokens(a), tokens(b));
    ta.len() == tb.len()
        && ta.iter().zip(&tb).all(|(&(na, x), &(nb, y))| {
            if x == y {
                return true;
            }
            if !(na && nb) {
                return false;
            }
            let shape = |t: &str| (t.contains('.'), t.contains('e'), t.starts_with('-'));
            match (x.parse::<f64>(), y.parse::<f64>()) {
                // Rounding noise about zero (a component of 1e-16 or 0.0) in either format.
                (Ok(u), Ok(v)) if u.abs().max(v.abs()) <= 1e-12 => true,
                (Ok(u), Ok(v)) => shape(x) == shape(y) && (u - v).abs() <= 1e-9 * u.abs().max(v.abs()),
                _ => false,
            }
        })
}

#[test]
fn golden_lines_differ_only_by_rounding() {
    assert!(same_but_rounding(r#"{"x":1.0000000000000002,"y":-3}"#, r#"{"x":1.0,"y":-3}"#));
    assert!(!same_but_rounding(r#"{"x":1.0,"y":-3}"#, r#"{"x":1,"y":-3}"#), "format of a number");
    assert!(!same_but_rounding(r#"{"x":1.0}"#, r#"{"x":1.001}"#), "a value");
    assert!(!same_but_rounding(r#"{"x":1.0}"#, r#"{"z":1.0}"#), "a key");
    assert!(!same_but_rounding(r#"{"x":1.0,"y":2.0}"#, r#"{"x":1.0}"#), "a field");
    assert!(same_but_rounding("message /tf at 20000000 ns: 13556 bytes", "message /tf at 20000000 ns: 13556 bytes"));
    assert!(!same_but_rounding("13556 bytes", "13557 bytes"), "sizes are integers: exact to 1e-9");
    assert!(same_but_rounding(r#"{"y":-1.1102230246251565e-16}"#, r#"{"y":0.0}"#), "noise about zero");
    assert!(!same_but_rounding(r#"{"y":1e-6}"#, r#"{"y":0.0}"#), "a small value is a value");
}

#[test]
fn schemas_and_messages_are_the_golden_ones() {
    let path = tmp("golden");
    let mut log = write(&path, 3);
    log.finish().unwrap();
    let text = golden_text(&std::fs::read(&path).unwrap());
    let golden = repo_root().join("tests/golden/mcap_log.txt");
    if std::env::var_os("CC_BLESS").is_some() {
        std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
        std::fs::write(&golden, &text).unwrap();
    }
    let expected = std::fs::read_to_string(&golden).unwrap();
    if let Some((i, (got, want))) =
        text.lines().zip(expected.lines()).enumerate().find(|(_, (a, b))| !same_but_rounding(a, b))
    {
        panic!("line {} of the log's text differs from {}:\n got: {got}\nwant: {want}", i + 1, golden.display());
    }
    assert_eq!(text.lines().count(), expected.lines().count(), "lines of the log's text vs {}", golden.display());
}
