//! A dense primal–dual interior point for the small programs of the optimal distribution: the
//! same program as clarabel's (`min ½zᵀPz + qᵀz` s.t. `Ez = d`, `Gz + s = h`, `s ∈ K`, `K` a
//! product of nonnegative rows and second-order cones; `E, d` the zero-cone rows of
//! [`Program`], `G, h` the others), without the sparse machinery, allocation-free.
//!
//! **Structure.** Every inequality row touches one *group* of variables only: `ε` (torque limits,
//! `ε` bounds, rigid force/moment cones) or the three forces of one contact (its friction cone,
//! its normal-force bounds); only the equality rows (the contact balance of eq. 14) couple them.
//! So `M = P + GᵀW⁻²G` is block diagonal (one `c×c` block, one `3×3` per contact) and the
//! Newton system `[M Eᵀ; E 0][Δz; Δy] = [r₁; r₂]` is solved by the Cholesky factors `M_g = L_gL_gᵀ`
//! and the small Schur complement `S = E M⁻¹ Eᵀ = Σ_g X_gᵀX_g`, `X_g = L_g⁻¹E_gᵀ` (6 rows per
//! contact grasp). [`Dense::new`] refuses a program whose rows do not split so. The solver
//! orders the inequality rows its own way: every nonneg row first (one vector: its scaling,
//! steps and Jordan algebra are elementwise), then the cones, each kind group by group, so that
//! `G` is one dense row-major block per group and kind and its products are plain
//! matrix–vector loops (`Dense::row_of` maps them back to the program's rows).
//!
//! **Method** (infeasible-start, as CVXOPT's `coneqp` and ECOS): Nesterov–Todd scaling `W`
//! (`Wλ = W⁻¹s = λ̃`; for a cone `W = η W̄`, `W̄ = [w̄₀ w̄₁ᵀ; w̄₁ I + w̄₁w̄₁ᵀ/(1+w̄₀)]`,
//! `w̄ = (s̄ + Jλ̄)/(2γ)`, `s̄ = s/√(sᵀJs)`, `λ̄ = λ/√(λᵀJλ)`, `γ = √((1 + s̄ᵀλ̄)/2)`,
//! `η = (sᵀJs/λᵀJλ)^¼`, `J = diag(1, −1, …)`, so `W⁻² = η⁻²(2Jw̄w̄ᵀJ − J)`) and Mehrotra's
//! predictor–corrector: each iteration solves
//!
//! ```text
//! P Δz + EᵀΔy + GᵀΔλ = −(Pz + q + Eᵀy + Gᵀλ)
//! E Δz = −(Ez − d),   G Δz + Δs = −(Gz + s − h)
//! λ̃ ∘ (WΔλ + W⁻¹Δs) = −λ̃∘λ̃ + σμe − (W⁻¹Δs_a)∘(WΔλ_a)
//! ```
//!
//! (`∘` the Jordan product, `μ = sᵀλ / degree`, `σ = (1 − α_a)³` from the affine step `a`), and
//! steps 0.99 of the way to the cone boundary. The cold start is the least-squares point
//! `min ½zᵀPz + qᵀz + ½‖Gz − h‖²` s.t. `Ez = d` with `s = h − Gz`, `λ = −s`, both shifted into
//! the cone.
//!
//! **Warm start.** A controller solves a sequence of nearby programs of one layout (500 Hz
//! along a smooth motion). After a solved program the answer `(z*, y*, s*, λ*)` is kept, and the
//! next solve (`solve(program, warm = true)`) starts from it pushed back into the interior:
//! `z = z*`, `y = y*`, `s = s* + θ s̄ e`, `λ = λ* + θ λ̂ e` (`e` each cone's identity, `s̄` the mean
//! `s*_k,0`, `λ̂ = max(mean λ*_k,0, f̄/(K s̄))`, `θ = 10⁻³`; [`Dense::warm_point`]), a start with
//! small residuals for the new data and a gap `≥ θ f̄` off the boundary, as Gondzio's and
//! Yildirim & Wright's warm starts do. No factorisation for the start. The iteration, its
//! stops and tolerances are the cold one's; if it does not converge, the **cold solve runs**
//! (the proven path; the iterations of both are counted) and only an answer from the warm
//! iteration sets `warm_started`. A failed or infeasible solve forgets the answer (the next
//! starts cold), as does [`Dense::forget_warm_point`]. Along the pads scenario's run (2 ms
//! steps) a warm solve takes 8.6 iterations against 17.6 cold, and from an unrelated random
//! state still ~7 against ~13 (`tests/tests/optimal_distribution.rs`).
//!
//! **Active-set route.** A program in `ε` alone (rigid grasps: no cones, no equality rows, one
//! group) is a strictly convex QP, whose optimum is fixed by its active set. After a solved
//! program its active set is kept (the rows whose multiplier exceeds their slack), and the next
//! warm solve first solves the equality-constrained QP on that set and checks the KKT
//! conditions (`λ_A ≥ 0`, `Gz ≤ h`, to the tolerances below); a failed check moves one row in
//! or out of the set and tries again, and only when that does not end in an optimum does the
//! interior point run ([`Dense::active_set_solve`]). Along a run the set rarely changes: one
//! pass, a few `c×c` triangular solves, per step (`route`; tests check its answers
//! against the interior point's).
//!
//! **Face route.** A program with cones (pad contacts) is not fixed by a set of rows — a cone's
//! active face is curved — but it is by its *face*: which rows bind, which contacts are about
//! to slip (on their cone's surface), stick (inside) or carry nothing (apex). After a solved
//! program the next warm solve first runs Newton's method on the optimality conditions of the
//! previous answer's face, from that answer, reusing the factors of an earlier solve while
//! they contract the residual tenfold ([`face`] has the equations); it checks the same KKT
//! conditions and tolerances (a violation changes the face and Newton goes on), and the
//! interior point runs when that fails. Along the pads scenario's run a solve takes two steps
//! and one factorisation.
//!
//! **Stops.** Solved when the relative residuals are ≤ 10⁻¹⁰ and the gap `sᵀλ` ≤ 10⁻¹⁰
//! (absolute, or relative to the objective) — clarabel's tolerances in this crate. Otherwise
//! [`Outcome::NotSolved`]: an infeasibility certificate in sight (`Eᵀy + Gᵀλ ≈ 0` with
//! `dᵀy + hᵀλ < 0`), a factorisation that fails, a stalled step, a non-finite number or the
//! iteration limit. The caller then hands the program to clarabel, which certifies
//! infeasibility and computes the least-violating answer ([`relaxed`](super::relaxed)).

mod face;

use crate::chain::optimal::program::{ConeKind, Program};
use crate::chain::optimal::result::SolveRoute;
use face::FaceWork;

/// Iteration limit (the programs here take 8–20).
const MAX_ITER: u32 = 50;
/// Iterations past the first acceptable iterate towards [`TOL_TARGET`], at most.
const EXTRA_ITERATIONS: u32 = 2;
/// Relative primal and dual residual tolerance of an acceptable answer (clarabel's here).
const TOL_FEAS: f64 = 1e-10;
/// Absolute and relative gap tolerance of an acceptable answer.
const TOL_GAP: f64 = 1e-10;
/// The tolerances (residuals and gap) the iteration goes on to while it makes progress; on
/// numerical trouble after an acceptable iterate, that iterate is the answer.
const TOL_TARGET: f64 = 1e-13;
/// Relative size of `Eᵀy + Gᵀλ` against `−(dᵀy + hᵀλ)` taken as an infeasibility certificate.
const TOL_INFEASIBLE: f64 = 1e-9;
/// Fraction of the step to the cone boundary.
const STEP_FRACTION: f64 = 0.99;
/// Steps shorter than this count as a stall.
const MIN_STEP: f64 = 1e-10;
/// Iterative refinement steps of the corrector's Newton solve in the late iterations (below
/// [`REFINE_BELOW`]; at most, they stop at roundoff). Along the pads scenario's run
/// (`profile_calls pads/optimal_warm`) two steps take 8.1 iterations per warm solve; one takes
/// 7.4, but where a friction cone binds its answers drift from the cold solve's to 1.4·10⁻⁶
/// (relative τ, against 2.6·10⁻⁷ with two); none ~26 (the warm iteration loses accuracy and the
/// cold solve runs). The predictor's direction is not refined: only its step length and its
/// second-order term enter the corrector, and refining it changed no iteration count while
/// costing a fifth of the solve's instructions.
const REFINEMENT_STEPS: usize = 2;
/// The shift `θ` of a warm start ([`Dense::warm_point`]), relative to the previous answer's
/// mean `s₀` and `λ₀`. Along the pads scenario's run (consecutive 2 ms steps) 10⁻³ takes 8.6
/// iterations per solve against 17.6 cold (10⁻¹: 9.6, 10⁻²: 9.2, 10⁻⁴: 8.2; 10⁻⁵ let some warm
/// starts fail, back to the cold solve); 10⁻³ keeps that margin.
const WARM_SHIFT: f64 = 1e-3;
/// The largest second-order cone handled (the programs here have 3 and 4).
const MAX_CONE_DIM: usize = 8;
/// Relative gap below which each Newton solve is refined.
const REFINE_BELOW: f64 = 1e-5;

/// How a dense solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Converged: `z` holds the answer.
    Solved,
    /// Not converged, with the reason (for the caller's record).
    NotSolved(&'static str),
}

/// One second-order cone: its slice of `s` and `λ` (after the nonneg rows), its group, its
/// block of `G`.
#[derive(Debug, Clone, Copy)]
struct Cone {
    /// Offset in `s`, `λ`, `h`.
    off: usize,
    dim: usize,
    group: usize,
    /// Offset of its `dim×len` block of `G` (row-major, its group's columns) in `gbuf`.
    g_off: usize,
    /// First row of its part of its group's `B_g`.
    q_row: usize,
}

/// A group of variables and its blocks.
#[derive(Debug, Clone, Copy, Default)]
struct Group {
    start: usize,
    len: usize,
    /// Offset of `M_g` (`len×len`, column-major; its Cholesky factor in place) in `mbuf`.
    m_off: usize,
    /// The equality rows that touch it: `e0..e0+ne`.
    e0: usize,
    ne: usize,
    /// Offset of its `ne×len` block of `E` (row-major) in `ebuf`, and of `X_g = L_g⁻¹E_gᵀ`
    /// (`len×ne`, column-major) in `xbuf`.
    e_off: usize,
    /// Its stacked square root `B_g` (`M_g = B_gᵀB_g`, `rows×len`, column-major) in `qbuf`:
    /// `L_Pᵀ` (the `ε` group), its nonneg rows, its cones' rows.
    q_off: usize,
    rows: usize,
    /// Its nonneg rows `s[nn_off..nn_off + nn_rows]`, their `nn_rows×len` block of `G`
    /// (row-major) at `nn_g` in `gbuf`, from row `nn_q` of `B_g`.
    nn_off: usize,
    nn_rows: usize,
    nn_g: usize,
    nn_q: usize,
    /// Its cones' rows `s[soc_off..soc_off + soc_rows]` and their block of `G` at `soc_g`.
    soc_off: usize,
    soc_rows: usize,
    soc_g: usize,
}

