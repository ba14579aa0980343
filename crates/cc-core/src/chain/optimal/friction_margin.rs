//! The friction margin of each point contact of a grasp under a given grasp wrench (issue 14,
//! item 4): could the contacts hold it without slipping?
//!
//! A rigid grasp's wrench `f_ci = [f; n]` (eq. 3, on the object at tool point i, world axes)
//! does not say how the pad's contacts share it: the contact forces of a pad are statically
//! indeterminate. The margin is therefore that of the **most favourable split**, the same
//! question the optimal program asks of its contact forces (its contact balance
//! `f_ci = Σ_j [f_j; (R_i p_j) × f_j]`): in the tool frame of grasp i, with
//! `w̃ = [R_iᵀ f; R_iᵀ n]` (moment about the tool point) and the contact points `p_j`, unit push
//! directions `n_j` and friction coefficients `μ_j` of [`Contact`] (tool frame),
//!
//! ```text
//! t* = max_{x, t} t   s.t.  Σ_j [x_j; p_j × x_j] = w̃,
//!                           ‖x_j − (n_j·x_j) n_j‖ ≤ μ_j (n_j·x_j) − t   (every contact j),
//!                           n_j·x_j ≤ max_normal_j                      (where finite),
//! ```
//!
//! a small SOCP (3m + 1 variables; only `w̃` changes between calls, so its clarabel solver is
//! built once and refilled). The margin of contact j is `m_j = μ_j (n_j·x_j) − ‖x_j −
//! (n_j·x_j)n_j‖` (N) at the maximising split; the smallest of them is `t*`. `t* ≥ 0`: some
//! split of the wrench keeps every contact force in its Coulomb cone, so the pad can hold it;
//! `t* < 0`: none does, some contact would slip (or would have to pull). `min_normal` is the
//! controller's design margin and not part of this test; `max_normal` is (a gripper cannot
//! press harder).
//!
//! Where the contacts cannot make every wrench (two contacts: no moment about the line through
//! them) the part of `w̃` they cannot make is dropped first (`w̃ ← G̃G̃⁺w̃`, the least-squares
//! projection). A grasp whose contacts can press the object between themselves (opposed jaws
//! of one gripper) would hold any wrench with a large enough grip: it needs `max_normal` on its
//! contacts, and [`FrictionMargins::new`] says so. Should the solver stop without an answer, the
//! margins are those of the minimum-norm split `x = G̃⁺w̃`, a split like any other, so its smallest
//! margin is a lower bound of `t*`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

use crate::chain::optimal::error::OptimalError;
use crate::chain::optimal::problem::{Contact, validate_contact};

/// Relative size below which a singular value of `G̃` is treated as zero.
const RANK_TOLERANCE: f64 = 1e-9;

/// Iteration bound of the SVD of `G̃` (a 6 × 3m matrix converges in a few dozen).
const SVD_ITERATIONS: usize = 1000;

/// One grasp's contacts, its tool-frame contact map and its margin program.
#[derive(Debug, Clone)]
struct GraspSplit {
    contacts: Vec<Contact>,
    /// `G̃⁺` (3m × 6) and the projection `G̃G̃⁺` (6 × 6).
    g_pinv: DMatrix<f64>,
    projection: DMatrix<f64>,
    /// The margin program `min qᵀz, Az + s = b, s ∈ K` over `z = [x; t]`.
    a: CscMatrix<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// Index of its first contact among all the chain's contacts.
    first: usize,
}

/// The friction margins of a chain's declared contacts (module docs). Buffers are sized once;
/// an update makes the clarabel solve's allocation (one per grasp with contacts after its first
/// solve).
pub struct FrictionMargins {
    grasps: Vec<Option<GraspSplit>>,
    solvers: Vec<Option<DefaultSolver<f64>>>,
    settings: DefaultSettings<f64>,
    margins: Vec<f64>,
    forces: Vec<Vector3<f64>>,
    wrench: Vector6<f64>,
    projected: Vector6<f64>,
    split: DVector<f64>,
}

impl Clone for FrictionMargins {
    /// A copy without the solvers (it builds its own at its first update).
    fn clone(&self) -> Self {
        Self {
            grasps: self.grasps.clone(),
            solvers: self.grasps.iter().map(|_| None).collect(),
            settings: self.settings.clone(),
            margins: self.margins.clone(),
            forces: self.forces.clone(),
            wrench: self.wrench,
            projected: self.projected,
            split: self.split.clone(),
        }
    }
}

impl std::fmt::Debug for FrictionMargins {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrictionMargins").field("contacts", &self.margins.len()).finish()
    }
}

