//! Load distribution (eq. 9–31 and DESIGN §4): the choice of `Φ`, `Ψ` and `M` that splits the
//! contact wrenches `f = [f_c1; …; f_ck]` (6k) into a motion-inducing part `ΦY` and an internal
//! part `Ψε`, with `ε = M f` (eq. 9, 14).
//!
//! * `L = [L_1 … L_k]` (6×6k, eq. 7) maps the wrenches to the net wrench at the CoM.
//! * `Ψ` (6k×6(k−1)) spans `null(L)`: eq. (13) generalised to k arms,
//!   column block j = `[−L_1⁻¹; 0; …; L_{j+1}⁻¹; …]`, or eq. (21)'s `[−L_1⁻¹L_{j+1}; …; I; …]`,
//!   optionally post-multiplied by a constant nonsingular matrix.
//! * `Φ` (6k×6) is a right inverse of `L` (`LΦ = I`): the load distribution proper.
//! * `M = Ψ⁺(I − ΦL)` (6(k−1)×6k), `Ψ⁺ = (ΨᵀΨ)⁻¹Ψᵀ`: the unique M with `S = [L; M]`,
//!   `S⁻¹ = [Φ Ψ]` (eq. 10–12). It is eq. (20) with `β = −Ψ⁺Φ`.
//!
//! Only ε and conditioning depend on these choices; `q̈` and the true wrenches do not.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x6, Matrix6, Vector3, Vector6};

use crate::chain::grasp::{GraspLever, lower_block};
use crate::error::ModelError;
use crate::math::linalg::{
    cholesky_in_place, cholesky_solve_columns, cholesky_solve_many, dot, gemm_small, get_block6, put_block,
};
use crate::spatial::skew;

/// The load-distribution rule: how `Φ` is chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadDistribution {
    /// Example 2 generalised (eq. 25–28): `Φ = [c_1 L_1⁻¹; …; c_k L_k⁻¹]`, `Σ c_i = 1`.
    /// `c = e_1` is Example 1 (eq. 24): arm 1 carries everything.
    Shares(Vec<f64>),
    /// Example 3 (eq. 29–31): `Φ = Lᵀ(LLᵀ)⁻¹`, `M = (ΨᵀΨ)⁻¹Ψᵀ`, `ΦᵀΨ = 0`. Depends on the length
    /// unit, and squeezes when the CoM is off the grasp centroid (see
    /// [`crate::ClosedChainModel::warnings`]).
    MoorePenrose,
    /// The weighted family `Φ_W = W Lᵀ(L W Lᵀ)⁻¹`, `W = blockdiag(m_i I₃, R_o J_i R_oᵀ)`: virtual
    /// masses `m_i` (kg) and inertias `J_i` (kg·m², object axes) per grasp. Unit-independent and
    /// non-squeezing in the sense of Erhart & Hirche (IEEE T-RO 2015) for any positive masses
    /// and positive-definite inertias; with `Σ m_i ʷr_i = 0` the weight splits in the ratio of the
    /// masses.
    Weighted {
        /// Virtual masses, one per grasp, > 0.
        masses: Vec<f64>,
        /// Virtual inertias in object axes, one per grasp, positive definite.
        inertias: Vec<Matrix3<f64>>,
    },
    /// The general family of eq. (20), `M = βL + (ΨᵀΨ)⁻¹Ψᵀ`, for a constant β (6(k−1)×6);
    /// then `Φ = L⁺ − Ψβ` (eq. 17 simplified).
    Beta(DMatrix<f64>),
}

/// The basis `Ψ` of `null(L)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NullBasis {
    /// Eq. (13): `[−L_1⁻¹; L_2⁻¹]` (k-arm form: one column block per arm after the first).
    #[default]
    Eq13,
    /// Eq. (21): `[−L_1⁻¹L_2; I]` — with Example 1 it makes `ε = f_c2`.
    Eq21,
}

/// The full designer's choice: `Φ` rule, `Ψ` basis and an optional constant post-multiplier
/// of `Ψ` (any nonsingular 6(k−1)×6(k−1) matrix; it rescales ε and nothing physical).
#[derive(Debug, Clone, PartialEq)]
pub struct DistributionSpec {
    /// How `Φ` is chosen.
    pub phi: LoadDistribution,
    /// Which `Ψ`.
    pub psi: NullBasis,
    /// `Ψ ← Ψ Q`.
    pub psi_post: Option<DMatrix<f64>>,
}