impl Group {
    /// Its two runs of inequality rows: `(offset in s, rows, offset in gbuf)`.
    #[inline]
    fn segments(&self) -> [(usize, usize, usize); 2] {
        [(self.nn_off, self.nn_rows, self.nn_g), (self.soc_off, self.soc_rows, self.soc_g)]
    }
}

/// The dense solver's layout and every buffer, sized once.
#[derive(Debug, Clone)]
pub(crate) struct Dense {
    c: usize,
    /// Equality rows (their program rows, in order).
    eq_rows: Vec<usize>,
    /// The program row of each inequality row `s[r]`: the nonneg rows first (`s[..nn]`, group
    /// by group), then the cones' (group by group), so that each group's rows of either kind
    /// are one run and the nonneg part is one vector.
    row_of: Vec<usize>,
    nn: usize,
    degree: usize,
    groups: Vec<Group>,
    cones: Vec<Cone>,
    gbuf: Vec<f64>,
    qbuf: Vec<f64>,
    /// The Cholesky factor of `P` (`c×c`, column-major lower) and whether `P` is definite.
    pfac: Vec<f64>,
    p_definite: bool,
    ebuf: Vec<f64>,
    mbuf: Vec<f64>,
    xbuf: Vec<f64>,
    schur: Vec<f64>,
    h: Vec<f64>,
    d: Vec<f64>,
    /// The primal answer.
    pub z: Vec<f64>,
    /// The last iterate within the acceptable tolerances (all four parts: the answer, and the
    /// point the next warm start starts from), and its iteration.
    z_best: Vec<f64>,
    y_best: Vec<f64>,
    s_best: Vec<f64>,
    lam_best: Vec<f64>,
    best_iteration: Option<u32>,
    /// `max(1, min(|primal|, |dual objective|))` at that iterate (the gap test's scale).
    best_objective: f64,
    /// Whether `*_best` hold the answer of the last solve (it was [`Outcome::Solved`]), so that
    /// the next solve may start from them.
    warm_ready: bool,
    y: Vec<f64>,
    s: Vec<f64>,
    lam: Vec<f64>,
    /// Scaling: `√(s/λ)` per nonneg row, `w̄` per cone; `η` per cone; `1/w` of each nonneg row
    /// and `1/η` (multiplied where `W⁻¹` is applied).
    w: Vec<f64>,
    eta: Vec<f64>,
    w_inv: Vec<f64>,
    eta_inv: Vec<f64>,
    /// `λ̃ = Wλ`.
    lt: Vec<f64>,
    rx: Vec<f64>,
    ry: Vec<f64>,
    rz: Vec<f64>,
    dz: Vec<f64>,
    dy: Vec<f64>,
    ds: Vec<f64>,
    dl: Vec<f64>,
    u: Vec<f64>,
    t: Vec<f64>,
    r1: Vec<f64>,
    wn: Vec<f64>,
    wp: Vec<f64>,
    bx: Vec<f64>,
    by: Vec<f64>,
    bz: Vec<f64>,
    bu: Vec<f64>,
    ox: Vec<f64>,
    oy: Vec<f64>,
    oz: Vec<f64>,
    dz0: Vec<f64>,
    dy0: Vec<f64>,
    ds0: Vec<f64>,
    dl0: Vec<f64>,
    wm: Vec<f64>,
    wm2: Vec<f64>,
    /// The active-set route ([`Dense::active_set_solve`]): whether the program is a QP in `ε`
    /// alone (one group, no cones, no equality rows), the nonneg rows of the previous answer's
    /// active set (capacity: every row), whether it is at hand, and the route's scratch:
    /// `X = L_P⁻¹G_Aᵀ` (`c×|A|`), `S = XᵀX`, the multipliers `λ_A`, `u = L_P⁻¹q`.
    qp_only: bool,
    active: Vec<usize>,
    active_ready: bool,
    xa: Vec<f64>,
    sa: Vec<f64>,
    la: Vec<f64>,
    ua: Vec<f64>,
    /// The face route's buffers ([`Dense::face_solve`]).
    face: FaceWork,
    /// The route of the last solve that converged: the active-set route (a QP in `ε`), the face
    /// route (a program with cones) or the interior point.
    pub route: SolveRoute,
    /// Iterations of the last solve (failed warm attempts' included: an active-set route's
    /// passes, a warm interior point's iterations).
    pub iterations: u32,
    /// Whether the last solve's answer came from the warm start.
    pub warm_started: bool,
}

impl Dense {
    /// The layout for `program`, or `None` when an inequality row spans two groups.
    pub fn new(program: &Program) -> Option<Self> {
        let (n, c, m) = (program.n, program.c, program.m);
        // Groups: ε, then three columns per contact.
        let mut groups = Vec::new();
        let mut col_group = vec![0usize; n];
        if c > 0 {
            groups.push(Group { start: 0, len: c, rows: c, nn_q: c, ..Group::default() });
        }
        for (i, x0) in program.x_offset.iter().enumerate() {
            if let Some(x0) = *x0 {
                for j in 0..program.contacts(i).len() {
                    groups.push(Group { start: x0 + 3 * j, len: 3, ..Group::default() });
                }
            }
        }
        for (gi, g) in groups.iter().enumerate() {
            col_group[g.start..g.start + g.len].fill(gi);
        }
        if groups.iter().map(|g| g.len).sum::<usize>() != n {
            return None;
        }
        // Column range of each row from the pattern.
        let mut row_lo = vec![usize::MAX; m];
        let mut row_hi = vec![0usize; m];
        for col in 0..n {
            for p in program.a_csc.colptr[col]..program.a_csc.colptr[col + 1] {
                let r = program.a_csc.rowval[p];
                row_lo[r] = row_lo[r].min(col);
                row_hi[r] = row_hi[r].max(col);
            }
        }
        // The group of rows lo..hi (a row that touches no column: the first group's, as zeros).
        let group_of = |lo: usize, hi: usize| -> Option<usize> {
            let (a, b) = (lo..hi).fold((usize::MAX, 0), |(a, b), r| (a.min(row_lo[r]), b.max(row_hi[r])));
            if a == usize::MAX {
                Some(0)
            } else if col_group[a] == col_group[b] {
                Some(col_group[a])
            } else {
                None
            }
        };
        if groups.is_empty() {
            return None;
        }
        let mut eq_rows = Vec::new();
        // (group, program row) of each nonneg row; (group, first row, dim) of each cone.
        let mut nn_rows = Vec::new();
        let mut soc_blocks = Vec::new();
        for blk in &program.blocks {
            match blk.kind {
                ConeKind::Zero => eq_rows.extend(blk.start..blk.start + blk.len),
                ConeKind::Nonneg => {
                    for row in blk.start..blk.start + blk.len {
                        nn_rows.push((group_of(row, row + 1)?, row));
                    }
                }
                ConeKind::Soc => {
                    if blk.len > MAX_CONE_DIM {
                        return None;
                    }
                    soc_blocks.push((group_of(blk.start, blk.start + blk.len)?, blk.start, blk.len));
                }
            }
        }
        // Group by group (stable: the program's order inside a group).
        nn_rows.sort_by_key(|&(g, _)| g);
        soc_blocks.sort_by_key(|&(g, _, _)| g);
        let nn = nn_rows.len();
        let mut row_of: Vec<usize> = nn_rows.iter().map(|&(_, row)| row).collect();
        for &(_, row, dim) in &soc_blocks {
            row_of.extend(row..row + dim);
        }
        let mi = row_of.len();
        let (mut g_len, mut soc_cursor) = (0, nn);
        for (gi, g) in groups.iter_mut().enumerate() {
            g.nn_off = nn_rows.iter().position(|&(h, _)| h == gi).unwrap_or(0);
            g.nn_rows = nn_rows.iter().filter(|&&(h, _)| h == gi).count();
            g.nn_q = g.rows;
            g.soc_off = soc_cursor;
            g.soc_rows = soc_blocks.iter().filter(|&&(h, _, _)| h == gi).map(|&(_, _, dim)| dim).sum();
            soc_cursor += g.soc_rows;
            g.nn_g = g_len;
            g.soc_g = g_len + g.nn_rows * g.len;
            g_len += (g.nn_rows + g.soc_rows) * g.len;
            g.rows += g.nn_rows + g.soc_rows;
        }
        let mut cones = Vec::new();
        let mut off = nn;
        for &(group, _, dim) in &soc_blocks {
            let g = &groups[group];
            let within = off - g.soc_off;
            cones.push(Cone { off, dim, group, g_off: g.soc_g + within * g.len, q_row: g.nn_q + g.nn_rows + within });
            off += dim;
        }
        let degree = nn + cones.len();
        let n_cones = cones.len();
        let qp_only = n_cones == 0 && eq_rows.is_empty() && groups.len() == 1 && c == n;
        let p = eq_rows.len();
        let group_lens: Vec<usize> = groups.iter().map(|g| g.len).collect();
        // Equality rows touching each group (a contiguous range: a grasp's six rows, or all).
        let (mut m_len, mut e_len, mut q_len) = (0, 0, 0);
        for g in groups.iter_mut() {
            let touching: Vec<usize> = (0..p)
                .filter(|&e| {
                    let r = eq_rows[e];
                    (g.start..g.start + g.len).any(|col| {
                        program.a_csc.rowval[program.a_csc.colptr[col]..program.a_csc.colptr[col + 1]].contains(&r)
                    })
                })
                .collect();
            if let (Some(&first), Some(&last)) = (touching.first(), touching.last()) {
                g.e0 = first;
                g.ne = last + 1 - first;
            }
            g.m_off = m_len;
            m_len += g.len * g.len;
            g.e_off = e_len;
            e_len += g.ne * g.len;
            g.q_off = q_len;
            q_len += g.rows * g.len;
        }
        Some(Self {
            c,
            eq_rows,
            row_of,
            nn,
            degree,
            groups,
            cones,
            gbuf: vec![0.0; g_len],
            qbuf: vec![0.0; q_len],
            pfac: vec![0.0; c * c],
            p_definite: false,
            ebuf: vec![0.0; e_len],
            mbuf: vec![0.0; m_len],
            xbuf: vec![0.0; e_len],
            schur: vec![0.0; p * p],
            h: vec![0.0; mi],
            d: vec![0.0; p],
            z: vec![0.0; n],
            z_best: vec![0.0; n],
            y_best: vec![0.0; p],
            s_best: vec![0.0; mi],
            lam_best: vec![0.0; mi],
            best_iteration: None,
            best_objective: 1.0,
            warm_ready: false,
            y: vec![0.0; p],
            s: vec![0.0; mi],
            lam: vec![0.0; mi],
            w: vec![0.0; mi],
            eta: vec![0.0; n_cones.max(1)],
            w_inv: vec![0.0; nn],
            eta_inv: vec![0.0; n_cones.max(1)],
            lt: vec![0.0; mi],
            rx: vec![0.0; n],
            ry: vec![0.0; p],
            rz: vec![0.0; mi],
            dz: vec![0.0; n],
            dy: vec![0.0; p],
            ds: vec![0.0; mi],
            dl: vec![0.0; mi],
            u: vec![0.0; mi],
            t: vec![0.0; mi],
            r1: vec![0.0; n],
            wn: vec![0.0; n],
            wp: vec![0.0; p],
            bx: vec![0.0; n],
            by: vec![0.0; p],
            bz: vec![0.0; mi],
            bu: vec![0.0; mi],
            ox: vec![0.0; n],
            oy: vec![0.0; p],
            oz: vec![0.0; mi],
            dz0: vec![0.0; n],
            dy0: vec![0.0; p],
            ds0: vec![0.0; mi],
            dl0: vec![0.0; mi],
            wm: vec![0.0; mi],
            wm2: vec![0.0; mi],
            qp_only,
            active: Vec::with_capacity(nn),
            active_ready: false,
            xa: vec![0.0; c * c],
            sa: vec![0.0; c * c],
            la: vec![0.0; c],
            ua: vec![0.0; c],
            face: FaceWork::new(nn, n_cones, mi, n, p, e_len, &group_lens),
            route: SolveRoute::InteriorPoint,
            iterations: 0,
            warm_started: false,
        })
    }

