//! URDF → [`ArmModel`], with every check (DESIGN §2, §9).
//!
//! The document is read by [`crate::arm::urdf_document`] (a streaming reader: no recursion, every
//! element with its line, every number checked where it is read). Here: the tree, the path,
//! merging, and the checks of the merged bodies. Every step is linear in the number of links.
//!
//! The chain runs from the base link (default: the URDF root) to the tip link (any link, e.g. a
//! TCP frame behind fixed joints). Revolute, continuous and prismatic joints on the path become
//! the model's joints. Fixed joints are merged into their parent body. Movable joints off the
//! path (fingers, another arm) — and path joints the user asks to lock — are locked at the value
//! given (default 0) and their bodies merged into the body they hang from, as Pinocchio's
//! reduced model does. Links that do not hang below the base are ignored.
//!
//! Inertias are checked where they matter: on the moving bodies after merging (a fixed base,
//! links welded to it and links not below the base enter no equation). A moving body whose
//! inertia no real body has is refused, accepted with a warning, or replaced by the nearest
//! physical one, as [`UrdfOptions::inertia`] says.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::arm::model::{ArmModel, ArmParts, DEFAULT_GRAVITY, Frame, Joint, JointKind, JointLimits, validate_inertia};
use crate::arm::physical::{InertiaPolicy, nearest_physical_inertia};
use crate::arm::urdf_document::{self as doc, Document, JointType};
use crate::error::ModelError;
use crate::spatial::{Inertia, Se3, rotation_about, unit};

/// Options for reading an arm from a URDF.
#[derive(Debug, Clone)]
pub struct UrdfOptions {
    /// Base link; `None` for the URDF root.
    pub base_link: Option<String>,
    /// Pose of the base link in the world (`X_W_base`).
    pub base_pose: Se3,
    /// Joints to lock, with their values (rad or m). Off-path movable joints not listed are
    /// locked at 0.
    pub locked_joints: Vec<(String, f64)>,
    /// Gravity in world axes.
    pub gravity: Vector3<f64>,
    /// What to do with a moving body whose inertia is not physical (default: refuse).
    pub inertia: InertiaPolicy,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        Self {
            base_link: None,
            base_pose: Se3::identity(),
            locked_joints: Vec::new(),
            gravity: DEFAULT_GRAVITY,
            inertia: InertiaPolicy::Refuse,
        }
    }
}

impl ArmModel {
    /// Reads the arm from `base_link` (or the root) to `tip_link` in the URDF file `path`
    /// (a regular file of at most [`doc::MAX_FILE_BYTES`]; see [`doc::read_text`]).
    pub fn from_urdf_file(path: impl AsRef<Path>, tip_link: &str, options: &UrdfOptions) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let label = path.display().to_string();
        let xml = doc::read_text(path)?;
        build(&xml, tip_link, options, &label).map_err(|e| e.in_source(label))
    }

    /// Reads the arm from a URDF document held in memory (messages say `<string>`).
    pub fn from_urdf_str(xml: &str, tip_link: &str, options: &UrdfOptions) -> Result<Self, ModelError> {
        Self::from_urdf_text(xml, "<string>", tip_link, options)
    }

    /// Reads the arm from a URDF document held in memory that came from `label` (a file name),
    /// which errors and warnings name.
    pub fn from_urdf_text(xml: &str, label: &str, tip_link: &str, options: &UrdfOptions) -> Result<Self, ModelError> {
        build(xml, tip_link, options, label).map_err(|e| e.in_source(label))
    }
}

fn joint_elem(name: &str) -> String {
    format!("joint '{name}'")
}

fn link_elem(name: &str) -> String {
    format!("link '{name}'")
}

