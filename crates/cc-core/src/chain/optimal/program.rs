//! The conic program of the optimal load distribution, in clarabel's standard form
//! `min ½ zᵀPz + qᵀz  s.t.  Az + s = b, s ∈ K`, over `z = [ε; x]`: `ε` (6(k−1)) and the
//! contact forces `x` of the grasps with contacts (3 per contact, world axes).
//!
//! Its layout (which rows, which cones, the sparsity pattern) is decided once from the problem;
//! each solve refills the dense `A`, `b`, `P`, `q` kept here and copies the pattern's entries.
//!
//! | rows | cone | meaning |
//! |---|---|---|
//! | 6 per contact grasp | zero | `Ψ_i ε − Σ_j G_ij x_ij = −(ΦY)_i`: the grasp wrench of eq. 14 is the contacts' sum, `G_ij = [I; [R_i p_j]×]` |
//! | 2 per limited joint | nonneg | `±(JᵀΨ ε)_j ≤ τ_max,j ∓ τ_a,j` with `τ_a = blockdiag(D_i)q̈ + C + JᵀΦY` |
//! | 1 per normal bound | nonneg | `n·x_ij ≥ min`, `n·x_ij ≤ max` |
//! | 1 per ε bound | nonneg | `ε_l ≤ ub_l`, `ε_l ≥ lb_l` |
//! | 3 per contact | SOC | `‖[t₁·x; t₂·x]‖ ≤ μ n·x` (exact Coulomb cone) |
//! | 4 per rigid bound | SOC | `‖f_i‖ ≤ F_max`, `‖n_i‖ ≤ N_max` of `f_ci = (ΦY + Ψε)_i` |

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::chain::optimal::problem::{Contact, Cost, GraspModel, OptimalProblem};
use crate::math::linalg::norm;

/// Which kind of cone a block of rows belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ConeKind {
    Zero,
    Nonneg,
    Soc,
}

/// A constraint of the problem, as reported among the active ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    /// The contact forces of grasp `grasp` sum to its wrench (always active).
    ContactBalance {
        /// Grasp index.
        grasp: usize,
    },
    /// `τ_joint = +τ_max`.
    TorqueUpper {
        /// Joint index in `q`.
        joint: usize,
    },
    /// `τ_joint = −τ_max`.
    TorqueLower {
        /// Joint index in `q`.
        joint: usize,
    },
    /// A contact's normal force at its minimum.
    MinNormal {
        /// Grasp index.
        grasp: usize,
        /// Contact index in the grasp.
        contact: usize,
    },
    /// A contact's normal force at its maximum.
    MaxNormal {
        /// Grasp index.
        grasp: usize,
        /// Contact index in the grasp.
        contact: usize,
    },
    /// `ε_index` at its upper bound.
    EpsUpper {
        /// Entry of `ε`.
        index: usize,
    },
    /// `ε_index` at its lower bound.
    EpsLower {
        /// Entry of `ε`.
        index: usize,
    },
    /// A contact force on its friction cone's surface (about to slip), or at its apex (unloaded).
    Friction {
        /// Grasp index.
        grasp: usize,
        /// Contact index in the grasp.
        contact: usize,
    },
    /// A rigid grasp's force at its bound.
    MaxForce {
        /// Grasp index.
        grasp: usize,
    },
    /// A rigid grasp's moment at its bound.
    MaxMoment {
        /// Grasp index.
        grasp: usize,
    },
}

/// A block of consecutive rows: one constraint.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Block {
    pub kind: ConeKind,
    pub start: usize,
    pub len: usize,
    pub tag: Constraint,
}

/// Per-state numbers the program is filled from (all world axes).
pub(crate) struct StateTerms<'a> {
    /// `H = JᵀΨ` (N×c).
    pub h: &'a DMatrix<f64>,
    /// `τ_a = blockdiag(D_i) q̈ + C + JᵀΦY` (N).
    pub tau_a: &'a DVector<f64>,
    /// `Ψ` (6k×c).
    pub psi: &'a DMatrix<f64>,
    /// `ΦY` (6k).
    pub phi_y: &'a DVector<f64>,
    /// Tool rotations `R_i`.
    pub r_tool: &'a [Matrix3<f64>],
}