    /// Copies `G`, `h`, `E`, `d` and `GᵀJG` out of the filled program.
    fn load(&mut self, program: &Program) {
        let (a, b) = (&program.a, &program.b);
        for (h, &row) in self.h.iter_mut().zip(&self.row_of) {
            *h = b[row];
        }
        for g in &self.groups {
            for (off, rows, g_off) in g.segments() {
                for i in 0..rows {
                    let row = self.row_of[off + i];
                    for j in 0..g.len {
                        self.gbuf[g_off + i * g.len + j] = a[(row, g.start + j)];
                    }
                }
            }
        }
        for g in &self.groups {
            for e in 0..g.ne {
                let row = self.eq_rows[g.e0 + e];
                for j in 0..g.len {
                    self.ebuf[g.e_off + e * g.len + j] = a[(row, g.start + j)];
                }
            }
        }
        for (e, &row) in self.eq_rows.iter().enumerate() {
            self.d[e] = b[row];
        }
        let c = self.c;
        for j in 0..c {
            for i in 0..c {
                self.pfac[j * c + i] = program.p[(i, j)];
            }
        }
        self.p_definite = cholesky(&mut self.pfac, c);
    }

    /// `out = G v` (inequality rows), group by group.
    fn g_mul(&self, v: &[f64], out: &mut [f64]) {
        for g in &self.groups {
            let x = &v[g.start..g.start + g.len];
            for (off, rows, g_off) in g.segments() {
                let block = &self.gbuf[g_off..g_off + rows * g.len];
                for (o, row) in out[off..off + rows].iter_mut().zip(block.chunks_exact(g.len)) {
                    *o = dot(row, x);
                }
            }
        }
    }

    /// `out += Gᵀ v`.
    fn gt_mul_add(&self, v: &[f64], out: &mut [f64]) {
        for g in &self.groups {
            let x = &mut out[g.start..g.start + g.len];
            for (off, rows, g_off) in g.segments() {
                let block = &self.gbuf[g_off..g_off + rows * g.len];
                for (&vr, row) in v[off..off + rows].iter().zip(block.chunks_exact(g.len)) {
                    axpy(vr, row, x);
                }
            }
        }
    }

    /// `out = E v`.
    fn e_mul(&self, v: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for g in &self.groups {
            let x = &v[g.start..g.start + g.len];
            let block = &self.ebuf[g.e_off..g.e_off + g.ne * g.len];
            for (o, row) in out[g.e0..g.e0 + g.ne].iter_mut().zip(block.chunks_exact(g.len)) {
                *o += dot(row, x);
            }
        }
    }

    /// `out += Eᵀ v`.
    fn et_mul_add(&self, v: &[f64], out: &mut [f64]) {
        for g in &self.groups {
            let x = &mut out[g.start..g.start + g.len];
            let block = &self.ebuf[g.e_off..g.e_off + g.ne * g.len];
            for (&ve, row) in v[g.e0..g.e0 + g.ne].iter().zip(block.chunks_exact(g.len)) {
                axpy(ve, row, x);
            }
        }
    }

    /// Identity scaling (`W = I`), for the starting point.
    fn identity_scaling(&mut self) {
        self.w[..self.nn].fill(1.0);
        for cone in &self.cones {
            self.w[cone.off] = 1.0;
            self.w[cone.off + 1..cone.off + cone.dim].fill(0.0);
        }
        self.eta.fill(1.0);
        self.w_inv.fill(1.0);
        self.eta_inv.fill(1.0);
    }

    /// Nesterov–Todd scaling at `(s, λ)` and `λ̃ = Wλ`; `false` if a point left its cone.
    fn nt_scaling(&mut self) -> bool {
        let nn = self.nn;
        for (((w, lt), &s), &l) in
            self.w[..nn].iter_mut().zip(&mut self.lt[..nn]).zip(&self.s[..nn]).zip(&self.lam[..nn])
        {
            if !(s > 0.0 && l > 0.0) {
                return false;
            }
            *w = (s / l).sqrt();
            *lt = (s * l).sqrt();
        }
        for (wi, w) in self.w_inv.iter_mut().zip(&self.w[..nn]) {
            *wi = 1.0 / w;
        }
        for (ci, cone) in self.cones.iter().enumerate() {
            let (o, dim) = (cone.off, cone.dim);
            let s = &self.s[o..o + dim];
            let l = &self.lam[o..o + dim];
            let sn2 = soc_det(s);
            let ln2 = soc_det(l);
            if !(sn2 > 0.0 && ln2 > 0.0 && s[0] > 0.0 && l[0] > 0.0) {
                return false;
            }
            let (sn, ln) = (sn2.sqrt(), ln2.sqrt());
            let dot: f64 = s.iter().zip(l).map(|(a, b)| a * b).sum::<f64>() / (sn * ln);
            let gamma = ((1.0 + dot) / 2.0).sqrt();
            let w = &mut self.w[o..o + dim];
            w[0] = (s[0] / sn + l[0] / ln) / (2.0 * gamma);
            for r in 1..dim {
                w[r] = (s[r] / sn - l[r] / ln) / (2.0 * gamma);
            }
            self.eta[ci] = (sn / ln).sqrt();
            self.eta_inv[ci] = 1.0 / self.eta[ci];
            let (wv, eta) = (&self.w[o..o + dim], self.eta[ci]);
            let (lt, lam) = (&mut self.lt[o..o + dim], &self.lam[o..o + dim]);
            apply_w(wv, eta, lam, lt);
        }
        true
    }

    /// Factors `M = P + GᵀW⁻²G` group by group as `M_g = B_gᵀB_g = L_gL_gᵀ`, `L_g = R_gᵀ` from
    /// the Householder QR of the stacked square root `B_g = [L_Pᵀ; W⁻¹G_g]` (accurate where
    /// forming `M_g` would square the condition of a cone near its boundary), then
    /// `S = E M⁻¹Eᵀ`; `false` if a factor is singular.
    fn factor(&mut self) -> bool {
        self.qbuf.fill(0.0);
        if let Some(g0) = self.groups.first()
            && self.c > 0
            && g0.start == 0
        {
            let (c, off, rows) = (self.c, g0.q_off, g0.rows);
            // Rows 0..c: L_Pᵀ, (L_Pᵀ)_{rj} = L_P(j, r).
            for j in 0..c {
                for r in 0..=j {
                    self.qbuf[off + j * rows + r] = self.pfac[r * c + j];
                }
            }
        }
        for g in &self.groups {
            let (k, rows) = (g.len, g.rows);
            for i in 0..g.nn_rows {
                let inv_w = self.w_inv[g.nn_off + i];
                let grow = &self.gbuf[g.nn_g + i * k..g.nn_g + (i + 1) * k];
                for (j, gj) in grow.iter().enumerate() {
                    self.qbuf[g.q_off + j * rows + g.nn_q + i] = inv_w * gj;
                }
            }
        }
        for ci in 0..self.cones.len() {
            let cone = self.cones[ci];
            let g = self.groups[cone.group];
            let (k, rows) = (g.len, g.rows);
            let dim = cone.dim;
            let mut v = [0.0; MAX_CONE_DIM];
            let mut out = [0.0; MAX_CONE_DIM];
            for j in 0..k {
                for (r, vr) in v[..dim].iter_mut().enumerate() {
                    *vr = self.gbuf[cone.g_off + r * k + j];
                }
                apply_w_inv(&self.w[cone.off..cone.off + dim], self.eta_inv[ci], &v[..dim], &mut out[..dim]);
                let start = g.q_off + j * rows + cone.q_row;
                self.qbuf[start..start + dim].copy_from_slice(&out[..dim]);
            }
        }
        for g in &self.groups {
            let b = &mut self.qbuf[g.q_off..g.q_off + g.rows * g.len];
            let l = &mut self.mbuf[g.m_off..g.m_off + g.len * g.len];
            // Cholesky of M_g = B_gᵀB_g first (a third of the work); the QR of B_g where that
            // meets a non-positive pivot.
            gram(b, g.rows, g.len, l);
            if !cholesky(l, g.len) && !householder_factor(b, g.rows, g.len, l) {
                return false;
            }
        }
        // X_g = L_g⁻¹E_gᵀ, S = Σ X_gᵀX_g.
        let p = self.eq_rows.len();
        if p == 0 {
            return true;
        }
        self.schur.fill(0.0);
        for g in &self.groups {
            let len = g.len;
            let l = &self.mbuf[g.m_off..g.m_off + len * len];
            for e in 0..g.ne {
                let col = &mut self.xbuf[g.e_off + e * len..g.e_off + (e + 1) * len];
                col.copy_from_slice(&self.ebuf[g.e_off + e * len..g.e_off + (e + 1) * len]);
                forward(l, len, col);
            }
            for a in 0..g.ne {
                let xa = &self.xbuf[g.e_off + a * len..g.e_off + (a + 1) * len];
                for b in a..g.ne {
                    let xb = &self.xbuf[g.e_off + b * len..g.e_off + (b + 1) * len];
                    let v: f64 = xa.iter().zip(xb).map(|(x, y)| x * y).sum();
                    self.schur[(g.e0 + b) * p + g.e0 + a] += v;
                }
            }
        }
        for a in 0..p {
            for b in a + 1..p {
                self.schur[a * p + b] = self.schur[b * p + a];
            }
        }
        cholesky(&mut self.schur, p)
    }