impl DistributionSpec {
    /// Example 1 (eq. 21–24): arm 1 carries the load, `ε = [f_c2; …; f_ck]`.
    pub fn example1(k: usize) -> Self {
        let mut c = vec![0.0; k.max(1)];
        c[0] = 1.0;
        Self { phi: LoadDistribution::Shares(c), psi: NullBasis::Eq21, psi_post: None }
    }
    /// Example 2 (eq. 25–28) with shares `c` (`Σ c = 1`).
    pub fn example2(c: Vec<f64>) -> Self {
        Self { phi: LoadDistribution::Shares(c), psi: NullBasis::Eq13, psi_post: None }
    }
    /// Example 3 (eq. 29–31): Moore–Penrose.
    pub fn example3() -> Self {
        Self { phi: LoadDistribution::MoorePenrose, psi: NullBasis::Eq13, psi_post: None }
    }
    /// The general family (eq. 20) with constant β, Ψ of eq. (13).
    pub fn beta(beta: DMatrix<f64>) -> Self {
        Self { phi: LoadDistribution::Beta(beta), psi: NullBasis::Eq13, psi_post: None }
    }
    /// The consistent, non-squeezing split: virtual masses `share_i · m_c` and inertias
    /// `share_i · K_body` (so W scales with the object and is unit-independent).
    pub fn non_squeezing(shares: &[f64], object_inertia: &Matrix3<f64>, object_mass: f64) -> Self {
        Self {
            phi: LoadDistribution::Weighted {
                masses: shares.iter().map(|s| s * object_mass).collect(),
                inertias: shares.iter().map(|s| object_inertia * *s).collect(),
            },
            psi: NullBasis::Eq13,
            psi_post: None,
        }
    }

    /// Checks the spec against `k` arms.
    pub fn validate(&self, k: usize) -> Result<(), ModelError> {
        if k < 2 {
            return Err(ModelError::new("distribution", format!("needs at least 2 grasps, got {k}")));
        }
        let m = 6 * (k - 1);
        match &self.phi {
            LoadDistribution::Shares(c) => {
                if c.len() != k || !c.iter().all(|x| x.is_finite()) {
                    return Err(ModelError::new(
                        "distribution shares",
                        format!("need {k} finite shares, got {}", c.len()),
                    ));
                }
                let sum: f64 = c.iter().sum();
                if (sum - 1.0).abs() > 1e-9 {
                    return Err(ModelError::new(
                        "distribution shares",
                        format!("must sum to 1 (eq. 25), sum is {sum}"),
                    ));
                }
            }
            LoadDistribution::MoorePenrose => {}
            LoadDistribution::Weighted { masses, inertias } => {
                if masses.len() != k || inertias.len() != k {
                    return Err(ModelError::new(
                        "distribution weights",
                        format!("need {k} virtual masses and inertias"),
                    ));
                }
                if !masses.iter().all(|m| m.is_finite() && *m > 0.0) {
                    return Err(ModelError::new("distribution weights", "virtual masses must be finite and > 0"));
                }
                for (i, j) in inertias.iter().enumerate() {
                    let sym = (j - j.transpose()).amax() <= 1e-12 * j.amax().max(1e-300);
                    if !sym || j.cholesky().is_none() {
                        return Err(ModelError::new(
                            format!("distribution virtual inertia {i}"),
                            "must be symmetric positive definite",
                        ));
                    }
                }
            }
            LoadDistribution::Beta(b) => {
                if b.nrows() != m || b.ncols() != 6 || !b.iter().all(|x| x.is_finite()) {
                    return Err(ModelError::new(
                        "distribution β",
                        format!("must be a finite {m}×6 matrix, got {}×{}", b.nrows(), b.ncols()),
                    ));
                }
            }
        }
        if let Some(q) = &self.psi_post {
            if q.nrows() != m || q.ncols() != m || !q.iter().all(|x| x.is_finite()) {
                return Err(ModelError::new("Ψ post-multiplier", format!("must be a finite {m}×{m} matrix")));
            }
            let svd = q.clone().svd(false, false);
            let (hi, lo) = (svd.singular_values.max(), svd.singular_values.min());
            if !(lo > 1e-12 * hi) {
                return Err(ModelError::new("Ψ post-multiplier", "is singular"));
            }
        }
        Ok(())
    }
}