/// The program's layout and its dense and sparse buffers.
#[derive(Debug, Clone)]
pub(crate) struct Program {
    /// `6(k−1)`.
    pub c: usize,
    /// Number of variables `c + 3 Σ n_i`.
    pub n: usize,
    /// Number of rows.
    pub m: usize,
    pub blocks: Vec<Block>,
    /// First variable of each grasp's contact forces (`None` for rigid grasps).
    pub x_offset: Vec<Option<usize>>,
    /// The problem it was laid out for.
    pub problem: OptimalProblem,
    /// Torque limits per joint (`∞` where none).
    limits: Vec<f64>,
    /// Torque-cost weights per joint.
    weights: Vec<f64>,
    pub a: DMatrix<f64>,
    pub b: Vec<f64>,
    /// The `ε` block of `P` (c×c).
    pub p: DMatrix<f64>,
    pub q: Vec<f64>,
    /// Constant of the objective, so that `½zᵀPz + qᵀz + constant` is the cost.
    pub constant: f64,
    /// Sparsity pattern of `A` (CSC) and its values.
    pub a_csc: CscMatrix<f64>,
    /// Upper triangle of `P` (CSC) and its values.
    pub p_csc: CscMatrix<f64>,
    pub cones: Vec<SupportedConeT<f64>>,
    /// `s = b − Az` at the last [`Program::fill_slack`].
    pub slack: DVector<f64>,
    wh: DMatrix<f64>,
    wv: DVector<f64>,
    pq: DVector<f64>,
}

impl Program {
    /// Lays out the program of a validated `problem` for a chain of `dof` joints.
    pub fn new(problem: &OptimalProblem, limits: Vec<f64>, weights: Vec<f64>, c: usize, k: usize) -> Self {
        let dof = limits.len();
        let mut x_offset = Vec::with_capacity(k);
        let mut n = c;
        for g in &problem.grasps {
            match g {
                GraspModel::Contacts(cs) => {
                    x_offset.push(Some(n));
                    n += 3 * cs.len();
                }
                GraspModel::Rigid { .. } => x_offset.push(None),
            }
        }
        let mut blocks = Vec::new();
        let mut m = 0;
        let mut push = |kind, len, tag, blocks: &mut Vec<Block>| {
            blocks.push(Block { kind, start: m, len, tag });
            m += len;
        };
        for (i, g) in problem.grasps.iter().enumerate() {
            if matches!(g, GraspModel::Contacts(_)) {
                push(ConeKind::Zero, 6, Constraint::ContactBalance { grasp: i }, &mut blocks);
            }
        }
        for (j, l) in limits.iter().enumerate() {
            if l.is_finite() {
                push(ConeKind::Nonneg, 1, Constraint::TorqueUpper { joint: j }, &mut blocks);
                push(ConeKind::Nonneg, 1, Constraint::TorqueLower { joint: j }, &mut blocks);
            }
        }
        for (i, g) in problem.grasps.iter().enumerate() {
            if let GraspModel::Contacts(cs) = g {
                for (j, ct) in cs.iter().enumerate() {
                    if ct.min_normal > 0.0 {
                        push(ConeKind::Nonneg, 1, Constraint::MinNormal { grasp: i, contact: j }, &mut blocks);
                    }
                    if ct.max_normal.is_finite() {
                        push(ConeKind::Nonneg, 1, Constraint::MaxNormal { grasp: i, contact: j }, &mut blocks);
                    }
                }
            }
        }
        for l in 0..c {
            if problem.eps_upper.as_ref().is_some_and(|u| u[l].is_finite()) {
                push(ConeKind::Nonneg, 1, Constraint::EpsUpper { index: l }, &mut blocks);
            }
            if problem.eps_lower.as_ref().is_some_and(|u| u[l].is_finite()) {
                push(ConeKind::Nonneg, 1, Constraint::EpsLower { index: l }, &mut blocks);
            }
        }
        for (i, g) in problem.grasps.iter().enumerate() {
            match g {
                GraspModel::Contacts(cs) => {
                    for j in 0..cs.len() {
                        push(ConeKind::Soc, 3, Constraint::Friction { grasp: i, contact: j }, &mut blocks);
                    }
                }
                GraspModel::Rigid { max_force, max_moment } => {
                    if max_force.is_finite() {
                        push(ConeKind::Soc, 4, Constraint::MaxForce { grasp: i }, &mut blocks);
                    }
                    if max_moment.is_finite() {
                        push(ConeKind::Soc, 4, Constraint::MaxMoment { grasp: i }, &mut blocks);
                    }
                }
            }
        }
        let mut program = Self {
            c,
            n,
            m,
            cones: cones_of(&blocks),
            a_csc: CscMatrix::zeros((0, 0)),
            p_csc: upper_dense(n, c),
            blocks,
            x_offset,
            problem: problem.clone(),
            limits,
            weights,
            a: DMatrix::zeros(m, n),
            b: vec![0.0; m],
            slack: DVector::zeros(m),
            p: DMatrix::zeros(c, c),
            q: vec![0.0; n],
            constant: 0.0,
            wh: DMatrix::zeros(if matches!(problem.cost, Cost::Wrench { .. }) { 6 * k } else { dof }, c),
            wv: DVector::zeros(dof.max(6 * k)),
            pq: DVector::zeros(c),
        };
        program.a_csc = program.pattern();
        program
    }