    /// `v ← M⁻¹ v` (block by block).
    fn m_solve(&self, v: &mut [f64]) {
        for g in &self.groups {
            let l = &self.mbuf[g.m_off..g.m_off + g.len * g.len];
            let part = &mut v[g.start..g.start + g.len];
            forward(l, g.len, part);
            backward(l, g.len, part);
        }
    }

    /// Solves `[M Eᵀ; E 0][Δz; Δy] = [r₁; b_y]` (`r₁` in `r1`, `b_y` in `wp`; the answer in
    /// `dz`, `dy`): `S Δy = E M⁻¹r₁ − b_y`, `Δz = M⁻¹(r₁ − EᵀΔy)`.
    fn saddle_once(&mut self) {
        let mut wn = std::mem::take(&mut self.wn);
        wn.copy_from_slice(&self.r1);
        self.m_solve(&mut wn);
        let p = self.eq_rows.len();
        if p == 0 {
            self.dz.copy_from_slice(&wn);
            self.wn = wn;
            return;
        }
        let mut dy = std::mem::take(&mut self.dy);
        self.e_mul(&wn, &mut dy);
        for (e, b) in dy.iter_mut().zip(&self.wp) {
            *e -= b;
        }
        forward(&self.schur, p, &mut dy);
        backward(&self.schur, p, &mut dy);
        wn.fill(0.0);
        self.et_mul_add(&dy, &mut wn);
        let mut dz = std::mem::take(&mut self.dz);
        for ((o, r), e) in dz.iter_mut().zip(&self.r1).zip(&wn) {
            *o = r - e;
        }
        self.m_solve(&mut dz);
        self.dz = dz;
        self.dy = dy;
        self.wn = wn;
    }

    /// The Newton direction for the residual right-hand sides (`b_x = −r_x`, `b_y = −r_y`,
    /// `b_z = −r_z`) and `u = λ̃ \ b_s` (in `u`), refined against the full system: the
    /// reduction to `Δz` loses accuracy in `Δλ` where `W` is far from `I` (late iterations),
    /// which the refinement restores, so the dual residual keeps shrinking.
    fn direction(&mut self, pm: &nalgebra::DMatrix<f64>, refine: bool) {
        for ((o, b), r) in self.ox.iter_mut().zip(self.bx.iter_mut()).zip(&self.rx) {
            *o = -r;
            *b = -r;
        }
        for ((o, b), r) in self.oy.iter_mut().zip(self.by.iter_mut()).zip(&self.ry) {
            *o = -r;
            *b = -r;
        }
        for ((o, b), r) in self.oz.iter_mut().zip(self.bz.iter_mut()).zip(&self.rz) {
            *o = -r;
            *b = -r;
        }
        self.bu.copy_from_slice(&self.u);
        self.newton();
        for _ in 0..if refine { REFINEMENT_STEPS } else { 0 } {
            // Residuals of P Δz + EᵀΔy + GᵀΔλ = b_x, EΔz = b_y, GΔz + Δs = b_z,
            // WΔλ + W⁻¹Δs = u, into the right-hand-side buffers.
            let c = self.c;
            let mut ra = std::mem::take(&mut self.bx);
            ra.fill(0.0);
            for j in 0..c {
                let dj = self.dz[j];
                for i in 0..c {
                    ra[i] += pm[(i, j)] * dj;
                }
            }
            self.et_mul_add(&self.dy, &mut ra);
            self.gt_mul_add(&self.dl, &mut ra);
            let mut worst: f64 = 0.0;
            for (r, o) in ra.iter_mut().zip(&self.ox) {
                *r = o - *r;
                worst = worst.max(r.abs() / (1.0 + o.abs()));
            }
            self.bx = ra;
            let mut rb = std::mem::take(&mut self.by);
            self.e_mul(&self.dz, &mut rb);
            for (r, o) in rb.iter_mut().zip(&self.oy) {
                *r = o - *r;
            }
            self.by = rb;
            let mut rc = std::mem::take(&mut self.bz);
            self.g_mul(&self.dz, &mut rc);
            for ((r, o), d) in rc.iter_mut().zip(&self.oz).zip(&self.ds) {
                *r = o - *r - d;
            }
            self.bz = rc;
            let nn = self.nn;
            for (((u, &bu), (&w, &wi)), (&dl, &ds)) in self.u[..nn]
                .iter_mut()
                .zip(&self.bu[..nn])
                .zip(self.w[..nn].iter().zip(&self.w_inv))
                .zip(self.dl[..nn].iter().zip(&self.ds[..nn]))
            {
                *u = bu - w * dl - ds * wi;
            }
            for (ci, cone) in self.cones.iter().enumerate() {
                let (o, dim) = (cone.off, cone.dim);
                let wv = &self.w[o..o + dim];
                let mut a = [0.0; MAX_CONE_DIM];
                let mut b = [0.0; MAX_CONE_DIM];
                apply_w(wv, self.eta[ci], &self.dl[o..o + dim], &mut a[..dim]);
                apply_w_inv(wv, self.eta_inv[ci], &self.ds[o..o + dim], &mut b[..dim]);
                for r in 0..dim {
                    self.u[o + r] = self.bu[o + r] - a[r] - b[r];
                }
            }
            if worst <= 1e-15 {
                break;
            }
            self.dz0.copy_from_slice(&self.dz);
            self.dy0.copy_from_slice(&self.dy);
            self.ds0.copy_from_slice(&self.ds);
            self.dl0.copy_from_slice(&self.dl);
            self.newton();
            for (d, d0) in self.dz.iter_mut().zip(&self.dz0) {
                *d += d0;
            }
            for (d, d0) in self.dy.iter_mut().zip(&self.dy0) {
                *d += d0;
            }
            for (d, d0) in self.ds.iter_mut().zip(&self.ds0) {
                *d += d0;
            }
            for (d, d0) in self.dl.iter_mut().zip(&self.dl0) {
                *d += d0;
            }
        }
        self.u.copy_from_slice(&self.bu);
    }

    /// One solve of the Newton system for `b_x, b_y, b_z` (in `bx`, `by`, `bz`) and `u`:
    /// `Δz, Δy` from the saddle system with `r₁ = b_x + GᵀW⁻¹(W⁻¹b_z − u)`, `Δs = b_z − GΔz`,
    /// `Δλ = W⁻¹(u − W⁻¹Δs)`. Uses `r1`, `wp`, `wm`, `wm2`, `t` as scratch.
    fn newton(&mut self) {
        let nn = self.nn;
        for (((t, &wi), &bz), &u) in self.t[..nn].iter_mut().zip(&self.w_inv).zip(&self.bz[..nn]).zip(&self.u[..nn]) {
            *t = (bz * wi - u) * wi;
        }
        for (ci, cone) in self.cones.iter().enumerate() {
            let (o, dim) = (cone.off, cone.dim);
            let wv = &self.w[o..o + dim];
            apply_w_inv(wv, self.eta_inv[ci], &self.bz[o..o + dim], &mut self.wm2[o..o + dim]);
            for r in 0..dim {
                self.wm2[o + r] -= self.u[o + r];
            }
            apply_w_inv(wv, self.eta_inv[ci], &self.wm2[o..o + dim], &mut self.t[o..o + dim]);
        }
        self.r1.copy_from_slice(&self.bx);
        let mut r1 = std::mem::take(&mut self.r1);
        self.gt_mul_add(&self.t, &mut r1);
        self.r1 = r1;
        self.wp.copy_from_slice(&self.by);
        self.saddle_once();
        let mut ds = std::mem::take(&mut self.ds);
        self.g_mul(&self.dz, &mut ds);
        for (d, b) in ds.iter_mut().zip(&self.bz) {
            *d = b - *d;
        }
        self.ds = ds;
        for (((dl, &wi), &ds), &u) in self.dl[..nn].iter_mut().zip(&self.w_inv).zip(&self.ds[..nn]).zip(&self.u[..nn]) {
            *dl = (u - ds * wi) * wi;
        }
        for (ci, cone) in self.cones.iter().enumerate() {
            let (o, dim) = (cone.off, cone.dim);
            let wv = &self.w[o..o + dim];
            apply_w_inv(wv, self.eta_inv[ci], &self.ds[o..o + dim], &mut self.wm[o..o + dim]);
            for r in 0..dim {
                self.wm[o + r] = self.u[o + r] - self.wm[o + r];
            }
            apply_w_inv(wv, self.eta_inv[ci], &self.wm[o..o + dim], &mut self.dl[o..o + dim]);
        }
    }

    /// The largest step `α ≤ 1` keeping `s + αΔs` and `λ + αΔλ` in their cones.
    fn max_step(&self) -> f64 {
        let mut alpha: f64 = 1.0;
        let nn = self.nn;
        for (x, dx) in [(&self.s, &self.ds), (&self.lam, &self.dl)] {
            for (&x, &dx) in x[..nn].iter().zip(&dx[..nn]) {
                if dx < 0.0 {
                    alpha = alpha.min(-x / dx);
                }
            }
            for cone in &self.cones {
                let (o, dim) = (cone.off, cone.dim);
                alpha = alpha.min(soc_step(&x[o..o + dim], &dx[o..o + dim]));
            }
        }
        alpha.max(0.0)
    }

    /// Residuals `r_x = Pz + q + Eᵀy + Gᵀλ`, `r_y = Ez − d`, `r_z = Gz + s − h`; returns the
    /// primal objective `½zᵀPz + qᵀz` and the scales of the primal and dual residuals (the
    /// largest of their terms, as clarabel normalises them).
    fn residuals(&mut self, p: &nalgebra::DMatrix<f64>, q: &[f64]) -> (f64, f64, f64) {
        let mut rz = std::mem::take(&mut self.rz);
        self.g_mul(&self.z, &mut rz);
        self.rz = rz;
        self.residuals_after_gz(p, q)
    }