/// The parent → child tree of a URDF: links by name, each link's parent joint.
struct Tree<'a> {
    robot: &'a Document,
    link_index: HashMap<&'a str, usize>,
    /// For each link, the index of the joint whose child it is.
    parent_joint: Vec<Option<usize>>,
    /// For each link, the joints whose parent it is.
    child_joints: Vec<Vec<usize>>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a Document) -> Result<Self, ModelError> {
        let mut link_index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(ModelError::new(link_elem(&l.name), "is defined more than once").at_line(l.line));
            }
        }
        if robot.links.is_empty() {
            return Err(ModelError::new("robot", "has no links"));
        }
        let mut joint_names = HashMap::new();
        let mut parent_joint = vec![None; robot.links.len()];
        let mut child_joints = vec![Vec::new(); robot.links.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            if joint_names.insert(joint.name.as_str(), j).is_some() {
                return Err(ModelError::new(joint_elem(&joint.name), "is defined more than once").at_line(joint.line));
            }
            let find = |name: &str, role: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    ModelError::new(
                        joint_elem(&joint.name),
                        format!("<{role}> names link '{name}', which does not exist"),
                    )
                    .at_line(joint.line)
                })
            };
            let p = find(&joint.parent, "parent")?;
            let c = find(&joint.child, "child")?;
            if let Some(other) = parent_joint[c] {
                let other: &doc::Joint = &robot.joints[other];
                return Err(ModelError::new(
                    link_elem(&joint.child),
                    format!(
                        "is the child of two joints ('{}' and '{}'); a URDF must be a tree",
                        other.name, joint.name
                    ),
                )
                .at_line(joint.line));
            }
            parent_joint[c] = Some(j);
            child_joints[p].push(j);
        }
        let tree = Tree { robot, link_index, parent_joint, child_joints };
        tree.check_acyclic()?;
        let roots: Vec<&str> = (0..robot.links.len())
            .filter(|&l| tree.parent_joint[l].is_none())
            .map(|l| robot.links[l].name.as_str())
            .collect();
        match roots.len() {
            1 => Ok(tree),
            0 => Err(ModelError::new("robot", "has no root link (the joints form a cycle)")),
            _ => Err(ModelError::new(
                "robot",
                format!("has several root links ({}); a URDF has exactly one", roots.join(", ")),
            )),
        }
    }

    /// Every walk up the parent joints ends at a root. Each link is walked over once: a walk
    /// stops at a link an earlier walk finished (linear, not a walk to the root per link).
    fn check_acyclic(&self) -> Result<(), ModelError> {
        const NEW: u8 = 0;
        const ON_WALK: u8 = 1;
        const DONE: u8 = 2;
        let n = self.robot.links.len();
        let mut state = vec![NEW; n];
        let mut walk = Vec::new();
        for start in 0..n {
            let mut l = start;
            while state[l] == NEW {
                state[l] = ON_WALK;
                walk.push(l);
                match self.parent_joint[l] {
                    Some(j) => l = self.parent_link(j),
                    None => break,
                }
            }
            if state[l] == ON_WALK && self.parent_joint[l].is_some() {
                let j = self.parent_joint[l].unwrap_or(0);
                let link = &self.robot.links[l];
                return Err(ModelError::new(
                    link_elem(&link.name),
                    format!("lies on a cycle of joints (through joint '{}')", self.robot.joints[j].name),
                )
                .at_line(link.line));
            }
            for &w in &walk {
                state[w] = DONE;
            }
            walk.clear();
        }
        Ok(())
    }

    fn link(&self, name: &str, role: &str) -> Result<usize, ModelError> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| ModelError::new(format!("{role} link '{name}'"), "does not exist in the URDF"))
    }

    fn parent_link(&self, joint: usize) -> usize {
        self.link_index[self.robot.joints[joint].parent.as_str()]
    }

    fn child_link(&self, joint: usize) -> usize {
        self.link_index[self.robot.joints[joint].child.as_str()]
    }

    fn root(&self) -> usize {
        (0..self.robot.links.len()).find(|&l| self.parent_joint[l].is_none()).unwrap_or(0)
    }
}

fn pose(o: &doc::Origin) -> Se3 {
    Se3::from_xyz_rpy(o.xyz, o.rpy)
}

/// A link's inertia in its own frame (zero without `<inertial>`). The numbers were bounded by
/// the reader; whether they are physical is checked on the merged moving bodies.
fn link_inertia(link: &doc::Link) -> Inertia {
    let Some(inertial) = &link.inertial else { return Inertia::zero() };
    let origin = pose(&inertial.origin);
    let [ixx, ixy, ixz, iyy, iyz, izz] = inertial.inertia;
    let raw = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    // Rotate the inertia into the link frame (R I Rᵀ); the CoM sits at the origin's xyz.
    Inertia::new(inertial.mass, origin.translation, origin.rotation * raw * origin.rotation.transpose())
}

fn joint_motion(kind: JointKind, axis: &Vector3<f64>, q: f64) -> Se3 {
    match kind {
        JointKind::Revolute => Se3::new(rotation_about(axis, q), Vector3::zeros()),
        JointKind::Prismatic => Se3::new(Matrix3::identity(), axis * q),
    }
}

fn movable_kind(joint: &doc::Joint) -> Option<JointKind> {
    match joint.kind {
        JointType::Revolute | JointType::Continuous => Some(JointKind::Revolute),
        JointType::Prismatic => Some(JointKind::Prismatic),
        _ => None,
    }
}

