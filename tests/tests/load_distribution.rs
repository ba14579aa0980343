//! The load-distribution algebra of report §3 (eq. 9–31) and DESIGN §4, §7: the identities of
//! eq. (12), Examples 1–3 in closed form and from the general family eq. (20), and the static
//! bar cases.

use cc_core::chain::distribution::{DistributionData, centroid_shares, evaluate, m_matrix};
use cc_core::chain::grasp::GraspLever;
use cc_core::{DistributionSpec, LoadDistribution, NullBasis};
use cc_tests::{Rng, assert_close};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

fn grasps(rng: &mut Rng, k: usize) -> Vec<GraspLever> {
    (0..k)
        .map(|_| GraspLever { r_world: rng.vec3(-0.6, 0.6), twist: Vector6::from_vec(rng.vector(6, -1.0, 1.0)) })
        .collect()
}

fn random_beta(rng: &mut Rng, k: usize) -> DMatrix<f64> {
    DMatrix::from_vec(6 * (k - 1), 6, rng.vector(36 * (k - 1), -1.0, 1.0))
}

fn specs(rng: &mut Rng, k: usize) -> Vec<(&'static str, DistributionSpec)> {
    let shares: Vec<f64> = {
        let raw = rng.vector(k, 0.1, 1.0);
        let s: f64 = raw.iter().sum();
        raw.iter().map(|x| x / s).collect()
    };
    let inertia = Matrix3::from_diagonal(&Vector3::new(0.05, 0.08, 0.1));
    let mut post = DistributionSpec::example3();
    post.psi_post = Some(DMatrix::from_vec(6 * (k - 1), 6 * (k - 1), rng.vector(36 * (k - 1) * (k - 1), -1.0, 1.0)));
    vec![
        ("example 1", DistributionSpec::example1(k)),
        ("example 2", DistributionSpec::example2(shares.clone())),
        ("example 3", DistributionSpec::example3()),
        ("non-squeezing", DistributionSpec::non_squeezing(&shares, &inertia, 4.0)),
        ("random β", DistributionSpec::beta(random_beta(rng, k))),
        (
            "β with Ψ of eq. 21",
            DistributionSpec { psi: NullBasis::Eq21, ..DistributionSpec::beta(random_beta(rng, k)) },
        ),
        ("Ψ post-multiplied", post),
    ]
}

#[test]
fn eq12_identities_hold_for_every_distribution() {
    let mut rng = Rng::new(20);
    for k in [2, 3] {
        for _ in 0..5 {
            let g = grasps(&mut rng, k);
            let r_o = rng.rotation();
            for (name, spec) in specs(&mut rng, k) {
                spec.validate(k).unwrap();
                let mut d = DistributionData::new(k);
                evaluate(&spec, &g, &r_o, &mut d);
                let m = m_matrix(&d);
                let (n, c) = (6 * k, 6 * (k - 1));
                assert_close(
                    &format!("{name}: LΦ = I"),
                    (&d.l * &d.phi).as_slice(),
                    DMatrix::<f64>::identity(6, 6).as_slice(),
                    1e-12,
                );
                assert_close(
                    &format!("{name}: LΨ = 0"),
                    (&d.l * &d.psi).as_slice(),
                    DMatrix::<f64>::zeros(6, c).as_slice(),
                    1e-12,
                );
                assert_close(
                    &format!("{name}: MΦ = 0"),
                    (&m * &d.phi).as_slice(),
                    DMatrix::<f64>::zeros(c, 6).as_slice(),
                    1e-10,
                );
                assert_close(
                    &format!("{name}: MΨ = I"),
                    (&m * &d.psi).as_slice(),
                    DMatrix::<f64>::identity(c, c).as_slice(),
                    1e-10,
                );
                let sum = &d.phi * &d.l + &d.psi * &m;
                assert_close(
                    &format!("{name}: ΦL + ΨM = I"),
                    sum.as_slice(),
                    DMatrix::<f64>::identity(n, n).as_slice(),
                    1e-10,
                );
            }
        }
    }
}