impl FrictionMargins {
    /// For `contacts`, one list per grasp (empty: a rigid grasp, no margins). Each contact is
    /// checked as the optimal problem checks it; the error names `grasp i contact j` and the
    /// entry, or the grasp whose contacts could squeeze the object between themselves without
    /// a `max_normal`.
    pub fn new(contacts: &[Vec<Contact>]) -> Result<Self, OptimalError> {
        let settings = DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            tol_gap_abs: 1e-9,
            tol_gap_rel: 1e-9,
            tol_feas: 1e-9,
            max_iter: 100,
            ..DefaultSettings::default()
        };
        let mut grasps = Vec::with_capacity(contacts.len());
        let mut total = 0;
        let mut largest = 0;
        for (i, cs) in contacts.iter().enumerate() {
            if cs.is_empty() {
                grasps.push(None);
                continue;
            }
            for (j, ct) in cs.iter().enumerate() {
                validate_contact(ct)
                    .map_err(|(what, reason)| OptimalError::problem(format!("grasp {i} contact {j} {what}"), reason))?;
            }
            let split = grasp_split(cs, total)
                .map_err(|reason| OptimalError::problem(format!("grasp {i} contacts"), reason))?;
            // Bounded? With w̃ = 0 a positive margin would scale without end.
            let mut probe = DefaultSolver::new(
                &zero_p(split.q.len()),
                &split.q,
                &split.a,
                &split.b,
                &split.cones,
                settings.clone(),
            )
            .map_err(|_| OptimalError::Solver { status: "setup failed" })?;
            probe.solve();
            if matches!(probe.solution.status, SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible) {
                return Err(OptimalError::problem(
                    format!("grasp {i} contacts"),
                    "can press the object between themselves (opposed normals), so any wrench could be held with a hard enough grip: give them a finite max_normal",
                ));
            }
            total += cs.len();
            largest = largest.max(cs.len());
            grasps.push(Some(split));
        }
        Ok(Self {
            solvers: grasps.iter().map(|_| None).collect(),
            grasps,
            settings,
            margins: vec![0.0; total],
            forces: vec![Vector3::zeros(); total],
            wrench: Vector6::zeros(),
            projected: Vector6::zeros(),
            split: DVector::zeros(3 * largest),
        })
    }

    /// Number of contacts over all grasps (the length of [`FrictionMargins::margins`]).
    pub fn len(&self) -> usize {
        self.margins.len()
    }

    /// True when no grasp declares contacts.
    pub fn is_empty(&self) -> bool {
        self.margins.is_empty()
    }

    /// The margins (module docs) of the grasp wrenches `wrenches` (6k, `[f; n]` per grasp on
    /// the object at its tool point, world axes); `tool_rotation(i)` is `R_i`, the world
    /// orientation of grasp i's tool frame. Returns the margins, N, in grasp then contact order.
    pub fn update(&mut self, wrenches: &[f64], tool_rotation: impl Fn(usize) -> Matrix3<f64>) -> &[f64] {
        for (i, g) in self.grasps.iter_mut().enumerate() {
            let Some(g) = g else { continue };
            let r = tool_rotation(i);
            let f = r.tr_mul(&Vector3::new(wrenches[6 * i], wrenches[6 * i + 1], wrenches[6 * i + 2]));
            let n = r.tr_mul(&Vector3::new(wrenches[6 * i + 3], wrenches[6 * i + 4], wrenches[6 * i + 5]));
            self.wrench.fixed_rows_mut::<3>(0).copy_from(&f);
            self.wrench.fixed_rows_mut::<3>(3).copy_from(&n);
            self.projected.gemv(1.0, &g.projection, &self.wrench, 0.0);
            let m = g.contacts.len();
            g.b[..6].copy_from_slice(self.projected.as_slice());
            let solved = solve(&mut self.solvers[i], g, &self.settings);
            let x = &mut self.split;
            match solved {
                Some(z) => x.rows_mut(0, 3 * m).copy_from_slice(&z[..3 * m]),
                None => x.rows_mut(0, 3 * m).gemv(1.0, &g.g_pinv, &self.wrench, 0.0),
            }
            for (j, ct) in g.contacts.iter().enumerate() {
                let xj = Vector3::new(x[3 * j], x[3 * j + 1], x[3 * j + 2]);
                let normal = ct.normal.dot(&xj);
                let tangential = (xj - ct.normal * normal).norm();
                self.margins[g.first + j] = ct.mu * normal - tangential;
                self.forces[g.first + j] = r * xj;
            }
        }
        &self.margins
    }

    /// The margins of the last update, N (grasp then contact order).
    pub fn margins(&self) -> &[f64] {
        &self.margins
    }

    /// The contact forces of the last update's split, world axes, on the object (grasp then
    /// contact order).
    pub fn forces(&self) -> &[Vector3<f64>] {
        &self.forces
    }

    /// The smallest margin of the last update (None without contacts).
    pub fn smallest(&self) -> Option<f64> {
        self.margins.iter().copied().reduce(f64::min)
    }
}