    /// The structural pattern of `A` from the blocks' column footprints.
    fn pattern(&self) -> CscMatrix<f64> {
        let mut entries: Vec<(usize, usize)> = Vec::new();
        for blk in &self.blocks {
            let cols: Vec<usize> = match blk.tag {
                Constraint::ContactBalance { grasp } => {
                    let x0 = self.x_offset[grasp].unwrap_or(self.c);
                    (0..self.c).chain(x0..x0 + 3 * self.contacts(grasp).len()).collect()
                }
                Constraint::TorqueUpper { .. }
                | Constraint::TorqueLower { .. }
                | Constraint::MaxForce { .. }
                | Constraint::MaxMoment { .. } => (0..self.c).collect(),
                Constraint::MinNormal { grasp, contact }
                | Constraint::MaxNormal { grasp, contact }
                | Constraint::Friction { grasp, contact } => {
                    let x0 = self.x_offset[grasp].unwrap_or(0) + 3 * contact;
                    (x0..x0 + 3).collect()
                }
                Constraint::EpsUpper { index } | Constraint::EpsLower { index } => vec![index],
            };
            for r in blk.start..blk.start + blk.len {
                entries.extend(cols.iter().map(|&col| (col, r)));
            }
        }
        entries.sort_unstable();
        let mut colptr = vec![0usize; self.n + 1];
        for &(col, _) in &entries {
            colptr[col + 1] += 1;
        }
        for j in 0..self.n {
            colptr[j + 1] += colptr[j];
        }
        let rowval = entries.iter().map(|&(_, r)| r).collect::<Vec<_>>();
        let nz = rowval.len();
        CscMatrix::new(self.m, self.n, colptr, rowval, vec![0.0; nz])
    }

    /// The contacts of grasp `i` (empty for a rigid grasp).
    pub fn contacts(&self, i: usize) -> &[Contact] {
        match &self.problem.grasps[i] {
            GraspModel::Contacts(cs) => cs,
            GraspModel::Rigid { .. } => &[],
        }
    }