#[test]
fn l_i_has_unit_determinant_and_closed_form_inverse() {
    let mut rng = Rng::new(21);
    for _ in 0..20 {
        let g = GraspLever { r_world: rng.vec3(-2.0, 2.0), twist: Vector6::zeros() };
        assert!((g.l().determinant() - 1.0).abs() < 1e-12);
        assert_close("L_i L_i⁻¹", (g.l() * g.l_inv()).as_slice(), Matrix6::<f64>::identity().as_slice(), 1e-14);
    }
}

#[test]
fn example3_motion_and_internal_parts_are_orthogonal() {
    // eq. (31): ΦᵀΨ = 0, and eq. (29): M = (ΨᵀΨ)⁻¹Ψᵀ.
    let mut rng = Rng::new(22);
    for k in [2, 3] {
        let g = grasps(&mut rng, k);
        let mut d = DistributionData::new(k);
        evaluate(&DistributionSpec::example3(), &g, &Matrix3::identity(), &mut d);
        let c = 6 * (k - 1);
        assert_close("ΦᵀΨ = 0", (d.phi.transpose() * &d.psi).as_slice(), DMatrix::<f64>::zeros(6, c).as_slice(), 1e-12);
        let ptp_inv = (d.psi.transpose() * &d.psi).try_inverse().unwrap();
        assert_close("M of eq. (29)", m_matrix(&d).as_slice(), (ptp_inv * d.psi.transpose()).as_slice(), 1e-10);
    }
}

/// Eq. (20) with eq. (23)'s β and eq. (21)'s Ψ gives Example 1's M = [0 I] and Φ = [L_1⁻¹; 0].
#[test]
fn example1_from_the_general_family() {
    let mut rng = Rng::new(23);
    let g = grasps(&mut rng, 2);
    let (l1, l2) = (g[0].l(), g[1].l());
    let mut d = DistributionData::new(2);
    evaluate(&DistributionSpec::example1(2), &g, &Matrix3::identity(), &mut d);
    let psi = d.psi.clone();
    let ptp_inv = (psi.transpose() * &psi).try_inverse().unwrap();
    let beta = &ptp_inv
        * DMatrix::from_column_slice(6, 6, (l2.transpose() * (l1 * l1.transpose()).try_inverse().unwrap()).as_slice());
    let m = &beta * &d.l + &ptp_inv * psi.transpose();
    let mut want_m = DMatrix::zeros(6, 12);
    want_m.view_mut((0, 6), (6, 6)).fill_diagonal(1.0);
    assert_close("eq. (22) from eq. (20, 23)", m.as_slice(), want_m.as_slice(), 1e-10);
    // Φ from eq. (17) with this M equals eq. (24).
    let llt_inv = (&d.l * d.l.transpose()).try_inverse().unwrap();
    let phi17 = d.l.transpose() * &llt_inv - &psi * &m * d.l.transpose() * &llt_inv;
    assert_close("eq. (24)", phi17.as_slice(), d.phi.as_slice(), 1e-10);
    assert_close("Φ = [L_1⁻¹; 0]", d.phi.view((0, 0), (6, 6)).clone_owned().as_slice(), g[0].l_inv().as_slice(), 1e-14);
}

/// Eq. (20) with eq. (27)'s β and eq. (13)'s Ψ gives Example 2's M = [−c_2L_1, c_1L_2], Φ of eq. (28).
#[test]
fn example2_from_the_general_family() {
    let mut rng = Rng::new(24);
    let g = grasps(&mut rng, 2);
    let (c1, c2) = (0.3, 0.7);
    let (l1, l2) = (g[0].l(), g[1].l());
    let mut d = DistributionData::new(2);
    evaluate(&DistributionSpec::example2(vec![c1, c2]), &g, &Matrix3::identity(), &mut d);
    let psi = d.psi.clone();
    let ptp_inv = (psi.transpose() * &psi).try_inverse().unwrap();
    let l2l2t_inv = DMatrix::from_column_slice(6, 6, (l2 * l2.transpose()).try_inverse().unwrap().as_slice());
    let beta = DMatrix::identity(6, 6) * c1 - &ptp_inv * l2l2t_inv;
    let m = &beta * &d.l + &ptp_inv * psi.transpose();
    let mut want_m = DMatrix::zeros(6, 12);
    want_m.view_mut((0, 0), (6, 6)).copy_from(&(l1 * -c2));
    want_m.view_mut((0, 6), (6, 6)).copy_from(&(l2 * c1));
    assert_close("eq. (26) from eq. (20, 27)", m.as_slice(), want_m.as_slice(), 1e-10);
    assert_close("M = Ψ⁺(I − ΦL)", m_matrix(&d).as_slice(), want_m.as_slice(), 1e-10);
}