/// Every matrix of the load distribution at one state, preallocated for k arms.
#[derive(Debug, Clone)]
pub struct DistributionData {
    /// `L` (6×6k, eq. 7).
    pub l: DMatrix<f64>,
    /// `L̇` (6×6k).
    pub l_dot: DMatrix<f64>,
    /// `Φ` (6k×6).
    pub phi: DMatrix<f64>,
    /// `Φ̇` (6k×6).
    pub phi_dot: DMatrix<f64>,
    /// `Ψ` (6k×6(k−1)).
    pub psi: DMatrix<f64>,
    /// `Ψ̇` (6k×6(k−1)).
    pub psi_dot: DMatrix<f64>,
    /// Object twist `ν_c = ΦᵀJq̇` (eq. 36), `[v_c; ω_c]`, world axes.
    pub object_twist: Vector6<f64>,
    /// Scratch: Ψ before the post-multiplier.
    raw: DMatrix<f64>,
    /// Scratch: the weights of the weighted family, world axes, one per grasp.
    w_mass: Vec<f64>,
    w_inertia: Vec<Matrix3<f64>>,
    w_inertia_dot: Vec<Matrix3<f64>>,
}

impl DistributionData {
    /// Buffers for `k` arms.
    pub fn new(k: usize) -> Self {
        let (n, m) = (6 * k, 6 * (k - 1));
        Self {
            l: DMatrix::zeros(6, n),
            l_dot: DMatrix::zeros(6, n),
            phi: DMatrix::zeros(n, 6),
            phi_dot: DMatrix::zeros(n, 6),
            psi: DMatrix::zeros(n, m),
            psi_dot: DMatrix::zeros(n, m),
            object_twist: Vector6::zeros(),
            raw: DMatrix::zeros(n, m),
            w_mass: vec![0.0; k],
            w_inertia: vec![Matrix3::zeros(); k],
            w_inertia_dot: vec![Matrix3::zeros(); k],
        }
    }

    /// Block `i` (6×6) of `Φ`.
    pub fn phi_block(&self, i: usize) -> Matrix6<f64> {
        get_block6(&self.phi, 6 * i, 0)
    }
}

/// Writes the 6×6 `m` into `dst` at `(r0, c0)`.
#[inline]
fn put6(dst: &mut DMatrix<f64>, r0: usize, c0: usize, m: &Matrix6<f64>) {
    put_block(dst, r0, c0, m.as_slice(), 6);
}

/// Fills `L, L̇, Φ, Ψ, Ψ̇`, the object twist, then `Φ̇`, for the grasps `g` and object orientation
/// `r_o`. Allocates nothing.
///
/// Every product with `L_i = [[I, 0], [E_i, I]]`, `L_i⁻¹` or `L̇_i` is written out in 3×3 blocks
/// (eq. 8): `E_i = −[ʷr_i]×`, `L_i⁻¹ = [[I, 0], [[ʷr_i]×, I]]`, `L̇_i = [[0, 0], [−[ʷṙ_i]×, 0]]`.
pub fn evaluate(spec: &DistributionSpec, g: &[GraspLever], r_o: &Matrix3<f64>, d: &mut DistributionData) {
    for (i, gi) in g.iter().enumerate() {
        put6(&mut d.l_dot, 0, 6 * i, &gi.l_dot());
    }
    fill_psi_and_rate(spec, g, d);
    fill_phi(spec, g, r_o, d);
}

/// The part of [`evaluate`] that the control law needs when Ψ is eq. (13)'s (whose products
/// it writes in closed form): `L`, `Φ`, `Φ̇` and the object twist; `Ψ`, `Ψ̇` only when `Φ` is
/// built from them (β), `L̇` not. The other fields of `d` keep their values.
pub(crate) fn evaluate_phi(spec: &DistributionSpec, g: &[GraspLever], r_o: &Matrix3<f64>, d: &mut DistributionData) {
    if matches!(spec.phi, LoadDistribution::Beta(_)) {
        fill_psi_and_rate(spec, g, d);
    }
    fill_phi(spec, g, r_o, d);
}