/// Runs grasp `g`'s margin program (building its solver at the first call); its solution `z`,
/// or None when the solver stopped without one.
fn solve<'s>(
    solver: &'s mut Option<DefaultSolver<f64>>,
    g: &GraspSplit,
    settings: &DefaultSettings<f64>,
) -> Option<&'s [f64]> {
    match solver {
        Some(s) => s.update_b(&g.b).ok()?,
        None => {
            let s = DefaultSolver::new(&zero_p(g.q.len()), &g.q, &g.a, &g.b, &g.cones, settings.clone()).ok()?;
            *solver = Some(s);
        }
    }
    let s = solver.as_mut()?;
    s.solve();
    let ok = matches!(s.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved);
    (ok && s.solution.x.iter().all(|v| v.is_finite())).then_some(s.solution.x.as_slice())
}

fn zero_p(n: usize) -> CscMatrix<f64> {
    CscMatrix::zeros((n, n))
}

/// `G̃`, its pseudo-inverse and projection, and the margin program of one grasp's contacts.
fn grasp_split(cs: &[Contact], first: usize) -> Result<GraspSplit, String> {
    let m = cs.len();
    let mut g = DMatrix::zeros(6, 3 * m);
    for (j, ct) in cs.iter().enumerate() {
        let px = ct.point.cross_matrix();
        for r in 0..3 {
            g[(r, 3 * j + r)] = 1.0;
            for s in 0..3 {
                g[(3 + r, 3 * j + s)] = px[(r, s)];
            }
        }
    }
    let svd = g
        .clone()
        .try_svd(true, true, f64::EPSILON, SVD_ITERATIONS)
        .ok_or_else(|| "the contact map's SVD did not converge (are the points far too large?)".to_string())?;
    let tol = RANK_TOLERANCE * svd.singular_values.max().max(f64::MIN_POSITIVE);
    let g_pinv = svd.pseudo_inverse(tol).map_err(|e| e.to_string())?;
    let projection = &g * &g_pinv;
    if !g_pinv.iter().chain(projection.iter()).all(|v| v.is_finite()) {
        return Err("the contact map is not finite (are the points far too large?)".to_string());
    }

    // z = [x (3m); t]; minimise −t.
    let nz = 3 * m + 1;
    let mut q = vec![0.0; nz];
    q[3 * m] = -1.0;
    let (mut ri, mut ci, mut vals, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0;
    // Zero cone: G̃x = w̃ (b filled per update).
    for r in 0..6 {
        for c in 0..3 * m {
            if g[(r, c)] != 0.0 {
                ri.push(row);
                ci.push(c);
                vals.push(g[(r, c)]);
            }
        }
        b.push(0.0);
        row += 1;
    }
    let mut cones = vec![SupportedConeT::ZeroConeT(6)];
    // Nonneg: n_j·x_j ≤ max_normal_j.
    let bounded: Vec<usize> = (0..m).filter(|&j| cs[j].max_normal.is_finite()).collect();
    for &j in &bounded {
        for s in 0..3 {
            ri.push(row);
            ci.push(3 * j + s);
            vals.push(cs[j].normal[s]);
        }
        b.push(cs[j].max_normal);
        row += 1;
    }
    if !bounded.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(bounded.len()));
    }
    // SOC per contact: s = (μ n·x − t, t₁·x, t₂·x) = b − Az with b = 0.
    for (j, ct) in cs.iter().enumerate() {
        let (t1, t2) = tangents(&ct.normal);
        for (k, dir) in [ct.normal * ct.mu, t1, t2].iter().enumerate() {
            for s in 0..3 {
                ri.push(row);
                ci.push(3 * j + s);
                vals.push(-dir[s]);
            }
            if k == 0 {
                ri.push(row);
                ci.push(3 * m);
                vals.push(1.0);
            }
            b.push(0.0);
            row += 1;
        }
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    let a = CscMatrix::new_from_triplets(row, nz, ri, ci, vals);
    Ok(GraspSplit { contacts: cs.to_vec(), g_pinv, projection, a, q, b, cones, first })
}

/// Two unit vectors completing `n` to an orthonormal basis.
fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let t1 = n.cross(&helper).normalize();
    (t1, n.cross(&t1))
}