/// The static bar of DESIGN §7: 10 kg, held at its ends, at rest.
fn bar_wrenches(spec: &DistributionSpec, p1: f64, p2: f64) -> Vec<Vector6<f64>> {
    let g = [p1, p2].map(|p| GraspLever { r_world: Vector3::new(-p, 0.0, 0.0), twist: Vector6::zeros() });
    let mut d = DistributionData::new(2);
    evaluate(spec, &g, &Matrix3::identity(), &mut d);
    let y = DVector::from_vec(vec![0.0, 0.0, 98.1, 0.0, 0.0, 0.0]); // Y = −m g
    let f = &d.phi * y;
    (0..2).map(|i| Vector6::from_column_slice(&f.as_slice()[6 * i..6 * i + 6])).collect()
}

#[test]
fn static_bar_examples_match_design() {
    let e1 = bar_wrenches(&DistributionSpec::example1(2), -0.5, 0.5);
    assert_close("Example 1, arm 1", e1[0].as_slice(), &[0.0, 0.0, 98.1, 0.0, -49.05, 0.0], 1e-12);
    assert_close("Example 1, arm 2", e1[1].as_slice(), &[0.0; 6], 1e-12);
    let e2 = bar_wrenches(&DistributionSpec::example2(vec![0.5, 0.5]), -0.5, 0.5);
    assert_close("Example 2, arm 1", e2[0].as_slice(), &[0.0, 0.0, 49.05, 0.0, -24.525, 0.0], 1e-12);
    assert_close("Example 2, arm 2", e2[1].as_slice(), &[0.0, 0.0, 49.05, 0.0, 24.525, 0.0], 1e-12);
    let e3 = bar_wrenches(&DistributionSpec::example3(), -0.5, 0.5);
    for w in &e3 {
        assert_close("Example 3", w.as_slice(), &[0.0, 0.0, 49.05, 0.0, 0.0, 0.0], 1e-12);
    }
}

#[test]
fn off_centre_bar_lever_split_and_moore_penrose_squeeze() {
    let (p1, p2) = (-0.2, 0.6);
    let pts = [Vector3::new(p1, 0.0, 0.0), Vector3::new(p2, 0.0, 0.0)];
    let (shares, gap) = centroid_shares(&pts).unwrap();
    assert_close("lever shares", &shares, &[0.75, 0.25], 1e-9);
    assert!(gap < 1e-9);
    let inertia = Matrix3::from_diagonal(&Vector3::new(0.001, 0.8, 0.8));
    let ns = bar_wrenches(&DistributionSpec::non_squeezing(&shares, &inertia, 10.0), p1, p2);
    assert_close("non-squeezing, arm 1", ns[0].as_slice(), &[0.0, 0.0, 73.575, 0.0, 0.0, 0.0], 1e-9);
    assert_close("non-squeezing, arm 2", ns[1].as_slice(), &[0.0, 0.0, 24.525, 0.0, 0.0, 0.0], 1e-9);
    let mp = bar_wrenches(&DistributionSpec::example3(), p1, p2);
    assert!((mp[0][2] - 73.575).abs() > 1.0, "Moore–Penrose differs from the lever split: {}", mp[0][2]);
    assert!(mp[0][4].abs() > 1.0 && mp[1][4].abs() > 1.0, "and it puts moments on both grasps");
    // Both hold the bar up: forces sum to the weight and moments about the CoM cancel
    // (their difference lies in null(L): it is internal).
    let sum_f = |w: &[Vector6<f64>]| w[0][2] + w[1][2];
    let moment_y = |w: &[Vector6<f64>]| w[0][4] + w[1][4] - p1 * w[0][2] - p2 * w[1][2];
    assert!(moment_y(&mp).abs() < 1e-12 && moment_y(&ns).abs() < 1e-12);
    assert!((sum_f(&mp) - 98.1).abs() < 1e-12 && (sum_f(&ns) - 98.1).abs() < 1e-12);
}

