//! The JSON of each topic (DESIGN §6; the fields are listed in the [module documentation](super))
//! from a [`Snapshot`]. Every number goes through [`Json`], which refuses NaN and ±∞ and names
//! the field.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::fields::{FieldForm, GRASP_SCALARS, JOINT_STATES_TOPIC, LogTopic, OWN_TOPICS};
use super::json::{FieldError, Json};
use super::layout::{Layout, TfSource};
use super::snapshot::Snapshot;
use super::{DIAGNOSTICS, FORCE_SCALE_M_PER_N, JOINT_STATES, JOINTS, OBJECT, SCENE, TF, TOPICS, WRENCHES};
use crate::io::signals::{SIGNALS, Width, signal_index};
use crate::spatial::Se3;

/// The signals the per-grasp scalars of `/wrenches` are computed from.
const TOTAL: usize = signal_index("wrenches");
const INTERNAL: usize = signal_index("internal_wrenches");

/// The order topics are encoded in: the raw signals first, so a NaN is reported where it
/// first appears (a joint, a wrench) rather than in a pose derived from it.
const ENCODE_ORDER: [usize; TOPICS.len()] = [JOINT_STATES, JOINTS, OBJECT, WRENCHES, DIAGNOSTICS, TF, SCENE];

const OBJECT_COLOR: [f64; 4] = [0.25, 0.5, 0.9, 0.85];
const DESIRED_COLOR: [f64; 4] = [0.2, 0.85, 0.3, 0.25];
const AXIS_COLORS: [[f64; 4]; 3] = [[0.9, 0.15, 0.15, 0.9], [0.15, 0.8, 0.15, 0.9], [0.15, 0.3, 0.95, 0.9]];
const TOTAL_FORCE_COLOR: [f64; 4] = [1.0, 0.55, 0.0, 1.0];
const INTERNAL_FORCE_COLOR: [f64; 4] = [0.85, 0.1, 0.85, 1.0];

/// The messages of one instant, one reused buffer per topic (indexed like [`TOPICS`]).
#[derive(Debug)]
pub(super) struct Messages {
    pub buffers: [Vec<u8>; TOPICS.len()],
    /// `"timestamp":{"sec":…,"nsec":…}` of the instant being encoded: every message, transform
    /// and entity carries the same one.
    timestamp: Vec<u8>,
    /// Where `q`, `q̇` and the applied `τ` are in `/joint_states` (N each, in that order):
    /// `/joints` copies their text rather than formatting the same numbers again.
    joint_spans: Vec<(usize, usize)>,
}

impl Messages {
    pub fn new() -> Self {
        Self {
            buffers: std::array::from_fn(|_| Vec::with_capacity(8192)),
            timestamp: Vec::with_capacity(64),
            joint_spans: Vec::with_capacity(3 * 64),
        }
    }

    /// Encodes every topic of `s`. On a non-finite number the error names the topic and the
    /// field, and the buffers must not be written.
    pub fn encode(&mut self, l: &Layout, s: &Snapshot) -> Result<(), String> {
        let mut t = Json::new(&mut self.timestamp);
        t.field_time("timestamp", s.ns);
        let ts = &self.timestamp[..];
        self.joint_spans.clear();
        for topic in ENCODE_ORDER {
            // The topics before this one (`/joints` reads `/joint_states`, encoded before it).
            let (before, rest) = self.buffers.split_at_mut(topic);
            let mut j = Json::new(&mut rest[0]);
            j.begin_object();
            // The Foxglove messages carry the time in each transform and entity, ours at the top.
            if topic != TF && topic != SCENE {
                j.raw(ts);
            }
            let r = match topic {
                JOINTS => {
                    encode_joints(&mut j, l, &before[JOINT_STATES], &self.joint_spans);
                    Ok(())
                }
                TF => encode_tf(&mut j, l, s, ts),
                SCENE => encode_scene(&mut j, l, s, ts),
                own => encode_own(&mut j, OWN_TOPICS[own - JOINT_STATES], l, s, &mut self.joint_spans),
            };
            j.end_object();
            r.map_err(|e| {
                format!("{} field `{}` is {}; non-finite values are not logged", TOPICS[topic].0, e.field, e.value)
            })?;
        }
        Ok(())
    }
}

/// Rotation → unit quaternion, sign chosen so that `w ≥ 0`.
fn quaternion(r: &Matrix3<f64>) -> UnitQuaternion<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    if q.w < 0.0 { UnitQuaternion::new_unchecked(-q.into_inner()) } else { q }
}

/// The orientation that turns +x onto `d` (identity for a zero vector).
fn arrow_orientation(d: &Vector3<f64>) -> UnitQuaternion<f64> {
    let n = d.norm();
    if !n.is_finite() || n <= 1e-12 {
        return UnitQuaternion::identity();
    }
    UnitQuaternion::rotation_between(&Vector3::x(), &(d / n))
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI))
}