    /// Refills `A`, `b`, `P`, `q` and the constant at a state (the sparse copies for clarabel:
    /// [`Program::fill_sparse`], when it runs).
    pub fn fill(&mut self, s: &StateTerms<'_>) {
        let c = self.c;
        self.a.as_mut_slice().fill(0.0);
        for bi in 0..self.blocks.len() {
            let blk = self.blocks[bi];
            let r = blk.start;
            match blk.tag {
                Constraint::ContactBalance { grasp } => {
                    let x0 = self.x_offset[grasp].unwrap_or(c);
                    for a in 0..6 {
                        for l in 0..c {
                            self.a[(r + a, l)] = s.psi[(6 * grasp + a, l)];
                        }
                        self.b[r + a] = -s.phi_y[6 * grasp + a];
                    }
                    let rot = s.r_tool[grasp];
                    let ncontacts = self.contacts(grasp).len();
                    for j in 0..ncontacts {
                        let pw = rot * self.contacts(grasp)[j].point;
                        let col = x0 + 3 * j;
                        for a in 0..3 {
                            self.a[(r + a, col + a)] = -1.0;
                        }
                        // −[p]× in rows 3..6: (p × f)_a = Σ_b [p]×_{ab} f_b.
                        let px = skew(&pw);
                        for a in 0..3 {
                            for bb in 0..3 {
                                self.a[(r + 3 + a, col + bb)] = -px[(a, bb)];
                            }
                        }
                    }
                }
                Constraint::TorqueUpper { joint } | Constraint::TorqueLower { joint } => {
                    let sign = if matches!(blk.tag, Constraint::TorqueUpper { .. }) { 1.0 } else { -1.0 };
                    for l in 0..c {
                        self.a[(r, l)] = sign * s.h[(joint, l)];
                    }
                    self.b[r] = self.limits[joint] - sign * s.tau_a[joint];
                }
                Constraint::MinNormal { grasp, contact } | Constraint::MaxNormal { grasp, contact } => {
                    let ct = &self.contacts(grasp)[contact];
                    let nw = s.r_tool[grasp] * ct.normal;
                    let (sign, bound) = match blk.tag {
                        Constraint::MinNormal { .. } => (-1.0, -ct.min_normal),
                        _ => (1.0, ct.max_normal),
                    };
                    let col = self.x_offset[grasp].unwrap_or(0) + 3 * contact;
                    for a in 0..3 {
                        self.a[(r, col + a)] = sign * nw[a];
                    }
                    self.b[r] = bound;
                }
                Constraint::EpsUpper { index } => {
                    self.a[(r, index)] = 1.0;
                    self.b[r] = self.problem.eps_upper.as_ref().map_or(f64::INFINITY, |u| u[index]);
                }
                Constraint::EpsLower { index } => {
                    self.a[(r, index)] = -1.0;
                    self.b[r] = -self.problem.eps_lower.as_ref().map_or(f64::NEG_INFINITY, |u| u[index]);
                }
                Constraint::Friction { grasp, contact } => {
                    let ct = &self.contacts(grasp)[contact];
                    let (mu, nw) = (ct.mu, s.r_tool[grasp] * ct.normal);
                    let (t1, t2) = tangents(&nw);
                    let col = self.x_offset[grasp].unwrap_or(0) + 3 * contact;
                    for a in 0..3 {
                        self.a[(r, col + a)] = -mu * nw[a];
                        self.a[(r + 1, col + a)] = -t1[a];
                        self.a[(r + 2, col + a)] = -t2[a];
                    }
                    self.b[r..r + 3].fill(0.0);
                }
                Constraint::MaxForce { grasp } | Constraint::MaxMoment { grasp } => {
                    let (off, bound) = match (&self.problem.grasps[grasp], blk.tag) {
                        (GraspModel::Rigid { max_force, .. }, Constraint::MaxForce { .. }) => (0, *max_force),
                        (GraspModel::Rigid { max_moment, .. }, _) => (3, *max_moment),
                        _ => (0, f64::INFINITY),
                    };
                    self.b[r] = bound;
                    for a in 0..3 {
                        let row = 6 * grasp + off + a;
                        for l in 0..c {
                            self.a[(r + 1 + a, l)] = -s.psi[(row, l)];
                        }
                        self.b[r + 1 + a] = s.phi_y[row];
                    }
                }
            }
        }
        self.fill_cost(s);
    }

    /// Copies the pattern's entries of the filled `A` and `P` into their sparse (CSC) forms,
    /// which only clarabel reads (the dense solver reads the dense ones).
    pub fn fill_sparse(&mut self) {
        for j in 0..self.n {
            for p in self.a_csc.colptr[j]..self.a_csc.colptr[j + 1] {
                self.a_csc.nzval[p] = self.a[(self.a_csc.rowval[p], j)];
            }
        }
        let mut p = 0;
        for j in 0..self.c {
            for i in 0..=j {
                self.p_csc.nzval[p] = self.p[(i, j)];
                p += 1;
            }
        }
    }

