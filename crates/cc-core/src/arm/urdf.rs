//! URDF → [`ArmModel`], with every check (DESIGN §2, §9).
//!
//! urdf-rs is used as the XML parser only (its helpers that shell out to xacro or panic are
//! never called, and the parse runs under `catch_unwind` so a parser bug cannot panic the
//! caller). Everything else — the tree, the path, merging, validation — is here.
//!
//! The chain runs from the base link (default: the URDF root) to the tip link (any link, e.g. a
//! TCP frame behind fixed joints). Revolute, continuous and prismatic joints on the path become
//! the model's joints. Fixed joints are merged into their parent body. Movable joints off the
//! path (fingers, another arm) — and path joints the user asks to lock — are locked at the value
//! given (default 0) and their bodies merged into the body they hang from, as Pinocchio's
//! reduced model does. Links that do not hang below the base are ignored.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::arm::model::{ArmModel, ArmParts, DEFAULT_GRAVITY, Frame, Joint, JointKind, JointLimits, validate_inertia};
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
}

impl Default for UrdfOptions {
    fn default() -> Self {
        Self { base_link: None, base_pose: Se3::identity(), locked_joints: Vec::new(), gravity: DEFAULT_GRAVITY }
    }
}

impl ArmModel {
    /// Reads the arm from `base_link` (or the root) to `tip_link` in the URDF file `path`.
    pub fn from_urdf_file(path: impl AsRef<Path>, tip_link: &str, options: &UrdfOptions) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let label = path.display().to_string();
        let xml = std::fs::read_to_string(path)
            .map_err(|e| ModelError::new("file", format!("cannot be read: {e}")).in_source(label.clone()))?;
        build(&xml, tip_link, options, &label).map_err(|e| e.in_source(label))
    }

    /// Reads the arm from a URDF document held in memory (messages say `<string>`).
    pub fn from_urdf_str(xml: &str, tip_link: &str, options: &UrdfOptions) -> Result<Self, ModelError> {
        build(xml, tip_link, options, "<string>").map_err(|e| e.in_source("<string>"))
    }
}

fn parse(xml: &str) -> Result<urdf_rs::Robot, ModelError> {
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(xml));
    match parsed {
        Ok(Ok(robot)) => Ok(robot),
        Ok(Err(e)) => Err(ModelError::new("document", format!("is not valid URDF XML: {e}"))),
        Err(_) => Err(ModelError::new("document", "the URDF parser failed on this input")),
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
    robot: &'a urdf_rs::Robot,
    link_index: HashMap<&'a str, usize>,
    /// For each link, the index of the joint whose child it is.
    parent_joint: Vec<Option<usize>>,
    /// For each link, the joints whose parent it is.
    child_joints: Vec<Vec<usize>>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self, ModelError> {
        let mut link_index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(ModelError::new(link_elem(&l.name), "is defined more than once"));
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
                return Err(ModelError::new(joint_elem(&joint.name), "is defined more than once"));
            }
            let find = |name: &str, role: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    ModelError::new(
                        joint_elem(&joint.name),
                        format!("<{role}> names link '{name}', which does not exist"),
                    )
                })
            };
            let p = find(&joint.parent.link, "parent")?;
            let c = find(&joint.child.link, "child")?;
            if let Some(other) = parent_joint[c] {
                let other: &urdf_rs::Joint = &robot.joints[other];
                return Err(ModelError::new(
                    link_elem(&joint.child.link),
                    format!(
                        "is the child of two joints ('{}' and '{}'); a URDF must be a tree",
                        other.name, joint.name
                    ),
                ));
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

    fn check_acyclic(&self) -> Result<(), ModelError> {
        let n = self.robot.links.len();
        for start in 0..n {
            let mut l = start;
            let mut steps = 0;
            while let Some(j) = self.parent_joint[l] {
                l = self.link_index[self.robot.joints[j].parent.link.as_str()];
                steps += 1;
                if steps > n {
                    return Err(ModelError::new(
                        link_elem(&self.robot.links[start].name),
                        format!("lies on a cycle of joints (through joint '{}')", self.robot.joints[j].name),
                    ));
                }
            }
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
        self.link_index[self.robot.joints[joint].parent.link.as_str()]
    }

    fn child_link(&self, joint: usize) -> usize {
        self.link_index[self.robot.joints[joint].child.link.as_str()]
    }

    fn root(&self) -> usize {
        (0..self.robot.links.len()).find(|&l| self.parent_joint[l].is_none()).unwrap_or(0)
    }
}

fn pose(p: &urdf_rs::Pose) -> Result<Se3, String> {
    let (xyz, rpy) = (*p.xyz, *p.rpy);
    if !xyz.iter().chain(rpy.iter()).all(|x| x.is_finite()) {
        return Err("<origin> has a non-finite value".into());
    }
    Ok(Se3::from_xyz_rpy(xyz, rpy))
}

fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia, ModelError> {
    let elem = || format!("link '{}' <inertial>", link.name);
    let inertial = &link.inertial;
    let origin = pose(&inertial.origin).map_err(|r| ModelError::new(elem(), r))?;
    let i = &inertial.inertia;
    let raw = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    validate_inertia(inertial.mass.value, &raw).map_err(|r| ModelError::new(elem(), r))?;
    // Rotate the inertia into the link frame (R I Rᵀ); the CoM sits at the origin's xyz.
    Ok(Inertia::new(inertial.mass.value, origin.translation, origin.rotation * raw * origin.rotation.transpose()))
}

fn joint_motion(kind: JointKind, axis: &Vector3<f64>, q: f64) -> Se3 {
    match kind {
        JointKind::Revolute => Se3::new(rotation_about(axis, q), Vector3::zeros()),
        JointKind::Prismatic => Se3::new(Matrix3::identity(), axis * q),
    }
}

fn movable_kind(joint: &urdf_rs::Joint) -> Option<JointKind> {
    match joint.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Some(JointKind::Revolute),
        urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
        _ => None,
    }
}