/// One of the own topics, field by field from its table ([`LogTopic::fields`]); the numbers
/// of the fields that `/joints` repeats ([`super::fields::LogField::joint_state`]) have their place in the
/// buffer appended to `spans`, field by field.
fn encode_own(
    j: &mut Json<'_>,
    topic: &LogTopic,
    l: &Layout,
    s: &Snapshot,
    spans: &mut Vec<(usize, usize)>,
) -> Result<(), FieldError> {
    let rows = s.rows();
    for f in topic.fields {
        match f.form {
            FieldForm::JointNames => {
                j.key(f.key);
                j.raw(&l.joint_names);
            }
            FieldForm::Signal(i) => {
                let (signal, row) = (&SIGNALS[i], rows.row(i));
                let written = match signal.width {
                    Width::One if signal.count => {
                        j.field_u64(f.key, row[0] as u64);
                        Ok(())
                    }
                    Width::One => j.field_f64(f.key, row[0]),
                    _ if f.joint_state.is_some() => j.field_f64s_spans(f.key, row, spans),
                    _ => j.field_f64s(f.key, row),
                };
                // The error of a joint's number names the joint too.
                written.map_err(|mut e| {
                    if signal.width == Width::Joints
                        && let Some(n) = row.iter().position(|x| !x.is_finite())
                    {
                        e.field = format!("{} ({})", e.field, l.joint_labels[n]);
                    }
                    e
                })?;
            }
            FieldForm::Quaternion(i) => j.field_xyzw(f.key, rows.row(i))?,
            FieldForm::Derived(value) => j.field_f64(f.key, value(&rows))?,
            FieldForm::GraspScalars => {
                let (total, internal) = (rows.row(TOTAL), rows.row(INTERNAL));
                let keys = l.grasp_keys.chunks(GRASP_SCALARS.len());
                for (i, keys) in keys.enumerate() {
                    let (w, wi) = (&total[6 * i..6 * i + 6], &internal[6 * i..6 * i + 6]);
                    for (key, scalar) in keys.iter().zip(&GRASP_SCALARS) {
                        j.field_f64(key, (scalar.value)(w, wi))?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// `foxglove.JointStates`: `joints[]` of `{name, …}` with the `/joint_states` fields that have
/// a [`super::fields::LogField::joint_state`] key (position, velocity, effort: τ applied), the numbers' text
/// copied from `/joint_states` (`joint_states` is its message, `spans` where those fields'
/// numbers are in it, N per field; they are finite, or `/joint_states` failed before this).
fn encode_joints(j: &mut Json<'_>, l: &Layout, joint_states: &[u8], spans: &[(usize, usize)]) {
    let n = l.joint_name_members.len();
    let keys = JOINT_STATES_TOPIC.fields.iter().filter_map(|f| f.joint_state);
    j.key("joints");
    j.begin_array();
    for (i, name) in l.joint_name_members.iter().enumerate() {
        j.begin_object();
        j.raw(name);
        for (field, key) in keys.clone().enumerate() {
            let (start, end) = spans[field * n + i];
            j.key(key);
            j.raw(&joint_states[start..end]);
        }
        j.end_object();
    }
    j.end_array();
}

/// One `FrameTransform`; `ts` is the pre-encoded `"timestamp":{…}` member, `ids` the frame ids.
fn transform(j: &mut Json<'_>, ts: &[u8], ids: &[u8], x: &Se3) -> Result<(), FieldError> {
    j.begin_object();
    j.raw(ts);
    j.raw(ids);
    j.field_xyz("translation", &x.translation)?;
    j.field_quaternion("rotation", &quaternion(&x.rotation))?;
    j.end_object();
    Ok(())
}

fn encode_tf(j: &mut Json<'_>, l: &Layout, s: &Snapshot, ts: &[u8]) -> Result<(), FieldError> {
    j.key("transforms");
    j.begin_array();
    for e in &l.transforms {
        let poses = &s.frame_poses[e.arm];
        let x = match e.source {
            TfSource::Base(x) => x,
            TfSource::RootFrame(f) => poses[f],
            TfSource::Link { frame, parent } => poses[parent].inverse().compose(&poses[frame]),
        };
        transform(j, ts, &e.ids, &x).map_err(|err| err.within(&format!("transforms[{}]", e.label)))?;
    }
    transform(j, ts, b"\"parent_frame_id\":\"world\",\"child_frame_id\":\"object\"", &s.object_pose)
        .map_err(|err| err.within("transforms[object]"))?;
    j.end_array();
    Ok(())
}

/// `"timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata"` of a scene entity;
/// `ts` (the `"timestamp":{…}` member), `frame_id`, `id` and `metadata` are pre-encoded JSON.
fn entity_start(j: &mut Json<'_>, ts: &[u8], frame_id: &[u8], id: &[u8], frame_locked: bool, metadata: &[u8]) {
    j.begin_object();
    j.raw(ts);
    j.key("frame_id");
    j.raw(frame_id);
    j.key("id");
    j.raw(id);
    j.raw(b"\"lifetime\":{\"sec\":0,\"nsec\":0}");
    j.key("frame_locked");
    j.raw(if frame_locked { &b"true"[..] } else { &b"false"[..] });
    j.key("metadata");
    j.raw(metadata);
}

/// The primitives a scene entity of this log never has, and the closing brace.
fn entity_end(j: &mut Json<'_>) {
    j.raw(b"\"spheres\":[],\"cylinders\":[],\"lines\":[],\"triangles\":[],\"texts\":[],\"models\":[]");
    j.end_object();
}

fn cube(
    j: &mut Json<'_>,
    p: &Vector3<f64>,
    q: &UnitQuaternion<f64>,
    size: &Vector3<f64>,
    color: [f64; 4],
) -> Result<(), FieldError> {
    j.begin_object();
    let r = j
        .field_pose("pose", p, q)
        .and_then(|()| j.field_xyz("size", size))
        .and_then(|()| j.field_color("color", color));
    j.end_object();
    r
}

/// An arrow from `tail` along `v` (its length is `‖v‖`, m).
fn arrow(
    j: &mut Json<'_>,
    tail: &Vector3<f64>,
    v: &Vector3<f64>,
    diameter: f64,
    color: [f64; 4],
) -> Result<(), FieldError> {
    let length = v.norm();
    let head = (0.3 * length).min(2.0 * diameter);
    j.begin_object();
    let r = j
        .field_pose("pose", tail, &arrow_orientation(v))
        .and_then(|()| j.field_f64("shaft_length", length - head))
        .and_then(|()| j.field_f64("shaft_diameter", diameter))
        .and_then(|()| j.field_f64("head_length", head))
        .and_then(|()| j.field_f64("head_diameter", 2.0 * diameter))
        .and_then(|()| j.field_color("color", color));
    j.end_object();
    r
}

fn encode_scene(j: &mut Json<'_>, l: &Layout, s: &Snapshot, ts: &[u8]) -> Result<(), FieldError> {
    j.key("deletions");
    j.raw(b"[]");
    j.key("entities");
    j.begin_array();

    entity_start(j, ts, b"\"object\"", b"\"object\"", true, &l.object_metadata);
    j.key("arrows");
    j.raw(b"[]");
    j.key("cubes");
    j.begin_array();
    cube(j, &Vector3::zeros(), &UnitQuaternion::identity(), &l.box_size, OBJECT_COLOR)
        .map_err(|e| e.within("entities[object].cubes[0]"))?;
    j.end_array();
    entity_end(j);

    let d = &s.reference_pose;
    let q_d = quaternion(&d.rotation);
    entity_start(j, ts, b"\"world\"", b"\"desired\"", false, b"[]");
    j.key("arrows");
    j.begin_array();
    for (a, color) in AXIS_COLORS.iter().enumerate() {
        let axis = d.rotation.column(a) * l.axis_length;
        arrow(j, &d.translation, &axis, 0.006, *color)
            .map_err(|e| e.within(&format!("entities[desired].arrows[{a}]")))?;
    }
    j.end_array();
    j.key("cubes");
    j.begin_array();
    cube(j, &d.translation, &q_d, &l.box_size, DESIRED_COLOR).map_err(|e| e.within("entities[desired].cubes[0]"))?;
    j.end_array();
    entity_end(j);

    entity_start(j, ts, b"\"world\"", b"\"wrenches\"", false, &l.wrenches_metadata);
    j.key("arrows");
    j.begin_array();
    let rows = s.rows();
    let (total, internal) = (rows.row(TOTAL), rows.row(INTERNAL));
    for i in 0..l.k {
        let tail = &s.tool_points[i];
        let f = Vector3::from_column_slice(&total[6 * i..6 * i + 3]) * FORCE_SCALE_M_PER_N;
        let fi = Vector3::from_column_slice(&internal[6 * i..6 * i + 3]) * FORCE_SCALE_M_PER_N;
        arrow(j, tail, &f, 0.01, TOTAL_FORCE_COLOR)
            .map_err(|e| e.within(&format!("entities[wrenches].arrows[{}]", 2 * i)))?;
        arrow(j, tail, &fi, 0.007, INTERNAL_FORCE_COLOR)
            .map_err(|e| e.within(&format!("entities[wrenches].arrows[{}]", 2 * i + 1)))?;
    }
    j.end_array();
    j.key("cubes");
    j.raw(b"[]");
    entity_end(j);

    j.end_array();
    Ok(())
}
