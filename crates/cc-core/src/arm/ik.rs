//! Inverse kinematics of one arm by damped least squares, for assembling a closed chain from a
//! desired object pose (DESIGN §5).

use nalgebra::{DMatrix, Matrix6, Vector6};

use crate::arm::data::ArmData;
use crate::arm::model::ArmModel;
use crate::arm::{jacobian::jacobian_after_fk, kinematics::forward_kinematics_unchecked};
use crate::error::{ModelError, check_vector};
use crate::spatial::Se3;

/// Settings of [`solve`].
#[derive(Debug, Clone, Copy)]
pub struct IkOptions {
    /// Stop when the 6-D pose error (m and rad, max norm) is below this.
    pub tolerance: f64,
    /// Iterations per attempt.
    pub max_iterations: usize,
    /// Initial damping λ of `(JJᵀ + λ²I)`.
    pub damping: f64,
    /// Keep joints inside their position limits.
    pub respect_limits: bool,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 500, damping: 1e-2, respect_limits: true }
    }
}

/// Solves `X_W_tool(q) = target` from the initial guess in `q` (overwritten with the answer).
/// Returns the final error norm; fails with the residual when it is above the tolerance.
pub fn solve(
    model: &ArmModel,
    data: &mut ArmData,
    target: &Se3,
    q: &mut [f64],
    opts: &IkOptions,
) -> Result<f64, ModelError> {
    check_vector("q", q, model.dof()).map_err(|e| ModelError::new("inverse kinematics", e.to_string()))?;
    let n = model.dof();
    let mut lambda = opts.damping;
    let mut err = pose_error(model, data, target, q);
    let mut trial = vec![0.0; n];
    let mut iterations = 0;
    // JJᵀ (6×6, summed column by column: no allocation) at q; a rejected step leaves q, J and
    // the error as they were, so only the damping changes before the next try.
    let mut jjt = Matrix6::zeros();
    let mut jacobian_at_q = false;
    // The error at the last stall checkpoint.
    let mut checkpoint = err.norm();
    let mut stalled = false;
    while iterations < opts.max_iterations {
        iterations += 1;
        if err.amax() < opts.tolerance {
            return Ok(err.norm());
        }
        if iterations % STALL_WINDOW == 0 {
            if err.norm() > STALL_RATIO * checkpoint {
                stalled = true;
                break;
            }
            checkpoint = err.norm();
        }
        if !jacobian_at_q {
            jacobian_after_fk(model, data);
            jjt.fill(0.0);
            for c in 0..n {
                let col = data.jacobian.fixed_view::<6, 1>(0, c);
                jjt += col * col.transpose();
            }
            jacobian_at_q = true;
        }
        let j = &data.jacobian;
        // dq = Jᵀ (JJᵀ + λ²I)⁻¹ e.
        let damped = jjt + Matrix6::identity() * (lambda * lambda);
        let dx = match damped.cholesky() {
            Some(c) => c.solve(&err),
            None => return Err(ModelError::new("inverse kinematics", "singular damped system")),
        };
        for i in 0..n {
            trial[i] = q[i] + j.fixed_view::<6, 1>(0, i).dot(&dx);
            if opts.respect_limits {
                let l = &model.joints()[i].limits;
                trial[i] = trial[i].clamp(l.lower, l.upper);
            }
        }
        let new_err = pose_error(model, data, target, &trial);
        if new_err.norm() < err.norm() {
            q.copy_from_slice(&trial);
            err = new_err;
            lambda = (lambda * 0.5).max(MIN_DAMPING);
            jacobian_at_q = false;
        } else if lambda >= MAX_DAMPING {
            // Rejected at the largest damping: the next iteration would repeat this one exactly
            // (same q, same λ, same step), so every remaining one would too. Stop here.
            break;
        } else {
            lambda = (lambda * 4.0).min(MAX_DAMPING);
        }
    }
    // The kinematics of `data` at the answer (the last rejected trial may have left them).
    if jacobian_at_q {
        forward_kinematics_unchecked(model, data, q);
    }
    let e = err.norm();
    if err.amax() < opts.tolerance {
        Ok(e)
    } else {
        Err(ModelError::new(
            format!("inverse kinematics of arm '{}'", model.name()),
            format!(
                "did not reach the target pose: residual {e:.3e} (m, rad) after {iterations} iterations{}",
                if stalled { " (stalled: less than 10 % progress over the last 50)" } else { "" }
            ),
        ))
    }
}

/// An attempt of [`solve`] stops as stalled when, over the last `STALL_WINDOW` iterations, its
/// error norm fell by less than `1 − STALL_RATIO` (10 %): what happens when the clamped steps
/// press a joint against its limit. At that rate the 10¹¹-fold reduction to the tolerance would
/// take ≈ 12 000 iterations, far more than the limit; cutting them makes the seeded restarts of
/// [`assemble`] about five times cheaper (the default scenario: 65 of its 120 attempts used to
/// run all 500 iterations).
const STALL_WINDOW: usize = 50;
const STALL_RATIO: f64 = 0.9;