#[test]
fn centroid_shares_reject_a_com_outside_the_grasps() {
    let pts = [Vector3::new(0.2, 0.0, 0.0), Vector3::new(0.6, 0.0, 0.0)];
    let err = centroid_shares(&pts).unwrap_err().to_string();
    assert!(err.contains("outside the hull"), "{err}");
}

#[test]
fn invalid_distributions_are_rejected_with_reasons() {
    let cases: Vec<(DistributionSpec, &str)> = vec![
        (DistributionSpec::example2(vec![0.5, 0.6]), "sum to 1"),
        (DistributionSpec::example2(vec![1.0]), "need 2"),
        (DistributionSpec::beta(DMatrix::zeros(5, 6)), "6×6"),
        (
            DistributionSpec {
                phi: LoadDistribution::Weighted { masses: vec![1.0, -1.0], inertias: vec![Matrix3::identity(); 2] },
                psi: NullBasis::Eq13,
                psi_post: None,
            },
            "masses",
        ),
        (DistributionSpec { psi_post: Some(DMatrix::zeros(6, 6)), ..DistributionSpec::example3() }, "singular"),
    ];
    for (spec, needle) in cases {
        let msg = spec.validate(2).unwrap_err().to_string();
        assert!(msg.contains(needle), "{msg} lacks {needle}");
    }
}

#[test]
fn a_squeeze_is_internal_and_reads_back() {
    use cc_core::chain::internal::{null_space_projection, split_by_distribution, squeeze_of, squeeze_wrenches};
    let mut rng = Rng::new(25);
    for k in [2usize, 3] {
        let g = grasps(&mut rng, k);
        // Tool points relative to the CoM at the origin: p_i = −ʷr_i.
        let pts: Vec<Vector3<f64>> = g.iter().map(|gi| -gi.r_world).collect();
        let f = squeeze_wrenches(&pts, 0, 1, 20.0).unwrap();
        for (name, spec) in specs(&mut rng, k) {
            let mut d = DistributionData::new(k);
            evaluate(&spec, &g, &Matrix3::identity(), &mut d);
            assert!((&d.l * &f).amax() < 1e-12, "{name}: a squeeze exerts no net wrench");
            let (mut motion, mut internal) = (DVector::zeros(6 * k), DVector::zeros(6 * k));
            split_by_distribution(&d.phi, &d.l, &f, &mut motion, &mut internal);
            assert!(motion.amax() < 1e-12, "{name}: nothing of a squeeze moves the object");
            // Commanding it through ε = M f reproduces it: Ψ ε = f.
            let eps = m_matrix(&d) * &f;
            assert_close(&format!("{name}: Ψ M f = f"), (&d.psi * eps).as_slice(), f.as_slice(), 1e-10);
        }
        assert!((squeeze_of(&pts, &f, 0, 1).unwrap() - 20.0).abs() < 1e-12);
        let mut d = DistributionData::new(k);
        evaluate(&DistributionSpec::example3(), &g, &Matrix3::identity(), &mut d);
        assert_close("projection keeps a squeeze", null_space_projection(&d.l, &f).as_slice(), f.as_slice(), 1e-12);
        // A wrench set that only carries the object has no internal part by projection.
        let carry = &d.phi * DVector::from_vec(vec![0.0, 0.0, 30.0, 0.0, 0.0, 0.0]);
        assert!(null_space_projection(&d.l, &carry).amax() < 1e-12);
    }
    assert!(
        squeeze_wrenches(&[Vector3::zeros(), Vector3::zeros()], 0, 1, 1.0)
            .unwrap_err()
            .to_string()
            .contains("coincide")
    );
}