/// `Ψ` and `Ψ̇` (with the post-multiplier) into `d`.
fn fill_psi_and_rate(spec: &DistributionSpec, g: &[GraspLever], d: &mut DistributionData) {
    match &spec.psi_post {
        None => {
            fill_psi(spec.psi, g, &mut d.psi, false);
            fill_psi(spec.psi, g, &mut d.psi_dot, true);
        }
        Some(q) => {
            fill_psi(spec.psi, g, &mut d.raw, false);
            gemm_small(&mut d.psi, 1.0, &d.raw, q, 0.0);
            fill_psi(spec.psi, g, &mut d.raw, true);
            gemm_small(&mut d.psi_dot, 1.0, &d.raw, q, 0.0);
        }
    }
}

/// `L`, then `Φ` (it does not need velocities), the object twist `ν_c`, then `Φ̇`, into `d`
/// (for β, after `Ψ` and `Ψ̇`).
fn fill_phi(spec: &DistributionSpec, g: &[GraspLever], r_o: &Matrix3<f64>, d: &mut DistributionData) {
    fill_l(g, d);
    match &spec.phi {
        LoadDistribution::Shares(c) => {
            // Φ_i = c_i L_i⁻¹, Φ̇_i = c_i d(L_i⁻¹)/dt = c_i [[0, 0], [[ʷṙ_i]×, 0]].
            for (i, gi) in g.iter().enumerate() {
                let ci = c[i];
                put6(&mut d.phi, 6 * i, 0, &(gi.l_inv() * ci));
                put6(&mut d.phi_dot, 6 * i, 0, &(gi.l_inv_dot() * ci));
            }
            object_twist(g, d);
        }
        LoadDistribution::MoorePenrose => {
            d.w_mass.fill(1.0);
            d.w_inertia.fill(Matrix3::identity());
            weighted(g, d, false);
        }
        LoadDistribution::Weighted { masses, inertias } => {
            for (i, (m, j)) in masses.iter().zip(inertias).enumerate() {
                d.w_mass[i] = *m;
                d.w_inertia[i] = r_o * j * r_o.transpose();
            }
            weighted(g, d, true);
        }
        LoadDistribution::Beta(beta) => {
            d.w_mass.fill(1.0);
            d.w_inertia.fill(Matrix3::identity());
            weighted(g, d, false);
            // Φ = L⁺ − Ψβ, Φ̇ = L̇⁺ − Ψ̇β.
            gemm_small(&mut d.phi, -1.0, &d.psi, beta, 1.0);
            gemm_small(&mut d.phi_dot, -1.0, &d.psi_dot, beta, 1.0);
            object_twist(g, d);
        }
    }
}

/// `L = [L_1 … L_k]` (6×6k, eq. 8) alone, into `d.l`.
pub(crate) fn fill_l(g: &[GraspLever], d: &mut DistributionData) {
    for (i, gi) in g.iter().enumerate() {
        put6(&mut d.l, 0, 6 * i, &gi.l());
    }
}

fn object_twist(g: &[GraspLever], d: &mut DistributionData) {
    let mut nu = Vector6::zeros();
    for (i, gi) in g.iter().enumerate() {
        nu += get_block6(&d.phi, 6 * i, 0).tr_mul(&gi.twist);
    }
    d.object_twist = nu;
}