    /// [`Dense::residuals`] with `Gz` already in `rz` (the face route forms it for `s = h − Gz`).
    fn residuals_after_gz(&mut self, p: &nalgebra::DMatrix<f64>, q: &[f64]) -> (f64, f64, f64) {
        let c = self.c;
        self.rx.copy_from_slice(q);
        let mut pobj = 0.0;
        let mut pz_norm: f64 = 0.0;
        for i in 0..c {
            let mut pz = 0.0;
            for j in 0..c {
                pz += p[(i, j)] * self.z[j];
            }
            self.rx[i] += pz;
            pz_norm = pz_norm.max(pz.abs());
            pobj += 0.5 * pz * self.z[i];
        }
        pobj += q.iter().zip(&self.z).map(|(a, b)| a * b).sum::<f64>();
        let mut dual = std::mem::take(&mut self.wn);
        dual.fill(0.0);
        self.et_mul_add(&self.y, &mut dual);
        self.gt_mul_add(&self.lam, &mut dual);
        for (r, d) in self.rx.iter_mut().zip(&dual) {
            *r += d;
        }
        let scale_d = 1f64.max(inf_norm(q)).max(pz_norm).max(inf_norm(&dual));
        self.wn = dual;
        let mut ry = std::mem::take(&mut self.ry);
        self.e_mul(&self.z, &mut ry);
        let mut scale_p = 1f64.max(inf_norm(&ry)).max(inf_norm(&self.d)).max(inf_norm(&self.h));
        for (r, d) in ry.iter_mut().zip(&self.d) {
            *r -= d;
        }
        self.ry = ry;
        let mut rz = std::mem::take(&mut self.rz);
        scale_p = scale_p.max(inf_norm(&rz)).max(inf_norm(&self.s));
        for ((r, s), h) in rz.iter_mut().zip(&self.s).zip(&self.h) {
            *r += s - h;
        }
        self.rz = rz;
        (pobj, scale_p, scale_d)
    }

    /// The acceptable iterate saved last (into `z`) if any, else `NotSolved(why)`.
    fn best_or(&mut self, why: &'static str) -> Outcome {
        match self.best_iteration {
            Some(_) => {
                self.z.copy_from_slice(&self.z_best);
                Outcome::Solved
            }
            None => Outcome::NotSolved(why),
        }
    }

    /// Solves the program as filled; `z` holds the answer when [`Outcome::Solved`]. With `warm`
    /// and the previous solve's answer at hand (it was solved, on this layout): first, for a QP
    /// in `ε` alone, the active-set route from that answer's active set
    /// ([`Dense::active_set_solve`]), for any other program the face route from that answer's
    /// face ([`Dense::face_solve`]); when that fails, the interior point starts from that answer
    /// pushed back inside its cones ([`Dense::warm_point`]); if that does not converge, the cold
    /// solve runs as without `warm` (the failed attempts' iterations are added).
    pub fn solve(&mut self, program: &Program, warm: bool) -> Outcome {
        self.load(program);
        self.route = SolveRoute::InteriorPoint;
        self.warm_started = false;
        let mut spent = 0;
        if warm && self.active_ready && self.p_definite {
            if self.active_set_solve(program) {
                self.route = SolveRoute::ActiveSet;
                self.warm_started = true;
                self.warm_ready = true;
                return Outcome::Solved;
            }
            spent = self.iterations;
        } else if warm && self.warm_ready && !self.qp_only && self.p_definite {
            if self.face_solve(program) {
                self.route = SolveRoute::Face;
                self.warm_started = true;
                return Outcome::Solved;
            }
            spent = self.iterations;
        }
        self.active_ready = false;
        self.face.forget();
        let from_last = warm && self.warm_ready;
        self.warm_ready = false;
        let mut outcome = Outcome::NotSolved("");
        if from_last {
            outcome = self.run(program, true);
            if outcome == Outcome::Solved {
                self.warm_started = true;
                self.iterations += spent;
            } else {
                spent += self.iterations;
            }
        }
        if !self.warm_started {
            outcome = self.run(program, false);
            self.iterations += spent;
        }
        self.warm_ready = outcome == Outcome::Solved;
        if self.warm_ready && self.qp_only {
            // The answer's active set: the rows whose multiplier exceeds their slack.
            self.active.clear();
            for r in 0..self.nn {
                if self.lam_best[r] > self.s_best[r] {
                    self.active.push(r);
                }
            }
            self.active_ready = true;
        }
        outcome
    }

    /// The active-set route of a QP in `ε` alone (`min ½zᵀPz + qᵀz` s.t. `Gz ≤ h`, `P = L_PL_Pᵀ`
    /// definite), from the previous answer's active set `A`: the equality-constrained optimum
    ///
    /// ```text
    /// S λ_A = −h_A − Xᵀu,   z = −L_P⁻ᵀ(u + X λ_A),   X = L_P⁻¹G_Aᵀ, S = XᵀX, u = L_P⁻¹q,
    /// ```
    ///
    /// is the program's optimum when `λ_A ≥ 0` and `Gz ≤ h` (the KKT conditions, with `s_A = 0`
    /// and `λ = 0` off `A`), checked to the interior point's tolerance. Otherwise a row with a
    /// negative multiplier leaves `A` or the most violated row joins it, and the pass repeats (at
    /// most `c + 2` passes); `false` when that does not end in an optimum, `A` outgrows `c`
    /// rows or `S` is singular — then the interior point answers. Along a controller's run the
    /// active set rarely changes, so most steps take one pass: one `c×c` triangular solve per
    /// active row instead of an interior point's ~8 factorisations. On success the answer
    /// (`z`, `s = h − Gz`, `λ`) is also the interior point's next warm start.
    fn active_set_solve(&mut self, program: &Program) -> bool {
        let (c, nn) = (self.c, self.nn);
        let q = program.q.as_slice();
        self.ua.copy_from_slice(q);
        forward(&self.pfac, c, &mut self.ua);
        let g = &self.gbuf[..nn * c];
        let h_scale = self.h.iter().filter(|h| h.is_finite()).fold(1f64, |m, h| m.max(h.abs()));
        for pass in 0..c as u32 + 2 {
            let na = self.active.len();
            if na > c {
                return false;
            }
            for (k, &a) in self.active.iter().enumerate() {
                let col = &mut self.xa[k * c..(k + 1) * c];
                col.copy_from_slice(&g[a * c..(a + 1) * c]);
                forward(&self.pfac, c, col);
            }
            let (xa, sa, la) = (&self.xa, &mut self.sa[..na * na], &mut self.la[..na]);
            for j in 0..na {
                let xj = &xa[j * c..(j + 1) * c];
                for i in j..na {
                    sa[j * na + i] = dot(&xa[i * c..(i + 1) * c], xj);
                }
                la[j] = -self.h[self.active[j]] - dot(xj, &self.ua);
            }
            if na > 0 {
                if !cholesky(sa, na) {
                    return false;
                }
                forward(sa, na, la);
                backward(sa, na, la);
            }
            // z = −L_P⁻ᵀ(u + Xλ_A).
            self.z.copy_from_slice(&self.ua);
            for (k, &l) in la.iter().enumerate() {
                axpy(l, &xa[k * c..(k + 1) * c], &mut self.z);
            }
            backward(&self.pfac, c, &mut self.z);
            for z in self.z.iter_mut() {
                *z = -*z;
            }
            // The KKT check: λ_A ≥ 0, s = h − Gz ≥ 0.
            let l_scale = 1f64.max(inf_norm(la));
            let (mut worst_l, mut leave) = (0.0, usize::MAX);
            for (k, &l) in la.iter().enumerate() {
                if l < worst_l {
                    (worst_l, leave) = (l, k);
                }
            }
            // s into scratch (`t`): the previous answer in `*_best` stays the interior point's
            // warm start should this route fail.
            let (mut worst_s, mut join) = (0.0, usize::MAX);
            for (r, ((row, &h), t)) in g.chunks_exact(c).zip(&self.h).zip(self.t.iter_mut()).enumerate() {
                let s = h - dot(row, &self.z);
                *t = s;
                if s < worst_s {
                    (worst_s, join) = (s, r);
                }
            }
            self.iterations = pass + 1;
            // The active rows hold with equality (else S was too ill-conditioned to trust).
            if self.active.iter().any(|&a| self.t[a].abs() > TOL_FEAS * h_scale) {
                return false;
            }
            if worst_l >= -TOL_FEAS * l_scale && worst_s >= -TOL_FEAS * h_scale {
                for (sb, &t) in self.s_best.iter_mut().zip(&self.t) {
                    *sb = t.max(0.0);
                }
                self.lam_best.fill(0.0);
                for (&a, &l) in self.active.iter().zip(la.iter()) {
                    self.lam_best[a] = l.max(0.0);
                    self.s_best[a] = 0.0;
                }
                self.z_best.copy_from_slice(&self.z);
                let pz = program.p.as_slice();
                let quad: f64 = (0..c).map(|j| self.z[j] * dot(&pz[j * c..(j + 1) * c], &self.z)).sum();
                self.best_objective = (0.5 * quad + dot(q, &self.z)).abs().max(1.0);
                return true;
            }
            if worst_l < -TOL_FEAS * l_scale {
                self.active.remove(leave);
            } else if self.active.contains(&join) {
                return false;
            } else {
                self.active.push(join);
            }
        }
        false
    }

    /// Forgets the last answer: the next solve starts cold.
    pub fn forget_warm_point(&mut self) {
        self.warm_ready = false;
        self.face.forget();
        self.active_ready = false;
    }

    /// Copies the iterate into `*_best`, with the objective scale of the gap test.
    fn save_best(&mut self, objective: f64) {
        self.best_objective = objective;
        self.z_best.copy_from_slice(&self.z);
        self.y_best.copy_from_slice(&self.y);
        self.s_best.copy_from_slice(&self.s);
        self.lam_best.copy_from_slice(&self.lam);
        self.best_iteration = Some(self.iterations);
    }

