//! Everything about the model that the log's messages need, encoded once when the log is
//! created: joint and frame names, the `/tf` tree, the per-grasp keys, the scene's constants.

use nalgebra::Vector3;

use super::fields::grasp_keys;
use super::json::encode_str;
use super::{DEFAULT_OBJECT_SIZE_M, FORCE_SCALE_M_PER_N};
use crate::chain::ClosedChainModel;
use crate::io::sample::Sample;
use crate::spatial::Se3;

/// Where a transform of `/tf` comes from.
#[derive(Debug, Clone, Copy)]
pub(super) enum TfSource {
    /// `world → arm/<base link>`: the arm's base pose (constant).
    Base(Se3),
    /// `world → arm/<link>` for a root link other than the base: its frame pose.
    RootFrame(usize),
    /// `arm/<parent> → arm/<link>`: `X_W_parent⁻¹ · X_W_link`.
    Link { frame: usize, parent: usize },
}

#[derive(Debug, Clone)]
pub(super) struct TfEntry {
    pub arm: usize,
    pub source: TfSource,
    /// `"parent_frame_id":"…","child_frame_id":"…"`, pre-encoded.
    pub ids: Vec<u8>,
    /// The child frame, for error messages.
    pub label: String,
}

/// Everything about the model the messages need, encoded once.
#[derive(Debug, Clone)]
pub(super) struct Layout {
    pub k: usize,
    pub dof: usize,
    pub frames_per_arm: Vec<usize>,
    /// Per arm: each frame's body (`None`: the base) and placement in it, and the base pose —
    /// what the writer thread needs to place the frames from the body poses.
    pub frame_placements: Vec<Vec<(Option<usize>, Se3)>>,
    pub base_poses: Vec<Se3>,
    /// Per arm: the number of bodies (joints).
    pub bodies_per_arm: Vec<usize>,
    /// `["arm1/…", …]`, pre-encoded.
    pub joint_names: Vec<u8>,
    pub joint_labels: Vec<String>,
    /// Per joint `"name":"arm1/…"`, pre-encoded (the `/joints` entries).
    pub joint_name_members: Vec<Vec<u8>>,
    pub transforms: Vec<TfEntry>,
    /// `grasp{i}_<suffix>` keys, [`super::fields::GRASP_SCALARS`]`.len()` per grasp.
    pub grasp_keys: Vec<String>,
    pub box_size: Vector3<f64>,
    /// Pre-encoded metadata arrays of the `object` and `wrenches` entities.
    pub object_metadata: Vec<u8>,
    pub wrenches_metadata: Vec<u8>,
    pub axis_length: f64,
}

pub(super) fn prefix(arm: usize) -> String {
    format!("arm{}/", arm + 1)
}

fn key_values(pairs: &[(&str, String)]) -> Result<Vec<u8>, String> {
    let mut out = vec![b'['];
    for (n, (k, v)) in pairs.iter().enumerate() {
        if n > 0 {
            out.push(b',');
        }
        out.extend_from_slice(b"{\"key\":");
        encode_str(&mut out, k)?;
        out.extend_from_slice(b",\"value\":");
        encode_str(&mut out, v)?;
        out.push(b'}');
    }
    out.push(b']');
    Ok(out)
}

fn tf_ids(parent: &str, child: &str) -> Result<Vec<u8>, String> {
    let mut ids = b"\"parent_frame_id\":".to_vec();
    encode_str(&mut ids, parent)?;
    ids.extend_from_slice(b",\"child_frame_id\":");
    encode_str(&mut ids, child)?;
    Ok(ids)
}

