//! The fields of the log's own topics (`/joint_states`, `/object`, `/wrenches`,
//! `/diagnostics`), each written once: its key, where its value comes from (a signal of
//! [`SIGNALS`], or a number computed from them), its description. The encoder writes the
//! messages from these tables, the JSON schemas are made from them, and Python's `read_log`
//! maps each topic back to the signals of a `SimulationResult` by them (`_native.LOG_FIELDS`,
//! [`read_back_fields`]). Adding a field is one entry here (and, for the reader of the docs,
//! its row in the topic table of the [module documentation](super), which a test checks; the
//! golden log `tests/golden/mcap_log.txt` shows the new bytes).

use nalgebra::Vector3;

use crate::io::signals::{SIGNALS, Signal, Width, signal_index};

/// The rows of every signal of one instant, one after another in [`SIGNALS`] order.
#[derive(Debug, Clone, Copy)]
pub struct SignalRows<'a> {
    values: &'a [f64],
    /// Where each signal's row starts in `values`, and (last) the end of the last one.
    starts: &'a [usize],
}

impl<'a> SignalRows<'a> {
    /// `values` holds the rows, `starts` (one more than [`SIGNALS`]) where each begins.
    pub(crate) fn new(values: &'a [f64], starts: &'a [usize]) -> Self {
        debug_assert_eq!(starts.len(), SIGNALS.len() + 1);
        Self { values, starts }
    }

    /// The row of signal `i` (an index into [`SIGNALS`]).
    pub fn row(&self, i: usize) -> &'a [f64] {
        &self.values[self.starts[i]..self.starts[i + 1]]
    }
}