    /// The warm start from the previous answer `(z*, y*, s*, λ*)` (in `*_best`, an iterate, so
    /// strictly inside its cones): `z = z*`, `y = y*`, and the cone parts pushed back inside
    /// along the cones' identity `e` (1 for a nonneg row, `(1, 0, …)` for a cone),
    ///
    /// ```text
    /// s = s* + θ s̄ e,   λ = λ* + θ λ̂ e,
    /// s̄ = (1/K) Σ_k s*_k,0,   λ̂ = max((1/K) Σ_k λ*_k,0, f̄ / (K s̄))
    /// ```
    ///
    /// (`K` cones, `θ` = [`WARM_SHIFT`], `f̄` the objective scale of the gap test at `z*`): on
    /// each side a shift of the size of that side's own iterate, the dual one at least the dual
    /// scale the objective implies (when no constraint binds, `λ* → 0` solve after solve and
    /// would underflow), so that the start's gap `sᵀλ ≥ θ λ̂ Σ_k s*_k,0 ≥ θ f̄`: a modest
    /// complementarity off the boundary, from which the new program's Mehrotra steps start (as
    /// Gondzio's and Yildirim & Wright's warm starts push the previous optimum back into the
    /// interior; a start on the boundary would stall the steps).
    fn warm_point(&mut self) {
        self.z.copy_from_slice(&self.z_best);
        self.y.copy_from_slice(&self.y_best);
        self.s.copy_from_slice(&self.s_best);
        self.lam.copy_from_slice(&self.lam_best);
        let nn = self.nn;
        let k = (nn + self.cones.len()).max(1) as f64;
        let first = |x: &[f64]| x[..nn].iter().sum::<f64>() + self.cones.iter().map(|c| x[c.off]).sum::<f64>();
        let s_bar = first(&self.s) / k;
        let l_bar = first(&self.lam) / k;
        let l_hat = if s_bar > 0.0 { l_bar.max(self.best_objective / (k * s_bar)) } else { l_bar };
        for (s, l) in self.s[..nn].iter_mut().zip(&mut self.lam[..nn]) {
            *s += WARM_SHIFT * s_bar;
            *l += WARM_SHIFT * l_hat;
        }
        for cone in &self.cones {
            self.s[cone.off] += WARM_SHIFT * s_bar;
            self.lam[cone.off] += WARM_SHIFT * l_hat;
        }
    }

    /// The cold start: `[P + GᵀG, Eᵀ; E, 0][z; y] = [−q + Gᵀh; d]`, `s = h − Gz`, `λ = −s`, both
    /// shifted inside; `false` if that system's factorisation fails.
    fn cold_point(&mut self, q: &[f64]) -> bool {
        self.identity_scaling();
        if !self.factor() {
            return false;
        }
        for (r, qi) in self.r1.iter_mut().zip(q) {
            *r = -qi;
        }
        let mut r1 = std::mem::take(&mut self.r1);
        self.gt_mul_add(&self.h, &mut r1);
        self.r1 = r1;
        self.wp.copy_from_slice(&self.d);
        self.saddle_once();
        self.z.copy_from_slice(&self.dz);
        self.y.copy_from_slice(&self.dy);
        let mut s = std::mem::take(&mut self.s);
        self.g_mul(&self.z, &mut s);
        for (si, h) in s.iter_mut().zip(&self.h) {
            *si = h - *si;
        }
        self.s = s;
        for (l, s) in self.lam.iter_mut().zip(&self.s) {
            *l = -s;
        }
        shift_inside(self.nn, &self.cones, &mut self.s);
        shift_inside(self.nn, &self.cones, &mut self.lam);
        true
    }

    /// One interior-point run from the cold start, or with `warm` from the last answer.
    fn run(&mut self, program: &Program, warm: bool) -> Outcome {
        self.iterations = 0;
        self.best_iteration = None;
        let (pm, q) = (&program.p, program.q.as_slice());
        if !self.p_definite {
            return Outcome::NotSolved("P is not positive definite");
        }
        if warm {
            self.warm_point();
        } else if !self.cold_point(q) {
            return Outcome::NotSolved("factorisation of the starting system failed");
        }

        let cert_scale = 1.0 + inf_norm(&self.h).max(inf_norm(&self.d));
        let mut stalls = 0;
        loop {
            let (pobj, scale_p, scale_d) = self.residuals(pm, q);
            let gap: f64 = self.s.iter().zip(&self.lam).map(|(a, b)| a * b).sum();
            let pres = inf_norm(&self.ry).max(inf_norm(&self.rz)) / scale_p;
            let dres = inf_norm(&self.rx) / scale_d;
            if !(pres.is_finite() && dres.is_finite() && gap.is_finite()) {
                return self.best_or("non-finite iterate");
            }
            let dobj = pobj
                + self.y.iter().zip(&self.ry).map(|(a, b)| a * b).sum::<f64>()
                + self.lam.iter().zip(&self.rz).map(|(a, b)| a * b).sum::<f64>()
                - gap;
            let objective = pobj.abs().min(dobj.abs()).max(1.0);
            let within = |tol_feas: f64, tol_gap: f64| {
                pres <= tol_feas && dres <= tol_feas && (gap <= tol_gap || gap <= tol_gap * objective)
            };
            if within(TOL_TARGET, TOL_TARGET) {
                self.save_best(objective);
                return Outcome::Solved;
            }
            if within(TOL_FEAS, TOL_GAP) {
                self.save_best(objective);
            } else if self.best_iteration.is_some() {
                // Past an acceptable iterate the residuals grew: roundoff has the upper hand.
                return self.best_or("");
            }
            if self.best_iteration.is_some_and(|b| self.iterations >= b + EXTRA_ITERATIONS) {
                return self.best_or("");
            }
            if self.iterations >= MAX_ITER {
                return self.best_or("iteration limit");
            }
            // A primal infeasibility certificate: Eᵀy + Gᵀλ ≈ 0 with dᵀy + hᵀλ < 0.
            let cert = -(self.d.iter().zip(&self.y).map(|(a, b)| a * b).sum::<f64>()
                + self.h.iter().zip(&self.lam).map(|(a, b)| a * b).sum::<f64>());
            if cert > 0.0 {
                let mut v = std::mem::take(&mut self.wn);
                v.fill(0.0);
                self.et_mul_add(&self.y, &mut v);
                self.gt_mul_add(&self.lam, &mut v);
                let res = inf_norm(&v);
                self.wn = v;
                if res * cert_scale <= TOL_INFEASIBLE * cert {
                    return Outcome::NotSolved("primal infeasible");
                }
            }
            if !self.nt_scaling() {
                return self.best_or("iterate left the cone");
            }
            if !self.factor() {
                return self.best_or("factorisation failed");
            }
            let mu = if self.degree > 0 { gap / self.degree as f64 } else { 0.0 };
            // Refinement pays only late, where the scaling is far from the identity.
            let refine = gap <= REFINE_BELOW * objective;
            // Predictor: u = −λ̃ (not refined: see REFINEMENT_STEPS).
            for (u, l) in self.u.iter_mut().zip(&self.lt) {
                *u = -l;
            }
            self.direction(pm, false);
            let alpha_a = self.max_step();
            let sigma = (1.0 - alpha_a).powi(3).clamp(0.0, 1.0);
            // Corrector: u = λ̃ \ (−λ̃∘λ̃ − (W⁻¹Δs_a)∘(WΔλ_a) + σμe).
            let nn = self.nn;
            // A nonneg row's (W⁻¹Δs_a)(WΔλ_a) is Δs_aΔλ_a.
            for ((u, &lt), (&ds, &dl)) in
                self.u[..nn].iter_mut().zip(&self.lt[..nn]).zip(self.ds[..nn].iter().zip(&self.dl[..nn]))
            {
                *u = (-(lt * lt) - ds * dl + sigma * mu) / lt;
            }
            for (ci, cone) in self.cones.iter().enumerate() {
                let (o, dim) = (cone.off, cone.dim);
                let wv = &self.w[o..o + dim];
                apply_w_inv(wv, self.eta_inv[ci], &self.ds[o..o + dim], &mut self.wm[o..o + dim]);
                apply_w(wv, self.eta[ci], &self.dl[o..o + dim], &mut self.wm2[o..o + dim]);
                let lt = &self.lt[o..o + dim];
                // b_s into t (scratch), then u = λ̃ \ b_s.
                jordan(lt, lt, &mut self.t[o..o + dim]);
                jordan(&self.wm[o..o + dim], &self.wm2[o..o + dim], &mut self.u[o..o + dim]);
                for r in 0..dim {
                    self.t[o + r] = -self.t[o + r] - self.u[o + r];
                }
                self.t[o] += sigma * mu;
                jordan_solve(lt, &self.t[o..o + dim], &mut self.u[o..o + dim]);
            }
            self.direction(pm, refine);
            let alpha = (STEP_FRACTION * self.max_step()).min(1.0);
            if alpha < MIN_STEP {
                stalls += 1;
                if stalls >= 3 {
                    return self.best_or("stalled");
                }
            }
            for (z, d) in self.z.iter_mut().zip(&self.dz) {
                *z += alpha * d;
            }
            for (y, d) in self.y.iter_mut().zip(&self.dy) {
                *y += alpha * d;
            }
            for (s, d) in self.s.iter_mut().zip(&self.ds) {
                *s += alpha * d;
            }
            for (l, d) in self.lam.iter_mut().zip(&self.dl) {
                *l += alpha * d;
            }
            self.iterations += 1;
        }
    }
}

/// `x₀² − ‖x₁‖²`.
#[inline]
fn soc_det(x: &[f64]) -> f64 {
    x[0] * x[0] - x[1..].iter().map(|v| v * v).sum::<f64>()
}

/// `out = W v`, `W = η W̄` of a cone's scaling point `w̄` (a nonneg row's `W = w` is written
/// out where it is used).
#[inline]
fn apply_w(w: &[f64], eta: f64, v: &[f64], out: &mut [f64]) {
    if w.len() == 3 {
        apply_w_impl(&w[..3], eta, &v[..3], &mut out[..3], 3)
    } else {
        apply_w_impl(w, eta, v, out, w.len())
    }
}

#[inline(always)]
fn apply_w_impl(w: &[f64], eta: f64, v: &[f64], out: &mut [f64], dim: usize) {
    let w1v1: f64 = (1..dim).map(|r| w[r] * v[r]).sum();
    out[0] = eta * (w[0] * v[0] + w1v1);
    let coef = v[0] + w1v1 / (1.0 + w[0]);
    for r in 1..dim {
        out[r] = eta * (v[r] + coef * w[r]);
    }
}

/// `out = W⁻¹ v` of a cone: `W̄⁻¹ = [w̄₀ −w̄₁ᵀ; −w̄₁ I + w̄₁w̄₁ᵀ/(1+w̄₀)]` (a nonneg row's is
/// `v/w`, written out where it is used).
#[inline]
fn apply_w_inv(w: &[f64], eta_inv: f64, v: &[f64], out: &mut [f64]) {
    if w.len() == 3 {
        apply_w_inv_soc(&w[..3], eta_inv, &v[..3], &mut out[..3], 3)
    } else {
        apply_w_inv_soc(w, eta_inv, v, out, w.len())
    }
}

#[inline(always)]
fn apply_w_inv_soc(w: &[f64], eta_inv: f64, v: &[f64], out: &mut [f64], dim: usize) {
    let w1v1: f64 = (1..dim).map(|r| w[r] * v[r]).sum();
    out[0] = (w[0] * v[0] - w1v1) * eta_inv;
    let coef = -v[0] + w1v1 / (1.0 + w[0]);
    for r in 1..dim {
        out[r] = (v[r] + coef * w[r]) * eta_inv;
    }
}