impl Layout {
    pub fn new(model: &ClosedChainModel) -> Result<Self, String> {
        let mut joint_names = vec![b'['];
        let mut joint_labels = Vec::with_capacity(model.dof());
        let mut transforms = Vec::new();
        for (i, arm) in model.arms().iter().enumerate() {
            let p = prefix(i);
            for name in arm.joint_names() {
                let label = format!("{p}{name}");
                if !joint_labels.is_empty() {
                    joint_names.push(b',');
                }
                encode_str(&mut joint_names, &label)?;
                joint_labels.push(label);
            }
            let base = format!("{p}{}", arm.base_link());
            transforms.push(TfEntry {
                arm: i,
                source: TfSource::Base(*arm.base_pose()),
                ids: tf_ids("world", &base)?,
                label: base,
            });
            for (f, frame) in arm.frames().iter().enumerate() {
                let child = format!("{p}{}", frame.name);
                let source = match frame.parent {
                    Some(parent) => TfSource::Link { frame: f, parent },
                    None if frame.name == arm.base_link() => continue,
                    None => TfSource::RootFrame(f),
                };
                let parent = match source {
                    TfSource::Link { parent, .. } => format!("{p}{}", arm.frames()[parent].name),
                    _ => "world".to_owned(),
                };
                transforms.push(TfEntry { arm: i, source, ids: tf_ids(&parent, &child)?, label: child });
            }
        }
        joint_names.push(b']');
        let joint_name_members = joint_labels
            .iter()
            .map(|label| {
                let mut m = b"\"name\":".to_vec();
                encode_str(&mut m, label).map(|()| m)
            })
            .collect::<Result<_, _>>()?;
        let grasp_keys = grasp_keys(model.k()).map(|(key, _)| key).collect();
        let object = model.object();
        let box_size = object.box_size().copied().unwrap_or_else(|| Vector3::repeat(DEFAULT_OBJECT_SIZE_M));
        let object_metadata = key_values(&[
            ("mass_kg", format!("{}", object.mass())),
            ("box_size_m", format!("{} {} {}", box_size.x, box_size.y, box_size.z)),
            ("box_size_given", format!("{}", object.box_size().is_some())),
        ])?;
        let wrenches_metadata = key_values(&[
            ("force_scale_m_per_N", format!("{FORCE_SCALE_M_PER_N}")),
            ("total_force", "orange: the total force f_ci on the object at tool point i".to_owned()),
            ("internal_force", "magenta: its internal part (Ψε)_i".to_owned()),
            ("arrows", "grasp 1 total, grasp 1 internal, grasp 2 total, …".to_owned()),
        ])?;
        Ok(Self {
            k: model.k(),
            dof: model.dof(),
            frames_per_arm: model.arms().iter().map(|a| a.frames().len()).collect(),
            frame_placements: model
                .arms()
                .iter()
                .map(|a| a.frames().iter().map(|f| (f.body, f.placement)).collect())
                .collect(),
            base_poses: model.arms().iter().map(|a| *a.base_pose()).collect(),
            bodies_per_arm: model.arms().iter().map(|a| a.dof()).collect(),
            joint_names,
            joint_labels,
            joint_name_members,
            transforms,
            grasp_keys,
            box_size,
            object_metadata,
            wrenches_metadata,
            axis_length: 0.75 * box_size.max().max(DEFAULT_OBJECT_SIZE_M),
        })
    }

    /// The model must be the one the log was made for, and the sample's arms sized for it.
    pub fn check(&self, model: &ClosedChainModel, s: &Sample<'_>) -> Result<(), String> {
        if model.k() != self.k
            || model.dof() != self.dof
            || model.arms().iter().zip(&self.frames_per_arm).any(|(a, &n)| a.frames().len() != n)
        {
            return Err(format!(
                "the model ({} arms, {} joints) is not the one the log was created for ({} arms, {} joints)",
                model.k(),
                model.dof(),
                self.k,
                self.dof
            ));
        }
        // The rows of the signals are checked as they are copied (`Snapshot::copy_from`).
        if s.truth.arms.len() != self.k {
            return Err(format!("sample.truth.arms has length {}, expected {}", s.truth.arms.len(), self.k));
        }
        for (i, (arm, &nb)) in s.truth.arms.iter().zip(&self.bodies_per_arm).enumerate() {
            if arm.o_m_i.len() != nb {
                return Err(format!("sample.truth.arms[{i}].o_m_i has length {}, expected {nb}", arm.o_m_i.len()));
            }
        }
        Ok(())
    }
}
