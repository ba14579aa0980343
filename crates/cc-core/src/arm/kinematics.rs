//! Forward kinematics: world poses of every body, the tool and (optionally) every frame, plus
//! the world-frame motion subspaces the dynamics algorithms use; and the world-frame body
//! inertias, a separate pass that only the algorithms needing them (RNEA, CRBA, energy, the
//! closed chain) run.

use nalgebra::{Matrix3, Vector3};

use crate::arm::data::ArmData;
use crate::arm::model::{ArmModel, AxisKind, JointKind, PlacementRotation};
use crate::error::{InputError, check_vector};
use crate::math::trig::sin_cos_batch;
use crate::spatial::{Inertia, Motion, Se3, SpatialInertia, rotation_about_sin_cos};

/// Computes `X_W_i` for each body, `X_W_tool` and the joint motion subspaces `S_i` for `q`
/// (length N). Results in `data.o_m_i`, `data.o_m_tool`, `data.s`.
///
/// The world-frame body inertias `data.inertia` are not computed here: [`world_inertias`] does
/// it, and every algorithm that needs them ([`crate::arm::rnea`], [`crate::arm::crba`],
/// [`crate::arm::energy`]) runs it itself after forward kinematics.
pub fn forward_kinematics(model: &ArmModel, data: &mut ArmData, q: &[f64]) -> Result<(), InputError> {
    check_vector("q", q, model.dof())?;
    forward_kinematics_unchecked(model, data, q);
    Ok(())
}