/// Jordan product of a cone, `u∘v = (uᵀv, u₀v₁ + v₀u₁)` (a nonneg row's, `uv`, is written out
/// where it is used).
#[inline]
fn jordan(u: &[f64], v: &[f64], out: &mut [f64]) {
    out[0] = u.iter().zip(v).map(|(a, b)| a * b).sum();
    for r in 1..u.len() {
        out[r] = u[0] * v[r] + v[0] * u[r];
    }
}

/// `x = u \ w`, the solution of `u∘x = w`: `x₀ = (u₀w₀ − u₁ᵀw₁)/det u`, `x₁ = (w₁ − x₀u₁)/u₀`.
#[inline]
fn jordan_solve(u: &[f64], w: &[f64], x: &mut [f64]) {
    let u1w1: f64 = (1..u.len()).map(|r| u[r] * w[r]).sum();
    x[0] = (u[0] * w[0] - u1w1) / soc_det(u);
    for r in 1..u.len() {
        x[r] = (w[r] - x[0] * u[r]) / u[0];
    }
}

/// The largest `α ≤ 1` with `x + αd` in the second-order cone (`x` inside): the smallest
/// positive root of `det(x + αd) = aα² + 2bα + c`.
fn soc_step(x: &[f64], d: &[f64]) -> f64 {
    let a = soc_det(d);
    let b = x[0] * d[0] - (1..x.len()).map(|r| x[r] * d[r]).sum::<f64>();
    let c = soc_det(x).max(0.0);
    let mut alpha: f64 = 1.0;
    // A root is also where x₀ + αd₀ crosses 0 (the apex side); guard it directly.
    if d[0] < 0.0 {
        alpha = alpha.min(-x[0] / d[0]);
    }
    if a == 0.0 {
        if b < 0.0 {
            alpha = alpha.min(-c / (2.0 * b));
        }
        return alpha;
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return alpha;
    }
    let sq = disc.sqrt();
    // Roots (−b ± √disc)/a, computed stably.
    let t = if b >= 0.0 { -b - sq } else { -b + sq };
    for root in [t / a, if t != 0.0 { c / t } else { f64::INFINITY }] {
        if root > 0.0 {
            alpha = alpha.min(root);
        }
    }
    alpha
}

/// `x ← x + (1 + t)e` when `t = −min eigenvalue` shows `x` is not strictly inside.
fn shift_inside(nn: usize, cones: &[Cone], x: &mut [f64]) {
    let mut t = x[..nn].iter().fold(f64::NEG_INFINITY, |t, &v| t.max(-v));
    for cone in cones {
        let o = cone.off;
        t = t.max((1..cone.dim).map(|r| x[o + r] * x[o + r]).sum::<f64>().sqrt() - x[o]);
    }
    if t >= -1e-8 * inf_norm(x).max(1.0) {
        for v in &mut x[..nn] {
            *v += 1.0 + t;
        }
        for cone in cones {
            x[cone.off] += 1.0 + t;
        }
    }
}

#[inline]
fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// In-place Cholesky `A = LLᵀ` of a column-major `n×n` block (lower triangle); `false` if a
/// pivot is not positive and finite.
#[inline(always)]
fn cholesky_impl(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[k * n + j] * a[k * n + j];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut v = a[j * n + i];
            for k in 0..j {
                v -= a[k * n + i] * a[k * n + j];
            }
            a[j * n + i] = v / d;
        }
    }
    true
}

/// `L = Rᵀ` (column-major `len×len`, lower) from the Householder QR of `b` (`rows×len`,
/// column-major, destroyed), so that `bᵀb = LLᵀ`; `false` if `R` is singular (a diagonal entry
/// zero, non-finite, or below 10⁻¹⁵ of the largest) or `rows < len`.
fn householder_factor(b: &mut [f64], rows: usize, len: usize, l: &mut [f64]) -> bool {
    if rows < len {
        return false;
    }
    for j in 0..len {
        let norm = (j..rows).map(|r| b[j * rows + r] * b[j * rows + r]).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if b[j * rows + j] > 0.0 { -norm } else { norm };
        b[j * rows + j] -= alpha;
        let vnorm2: f64 = (j..rows).map(|r| b[j * rows + r] * b[j * rows + r]).sum();
        if vnorm2 > 0.0 {
            for k in j + 1..len {
                let dot: f64 = (j..rows).map(|r| b[j * rows + r] * b[k * rows + r]).sum();
                let f = 2.0 * dot / vnorm2;
                for r in j..rows {
                    b[k * rows + r] -= f * b[j * rows + r];
                }
            }
        }
        b[j * rows + j] = alpha;
    }
    let mut largest: f64 = 0.0;
    for j in 0..len {
        largest = largest.max(b[j * rows + j].abs());
    }
    for j in 0..len {
        let d = b[j * rows + j];
        if !(d.is_finite() && d.abs() > 1e-15 * largest) {
            return false;
        }
        for i in j..len {
            // L(i, j) = R(j, i).
            l[j * len + i] = b[i * rows + j];
        }
        for i in 0..j {
            l[j * len + i] = 0.0;
        }
    }
    true
}

/// `m = bᵀb` (`b` `rows×len` column-major; `m` `len×len` column-major, lower triangle).
#[inline(always)]
fn gram_impl(b: &[f64], rows: usize, len: usize, m: &mut [f64]) {
    for j in 0..len {
        let bj = &b[j * rows..(j + 1) * rows];
        for i in j..len {
            let bi = &b[i * rows..(i + 1) * rows];
            m[j * len + i] = bi.iter().zip(bj).map(|(x, y)| x * y).sum();
        }
    }
}

/// `v ← L⁻¹v` (column-major lower factor).
#[inline(always)]
fn forward_impl(l: &[f64], n: usize, v: &mut [f64]) {
    for j in 0..n {
        v[j] /= l[j * n + j];
        let vj = v[j];
        for i in j + 1..n {
            v[i] -= l[j * n + i] * vj;
        }
    }
}

/// `v ← L⁻ᵀv`.
#[inline(always)]
fn backward_impl(l: &[f64], n: usize, v: &mut [f64]) {
    for j in (0..n).rev() {
        let mut x = v[j];
        for i in j + 1..n {
            x -= l[j * n + i] * v[i];
        }
        v[j] = x / l[j * n + j];
    }
}

/// [`cholesky_impl`], with the size a constant for the 3×3 contact blocks.
#[inline]
fn cholesky(a: &mut [f64], n: usize) -> bool {
    if n == 3 { cholesky_impl(&mut a[..9], 3) } else { cholesky_impl(a, n) }
}

/// [`gram_impl`], with the sizes constant for a contact's 3 columns.
#[inline]
fn gram(b: &[f64], rows: usize, len: usize, m: &mut [f64]) {
    match (rows, len) {
        (4, 3) => gram_impl(&b[..12], 4, 3, &mut m[..9]),
        (5, 3) => gram_impl(&b[..15], 5, 3, &mut m[..9]),
        (6, 3) => gram_impl(&b[..18], 6, 3, &mut m[..9]),
        _ => gram_impl(b, rows, len, m),
    }
}

/// [`forward_impl`], written out for the 3×3 contact blocks (the same operations in the same
/// order).
#[inline(always)]
fn forward(l: &[f64], n: usize, v: &mut [f64]) {
    if let (3, Ok(l), Ok(v)) = (n, <&[f64; 9]>::try_from(&l[..n * n]), <&mut [f64; 3]>::try_from(&mut v[..n])) {
        v[0] /= l[0];
        v[1] = (v[1] - l[1] * v[0]) / l[4];
        v[2] = (v[2] - l[2] * v[0] - l[5] * v[1]) / l[8];
    } else {
        forward_impl(l, n, v)
    }
}

/// [`backward_impl`], written out for the 3×3 contact blocks (the same operations in the same
/// order).
#[inline(always)]
fn backward(l: &[f64], n: usize, v: &mut [f64]) {
    if let (3, Ok(l), Ok(v)) = (n, <&[f64; 9]>::try_from(&l[..n * n]), <&mut [f64; 3]>::try_from(&mut v[..n])) {
        v[2] /= l[8];
        v[1] = (v[1] - l[5] * v[2]) / l[4];
        v[0] = (v[0] - l[1] * v[1] - l[2] * v[2]) / l[0];
    } else {
        backward_impl(l, n, v)
    }
}

/// `aᵀb` (as `a.iter().zip(b)…sum()`), with the length a constant for a contact's 3 columns.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    if let (Ok(a), Ok(b)) = (<&[f64; 3]>::try_from(a), <&[f64; 3]>::try_from(b)) {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    } else {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }
}