fn type_name(t: &urdf_rs::JointType) -> &'static str {
    match t {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

fn limits(joint: &urdf_rs::Joint) -> JointLimits {
    let l = &joint.limit;
    let no_limit_element = l.lower == 0.0 && l.upper == 0.0 && l.effort == 0.0 && l.velocity == 0.0;
    let mut out = JointLimits::default();
    if no_limit_element {
        return out;
    }
    if !matches!(joint.joint_type, urdf_rs::JointType::Continuous) {
        out.lower = l.lower;
        out.upper = l.upper;
    }
    out.velocity = l.velocity;
    out.effort = l.effort;
    out
}

fn build(xml: &str, tip_link: &str, options: &UrdfOptions, label: &str) -> Result<ArmModel, ModelError> {
    let robot = parse(xml)?;
    let tree = Tree::new(&robot)?;
    let base = match &options.base_link {
        Some(name) => tree.link(name, "base")?,
        None => tree.root(),
    };
    let tip = tree.link(tip_link, "tip")?;

    let mut locked: HashMap<&str, f64> = HashMap::new();
    for (name, value) in &options.locked_joints {
        let Some(joint) = robot.joints.iter().find(|j| &j.name == name) else {
            return Err(ModelError::new(format!("locked joint '{name}'"), "does not exist in the URDF"));
        };
        if movable_kind(joint).is_none() {
            return Err(ModelError::new(
                format!("locked joint '{name}'"),
                format!(
                    "is {}; only revolute, continuous and prismatic joints take a locked value",
                    type_name(&joint.joint_type)
                ),
            ));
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
        match joint.joint_type {
            urdf_rs::JointType::Floating | urdf_rs::JointType::Planar | urdf_rs::JointType::Spherical => {
                return Err(ModelError::new(
                    joint_elem(&joint.name),
                    format!(
                        "is {} and lies on the path from base to tip; only revolute, continuous, prismatic and fixed joints are supported there",
                        type_name(&joint.joint_type)
                    ),
                ));
            }
            urdf_rs::JointType::Fixed => {}
            _ => {
                if locked.contains_key(joint.name.as_str()) {
                    continue;
                }
                if joint.mimic.is_some() {
                    return Err(ModelError::new(
                        joint_elem(&joint.name),
                        "is a mimic joint on the path from base to tip; mimic joints are not supported there (lock it instead)",
                    ));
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
        let inertia = link_inertia(link_ref)?;
        if let Some(b) = body {
            bodies[b] = bodies[b].merged(&inertia.transformed(&x_body_link));
        }
        for &j in &tree.child_joints[link] {
            let joint = &robot.joints[j];
            let origin = pose(&joint.origin).map_err(|r| ModelError::new(joint_elem(&joint.name), r))?;
            let x_body_joint = x_body_link.compose(&origin);
            let child = tree.child_link(j);
            let kind = movable_kind(joint);
            let axis = match kind {
                Some(_) => Some(
                    unit(&Vector3::from(*joint.axis.xyz))
                        .ok_or_else(|| {
                            ModelError::new(format!("joint '{}' <axis>", joint.name), "is zero or not finite")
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
    ArmModel::from_parts(ArmParts {
        name: if robot.name.is_empty() { label.to_string() } else { robot.name.clone() },
        base_link: robot.links[base].name.clone(),
        base_pose: options.base_pose,
        joints,
        bodies,
        frames,
        tool_frame,
        gravity: options.gravity,
    })
}