/// How a field's value is made and written.
#[derive(Debug, Clone, Copy)]
pub enum FieldForm {
    /// The joint names `["arm1/…", …]` (from the model, the same at every instant).
    JointNames,
    /// A signal's row (an index into [`SIGNALS`]): a number for a one-number signal (an integer
    /// for a count), else an array of numbers.
    Signal(usize),
    /// A quaternion signal `(x, y, z, w)` written as `{"x", "y", "z", "w"}`.
    Quaternion(usize),
    /// A number computed from the instant's signals.
    Derived(fn(&SignalRows<'_>) -> f64),
    /// `grasp{i}_<suffix>` for every grasp `i` (1-based) and every entry of [`GRASP_SCALARS`],
    /// grasp by grasp; the field's own key is only a label.
    GraspScalars,
}

/// One field of a topic's messages.
#[derive(Debug, Clone, Copy)]
pub struct LogField {
    /// The JSON key.
    pub key: &'static str,
    /// Where the value comes from and how it is written.
    pub form: FieldForm,
    /// What it is (the JSON schema's `description`).
    pub description: &'static str,
    /// For `/joint_states`: the key of Foxglove's `JointState` in `/joints` that repeats this
    /// field per joint.
    pub joint_state: Option<&'static str>,
    /// Logs written before this field existed lack it: a reader fills NaN, 0 or an empty row.
    pub optional: bool,
}

/// One of the log's own topics.
#[derive(Debug, Clone, Copy)]
pub struct LogTopic {
    /// The topic, e.g. `/object`.
    pub topic: &'static str,
    /// The name (and `title`) of its JSON schema.
    pub schema: &'static str,
    /// The schema's description.
    pub description: &'static str,
    /// Its fields after `timestamp`, in the order they are written.
    pub fields: &'static [LogField],
}

/// One per-grasp scalar of `/wrenches`: `grasp{i}_<suffix>`.
#[derive(Debug, Clone, Copy)]
pub struct GraspScalar {
    /// The key's suffix.
    pub suffix: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Its value from the grasp's total and internal wrenches `[f; n]` (6 numbers each).
    pub value: fn(total: &[f64], internal: &[f64]) -> f64,
}

const fn grasp(suffix: &'static str, description: &'static str, value: fn(&[f64], &[f64]) -> f64) -> GraspScalar {
    GraspScalar { suffix, description, value }
}

const fn field(key: &'static str, form: FieldForm, description: &'static str) -> LogField {
    LogField { key, form, description, joint_state: None, optional: false }
}

/// A signal's row under its own name; absent from older logs.
const fn diagnostic(name: &'static str, description: &'static str) -> LogField {
    LogField { optional: true, ..field(name, FieldForm::Signal(signal_index(name)), description) }
}

const fn signal(key: &'static str, name: &'static str, description: &'static str) -> LogField {
    field(key, FieldForm::Signal(signal_index(name)), description)
}

const fn joint_signal(
    key: &'static str,
    name: &'static str,
    joint_state: &'static str,
    description: &'static str,
) -> LogField {
    LogField { joint_state: Some(joint_state), ..signal(key, name, description) }
}

const fn quaternion(key: &'static str, name: &'static str, description: &'static str) -> LogField {
    field(key, FieldForm::Quaternion(signal_index(name)), description)
}

fn norm3(x: &[f64]) -> f64 {
    Vector3::new(x[0], x[1], x[2]).norm()
}

const POSE_ERROR: usize = signal_index("pose_error");
const EPS: usize = signal_index("eps");
const EPS_DESIRED: usize = signal_index("eps_desired");

/// `/joint_states`.
pub const JOINT_STATES_TOPIC: LogTopic = LogTopic {
    topic: "/joint_states",
    schema: "closedchain.JointStates",
    description: "Joint state of every arm, flat arrays in `name` order",
    fields: &[
        field("name", FieldForm::JointNames, "Joint names, `arm{i}/<joint>`, arms in order, base to tip"),
        joint_signal("position", "q", "position", "q: joint positions, rad (revolute) or m (prismatic)"),
        joint_signal("velocity", "qd", "velocity", "q̇: joint rates, rad/s or m/s"),
        signal("effort_commanded", "tau_commanded", "τ the controller asked for, N·m or N"),
        joint_signal("effort_applied", "tau_applied", "effort", "τ applied to the truth after saturation, N·m or N"),
    ],
};

/// `/object`.
pub const OBJECT_TOPIC: LogTopic = LogTopic {
    topic: "/object",
    schema: "closedchain.ObjectState",
    description: "Pose and twist of the held object (its CoM frame) and of its reference, world frame",
    fields: &[
        signal("position", "object_position", "Object CoM position, m"),
        quaternion("orientation", "object_orientation", "Object orientation"),
        signal("twist", "object_twist", "[v; ω] of the object CoM, m/s and rad/s, world axes"),
        signal("desired_position", "desired_position", "Reference position, m"),
        quaternion("desired_orientation", "desired_orientation", "Reference orientation"),
        signal("desired_twist", "desired_twist", "Reference [v; ω], m/s and rad/s"),
        signal("pose_error", "pose_error", "[p_d − p; log(R_d Rᵀ)], m and rad, world axes"),
        field("error_position_m", FieldForm::Derived(|s| norm3(&s.row(POSE_ERROR)[..3])), "‖pose_error[0..3]‖, m"),
        field("error_rotation_rad", FieldForm::Derived(|s| norm3(&s.row(POSE_ERROR)[3..])), "‖pose_error[3..6]‖, rad"),
    ],
};

/// `/wrenches`.
pub const WRENCHES_TOPIC: LogTopic = LogTopic {
    topic: "/wrenches",
    schema: "closedchain.Wrenches",
    description: "Grasp wrenches: total, motion-inducing and internal, and ε",
    fields: &[
        signal("total", "wrenches", "f = ΦY + Ψε: [f; n] on the object at each tool point, N and N·m, world axes"),
        signal("motion", "motion_wrenches", "Motion-inducing part ΦY, per grasp [f; n]"),
        signal("internal", "internal_wrenches", "Internal part Ψε, per grasp [f; n]"),
        signal("eps", "eps", "ε = M f, the internal-force coordinates of the true wrenches"),
        signal("eps_desired", "eps_desired", "ε_d, the commanded internal-force coordinates"),
        field(
            "eps_error_norm",
            FieldForm::Derived(|s| {
                s.row(EPS).iter().zip(s.row(EPS_DESIRED)).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt()
            }),
            "‖ε − ε_d‖",
        ),
        field("grasp{i}_<suffix>", FieldForm::GraspScalars, "Per-grasp scalars of the total and internal wrenches"),
    ],
};

/// `/diagnostics`.
pub const DIAGNOSTICS_TOPIC: LogTopic = LogTopic {
    topic: "/diagnostics",
    schema: "closedchain.Diagnostics",
    description: "Scalar health signals of the run",
    fields: &[
        diagnostic("grasp_error_m", "Largest grasp translation error, m"),
        diagnostic("grasp_error_rad", "Largest grasp rotation error, rad"),
        diagnostic("a_qdot_norm", "‖A q̇‖ (eq. 38), velocity constraint residual"),
        diagnostic("energy_balance", "E(t) − E(0) − ∫τᵀq̇ dt, J"),
        diagnostic("energy", "Total mechanical energy E(t), J"),
        diagnostic("schur_condition", "Lower bound of cond(A D⁻¹ Aᵀ)"),
        diagnostic("control_step_ns", "Wall time of the last control step, ns"),
        signal(
            "torque_limit_violations",
            "torque_limit_violations",
            "Joints whose commanded torque exceeded the effort limit",
        ),
        diagnostic("torque_ratio", "Largest |τ_j| / limit_j of the applied torques (1 = at a limit)"),
        diagnostic(
            "friction_margins",
            "Per declared contact (grasp then contact order): μ f_n − ‖f_t‖ of the most favourable split of the true grasp wrench, N; negative would slip",
        ),
        diagnostic(
            "optimal_infeasible_steps",
            "Control steps so far whose optimal internal-force program was infeasible (previous ε_d kept)",
        ),
    ],
};

/// The own topics, in the order they are declared in the file (after `/tf` and `/scene`).
pub const OWN_TOPICS: [&LogTopic; 4] = [&JOINT_STATES_TOPIC, &OBJECT_TOPIC, &WRENCHES_TOPIC, &DIAGNOSTICS_TOPIC];

/// Per-grasp scalars of `/wrenches`, in the order they are written for each grasp.
pub const GRASP_SCALARS: [GraspScalar; 10] = [
    grasp("force_x", "x of the total force on the object at this grasp, N, world axes", |w, _| w[0]),
    grasp("force_y", "y of the total force on the object at this grasp, N", |w, _| w[1]),
    grasp("force_z", "z of the total force on the object at this grasp, N", |w, _| w[2]),
    grasp("moment_x", "x of the total moment at this tool point, N·m", |w, _| w[3]),
    grasp("moment_y", "y of the total moment at this tool point, N·m", |w, _| w[4]),
    grasp("moment_z", "z of the total moment at this tool point, N·m", |w, _| w[5]),
    grasp("force_norm", "‖f‖ of the total wrench at this grasp, N", |w, _| norm3(&w[..3])),
    grasp("moment_norm", "‖n‖ of the total wrench at this grasp, N·m", |w, _| norm3(&w[3..])),
    grasp("internal_force_norm", "‖f‖ of the internal part at this grasp, N", |_, wi| norm3(&wi[..3])),
    grasp("internal_moment_norm", "‖n‖ of the internal part at this grasp, N·m", |_, wi| norm3(&wi[3..])),
];

/// The keys `grasp{i}_<suffix>` of `k` grasps (`i` 1-based), grasp by grasp, each with its
/// scalar.
pub fn grasp_keys(k: usize) -> impl Iterator<Item = (String, &'static GraspScalar)> {
    (0..k).flat_map(|i| GRASP_SCALARS.iter().map(move |g| (format!("grasp{}_{}", i + 1, g.suffix), g)))
}

/// How a reader turns a field back into its signal: `number`, `count` (an integer), `row`
/// (an array per instant: (T, width)), `per_arm` (a wrench per arm: (T, k, 6)) or
/// `quaternion` (`{x, y, z, w}` → (T, 4)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadBack {
    /// The topic.
    pub topic: &'static str,
    /// The field's key in the topic's messages.
    pub key: &'static str,
    /// The signal ([`SIGNALS`]) it is read back into.
    pub signal: &'static str,
    /// How (see the type's documentation).
    pub kind: &'static str,
    /// Logs written before the field existed lack it ([`LogField::optional`]).
    pub optional: bool,
}

impl LogField {
    /// The signal this field is read back into, and how; None for the fields derived from
    /// others and the joint names.
    pub fn read_back(&self) -> Option<(&'static Signal, &'static str)> {
        match self.form {
            FieldForm::Signal(i) => {
                let s = &SIGNALS[i];
                let kind = match (s.width, s.count) {
                    (Width::One, true) => "count",
                    (Width::One, false) => "number",
                    (Width::Wrenches, _) => "per_arm",
                    _ => "row",
                };
                Some((s, kind))
            }
            FieldForm::Quaternion(i) => Some((&SIGNALS[i], "quaternion")),
            FieldForm::JointNames | FieldForm::Derived(_) | FieldForm::GraspScalars => None,
        }
    }
}

/// Every field of the own topics that holds a signal, topic by topic: what Python's
/// `read_log` reads (`_native.LOG_FIELDS`).
pub fn read_back_fields() -> Vec<ReadBack> {
    OWN_TOPICS
        .iter()
        .flat_map(|t| {
            t.fields.iter().filter_map(|f| {
                f.read_back().map(|(s, kind)| ReadBack {
                    topic: t.topic,
                    key: f.key,
                    signal: s.name,
                    kind,
                    optional: f.optional,
                })
            })
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_unique_per_topic_and_every_signal_but_two_is_logged() {
        for t in OWN_TOPICS {
            let mut keys: Vec<&str> = t.fields.iter().map(|f| f.key).collect();
            keys.sort_unstable();
            let before = keys.len();
            keys.dedup();
            assert_eq!(before, keys.len(), "duplicate key in {}", t.topic);
        }
        let logged: Vec<&str> = read_back_fields().iter().map(|r| r.signal).collect();
        let missing: Vec<&str> = SIGNALS.iter().map(|s| s.name).filter(|n| !logged.contains(n)).collect();
        // `t` is the log time; the reference's acceleration is not logged.
        assert_eq!(missing, ["t", "desired_acceleration"]);
        let joints: Vec<_> = JOINT_STATES_TOPIC.fields.iter().filter_map(|f| f.joint_state).collect();
        assert_eq!(joints, ["position", "velocity", "effort"], "the /joints entries");
    }

    /// The topic table of the module documentation (`log/mod.rs`) names every field of every
    /// own topic in that topic's rows.
    #[test]
    fn the_module_documentation_lists_every_field() {
        let doc: Vec<&str> = include_str!("mod.rs").lines().filter(|l| l.starts_with("//! |")).collect();
        for t in OWN_TOPICS {
            let start = doc.iter().position(|l| l.starts_with(&format!("//! | `{}` |", t.topic)));
            let start = start.unwrap_or_else(|| panic!("{} is not in the topic table", t.topic));
            let end =
                doc[start + 1..].iter().position(|l| !l.starts_with("//! | |")).map_or(doc.len(), |e| start + 1 + e);
            let rows = doc[start..end].join("\n");
            for f in t.fields.iter().filter(|f| !matches!(f.form, FieldForm::GraspScalars)) {
                assert!(rows.contains(&format!("| `{}` |", f.key)), "{} `{}` is not documented", t.topic, f.key);
            }
            let per_grasp = t.fields.iter().any(|f| matches!(f.form, FieldForm::GraspScalars));
            for g in GRASP_SCALARS.iter().filter(|_| per_grasp) {
                let tail = g.suffix.rsplit('_').next().unwrap_or(g.suffix);
                assert!(rows.contains(g.suffix) || rows.contains(&format!("`_{tail}`")), "grasp scalar {}", g.suffix);
            }
        }
    }
}