/// `out += f a` over the shorter length, with the length a constant for a contact's 3 columns.
#[inline(always)]
fn axpy(f: f64, a: &[f64], out: &mut [f64]) {
    if let (Ok(a), Ok(out)) = (<&[f64; 3]>::try_from(a), <&mut [f64; 3]>::try_from(&mut *out)) {
        for (o, x) in out.iter_mut().zip(a) {
            *o += x * f;
        }
    } else {
        for (o, x) in out.iter_mut().zip(a) {
            *o += x * f;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::optimal::problem::{Cost, GraspModel, OptimalProblem, parallel_jaw_pads};
    use crate::chain::optimal::program::StateTerms;
    use nalgebra::{DMatrix, DVector, Matrix3};

    /// A two-grasp program (c = 6, eight joints with 30 N·m limits, parallel-jaw pads on both
    /// grasps) at a synthetic state that moves with `t`: `H`, `τ_a` and the grasps' share of a
    /// 10 N weight (`ΦY`) change smoothly, `Ψ = [I; −I]`.
    fn program_at(program: &mut Program, t: f64) {
        let h = DMatrix::from_fn(8, 6, |i, j| (((i + 1) * (j + 1)) as f64 * 0.7 + t).sin() * 0.5);
        let tau_a = DVector::from_fn(8, |i, _| 5.0 * ((i as f64) + 2.0 * t).cos());
        let mut psi = DMatrix::zeros(12, 6);
        for i in 0..6 {
            psi[(i, i)] = 1.0;
            psi[(6 + i, i)] = -1.0;
        }
        let phi_y = DVector::from_fn(12, |i, _| match i {
            2 | 8 => -5.0 + t,
            0 => 1.0 + t.sin(),
            _ => 0.0,
        });
        let r_tool = [Matrix3::identity(); 2];
        program.fill(&StateTerms { h: &h, tau_a: &tau_a, psi: &psi, phi_y: &phi_y, r_tool: &r_tool });
    }

    fn pads_program() -> Program {
        let problem = OptimalProblem {
            cost: Cost::Torque { weights: None },
            torque_limits: Some(vec![30.0; 8]),
            grasps: vec![GraspModel::Contacts(parallel_jaw_pads(0.04, 0.015, 0.5, 1.0)); 2],
            eps_lower: None,
            eps_upper: None,
        };
        Program::new(&problem, vec![30.0; 8], vec![1.0 / 900.0; 8], 6, 2)
    }

    /// Along a sequence of nearby programs, the warm-started solve (from the previous answer)
    /// gives the cold solve's `z` (ε, the only part with a unique optimum here, to 1e-7
    /// relative) in fewer iterations; a reset or a failed solve makes the next start cold.
    #[test]
    fn warm_start_gives_the_cold_answer_in_fewer_iterations() {
        let mut program = pads_program();
        let mut warm = Dense::new(&program).expect("the program splits into its groups");
        let mut cold = warm.clone();
        let (mut it_warm, mut it_cold) = (0, 0);
        for step in 0..40 {
            if step == 20 {
                warm.forget_warm_point();
            }
            program_at(&mut program, 0.002 * step as f64);
            assert_eq!(warm.solve(&program, true), Outcome::Solved);
            assert_eq!(cold.solve(&program, false), Outcome::Solved);
            assert_eq!(warm.warm_started, step != 0 && step != 20, "step {step}");
            assert!(!cold.warm_started);
            let (a, b) = (&warm.z[..6], &cold.z[..6]);
            let diff = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
            let size = b.iter().map(|y| y * y).sum::<f64>().sqrt().max(1.0);
            assert!(diff <= 1e-7 * size, "step {step}: ε {a:?} vs {b:?}");
            if warm.warm_started {
                it_warm += warm.iterations;
                it_cold += cold.iterations;
            }
        }
        assert!(2 * it_warm < it_cold + it_cold / 4, "{it_warm} iterations warm against {it_cold} cold");
    }

    /// With rigid grasps the program is a QP in `ε` alone: after the first solve the warm
    /// solves take the active-set route, and give the interior point's answers (cold, every
    /// step) to 1e-9 while the torque limits bind and let go along the way.
    #[test]
    fn the_active_set_route_gives_the_interior_points_answers() {
        let problem = OptimalProblem {
            cost: Cost::Torque { weights: None },
            torque_limits: Some(vec![LIMIT; 8]),
            grasps: vec![GraspModel::rigid(); 2],
            eps_lower: None,
            eps_upper: None,
        };
        const LIMIT: f64 = 4.5;
        let mut program = Program::new(&problem, vec![LIMIT; 8], vec![1.0 / (LIMIT * LIMIT); 8], 6, 2);
        let mut warm = Dense::new(&program).expect("one group");
        assert!(warm.qp_only);
        let mut cold = warm.clone();
        let (mut routed, mut changes, mut binding) = (0, 0, 0);
        let mut last_active: Vec<usize> = Vec::new();
        for step in 0..400 {
            program_at(&mut program, 0.01 * step as f64);
            assert_eq!(cold.solve(&program, false), Outcome::Solved, "step {step}");
            assert_eq!(warm.solve(&program, true), Outcome::Solved, "step {step}");
            assert_eq!(cold.route, SolveRoute::InteriorPoint);
            routed += usize::from(warm.route == SolveRoute::ActiveSet);
            let diff = warm.z.iter().zip(&cold.z).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            let size = cold.z.iter().fold(1.0f64, |m, b| m.max(b.abs()));
            assert!(diff <= 1e-9 * size, "step {step}: {:?} vs {:?}", warm.z, cold.z);
            if warm.route == SolveRoute::ActiveSet {
                binding += usize::from(!warm.active.is_empty());
                changes += usize::from(warm.active != last_active);
                last_active.clone_from(&warm.active);
            }
        }
        eprintln!("{routed} of 400 solves by the active-set route, {binding} with a binding limit, {changes} changes");
        assert!(routed >= 390, "{routed} of 400 solves by the active-set route");
        assert!(binding >= 100 && changes >= 5, "{binding} steps with a binding limit, {changes} changes");
    }

    /// With pad contacts (cones) the warm solves take the face route — Newton's method on the
    /// previous answer's face, with the factors of an earlier solve while they contract — and
    /// give the cold interior point's answers: the same cost and ε to 1e-10 (in the cost's norm)
    /// and a primal point feasible to the solvers' tolerances, while contacts slip and stick
    /// and the face changes along the way (within a solve, or by falling back to the interior
    /// point).
    #[test]
    fn the_face_route_gives_the_interior_points_answers() {
        let mut program = pads_program();
        let mut warm = Dense::new(&program).expect("the program splits into its groups");
        let mut cold = warm.clone();
        let (mut face, mut fallbacks, mut steps, mut factorizations) = (0, 0, 0, 0);
        let mut last_face: Vec<face::ConeFace> = Vec::new();
        let mut face_changes = 0;
        for step in 0..400 {
            program_at(&mut program, 0.004 * step as f64);
            assert_eq!(cold.solve(&program, false), Outcome::Solved, "step {step}");
            assert_eq!(warm.solve(&program, true), Outcome::Solved, "step {step}");
            assert_eq!(cold.route, SolveRoute::InteriorPoint);
            match warm.route {
                SolveRoute::Face => {
                    face += 1;
                    steps += warm.iterations;
                    factorizations += warm.face.factorizations;
                }
                _ => fallbacks += usize::from(step > 0),
            }
            // The same cost, and the same ε in the cost's own norm: `P` has eigenvalues down to
            // 10⁻⁷ (against 2.5·10⁻³) along the way, so ε's flat direction is fixed only to
            // ~10⁻⁶ relative by either solver's tolerances.
            let (cw, cc) = (program.cost_at(&warm.z), program.cost_at(&cold.z));
            assert!((cw - cc).abs() <= 1e-10 * cc.abs(), "step {step} ({:?}): cost {cw} vs {cc}", warm.route);
            let d: Vec<f64> = warm.z[..6].iter().zip(&cold.z[..6]).map(|(x, y)| x - y).collect();
            let energy: f64 = (0..6).map(|i| d[i] * (0..6).map(|j| program.p[(i, j)] * d[j]).sum::<f64>()).sum();
            assert!(
                0.5 * energy <= 1e-10 * cc.abs(),
                "step {step} ({:?}): ε {:?} vs {:?}",
                warm.route,
                &warm.z[..6],
                &cold.z[..6]
            );
            // Every contact force in its cone, every row kept (s = h − Gz).
            let mut s = vec![0.0; warm.h.len()];
            warm.g_mul(&warm.z, &mut s);
            // (Feasible to the solvers' own tolerance, relative to the rows' size.)
            let scale = inf_norm(&warm.h).max(inf_norm(&s)).max(1.0);
            for (r, (si, h)) in s.iter().zip(&warm.h).enumerate().take(warm.nn) {
                assert!(h - si >= -1e-9 * scale, "step {step}: row {r} violated by {}", si - h);
            }
            for cone in &warm.cones {
                let v: Vec<f64> = (0..cone.dim).map(|r| warm.h[cone.off + r] - s[cone.off + r]).collect();
                assert!(v[0] - (v[1] * v[1] + v[2] * v[2]).sqrt() >= -1e-9 * scale, "step {step}: cone {v:?}");
            }
            if warm.route == SolveRoute::Face {
                face_changes += usize::from(!last_face.is_empty() && warm.face.cone_faces() != last_face.as_slice());
                last_face = warm.face.cone_faces().to_vec();
            }
        }
        eprintln!(
            "{face} of 400 solves by the face route in {steps} steps and {factorizations} factorisations; \
             {fallbacks} fell back; {face_changes} face changes between face-route solves"
        );
        assert!(face >= 300 && fallbacks >= 2, "{face} face-route solves, {fallbacks} fell back");
        assert!(steps <= 5 * face && factorizations <= 3 * face, "{steps} steps, {factorizations} factorisations");
    }

    #[test]
    fn nt_scaling_maps_s_and_lambda_to_the_same_point() {
        let s = [2.0, 0.3, -0.5];
        let l = [1.5, -0.7, 0.2];
        let sn = soc_det(&s).sqrt();
        let ln = soc_det(&l).sqrt();
        let dot: f64 = s.iter().zip(&l).map(|(a, b)| a * b).sum::<f64>() / (sn * ln);
        let gamma = ((1.0 + dot) / 2.0).sqrt();
        let w = [
            (s[0] / sn + l[0] / ln) / (2.0 * gamma),
            (s[1] / sn - l[1] / ln) / (2.0 * gamma),
            (s[2] / sn - l[2] / ln) / (2.0 * gamma),
        ];
        let eta = (sn / ln).sqrt();
        let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
        apply_w(&w, eta, &l, &mut a);
        apply_w_inv(&w, 1.0 / eta, &s, &mut b);
        for r in 0..3 {
            assert!((a[r] - b[r]).abs() < 1e-14, "{a:?} vs {b:?}");
        }
        // W⁻¹W = I.
        let v = [0.3, -1.0, 2.0];
        apply_w(&w, eta, &v, &mut a);
        apply_w_inv(&w, 1.0 / eta, &a, &mut b);
        for r in 0..3 {
            assert!((b[r] - v[r]).abs() < 1e-13);
        }
        // u∘(u\w) = w.
        let mut x = [0.0; 3];
        jordan_solve(&l, &v, &mut x);
        jordan(&l, &x, &mut a);
        for r in 0..3 {
            assert!((a[r] - v[r]).abs() < 1e-13);
        }
    }

    #[test]
    fn soc_step_stops_on_the_boundary() {
        let x = [1.0, 0.0, 0.0];
        let d = [0.0, 1.0, 0.0];
        let a = soc_step(&x, &d);
        assert!((a - 1.0).abs() < 1e-15);
        let d = [-1.0, 2.0, 0.0];
        let a = soc_step(&x, &d);
        let p = [x[0] + a * d[0], x[1] + a * d[1]];
        assert!((p[0] - p[1].abs()).abs() < 1e-14 && a < 1.0, "{a}");
    }

    #[test]
    fn cholesky_solves() {
        let mut a = vec![4.0, 2.0, 2.0, 3.0];
        assert!(cholesky(&mut a, 2));
        let mut v = vec![2.0, 1.0];
        forward(&a, 2, &mut v);
        backward(&a, 2, &mut v);
        // [4 2; 2 3] x = [2; 1] → x = [0.5, 0].
        assert!((v[0] - 0.5).abs() < 1e-15 && v[1].abs() < 1e-15);
    }
}