/// `Φ_W = W Lᵀ P⁻¹`, `P = L W Lᵀ`; `Φ̇_W = (ẆLᵀ + WL̇ᵀ)P⁻¹ − Φ_W Ṗ P⁻¹`,
/// `Ṗ = L̇WLᵀ + LẆLᵀ + LWL̇ᵀ`; `Ẇ_i = blockdiag(0, [ω_c]×J_i − J_i[ω_c]×)` when the inertias
/// turn with the object (`rotating`). The weights `W_i = blockdiag(m_i I₃, J_i)` are in
/// `d.w_mass`, `d.w_inertia`.
///
/// In blocks, with `r_i = ʷr_i`, `u_i = ʷṙ_i`, `M = Σ m_i`, `s = Σ m_i r_i`:
/// `P = [[M I, [s]×], [−[s]×, Σ J_i − m_i [r_i]×²]]`, inverted through its Schur complement
/// `K = P₂₂ + [s]×²/M` (the weighted inertia about the weighted centroid);
/// `W_i L_iᵀ X = [m_i (X_t + [r_i]× X_b); J_i X_b]` for `X = [X_t; X_b]`;
/// `(Ẇ_i L_iᵀ + W_i L̇_iᵀ) X = [m_i [u_i]× X_b; J̇_i X_b]`;
/// `Ṗ = [[0, [ṡ]×], [−[ṡ]×, Σ J̇_i − m_i([u_i]×[r_i]× + [r_i]×[u_i]×)]]`, `ṡ = Σ m_i u_i`.
fn weighted(g: &[GraspLever], d: &mut DistributionData, rotating: bool) {
    let (mut mass, mut s, mut p22) = (0.0, Vector3::zeros(), Matrix3::zeros());
    for (i, gi) in g.iter().enumerate() {
        let (m, r) = (d.w_mass[i], &gi.r_world);
        let sr = skew(r);
        mass += m;
        s += r * m;
        p22 += d.w_inertia[i] - sr * sr * m;
    }
    // P⁻¹ = [[I/M − [s]× K⁻¹ [s]× / M², −[s]× K⁻¹ / M], [K⁻¹ [s]× / M, K⁻¹]].
    let ss = skew(&s);
    let k_inv = if mass > 0.0 { (p22 + ss * ss / mass).cholesky().map(|c| c.inverse()) } else { None };
    let (x_t, x_b) = match k_inv {
        Some(k_inv) => {
            let t = ss * k_inv;
            let x11 = Matrix3::identity() / mass - (t * ss) / (mass * mass);
            (hstack(&x11, &(-t / mass)), hstack(&(k_inv * ss / mass), &k_inv))
        }
        None => (Matrix3x6::zeros(), Matrix3x6::zeros()),
    };
    for (i, gi) in g.iter().enumerate() {
        let m = d.w_mass[i];
        let top = (x_t + skew(&gi.r_world) * x_b) * m;
        let bottom = d.w_inertia[i] * x_b;
        put6(&mut d.phi, 6 * i, 0, &vstack(&top, &bottom));
    }
    object_twist(g, d);
    let omega_c = Vector3::new(d.object_twist[3], d.object_twist[4], d.object_twist[5]);
    let so = skew(&omega_c);
    let (mut s_dot, mut p22_dot) = (Vector3::zeros(), Matrix3::zeros());
    for (i, gi) in g.iter().enumerate() {
        let m = d.w_mass[i];
        let j = &d.w_inertia[i];
        d.w_inertia_dot[i] = if rotating { so * j - j * so } else { Matrix3::zeros() };
        let (sr, su) = (skew(&gi.r_world), skew(&gi.r_dot()));
        s_dot += gi.r_dot() * m;
        p22_dot += d.w_inertia_dot[i] - (su * sr + sr * su) * m;
    }
    // Q = Ṗ P⁻¹ with Ṗ = [[0, [ṡ]×], [−[ṡ]×, Ṗ₂₂]].
    let sd = skew(&s_dot);
    let q = vstack(&(sd * x_b), &(p22_dot * x_b - sd * x_t));
    for (i, gi) in g.iter().enumerate() {
        let m = d.w_mass[i];
        let phi_i = get_block6(&d.phi, 6 * i, 0);
        let top = skew(&gi.r_dot()) * x_b * m;
        let bottom = d.w_inertia_dot[i] * x_b;
        put6(&mut d.phi_dot, 6 * i, 0, &(vstack(&top, &bottom) - phi_i * q));
    }
}