/// Smallest and largest damping λ of the Levenberg–Marquardt steps of [`solve`].
const MIN_DAMPING: f64 = 1e-9;
const MAX_DAMPING: f64 = 10.0;

/// `[p_target − p; log(R_target Rᵀ)]` at `q` (runs forward kinematics).
fn pose_error(model: &ArmModel, data: &mut ArmData, target: &Se3, q: &[f64]) -> Vector6<f64> {
    forward_kinematics_unchecked(model, data, q);
    data.o_m_tool.error_to(target)
}

/// Assembles a closed chain at object pose `x_w_obj` (world): inverse kinematics of every arm so
/// that `X_W_tool_i · X_tool_obj_i = X_W_obj` to `opts.tolerance`. Each arm starts from its part
/// of `q0`; when that fails, from `restarts` seeded random guesses inside the joint limits,
/// keeping the solution farthest from limits and singularities. Fails naming the arm and the
/// residual.
///
/// The arms are solved side by side on scoped threads (they share nothing); the guesses are
/// drawn first, in arm order, so the answer is the same as solving one arm after the other.
pub fn assemble(
    model: &crate::ClosedChainModel,
    x_w_obj: &Se3,
    q0: Option<&[f64]>,
    restarts: usize,
    opts: &IkOptions,
) -> Result<Vec<f64>, ModelError> {
    let mut q = match q0 {
        Some(q0) => {
            check_vector("q0", q0, model.dof()).map_err(|e| ModelError::new("assembly", e.to_string()))?;
            q0.to_vec()
        }
        None => vec![0.0; model.dof()],
    };
    let arms = model.arms();
    let targets: Vec<Se3> = model.grasps().iter().map(|g| x_w_obj.compose(&g.x_tool_object.inverse())).collect();
    let part = |i: usize| model.offset(i)..model.offset(i) + arms[i].dof();
    // From the given guess first: an arm that reaches its grasp from there draws no guesses.
    let mut pending: Vec<(usize, Option<ModelError>)> = Vec::new();
    for (i, arm) in arms.iter().enumerate() {
        if q0.is_none() {
            pending.push((i, None));
            continue;
        }
        let mut qi = q[part(i)].to_vec();
        match solve(arm, &mut ArmData::new(arm), &targets[i], &mut qi, opts) {
            Ok(_) => q[part(i)].copy_from_slice(&qi),
            Err(e) => pending.push((i, Some(e))),
        }
    }
    // The seeded guesses of the arms still to solve, drawn in arm order.
    let mut next = seeded_uniform(0x5EED_CC01);
    let guesses: Vec<Vec<Vec<f64>>> = pending
        .iter()
        .map(|&(i, _)| {
            (0..restarts)
                .map(|_| {
                    arms[i]
                        .joints()
                        .iter()
                        .map(|j| {
                            let (lo, hi) =
                                (j.limits.lower.max(-std::f64::consts::PI), j.limits.upper.min(std::f64::consts::PI));
                            lo + (hi - lo) * next()
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    // Each pending arm from its guesses, side by side.
    let best_of = |i: usize, guesses: &[Vec<f64>], first_err: Option<ModelError>| {
        let (arm, mut data) = (&arms[i], ArmData::new(&arms[i]));
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut last_err = first_err;
        for guess in guesses {
            let mut guess = guess.clone();
            match solve(arm, &mut data, &targets[i], &mut guess, opts) {
                Ok(_) => {
                    let score = quality(arm, &mut data, &guess);
                    if best.as_ref().is_none_or(|(s, _)| score > *s) {
                        best = Some((score, guess));
                    }
                }
                Err(e) => last_err = Some(e),
            }
        }
        best.map(|(_, sol)| sol).ok_or(last_err)
    };
    let results: Vec<Result<Vec<f64>, Option<ModelError>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = pending
            .iter()
            .zip(&guesses)
            .skip(1)
            .map(|(&(i, ref e), g)| scope.spawn(move || best_of(i, g, e.clone())))
            .collect();
        let first = pending.first().map(|(i, e)| best_of(*i, &guesses[0], e.clone()));
        first.into_iter().chain(handles.into_iter().map(|h| h.join().unwrap_or_else(|_| Err(None)))).collect()
    });
    for (&(i, _), result) in pending.iter().zip(results) {
        match result {
            Ok(sol) => q[part(i)].copy_from_slice(&sol),
            Err(last_err) => {
                // No attempt at all (restarts = 0 and no guess) is not "unreachable".
                let why = last_err.map_or_else(
                    || "no attempt was made: restarts must be ≥ 1 without an initial guess".to_string(),
                    |e| e.reason,
                );
                return Err(ModelError::new(
                    format!("assembly of arm {} ('{}')", i + 1, arms[i].name()),
                    format!("its grasp pose is not reachable ({} restarts): {why}", restarts),
                ));
            }
        }
    }
    Ok(q)
}

/// Uniform numbers in [0, 1) from `seed` (splitmix64), the same sequence on every machine.
fn seeded_uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Distance to the nearest joint limit (capped at 1) times the smallest singular value of J.
fn quality(arm: &ArmModel, data: &mut ArmData, q: &[f64]) -> f64 {
    let margin = arm
        .joints()
        .iter()
        .zip(q)
        .map(|(j, x)| (x - j.limits.lower).min(j.limits.upper - x))
        .fold(f64::INFINITY, f64::min)
        .min(1.0);
    forward_kinematics_unchecked(arm, data, q);
    jacobian_after_fk(arm, data);
    let j = DMatrix::from_column_slice(6, arm.dof(), data.jacobian.as_slice());
    margin * j.svd(false, false).singular_values.min()
}

#[cfg(all(test, feature = "urdf"))]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::arm::UrdfOptions;

    /// A planar two-link arm (links of 0.5 m) about z, reach 1 m.
    fn planar() -> ArmModel {
        let link = |name: &str| {
            format!(
                r#"<link name="{name}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>"#
            )
        };
        let joint = |name: &str, parent: &str, child: &str, x: f64| {
            format!(
                r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><origin xyz="{x} 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>"#
            )
        };
        let xml = format!(
            r#"<robot name="planar"><link name="base"/>{}{}<link name="tip"/>{}{}<joint name="tool" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.5 0 0"/></joint></robot>"#,
            link("l1"),
            link("l2"),
            joint("j1", "base", "l1", 0.0),
            joint("j2", "l1", "l2", 0.5),
        );
        ArmModel::from_urdf_str(&xml, "tip", &UrdfOptions::default()).expect("planar arm")
    }

    /// The iteration count an inverse-kinematics error reports ("… after N iterations").
    fn iterations_in(e: &ModelError) -> usize {
        e.reason
            .split("after ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .expect("the iteration count in the reason")
    }

    #[test]
    fn a_reachable_pose_is_found_and_an_unreachable_one_stops_once_it_stalls() {
        let arm = planar();
        let mut data = ArmData::new(&arm);
        // Reachable: the pose of q = (0.4, 0.9), from another guess.
        let mut q = [0.4, 0.9];
        forward_kinematics_unchecked(&arm, &mut data, &q);
        let target = data.o_m_tool;
        q = [0.1, 0.3];
        let opts = IkOptions::default();
        let residual = solve(&arm, &mut data, &target, &mut q, &opts).expect("reachable");
        assert!(residual < 1e-11, "{residual}");
        forward_kinematics_unchecked(&arm, &mut data, &q);
        assert!(data.o_m_tool.error_to(&target).amax() < 1e-12);
        // Unreachable: 2 m away. The steps are refused at the largest damping well before the
        // iteration limit, and the error says after how many iterations.
        let mut far = target;
        far.translation = Vector3::new(2.0, 0.0, 0.0);
        let mut q = [0.1, 0.3];
        let e = solve(&arm, &mut data, &far, &mut q, &opts).expect_err("out of reach");
        let iterations = iterations_in(&e);
        assert!(iterations < opts.max_iterations, "{e}");
        assert!(e.reason.contains("did not reach the target pose"), "{e}");
    }

    #[test]
    fn an_attempt_pressed_against_a_joint_limit_stops_as_stalled() {
        // The pose of an elbow bent to 3.1 rad, inside the workspace, but both of its solutions
        // bend the elbow past the ±3 rad limit: the clamped steps creep and the attempt stops
        // as stalled, long before the iteration limit.
        let arm = planar();
        let mut data = ArmData::new(&arm);
        let opts = IkOptions { respect_limits: false, ..IkOptions::default() };
        let mut q = [0.2, 3.1];
        forward_kinematics_unchecked(&arm, &mut data, &q);
        let target = data.o_m_tool;
        q = [0.1, 0.3];
        let e = solve(&arm, &mut data, &target, &mut q, &IkOptions::default()).expect_err("beyond the limit");
        assert!(e.reason.contains("stalled"), "{e}");
        let iterations = iterations_in(&e);
        assert!(iterations < 200, "{e}");
        // Without the limits the same target is reached from the same guess.
        let mut q = [0.1, 0.3];
        let residual = solve(&arm, &mut data, &target, &mut q, &opts).expect("reachable without limits");
        assert!(residual < 1e-11, "{residual}");
    }
}