/// The joint's limits: infinite without `<limit>`; a continuous joint has no position limits.
fn limits(joint: &doc::Joint) -> JointLimits {
    let mut out = JointLimits::default();
    let Some(l) = &joint.limit else { return out };
    if joint.kind != JointType::Continuous {
        out.lower = l.lower;
        out.upper = l.upper;
    }
    out.velocity = l.velocity;
    out.effort = l.effort;
    out
}

/// The element and line to name for body `b` whose inertia is not physical: the one link that
/// gives it inertia when there is one, else the joint that moves it with the links merged.
fn body_place(robot: &Document, joint: &Joint, joint_line: usize, links: &[usize]) -> (String, usize) {
    let with_inertia: Vec<&doc::Link> = links
        .iter()
        .map(|&l| &robot.links[l])
        .filter(|l| l.inertial.as_ref().is_some_and(|i| i.mass > 0.0 || i.inertia != [0.0; 6]))
        .collect();
    if let [only] = with_inertia.as_slice() {
        let line = only.inertial.as_ref().map_or(only.line, |i| i.line);
        return (format!("link '{}' <inertial>", only.name), line);
    }
    let names: Vec<&str> = with_inertia.iter().map(|l| l.name.as_str()).collect();
    (format!("body moved by joint '{}' (links {} merged)", joint.name, names.join(" + ")), joint_line)
}