/// `[a b]` (3×6) from two 3×3 blocks.
#[inline(always)]
fn hstack(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3x6<f64> {
    Matrix3x6::from_fn(|r, c| if c < 3 { a[(r, c)] } else { b[(r, c - 3)] })
}

/// `[a; b]` (6×6) from two 3×6 blocks.
#[inline(always)]
fn vstack(a: &Matrix3x6<f64>, b: &Matrix3x6<f64>) -> Matrix6<f64> {
    Matrix6::from_fn(|r, c| if r < 3 { a[(r, c)] } else { b[(r - 3, c)] })
}

/// Ψ (or Ψ̇ with `derivative`) before the post-multiplier, into `out` (6k×6(k−1)), block by
/// block in closed form: eq. (13) `[−L_1⁻¹; …; L_j⁻¹; …]`, rate `[−d(L_1⁻¹); …; d(L_j⁻¹); …]`
/// with `d(L_i⁻¹)/dt = [[0, 0], [[ʷṙ_i]×, 0]]`; eq. (21) `[−L_1⁻¹L_j; …; I; …]` with
/// `L_1⁻¹L_j = [[I, 0], [[r_1 − r_j]×, I]]`, rate `[[0, 0], [[u_1 − u_j]×, 0]]`, negated.
fn fill_psi(basis: NullBasis, g: &[GraspLever], out: &mut DMatrix<f64>, derivative: bool) {
    out.as_mut_slice().fill(0.0);
    let (g1, r1, u1) = (&g[0], g[0].r_world, g[0].r_dot());
    for (j, gj) in g.iter().enumerate().skip(1) {
        let col = 6 * (j - 1);
        let (top, own) = match (basis, derivative) {
            (NullBasis::Eq13, false) => (-g1.l_inv(), gj.l_inv()),
            (NullBasis::Eq13, true) => (-g1.l_inv_dot(), gj.l_inv_dot()),
            (NullBasis::Eq21, false) => (lower_block(-1.0, &-skew(&(r1 - gj.r_world)), -1.0), Matrix6::identity()),
            (NullBasis::Eq21, true) => (lower_block(0.0, &-skew(&(u1 - gj.r_dot())), 0.0), Matrix6::zeros()),
        };
        put6(out, 0, col, &top);
        put6(out, 6 * j, col, &own);
    }
}

/// `M = Ψ⁺(I − ΦL)` (6(k−1)×6k) from `Φ`, `Ψ`, `L` in `d`. Allocates (analysis only).
pub fn m_matrix(d: &DistributionData) -> DMatrix<f64> {
    let n = d.phi.nrows();
    let mut ptp = d.psi.transpose() * &d.psi;
    let mut rhs = d.psi.transpose() * (DMatrix::identity(n, n) - &d.phi * &d.l);
    if cholesky_in_place(&mut ptp).is_ok() {
        cholesky_solve_columns(&ptp, &mut rhs);
    }
    rhs
}

/// Load shares `s` (Σ s = 1) that put the virtual centroid `Σ s_i p_i` of the grasp points
/// `points` (object frame, CoM at the origin) as close to the CoM as possible, nearest to equal
/// shares when several do (least squares with a tiny ridge). With them the weighted
/// distribution satisfies `Σ m_i r_i = 0` whenever the geometry allows, and the weight splits by
/// the lever rule. Returns the shares and the distance left between centroid and CoM (m); fails
/// when a share would be negative (the CoM is outside the grasp points' hull).
pub fn centroid_shares(points: &[Vector3<f64>]) -> Result<(Vec<f64>, f64), ModelError> {
    let k = points.len();
    let scale = points.iter().map(|p| p.norm_squared()).fold(1e-12, f64::max);
    let mu = 1e-10 * scale;
    let mut kkt = DMatrix::zeros(k + 1, k + 1);
    for i in 0..k {
        for j in 0..k {
            kkt[(i, j)] = 2.0 * points[i].dot(&points[j]) + if i == j { 2.0 * mu } else { 0.0 };
        }
        kkt[(i, k)] = 1.0;
        kkt[(k, i)] = 1.0;
    }
    let mut rhs = DVector::zeros(k + 1);
    rhs[k] = 1.0;
    let sol = kkt.lu().solve(&rhs).ok_or_else(|| ModelError::new("load shares", "grasp points are degenerate"))?;
    let shares: Vec<f64> = (0..k).map(|i| sol[i]).collect();
    if shares.iter().any(|s| *s < -1e-9) {
        return Err(ModelError::new(
            "load shares",
            format!(
                "the CoM lies outside the hull of the grasp points (least-squares shares {shares:?}); give shares explicitly"
            ),
        ));
    }
    let centroid = points.iter().zip(&shares).fold(Vector3::zeros(), |acc, (p, s)| acc + p * *s);
    Ok((shares, centroid.norm()))
}

/// `M = Ψ⁺(I − ΦL)` (eq. 9–12) into `m` (6(k−1)×6k) through a left inverse of a Ψ without a
/// post-multiplier, for any `Φ`: column block j of Ψ has one entry outside block row 1,
/// `K_{j+1}⁻¹` in block row j+1 (`L_{j+1}⁻¹` for eq. 13, `I` for eq. 21), so
/// `ε_j = K_{j+1}(Ψε)_{j+1}` inverts Ψ from the left; `(I − ΦL)f` lies in range(Ψ), where every left inverse agrees with
/// Ψ⁺, hence in 6×6 blocks
///
/// `M_{j,i} = K_{j+1}(δ_{i,j+1} I − Φ_{j+1} L_i)`,
///
/// `M` itself, from the levers' products `L_a x` and `L_iᵀ x` (a tenth of the flops of the Gram
/// route, [`m_matrix_into`], which a post-multiplied Ψ needs). `d` holds `Φ` of the state, `g`
/// its grasp levers.
pub fn m_matrix_left_inverse_into(basis: NullBasis, g: &[GraspLever], d: &DistributionData, m: &mut DMatrix<f64>) {
    let rows6k = d.phi.nrows();
    let phi = d.phi.as_slice();
    for (j, ga) in g.iter().enumerate().skip(1) {
        // The rows of K_a Φ_a (a = j + 1 counted from 1), a column of Φ_a at a time.
        let mut k_phi = [[0.0; 6]; 6];
        for c in 0..6 {
            let col = &phi[c * rows6k + 6 * j..c * rows6k + 6 * j + 6];
            let kc = match basis {
                NullBasis::Eq13 => ga.l_times(col),
                NullBasis::Eq21 => [col[0], col[1], col[2], col[3], col[4], col[5]],
            };
            for (row, v) in k_phi.iter_mut().zip(kc) {
                row[c] = v;
            }
        }
        let k = match basis {
            NullBasis::Eq13 => ga.l(),
            NullBasis::Eq21 => Matrix6::identity(),
        };
        // Row r of −(K_aΦ_a) L_i is −L_iᵀ (row r of K_aΦ_a).
        for (i, gi) in g.iter().enumerate() {
            for (r, kr) in k_phi.iter().enumerate() {
                let row = gi.l_t_times(kr);
                for (c, v) in row.into_iter().enumerate() {
                    let diagonal = if i == j { k[(r, c)] } else { 0.0 };
                    m[(6 * (j - 1) + r, 6 * i + c)] = diagonal - v;
                }
            }
        }
    }
}

/// `M = Ψ⁺(I − ΦL)` into `m` (6(k−1)×6k) without allocating; `ptp` (6(k−1) square) and `psi_t_phi`
/// (6(k−1)×6) are scratch. Fails when `ΨᵀΨ` is singular (never for a valid Ψ).
///
/// `M = (ΨᵀΨ)⁻¹(Ψᵀ − (ΨᵀΦ)L)`: the Gram matrices from dot products of the (contiguous) columns,
/// the product with `L` skipping its zeros, one many-right-hand-side Cholesky solve.
pub fn m_matrix_into(
    d: &DistributionData,
    m: &mut DMatrix<f64>,
    ptp: &mut DMatrix<f64>,
    psi_t_phi: &mut DMatrix<f64>,
) -> Result<(), usize> {
    let (n, c) = (d.psi.nrows(), d.psi.ncols());
    let psi = d.psi.as_slice();
    let phi = d.phi.as_slice();
    fn col(s: &[f64], n: usize, k: usize) -> &[f64] {
        &s[k * n..k * n + n]
    }
    let g = ptp.as_mut_slice();
    for a in 0..c {
        for b in a..c {
            let v = dot(col(psi, n, a), col(psi, n, b));
            g[a * c + b] = v;
            g[b * c + a] = v;
        }
    }
    cholesky_in_place(ptp)?;
    let x = psi_t_phi.as_mut_slice();
    for k in 0..6 {
        for a in 0..c {
            x[k * c + a] = dot(col(psi, n, a), col(phi, n, k));
        }
    }
    // Ψᵀ − (ΨᵀΦ) L, column by column.
    let l = d.l.as_slice();
    let out = m.as_mut_slice();
    for (j, out_j) in out.chunks_exact_mut(c).enumerate() {
        for (r, v) in out_j.iter_mut().enumerate() {
            *v = psi[r * n + j];
        }
        for (t, &l_tj) in l[j * 6..j * 6 + 6].iter().enumerate() {
            let b = -l_tj;
            if b != 0.0 {
                for (v, x_rt) in out_j.iter_mut().zip(&x[t * c..t * c + c]) {
                    *v += x_rt * b;
                }
            }
        }
    }
    cholesky_solve_many(ptp.as_slice(), c, out, n, false);
    Ok(())
}