    /// `P`, `q` and the constant of the cost (see [`Cost`]).
    fn fill_cost(&mut self, s: &StateTerms<'_>) {
        let c = self.c;
        self.q.fill(0.0);
        match &self.problem.cost {
            Cost::Torque { .. } => {
                // P = HᵀWH, q = HᵀWτ_a, constant ½τ_aᵀWτ_a.
                let dof = self.weights.len();
                self.constant = 0.0;
                for j in 0..dof {
                    let w = self.weights[j];
                    for l in 0..c {
                        self.wh[(j, l)] = w * s.h[(j, l)];
                    }
                    self.wv[j] = w * s.tau_a[j];
                    self.constant += 0.5 * w * s.tau_a[j] * s.tau_a[j];
                }
                s.h.tr_mul_to(&self.wh, &mut self.p);
                let wv = self.wv.rows(0, dof);
                s.h.tr_mul_to(&wv, &mut self.pq);
            }
            Cost::Wrench { length } => {
                // W_f = blockdiag(I₃, I₃/ℓ²) per grasp; P = ΨᵀW_fΨ, q = ΨᵀW_fΦY.
                let rows = s.psi.nrows();
                let inv_l2 = 1.0 / (length * length);
                self.constant = 0.0;
                for row in 0..rows {
                    let w = if row % 6 < 3 { 1.0 } else { inv_l2 };
                    for l in 0..c {
                        self.wh[(row, l)] = w * s.psi[(row, l)];
                    }
                    self.wv[row] = w * s.phi_y[row];
                    self.constant += 0.5 * w * s.phi_y[row] * s.phi_y[row];
                }
                s.psi.tr_mul_to(&self.wh, &mut self.p);
                let wv = self.wv.rows(0, rows);
                s.psi.tr_mul_to(&wv, &mut self.pq);
            }
            Cost::Internal { eps_ref } => {
                self.p.fill_with_identity();
                for (p, e) in self.pq.iter_mut().zip(eps_ref) {
                    *p = -e;
                }
                self.constant = 0.5 * eps_ref.iter().map(|e| e * e).sum::<f64>();
            }
        }
        self.q[..c].copy_from_slice(self.pq.as_slice());
    }

    /// The cost `½zᵀPz + qᵀz + constant` at `z`.
    pub fn cost_at(&self, z: &[f64]) -> f64 {
        let c = self.c;
        let mut v = self.constant;
        for i in 0..c {
            v += self.q[i] * z[i];
            for j in 0..c {
                v += 0.5 * z[i] * self.p[(i, j)] * z[j];
            }
        }
        v
    }

    /// `s = b − Az` at `z`, into [`Program::slack`] (one pass over the dense `A`).
    pub fn fill_slack(&mut self, z: &[f64]) {
        let zv = nalgebra::DVectorView::from_slice(z, self.n);
        self.slack.as_mut_slice().copy_from_slice(&self.b);
        self.slack.gemv(-1.0, &self.a, &zv, 1.0);
    }

    /// The margin of block `blk` at the `z` of the last [`Program::fill_slack`]: `s = b − Az`
    /// for a nonneg row, `s₀ − ‖s₁..‖` for a cone, `−‖s‖` for a zero block (0 when satisfied,
    /// negative when violated).
    pub fn margin(&self, blk: &Block) -> f64 {
        let s = &self.slack.as_slice()[blk.start..blk.start + blk.len];
        match blk.kind {
            ConeKind::Nonneg => s[0],
            ConeKind::Zero => -norm(s),
            ConeKind::Soc => s[0] - norm(&s[1..]),
        }
    }
}

/// The cones of `blocks` in order, consecutive zero and nonneg rows merged.
pub(crate) fn cones_of(blocks: &[Block]) -> Vec<SupportedConeT<f64>> {
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    for blk in blocks {
        match (blk.kind, cones.last_mut()) {
            (ConeKind::Zero, Some(SupportedConeT::ZeroConeT(n))) => *n += blk.len,
            (ConeKind::Nonneg, Some(SupportedConeT::NonnegativeConeT(n))) => *n += blk.len,
            (ConeKind::Zero, _) => cones.push(SupportedConeT::ZeroConeT(blk.len)),
            (ConeKind::Nonneg, _) => cones.push(SupportedConeT::NonnegativeConeT(blk.len)),
            (ConeKind::Soc, _) => cones.push(SupportedConeT::SecondOrderConeT(blk.len)),
        }
    }
    cones
}

/// An `n×n` CSC upper triangle, dense in its leading `c×c` block, empty elsewhere.
fn upper_dense(n: usize, c: usize) -> CscMatrix<f64> {
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::with_capacity(c * (c + 1) / 2);
    for j in 0..n {
        if j < c {
            rowval.extend(0..=j);
        }
        colptr[j + 1] = rowval.len();
    }
    let nz = rowval.len();
    CscMatrix::new(n, n, colptr, rowval, vec![0.0; nz])
}

/// `[p]×`.
fn skew(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -p.z, p.y, p.z, 0.0, -p.x, -p.y, p.x, 0.0)
}

/// An orthonormal pair `t₁, t₂` with `(t₁, t₂, n)` right-handed, for a unit `n`.
pub(crate) fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let e = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        Vector3::x()
    } else if n.y.abs() <= n.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let t1 = n.cross(&e).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}