/// `R · R_axis(θ)` for a rotation `θ` about a coordinate axis, from `(s, c) = (sin θ, cos θ)`:
/// two columns of `r` mixed (12 flops instead of a Rodrigues matrix and a 3×3 product).
#[inline(always)]
fn rotate_about_coordinate_axis(r: &Matrix3<f64>, axis: usize, (s, c): (f64, f64)) -> Matrix3<f64> {
    // Rotation about axis k mixes the two other columns (i, j) in cyclic order (k, i, j):
    // new_i = c·col_i + s·col_j, new_j = −s·col_i + c·col_j.
    let (i, j) = match axis {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let (ci, cj) = (r.column(i).into_owned(), r.column(j).into_owned());
    let mut out = *r;
    out.set_column(i, &(ci * c + cj * s));
    out.set_column(j, &(cj * c - ci * s));
    out
}

/// [`forward_kinematics`] without the input checks (`q.len() == N` is still required).
pub fn forward_kinematics_unchecked(model: &ArmModel, data: &mut ArmData, q: &[f64]) {
    // Every joint's (sin q_i, cos q_i) at once (prismatic joints' unused): one branch-free loop.
    sin_cos_batch(q, &mut data.sin_cos);
    let mut parent = *model.base_pose();
    let joints = model.joints().iter().zip(model.axis_kinds()).zip(model.placement_rotations());
    for ((((joint, kind), placement), (&qi, &(sin, cos))), (x_out, s_out)) in
        joints.zip(q.iter().zip(&data.sin_cos)).zip(data.o_m_i.iter_mut().zip(data.s.iter_mut()))
    {
        // X_W_i = X_W_parent · X_parent_joint · X_joint(q): R_W_parent · R_placement first (for
        // a signed permutation, columns picked and signed), then the joint motion (for a
        // coordinate axis, two columns mixed).
        let pl = &joint.placement;
        let r_pp = match placement {
            PlacementRotation::SignedPermutation(cols) => {
                let mut r = parent.rotation;
                for (k, &(i, sign)) in cols.iter().enumerate() {
                    r.set_column(k, &(parent.rotation.column(i) * sign));
                }
                r
            }
            PlacementRotation::General => parent.rotation * pl.rotation,
        };
        let t = parent.rotation * pl.translation + parent.translation;
        let x = match joint.kind {
            JointKind::Revolute => {
                // A negative coordinate axis turns by −q_i: sin(−q) = −sin q.
                let signed_sc = |neg: bool| if neg { (-sin, cos) } else { (sin, cos) };
                let r = match *kind {
                    AxisKind::X(neg) => rotate_about_coordinate_axis(&r_pp, 0, signed_sc(neg)),
                    AxisKind::Y(neg) => rotate_about_coordinate_axis(&r_pp, 1, signed_sc(neg)),
                    AxisKind::Z(neg) => rotate_about_coordinate_axis(&r_pp, 2, signed_sc(neg)),
                    AxisKind::General => r_pp * rotation_about_sin_cos(&joint.axis, sin, cos),
                };
                Se3::new(r, t)
            }
            JointKind::Prismatic => Se3::new(r_pp, t + r_pp * (joint.axis * qi)),
        };
        let z = match *kind {
            AxisKind::X(neg) => signed(x.rotation.column(0).into_owned(), neg),
            AxisKind::Y(neg) => signed(x.rotation.column(1).into_owned(), neg),
            AxisKind::Z(neg) => signed(x.rotation.column(2).into_owned(), neg),
            AxisKind::General => x.rotation * joint.axis,
        };
        *s_out = match joint.kind {
            JointKind::Revolute => Motion::new(x.translation.cross(&z), z),
            JointKind::Prismatic => Motion::new(z, Vector3::zeros()),
        };
        *x_out = x;
        parent = x;
    }
    let tool = model.tool();
    data.o_m_tool = frame_pose(&data.o_m_i, model.base_pose(), tool.body, &tool.placement);
    data.inertia_current = false;
}

/// [`forward_kinematics_unchecked`], then [`world_inertias`] (for the algorithms that need both:
/// RNEA, CRBA, the energies, the closed chain). Two passes: fused into one, the loop is slower.
pub fn forward_kinematics_with_inertias(model: &ArmModel, data: &mut ArmData, q: &[f64]) {
    forward_kinematics_unchecked(model, data, q);
    world_inertias(model, data);
}

#[inline(always)]
fn signed(v: Vector3<f64>, neg: bool) -> Vector3<f64> {
    if neg { -v } else { v }
}

/// The world-frame spatial inertia of every body (`data.inertia`, additive form about the world
/// origin), from the body poses of [`forward_kinematics`]:
/// `c = R c_B + p`, `I_O = R I_c Rᵀ + m(|c|² I₃ − c cᵀ)` (= `R I_c Rᵀ − m [c]×²`).
/// Does nothing when they are already current for the last forward kinematics.
pub fn world_inertias(model: &ArmModel, data: &mut ArmData) {
    if data.inertia_current {
        return;
    }
    let bodies = model.bodies().iter().zip(model.diagonal_inertia()).zip(&data.o_m_i);
    for (((body, &diagonal), x), out) in bodies.zip(data.inertia.iter_mut()) {
        *out = world_inertia(body, diagonal, x);
    }
    data.inertia_current = true;
}

/// One body's spatial inertia about the world origin, for body pose `x`:
/// `c = R c_B + p`, `I_O = R I_c Rᵀ + m(|c|² I₃ − c cᵀ)`, `R I_c Rᵀ` from its upper triangle (and
/// with `diagonal`, `I_c = diag(d)`, as `Σ_k d_k r_k r_kᵀ` over the columns `r_k` of `R`).
#[inline(always)]
fn world_inertia(body: &Inertia, diagonal: bool, x: &Se3) -> SpatialInertia {
    let (m, r) = (body.mass, &x.rotation);
    let c = r * body.com + x.translation;
    let t = if diagonal {
        let i = &body.inertia_com;
        let mut t = *r;
        for k in 0..3 {
            let d = i[(k, k)];
            t[(0, k)] *= d;
            t[(1, k)] *= d;
            t[(2, k)] *= d;
        }
        t
    } else {
        r * body.inertia_com
    };
    let e = |a: usize, b: usize| t[(a, 0)] * r[(b, 0)] + t[(a, 1)] * r[(b, 1)] + t[(a, 2)] * r[(b, 2)];
    let mc = c * m;
    let c2 = mc.dot(&c);
    let (xx, yy, zz) = (e(0, 0) + c2 - mc.x * c.x, e(1, 1) + c2 - mc.y * c.y, e(2, 2) + c2 - mc.z * c.z);
    let (xy, xz, yz) = (e(0, 1) - mc.x * c.y, e(0, 2) - mc.x * c.z, e(1, 2) - mc.y * c.z);
    SpatialInertia { mass: m, h: mc, i_o: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) }
}