fn build(xml: &str, tip_link: &str, options: &UrdfOptions, label: &str) -> Result<ArmModel, ModelError> {
    let robot = doc::parse(xml)?;
    let tree = Tree::new(&robot)?;
    let base = match &options.base_link {
        Some(name) => tree.link(name, "base")?,
        None => tree.root(),
    };
    let tip = tree.link(tip_link, "tip")?;
    let joint_index: HashMap<&str, usize> =
        robot.joints.iter().enumerate().map(|(i, j)| (j.name.as_str(), i)).collect();

    let mut locked: HashMap<&str, f64> = HashMap::new();
    for (name, value) in &options.locked_joints {
        let Some(joint) = joint_index.get(name.as_str()).map(|&j| &robot.joints[j]) else {
            return Err(ModelError::new(format!("locked joint '{name}'"), "does not exist in the URDF"));
        };
        if movable_kind(joint).is_none() {
            return Err(ModelError::new(
                format!("locked joint '{name}'"),
                format!("is {}; only revolute, continuous and prismatic joints take a locked value", joint.kind.name()),
            )
            .at_line(joint.line));
        }
        if !value.is_finite() {
            return Err(ModelError::new(format!("locked joint '{name}'"), format!("value {value} is not finite")));
        }
        locked.insert(name.as_str(), *value);
    }

    // The path from tip up to base.
    let mut path = Vec::new();
    let mut l = tip;
    while l != base {
        match tree.parent_joint[l] {
            Some(j) => {
                path.push(j);
                l = tree.parent_link(j);
            }
            None => {
                return Err(ModelError::new(
                    format!("tip link '{tip_link}'"),
                    format!("is not below base link '{}'", robot.links[base].name),
                ));
            }
        }
    }
    path.reverse();

    // Movable path joints become the model's joints, in order.
    let mut body_of_joint: HashMap<usize, usize> = HashMap::new();
    for &j in &path {
        let joint = &robot.joints[j];
        match joint.kind {
            JointType::Floating | JointType::Planar | JointType::Spherical => {
                return Err(ModelError::new(
                    joint_elem(&joint.name),
                    format!(
                        "is {} and lies on the path from base to tip: unsupported there (only revolute, continuous, prismatic and fixed joints are)",
                        joint.kind.name()
                    ),
                )
                .at_line(joint.line));
            }
            JointType::Fixed => {}
            _ => {
                if locked.contains_key(joint.name.as_str()) {
                    continue;
                }
                if let Some(leader) = &joint.mimic {
                    return Err(ModelError::new(
                        joint_elem(&joint.name),
                        format!(
                            "is a mimic joint (of '{leader}') on the path from base to tip: mimic joints are an unsupported feature there (lock it, or choose a tip before it)"
                        ),
                    )
                    .at_line(joint.line));
                }
                let n = body_of_joint.len();
                body_of_joint.insert(j, n);
            }
        }
    }
    if body_of_joint.is_empty() {
        return Err(ModelError::new(
            format!("tip link '{tip_link}'"),
            format!("is reached from base link '{}' without any movable joint", robot.links[base].name),
        ));
    }

    // Walk the subtree below the base: every link gets (body, pose in body frame).
    let n_bodies = body_of_joint.len();
    let mut bodies = vec![Inertia::zero(); n_bodies];
    let mut body_links: Vec<Vec<usize>> = vec![Vec::new(); n_bodies];
    let mut joint_lines = vec![0; n_bodies];
    let mut joints: Vec<Option<Joint>> = vec![None; n_bodies];
    let mut frames = Vec::new();
    let mut tool_frame = 0;
    let mut stack: Vec<(usize, Option<usize>, Se3, Option<usize>)> = vec![(base, None, Se3::identity(), None)];
    while let Some((link, body, x_body_link, parent_frame)) = stack.pop() {
        if link == tip {
            tool_frame = frames.len();
        }
        let link_ref = &robot.links[link];
        let this_frame = frames.len();
        frames.push(Frame { name: link_ref.name.clone(), body, placement: x_body_link, parent: parent_frame });
        if let Some(b) = body {
            bodies[b] = bodies[b].merged(&link_inertia(link_ref).transformed(&x_body_link));
            body_links[b].push(link);
        }
        for &j in &tree.child_joints[link] {
            let joint = &robot.joints[j];
            let x_body_joint = x_body_link.compose(&pose(&joint.origin));
            let child = tree.child_link(j);
            let kind = movable_kind(joint);
            let axis = match kind {
                Some(_) => Some(
                    unit(&Vector3::from(joint.axis))
                        .ok_or_else(|| {
                            ModelError::new(format!("joint '{}' <axis>", joint.name), "is zero or not finite")
                                .at_line(joint.axis_line)
                        })?
                        .into_inner(),
                ),
                None => None,
            };
            if let Some(&k) = body_of_joint.get(&j) {
                let (kind, axis) = (kind.unwrap_or(JointKind::Revolute), axis.unwrap_or_else(Vector3::x));
                joints[k] = Some(Joint {
                    name: joint.name.clone(),
                    link: robot.links[child].name.clone(),
                    kind,
                    axis,
                    placement: x_body_joint,
                    limits: limits(joint),
                });
                joint_lines[k] = joint.line;
                stack.push((child, Some(k), Se3::identity(), Some(this_frame)));
                continue;
            }
            // Fixed, locked or off-path: rigidly attached to the current body.
            let x = match (kind, axis) {
                (Some(kind), Some(axis)) => {
                    let value = locked.get(joint.name.as_str()).copied().unwrap_or(0.0);
                    x_body_joint.compose(&joint_motion(kind, &axis, value))
                }
                _ => x_body_joint,
            };
            stack.push((child, body, x, Some(this_frame)));
        }
    }
    let joints: Vec<Joint> = joints.into_iter().flatten().collect();
    if joints.len() != n_bodies {
        return Err(ModelError::new("robot", "internal error: a path joint was not reached from the base"));
    }

    // The moving bodies' inertias, as the policy says.
    let mut warnings = Vec::new();
    for (k, body) in bodies.iter_mut().enumerate() {
        let Err(reason) = validate_inertia(body.mass, &body.inertia_com) else { continue };
        let (element, line) = body_place(&robot, &joints[k], joint_lines[k], &body_links[k]);
        match options.inertia {
            _ if !reason.policy_applies() => return Err(ModelError::new(element, reason.to_string()).at_line(line)),
            InertiaPolicy::Refuse => {
                return Err(ModelError::new(
                    element,
                    format!(
                        "{reason} (to accept it: inertia policy 'warn', or 'fix' for the nearest physical inertia)"
                    ),
                )
                .at_line(line));
            }
            InertiaPolicy::Warn => {
                warnings.push(format!("{label}:{line}: {element}: {reason}; accepted as it is (inertia policy 'warn')"))
            }
            InertiaPolicy::Fix => {
                let fixed = nearest_physical_inertia(&body.inertia_com);
                let ev = nalgebra::SymmetricEigen::new(fixed).eigenvalues;
                warnings.push(format!(
                    "{label}:{line}: {element}: {reason}; replaced by the nearest physical inertia (principal moments {:.6e}, {:.6e}, {:.6e}; inertia policy 'fix')",
                    ev[0], ev[1], ev[2]
                ));
                body.inertia_com = fixed;
            }
        }
    }
    let model = ArmModel::from_parts_with(
        ArmParts {
            name: if robot.name.is_empty() { label.to_string() } else { robot.name.clone() },
            base_link: robot.links[base].name.clone(),
            base_pose: options.base_pose,
            joints,
            bodies,
            frames,
            tool_frame,
            gravity: options.gravity,
        },
        options.inertia,
    )?;
    Ok(model.with_warnings(warnings))
}