/// `X_W_frame = X_W_body · placement` for a frame fixed to `body` (`X_W_base` for `None`), from
/// the body poses `o_m_i`.
#[inline]
pub(crate) fn frame_pose(o_m_i: &[Se3], base: &Se3, body: Option<usize>, placement: &Se3) -> Se3 {
    match body {
        Some(b) => o_m_i[b].compose(placement),
        None => base.compose(placement),
    }
}

/// World poses of every frame (URDF link) of the model, after [`forward_kinematics`]; results
/// in `data.frame_poses`, in [`ArmModel::frames`] order.
pub fn update_frame_poses(model: &ArmModel, data: &mut ArmData) {
    for (k, f) in model.frames().iter().enumerate() {
        data.frame_poses[k] = frame_pose(&data.o_m_i, model.base_pose(), f.body, &f.placement);
    }
}

/// The tool pose `X_W_tool` for `q`.
pub fn tool_pose(model: &ArmModel, data: &mut ArmData, q: &[f64]) -> Result<Se3, InputError> {
    forward_kinematics(model, data, q)?;
    crate::error::check_result("tool_pose: X_W_tool", data.o_m_tool.translation.as_slice())?;
    Ok(data.o_m_tool)
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix3, Vector3};

    use super::*;
    use crate::arm::model::{ArmParts, Frame, Joint, JointLimits};
    use crate::spatial::{Inertia, rotation_about, rotation_from_rpy};

    /// Joints whose axes are ±x, ±y, ±z or general and whose placements are signed permutations
    /// (rpy in multiples of π/2) or general: the fast paths of forward kinematics agree with the
    /// plain composition `X_W_parent · X_placement · X_joint(q)` and Rodrigues.
    #[test]
    fn coordinate_axes_and_right_angle_placements_match_the_general_composition() {
        use std::f64::consts::FRAC_PI_2;
        let axes = [
            Vector3::x(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
            Vector3::new(0.3, -0.5, 0.8).normalize(),
            -Vector3::x(),
            Vector3::y(),
            Vector3::z(),
        ];
        let rpys = [
            [0.0, 0.0, 0.0],
            [FRAC_PI_2, 0.0, 0.0],
            [0.0, -FRAC_PI_2, 0.0],
            [0.3, 0.2, -0.1],
            [-FRAC_PI_2, 0.0, FRAC_PI_2],
            [0.0, 0.0, std::f64::consts::PI],
            [FRAC_PI_2, FRAC_PI_2, 0.0],
            [0.0, 0.0, 0.0],
        ];
        let kinds = [
            JointKind::Revolute,
            JointKind::Revolute,
            JointKind::Revolute,
            JointKind::Revolute,
            JointKind::Revolute,
            JointKind::Prismatic,
            JointKind::Revolute,
            JointKind::Prismatic,
        ];
        let mut joints = Vec::new();
        let mut bodies = Vec::new();
        let mut frames = vec![Frame { name: "base".into(), body: None, placement: Se3::identity(), parent: None }];
        for (i, ((axis, rpy), kind)) in axes.iter().zip(&rpys).zip(&kinds).enumerate() {
            joints.push(Joint {
                name: format!("j{i}"),
                link: format!("l{i}"),
                kind: *kind,
                axis: *axis,
                placement: Se3::from_xyz_rpy([0.1 * i as f64, -0.05, 0.2], *rpy),
                limits: JointLimits::default(),
            });
            let inertia = Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.04));
            bodies.push(Inertia::new(1.0 + i as f64, Vector3::new(0.01, 0.02, -0.03), inertia));
            frames.push(Frame { name: format!("l{i}"), body: Some(i), placement: Se3::identity(), parent: Some(i) });
        }
        let parts = ArmParts {
            name: "axes".into(),
            base_link: "base".into(),
            base_pose: Se3::new(rotation_from_rpy([0.1, -0.2, 0.3]), Vector3::new(0.5, -0.4, 0.3)),
            joints,
            bodies,
            frames,
            tool_frame: 8,
            gravity: crate::arm::model::DEFAULT_GRAVITY,
        };
        let model = ArmModel::from_parts(parts).expect("valid arm");
        let mut data = ArmData::new(&model);
        for q in [[0.0; 8], [0.4, -1.3, 2.9, -0.7, 1.1, 0.05, -2.5, -0.1], [3.5, 7.0, -4.2, 0.9, -6.1, -0.2, 1.6, 0.3]]
        {
            forward_kinematics(&model, &mut data, &q).expect("finite q");
            let mut parent = *model.base_pose();
            for (i, joint) in model.joints().iter().enumerate() {
                let x_joint = match joint.kind {
                    JointKind::Revolute => Se3::new(rotation_about(&joint.axis, q[i]), Vector3::zeros()),
                    JointKind::Prismatic => Se3::new(Matrix3::identity(), joint.axis * q[i]),
                };
                let x = parent.compose(&joint.placement).compose(&x_joint);
                let z = x.rotation * joint.axis;
                let s = match joint.kind {
                    JointKind::Revolute => Motion::new(x.translation.cross(&z), z),
                    JointKind::Prismatic => Motion::new(z, Vector3::zeros()),
                };
                let got = &data.o_m_i[i];
                assert!((got.rotation - x.rotation).amax() < 1e-14, "joint {i}: rotation");
                assert!((got.translation - x.translation).amax() < 1e-14, "joint {i}: translation");
                assert!((data.s[i].to_vector() - s.to_vector()).amax() < 1e-14, "joint {i}: motion subspace");
                parent = x;
            }
        }
    }

    #[test]
    fn world_inertias_match_the_transformed_body_inertias() {
        let inertia = Matrix3::new(0.05, 0.001, -0.002, 0.001, 0.04, 0.003, -0.002, 0.003, 0.03);
        for (i_c, label) in [(inertia, "full"), (Matrix3::from_diagonal(&inertia.diagonal()), "diagonal")] {
            let body = Inertia::new(2.5, Vector3::new(0.1, -0.2, 0.05), i_c);
            let parts = ArmParts {
                name: "one".into(),
                base_link: "base".into(),
                base_pose: Se3::identity(),
                joints: vec![Joint {
                    name: "j".into(),
                    link: "l".into(),
                    kind: JointKind::Revolute,
                    axis: Vector3::new(0.2, 0.3, 0.9),
                    placement: Se3::from_xyz_rpy([0.3, 0.1, -0.2], [0.4, 0.5, 0.6]),
                    limits: JointLimits::default(),
                }],
                bodies: vec![body],
                frames: vec![Frame { name: "l".into(), body: Some(0), placement: Se3::identity(), parent: None }],
                tool_frame: 0,
                gravity: crate::arm::model::DEFAULT_GRAVITY,
            };
            let model = ArmModel::from_parts(parts).expect("valid arm");
            let mut data = ArmData::new(&model);
            forward_kinematics_with_inertias(&model, &mut data, &[0.7]);
            let expected = SpatialInertia::from_inertia(&body.transformed(&data.o_m_i[0]));
            let got = &data.inertia[0];
            assert!((got.mass - expected.mass).abs() < 1e-15, "{label}: mass");
            assert!((got.h - expected.h).amax() < 1e-15, "{label}: first moment");
            assert!((got.i_o - expected.i_o).amax() < 1e-15, "{label}: rotational inertia");
        }
    }
}
