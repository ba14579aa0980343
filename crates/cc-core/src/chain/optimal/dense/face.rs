//! The face route of a program with cones: Newton's method on the optimality conditions of the
//! previous answer's *face*, from that answer.
//!
//! **Face.** At an optimum every constraint is in one of a few states, read off the previous
//! answer `(s*, λ*)` by comparing each multiplier with its slack (as the active-set route
//! does for rows):
//!
//! | constraint | state | held as |
//! |---|---|---|
//! | nonneg row | inactive (`λ ≤ s`) | `λ = 0` |
//! | nonneg row | active | `g_rᵀz = h_r`, multiplier `λ_r` |
//! | cone | inside (`λ₀ ≤ s₀ − ‖s₁‖`) | `λ = 0` |
//! | cone | apex (`s₀ ≤ λ₀ − ‖λ₁‖`) | `s = h − G_kz = 0`, multiplier `λ_k` (a vector) |
//! | cone | boundary (else) | `ψ(z) = ‖s₁‖ − s₀ = 0`, multiplier `ν ≥ 0`, `λ = ν(1, −ŝ₁)` |
//!
//! A friction cone on its boundary is a contact about to slip (`‖f_t‖ = μ f_n`); its dual
//! `λ = ν(1, −ŝ₁)` is the complementary ray, so `s∘λ = 0` holds exactly on the face. On a fixed
//! face the optimum solves a smooth system of equations: stationarity
//! `Pz + q + Eᵀy + Gᵀλ = 0` (with `λ` as in the table), `Ez = d`, and the face's equalities.
//!
//! **Newton step.** Its linearisation, with `H = P + Σ_boundary ν ∇²ψ`
//! (`∇²ψ = G₁ᵀ(I − ŝ₁ŝ₁ᵀ)G₁/‖s₁‖`, positive semidefinite), keeps the block structure of the
//! interior point's: every face equality touches one group (the `ε` group or one contact), so
//! in each group the step splits along the QR factors of its face rows `C_gᵀ = [Y Z][R; 0]`:
//!
//! ```text
//! Δz_g = Y R⁻ᵀ t_g + Z u_g            (C_g Δz_g = t_g, the face equalities' linearisation)
//! M_g u_g = b_g − (E_gZ)ᵀΔy,   M_g = Zᵀ(H_g + δ_g I)Z,   b_g = −Zᵀ(r_x,g + H_g Y R⁻ᵀ t_g)
//! S Δy = r_y + Σ_g (E_g Y R⁻ᵀ t_g + E_gZ M_g⁻¹ b_g),      S = Σ_g E_gZ M_g⁻¹ (E_gZ)ᵀ
//! R Δμ_g = −Yᵀ(r_x,g + H_g Δz_g + E_gᵀΔy)                 (the face multipliers' steps)
//! ```
//!
//! A contact's force along its own ray (boundary) or in free directions (inside) has no
//! curvature of its own — only the contact balance `E` fixes it — so its groups carry
//! `δ_g = 10⁻⁸ max_i P_ii`: a proximal term that the next Newton iteration's exact residuals
//! correct (each step contracts that part by `δ_g` over the balance's curvature, ~10⁻⁸). Where
//! the split among a pad's corners is not unique the proximal term keeps the previous split.
//!
//! **Factors kept.** The factors (`Q`, `R`, `M_g`, `X_g`, `S` with the `H_g` and `C_g` they came
//! from) outlive the solve. A step with factors of an earlier point — an earlier step, or the
//! previous solve's answer on the same face — is a chord step: the residuals are exact, the
//! matrix is a neighbour's, and its fixed point is the same optimum. Such steps go on while each
//! cuts the residual by [`CHORD_CONTRACTION`]; where one does not, the next step refactors at
//! the current point, and so does the step after a chord step. Along the pads scenario's run
//! (2 ms apart) the previous solve's factors take the residual from 5·10⁻⁵ to 10⁻⁸ in one step
//! (chord steps from there gain ~10⁻³ each, four in all to the target), and one Newton step
//! with new factors from 10⁻⁸ to 10⁻¹⁶: two steps and one factorisation per solve.
//!
//! **Check.** A point whose residuals reach the interior point's target (or its acceptable
//! tolerances where a Newton step gains no more) is the program's optimum when the face holds:
//! inactive rows and inside cones feasible, multipliers `λ_r ≥ 0`, `ν ≥ 0`, an apex's `λ` in
//! its cone, a boundary point off the apex. The worst violation otherwise changes the face — a
//! row that binds or lets go, a contact that starts to slip (inside → boundary, `ν = 0`) or
//! sticks again (boundary → inside), one that lets go (boundary → apex) — and Newton's method
//! goes on from the same point with new factors, at most [`MAX_FACE_CHANGES`] times and
//! [`FACE_ITERATIONS`] steps in all. Past those (or an apex whose multiplier left its cone, a
//! singular factor, a non-finite number) the route gives up: the interior point runs from the
//! same previous answer, and the factors are forgotten.

use super::{Dense, TOL_FEAS, TOL_TARGET, axpy, backward, cholesky, dot, forward, inf_norm};
use crate::chain::optimal::program::Program;
use crate::math::linalg::norm;

/// Steps of one face solve, at most (along the pads scenario's run it takes 2).
pub(super) const FACE_ITERATIONS: u32 = 8;
/// Face changes within one solve, at most (then the interior point answers).
const MAX_FACE_CHANGES: u32 = 3;
/// A step with factors of an earlier point (a chord step) must cut the residual by this much, or
/// the next one refactors (as does the step after any chord step).
const CHORD_CONTRACTION: f64 = 0.01;
/// The proximal term `δ_g` of a contact group, relative to `max_i P_ii`.
const FACE_REGULARIZATION: f64 = 1e-8;

/// The state of a cone on the face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(super) enum ConeFace {
    #[default]
    Inside,
    Boundary,
    Apex,
}

/// A group's length: a contact's 3, known to the compiler (its loops unrolled, its slices'
/// bounds checked once), or any (the `ε` group's).
trait Len: Copy {
    fn get(self) -> usize;
    /// The number of equality rows that touch the group (`ne`): a contact's grasp's 6.
    fn ne(self, ne: usize) -> usize;
}

/// A contact group's length.
#[derive(Debug, Clone, Copy)]
struct Three;

impl Len for Three {
    #[inline(always)]
    fn get(self) -> usize {
        3
    }
    #[inline(always)]
    fn ne(self, ne: usize) -> usize {
        debug_assert_eq!(ne, 6, "a contact's grasp has six balance rows");
        6
    }
}

impl Len for usize {
    #[inline(always)]
    fn get(self) -> usize {
        self
    }
    #[inline(always)]
    fn ne(self, ne: usize) -> usize {
        ne
    }
}

/// The verdict on a converged face point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    Accepted,
    Changed,
    Failed,
}

/// How a violated face condition is mended: a nonneg row made active (`true`) or inactive, a
/// cone moved to another state, or not at all.
#[derive(Debug, Clone, Copy)]
enum Mend {
    Row(usize, bool),
    Cone(usize, ConeFace),
    Fail,
}

/// A face equality of a group: an active nonneg row (its index in `s`), a boundary cone (its
/// index), or one row of an apex cone (cone, row).
#[derive(Debug, Clone, Copy)]
enum FaceRow {
    Row(usize),
    Boundary(usize),
    Apex(usize, usize),
}

/// The face route's layout and scratch, sized once with the solver.
#[derive(Debug, Clone, Default)]
pub(super) struct FaceWork {
    /// Whether each nonneg row is active, and each cone's state.
    active: Vec<bool>,
    cone: Vec<ConeFace>,
    /// `ν` of each boundary cone, and `‖s₁‖`, `ŝ₁` at the current point (`ŝ₁` in `s_hat`, at
    /// the cone's offset).
    nu: Vec<f64>,
    s1_norm: Vec<f64>,
    s_hat: Vec<f64>,
    /// Offset of each group's `len×len` blocks in `hq`, `q`, `r`, `m`, `c`.
    sq_off: Vec<usize>,
    /// The face rows, group by group, each with its index in `dmu` (`rows_off[g] + i`).
    rows: Vec<(FaceRow, usize)>,
    rows_off: Vec<usize>,
    k: Vec<usize>,
    /// Per group: `H_g`, `Q = [Y Z]`, `R`, the Cholesky factor of `M_g` (all column-major) and
    /// the face rows `C_g` (row-major, `k×len`).
    hq: Vec<f64>,
    q: Vec<f64>,
    r: Vec<f64>,
    m: Vec<f64>,
    c: Vec<f64>,
    /// Per group (at its `e_off`): `X_g = L_M⁻¹(E_gZ)ᵀ`, `(len−k)×ne`, column-major.
    x: Vec<f64>,
    /// `t_g` (face rows' right-hand sides) and `Δμ` (at each group's `rows_off`).
    t: Vec<f64>,
    dmu: Vec<f64>,
    /// Per variable (at the group's `start`): `Y R⁻ᵀ t_g`, and `b_g`, `u_g` (first `len − k`).
    dzp: Vec<f64>,
    b: Vec<f64>,
    s: Vec<f64>,
    rhs_y: Vec<f64>,
    /// Whether the factors (`hq` … `s`, `rows`, `k`) are of the current face, and how many
    /// factorisations the last solve made.
    factored: bool,
    pub factorizations: u32,
    /// Householder vectors of one QR (`len×len`) and a column of length `len`.
    house: Vec<f64>,
    col: Vec<f64>,
}

impl FaceWork {
    /// Buffers for `nn` nonneg rows, `cones` cones, `mi` inequality rows, `n` variables, `p`
    /// equality rows, `e_len` entries of `E`'s group blocks and groups of the given lengths.
    pub fn new(nn: usize, cones: usize, mi: usize, n: usize, p: usize, e_len: usize, group_lens: &[usize]) -> Self {
        let mut sq_off = Vec::with_capacity(group_lens.len());
        let mut sq = 0;
        let mut rows_off = Vec::with_capacity(group_lens.len());
        let mut roff = 0;
        for &len in group_lens {
            sq_off.push(sq);
            sq += len * len;
            rows_off.push(roff);
            roff += len;
        }
        let max_len = group_lens.iter().copied().max().unwrap_or(0);
        Self {
            active: vec![false; nn],
            cone: vec![ConeFace::Inside; cones],
            nu: vec![0.0; cones],
            s1_norm: vec![0.0; cones],
            s_hat: vec![0.0; mi],
            sq_off,
            rows: Vec::with_capacity(n),
            rows_off,
            k: vec![0; group_lens.len()],
            hq: vec![0.0; sq],
            q: vec![0.0; sq],
            r: vec![0.0; sq],
            m: vec![0.0; sq],
            c: vec![0.0; sq],
            x: vec![0.0; e_len],
            t: vec![0.0; n],
            dmu: vec![0.0; n],
            dzp: vec![0.0; n],
            b: vec![0.0; n],
            s: vec![0.0; p * p],
            rhs_y: vec![0.0; p],
            factored: false,
            factorizations: 0,
            house: vec![0.0; max_len * max_len],
            col: vec![0.0; max_len],
        }
    }

    /// The state of each cone on the face of the last face solve.
    #[cfg(test)]
    pub fn cone_faces(&self) -> &[ConeFace] {
        &self.cone
    }

    /// Forgets the factors (the next face solve factors afresh).
    pub fn forget(&mut self) {
        self.factored = false;
    }
}

impl Dense {
    /// The face route (module docs): Newton's method on the previous answer's face, from that
    /// answer (in `*_best`); `true` with the optimum in `z` and `*_best` when it converges and
    /// the face holds, `false` (nothing of `*_best` changed) otherwise.
    pub(super) fn face_solve(&mut self, program: &Program) -> bool {
        let mut f = std::mem::take(&mut self.face);
        self.iterations = 0;
        f.factorizations = 0;
        let ok = self.face_newton(program, &mut f);
        if !ok {
            f.factored = false;
        }
        self.face = f;
        ok
    }

    fn face_newton(&mut self, program: &Program, f: &mut FaceWork) -> bool {
        let (nn, c) = (self.nn, self.c);
        // The face of the previous answer (the factors at hand are of that face, or forgotten).
        let mut same = true;
        for r in 0..nn {
            let active = self.lam_best[r] > self.s_best[r];
            same &= f.active[r] == active;
            f.active[r] = active;
        }
        for (ci, cone) in self.cones.iter().enumerate() {
            let (o, dim) = (cone.off, cone.dim);
            let (s, l) = (&self.s_best[o..o + dim], &self.lam_best[o..o + dim]);
            let ds = s[0] - norm(&s[1..]);
            let dl = l[0] - norm(&l[1..]);
            let face = if l[0] <= ds {
                ConeFace::Inside
            } else if s[0] <= dl {
                ConeFace::Apex
            } else {
                ConeFace::Boundary
            };
            same &= f.cone[ci] == face;
            f.cone[ci] = face;
            f.nu[ci] = l[0];
        }
        f.factored &= same;
        self.z.copy_from_slice(&self.z_best);
        self.y.copy_from_slice(&self.y_best);
        self.lam.copy_from_slice(&self.lam_best);
        let (pm, q) = (&program.p, program.q.as_slice());
        let p_max = (0..c).map(|i| pm[(i, i)]).fold(0.0f64, f64::max);
        let delta = FACE_REGULARIZATION * p_max;
        if !(delta > 0.0 && delta.is_finite()) {
            return false;
        }
        let (mut steps, mut previous, mut fresh, mut changes) = (0, f64::INFINITY, false, 0);
        loop {
            // s = h − Gz (Gz kept in rz for the residuals), the boundary cones' ŝ₁ and
            // λ = ν(1, −ŝ₁), λ = 0 off the face.
            let mut gz = std::mem::take(&mut self.rz);
            self.g_mul(&self.z, &mut gz);
            for ((si, h), g) in self.s.iter_mut().zip(&self.h).zip(&gz) {
                *si = h - g;
            }
            self.rz = gz;
            for r in 0..nn {
                if !f.active[r] {
                    self.lam[r] = 0.0;
                }
            }
            for (ci, cone) in self.cones.iter().enumerate() {
                let (o, dim) = (cone.off, cone.dim);
                match f.cone[ci] {
                    ConeFace::Inside => self.lam[o..o + dim].fill(0.0),
                    ConeFace::Apex => {}
                    ConeFace::Boundary => {
                        let sn = norm(&self.s[o + 1..o + dim]);
                        if !(sn > 0.0 && sn.is_finite()) {
                            return false;
                        }
                        f.s1_norm[ci] = sn;
                        f.s_hat[o] = 0.0;
                        self.lam[o] = f.nu[ci];
                        for r in 1..dim {
                            f.s_hat[o + r] = self.s[o + r] / sn;
                            self.lam[o + r] = -f.nu[ci] * f.s_hat[o + r];
                        }
                    }
                }
            }
            // Residuals: r_x = Pz + q + Eᵀy + Gᵀλ, r_y = Ez − d, and the face rows' t (the
            // step's right-hand sides: C Δz = t).
            let (_, scale_p, scale_d) = self.residuals_after_gz(pm, q);
            let mut worst_face: f64 = 0.0;
            for r in 0..nn {
                if f.active[r] {
                    worst_face = worst_face.max(self.s[r].abs());
                }
            }
            for (ci, cone) in self.cones.iter().enumerate() {
                let (o, dim) = (cone.off, cone.dim);
                match f.cone[ci] {
                    ConeFace::Inside => {}
                    ConeFace::Apex => worst_face = worst_face.max(inf_norm(&self.s[o..o + dim])),
                    ConeFace::Boundary => worst_face = worst_face.max((f.s1_norm[ci] - self.s[o]).abs()),
                }
            }
            let pres = inf_norm(&self.ry).max(worst_face) / scale_p;
            let dres = inf_norm(&self.rx) / scale_d;
            let res = pres.max(dres);
            if !res.is_finite() {
                return false;
            }
            // As the interior point: on to TOL_TARGET while the steps gain, an acceptable point
            // (TOL_FEAS) where roundoff stops them — a Newton step (fresh factors) that did not
            // gain a factor CHORD_CONTRACTION; a slow chord step refactors instead. The
            // acceptable tolerances alone would leave ε 10⁻⁶ off (relative) where the system is
            // ill-conditioned.
            let stalled = (fresh && res > CHORD_CONTRACTION * previous) || steps == FACE_ITERATIONS;
            if res <= TOL_TARGET || (res <= TOL_FEAS && stalled) {
                match self.face_accept(program, f, scale_p, scale_d) {
                    Verdict::Accepted => return true,
                    Verdict::Failed => return false,
                    Verdict::Changed => {
                        changes += 1;
                        if changes > MAX_FACE_CHANGES {
                            return false;
                        }
                        (previous, fresh) = (f64::INFINITY, false);
                        continue;
                    }
                }
            }
            if steps == FACE_ITERATIONS {
                return false;
            }
            // The factors at hand (the previous solve's, or an earlier step's) for one step, if
            // the last step with them gained a factor CHORD_CONTRACTION; then new ones: a chord
            // step takes the previous solve's answer from 5·10⁻⁵ to 10⁻⁸ along the pads run, a
            // Newton step from there to 10⁻¹⁶, where further chord steps gain only ~10⁻³ each.
            fresh = !f.factored || res > CHORD_CONTRACTION * previous || (steps > 0 && !fresh);
            if fresh {
                if !self.face_factor(pm, f, delta) {
                    return false;
                }
                f.factorizations += 1;
            }
            self.face_apply(f);
            steps += 1;
            self.iterations = steps;
            previous = res;
        }
    }

    /// Factors the Newton system of the face at the current point (module docs): per group
    /// `H_g`, the face rows `C_g` and their QR factors, `M_g = L_ML_Mᵀ` and `X_g`, then `S`;
    /// `false` if a group has more independent face rows than variables or a factor is singular.
    fn face_factor(&mut self, pm: &nalgebra::DMatrix<f64>, f: &mut FaceWork, delta: f64) -> bool {
        f.factored = false;
        let p = self.eq_rows.len();
        f.s.fill(0.0);
        f.rows.clear();
        for gi in 0..self.groups.len() {
            let ok = match self.groups[gi].len {
                3 => self.factor_group(pm, f, delta, gi, Three),
                len => self.factor_group(pm, f, delta, gi, len),
            };
            if !ok {
                return false;
            }
        }
        if p > 0 {
            for a in 0..p {
                for bb in a + 1..p {
                    f.s[a * p + bb] = f.s[bb * p + a];
                }
            }
            if !cholesky(&mut f.s, p) {
                return false;
            }
        }
        f.factored = true;
        true
    }

    /// Group `gi`'s part of [`Dense::face_factor`]: `H_g`, `C_g`, their QR, `M_g`, `X_g` and its
    /// terms of `S`; `false` as there.
    #[inline(always)]
    fn factor_group<L: Len>(&self, pm: &nalgebra::DMatrix<f64>, f: &mut FaceWork, delta: f64, gi: usize, l: L) -> bool {
        let p = self.eq_rows.len();
        let g = self.groups[gi];
        let (len, ne) = (l.get(), l.ne(g.ne));
        let sq = f.sq_off[gi];
        let is_eps = gi == 0 && self.c > 0 && g.start == 0;
        // H_g.
        let hq = &mut f.hq[sq..sq + len * len];
        hq.fill(0.0);
        if is_eps {
            for j in 0..len {
                for i in 0..len {
                    hq[j * len + i] = pm[(i, j)];
                }
            }
        }
        // Face rows C_g (row-major).
        let roff = f.rows_off[gi];
        let mut k = 0;
        for i in 0..g.nn_rows {
            let r = g.nn_off + i;
            if f.active[r] {
                if k == len {
                    return false;
                }
                let row = &self.gbuf[g.nn_g + i * len..g.nn_g + (i + 1) * len];
                f.c[sq + k * len..sq + (k + 1) * len].copy_from_slice(row);
                f.rows.push((FaceRow::Row(r), roff + k));
                k += 1;
            }
        }
        for (ci, cone) in self.cones.iter().enumerate() {
            if cone.group != gi {
                continue;
            }
            let (o, dim) = (cone.off, cone.dim);
            let block = &self.gbuf[cone.g_off..cone.g_off + dim * len];
            match f.cone[ci] {
                ConeFace::Inside => {}
                ConeFace::Apex => {
                    for r in 0..dim {
                        if k == len {
                            return false;
                        }
                        f.c[sq + k * len..sq + (k + 1) * len].copy_from_slice(&block[r * len..(r + 1) * len]);
                        f.rows.push((FaceRow::Apex(ci, r), roff + k));
                        k += 1;
                    }
                }
                ConeFace::Boundary => {
                    if k == len {
                        return false;
                    }
                    // ∇ψ = Gᵀ(1, −ŝ₁).
                    let crow = &mut f.c[sq + k * len..sq + (k + 1) * len];
                    crow.copy_from_slice(&block[..len]);
                    for r in 1..dim {
                        axpy(-f.s_hat[o + r], &block[r * len..(r + 1) * len], crow);
                    }
                    f.rows.push((FaceRow::Boundary(ci), roff + k));
                    k += 1;
                    // H_g += ν/‖s₁‖ (G₁ᵀG₁ − (G₁ᵀŝ₁)(G₁ᵀŝ₁)ᵀ).
                    let w = f.nu[ci] / f.s1_norm[ci];
                    let col = &mut f.col[..len];
                    col.fill(0.0);
                    for r in 1..dim {
                        axpy(f.s_hat[o + r], &block[r * len..(r + 1) * len], col);
                    }
                    for r in 1..dim {
                        let gr = &block[r * len..(r + 1) * len];
                        for j in 0..len {
                            for i in 0..len {
                                hq[j * len + i] += w * gr[i] * gr[j];
                            }
                        }
                    }
                    for j in 0..len {
                        for i in 0..len {
                            hq[j * len + i] -= w * col[i] * col[j];
                        }
                    }
                }
            }
        }
        f.k[gi] = k;
        // C_gᵀ = Q[R; 0].
        if !qr_full(
            &f.c[sq..sq + k * len],
            len,
            k,
            &mut f.q[sq..sq + len * len],
            &mut f.r[sq..sq + len * len],
            &mut f.house,
        ) {
            return false;
        }
        let qg = &f.q[sq..sq + len * len];
        // M_g = Zᵀ(H_g + δI)Z.
        let mdim = len - k;
        let hq = &f.hq[sq..sq + len * len];
        let reg = if is_eps { 0.0 } else { delta };
        let m = &mut f.m[sq..sq + mdim * mdim];
        for a in 0..mdim {
            // H z_a (H symmetric, column-major), then z_bᵀ(H z_a) for b ≥ a.
            let za = &qg[(k + a) * len..(k + a + 1) * len];
            let hza = &mut f.col[..len];
            hza.fill(0.0);
            for j in 0..len {
                axpy(za[j], &hq[j * len..(j + 1) * len], hza);
            }
            for bb in a..mdim {
                let v = dot(&qg[(k + bb) * len..(k + bb + 1) * len], hza) + if a == bb { reg } else { 0.0 };
                m[a * mdim + bb] = v;
                m[bb * mdim + a] = v;
            }
        }
        if mdim > 0 && !cholesky(m, mdim) {
            return false;
        }
        // X_g = L_M⁻¹(E_gZ)ᵀ, S += X_gᵀX_g.
        let m = &f.m[sq..sq + mdim * mdim];
        for e in 0..ne {
            let erow = &self.ebuf[g.e_off + e * len..g.e_off + (e + 1) * len];
            let xcol = &mut f.x[g.e_off + e * mdim..g.e_off + (e + 1) * mdim];
            for a in 0..mdim {
                xcol[a] = dot(erow, &qg[(k + a) * len..(k + a + 1) * len]);
            }
            forward(m, mdim, xcol);
        }
        for a in 0..ne {
            let xa = &f.x[g.e_off + a * mdim..g.e_off + (a + 1) * mdim];
            for bb in a..ne {
                let xb = &f.x[g.e_off + bb * mdim..g.e_off + (bb + 1) * mdim];
                f.s[(g.e0 + bb) * p + g.e0 + a] += dot(xa, xb);
            }
        }
        true
    }

    /// One step with the factors at hand (of this point: Newton's step; of an earlier one, or of
    /// the previous solve's answer: a chord step), applied in full.
    fn face_apply(&mut self, f: &mut FaceWork) {
        let p = self.eq_rows.len();
        // The face rows' right-hand sides at the current point: C Δz = t.
        for &(row, i) in &f.rows {
            f.t[i] = match row {
                FaceRow::Row(r) => self.s[r],
                FaceRow::Apex(ci, r) => self.s[self.cones[ci].off + r],
                FaceRow::Boundary(ci) => self.s[self.cones[ci].off] - f.s1_norm[ci],
            };
        }
        f.rhs_y.copy_from_slice(&self.ry);
        for gi in 0..self.groups.len() {
            match self.groups[gi].len {
                3 => self.apply_down(f, gi, Three),
                len => self.apply_down(f, gi, len),
            }
        }
        if p > 0 {
            self.dy.copy_from_slice(&f.rhs_y);
            forward(&f.s, p, &mut self.dy);
            backward(&f.s, p, &mut self.dy);
        }
        // Back in each group: u_g, Δz_g, Δμ_g.
        for gi in 0..self.groups.len() {
            match self.groups[gi].len {
                3 => self.apply_up(f, gi, Three),
                len => self.apply_up(f, gi, len),
            }
        }
        // The full step.
        for (z, d) in self.z.iter_mut().zip(&self.dz) {
            *z += d;
        }
        if p > 0 {
            for (y, d) in self.y.iter_mut().zip(&self.dy) {
                *y += d;
            }
        }
        for &(row, i) in &f.rows {
            let d = f.dmu[i];
            match row {
                FaceRow::Row(r) => self.lam[r] += d,
                FaceRow::Boundary(ci) => f.nu[ci] += d,
                FaceRow::Apex(ci, r) => self.lam[self.cones[ci].off + r] += d,
            }
        }
    }

    /// Group `gi`'s part of a step before `Δy`: `Δz_p = Y R⁻ᵀt`, `L_M⁻¹b_g` and its terms of
    /// the right-hand side of `S Δy` (a contact's length known to the compiler, [`Three`]).
    #[inline(always)]
    fn apply_down<L: Len>(&self, f: &mut FaceWork, gi: usize, l: L) {
        let g = self.groups[gi];
        let ne = l.ne(g.ne);
        let (len, k, sq, roff) = (l.get(), f.k[gi], f.sq_off[gi], f.rows_off[gi]);
        let mdim = len - k;
        let (qg, rg, m, hq) =
            (&f.q[sq..sq + len * len], &f.r[sq..sq + len * len], &f.m[sq..sq + mdim * mdim], &f.hq[sq..sq + len * len]);
        // Δz_p = Y R⁻ᵀ t.
        let w = &mut f.col[..len];
        w[..k].copy_from_slice(&f.t[roff..roff + k]);
        for i in 0..k {
            let mut v = w[i];
            for j in 0..i {
                v -= rg[i * len + j] * w[j];
            }
            w[i] = v / rg[i * len + i];
        }
        let dzp = &mut f.dzp[g.start..g.start + len];
        dzp.fill(0.0);
        for j in 0..k {
            axpy(w[j], &qg[j * len..(j + 1) * len], dzp);
        }
        // b_g = −Zᵀ(r_x,g + H_gΔz_p), then L_M⁻¹b_g.
        let hd = &mut f.col[..len];
        hd.copy_from_slice(&self.rx[g.start..g.start + len]);
        for j in 0..len {
            axpy(dzp[j], &hq[j * len..(j + 1) * len], hd);
        }
        let b = &mut f.b[g.start..g.start + mdim];
        for a in 0..mdim {
            b[a] = -dot(&qg[(k + a) * len..(k + a + 1) * len], hd);
        }
        forward(m, mdim, b);
        // rhs_y += E_gΔz_p + X_gᵀL_M⁻¹b_g.
        for e in 0..ne {
            let erow = &self.ebuf[g.e_off + e * len..g.e_off + (e + 1) * len];
            let xcol = &f.x[g.e_off + e * mdim..g.e_off + (e + 1) * mdim];
            f.rhs_y[g.e0 + e] += dot(erow, dzp) + dot(xcol, b);
        }
    }

    /// Group `gi`'s part of a step after `Δy`: `u_g`, `Δz_g` and the face multipliers' `Δμ_g`.
    #[inline(always)]
    fn apply_up<L: Len>(&mut self, f: &mut FaceWork, gi: usize, l: L) {
        let g = self.groups[gi];
        let ne = l.ne(g.ne);
        let (len, k, sq, roff) = (l.get(), f.k[gi], f.sq_off[gi], f.rows_off[gi]);
        let mdim = len - k;
        let (qg, rg, m) = (&f.q[sq..sq + len * len], &f.r[sq..sq + len * len], &f.m[sq..sq + mdim * mdim]);
        // u = L_M⁻ᵀ(L_M⁻¹b − X_gΔy).
        let u = &mut f.b[g.start..g.start + mdim];
        for e in 0..ne {
            axpy(-self.dy[g.e0 + e], &f.x[g.e_off + e * mdim..g.e_off + (e + 1) * mdim], u);
        }
        backward(m, mdim, u);
        let dz = &mut self.dz[g.start..g.start + len];
        dz.copy_from_slice(&f.dzp[g.start..g.start + len]);
        for a in 0..mdim {
            axpy(u[a], &qg[(k + a) * len..(k + a + 1) * len], dz);
        }
        if k == 0 {
            return;
        }
        // w = −(r_x,g + H_gΔz_g + E_gᵀΔy); R Δμ = Yᵀw.
        let hq = &f.hq[sq..sq + len * len];
        let w = &mut f.col[..len];
        for (wi, r) in w.iter_mut().zip(&self.rx[g.start..g.start + len]) {
            *wi = -r;
        }
        for j in 0..len {
            axpy(-dz[j], &hq[j * len..(j + 1) * len], w);
        }
        for e in 0..ne {
            axpy(-self.dy[g.e0 + e], &self.ebuf[g.e_off + e * len..g.e_off + (e + 1) * len], w);
        }
        let dmu = &mut f.dmu[roff..roff + k];
        for i in (0..k).rev() {
            let mut v = dot(&qg[i * len..(i + 1) * len], w);
            for j in i + 1..k {
                v -= rg[j * len + i] * dmu[j];
            }
            dmu[i] = v / rg[i * len + i];
        }
    }

    /// The checks of a converged face point (module docs). When they hold the answer is stored
    /// as the interior point's would be (`z`, and `*_best` for the next warm start); when the
    /// worst violation can be mended by a face change — a row that binds or lets go, a contact
    /// that starts to slip (inside → boundary) or sticks again (boundary → inside, its `ν < 0`),
    /// one that lets go (boundary → apex) — the face changes (`Changed`) and Newton's method
    /// goes on from this point.
    fn face_accept(&mut self, program: &Program, f: &mut FaceWork, scale_p: f64, scale_d: f64) -> Verdict {
        let nn = self.nn;
        let (tol_s, tol_l) = (TOL_FEAS * scale_p, TOL_FEAS * scale_d);
        // The worst violation, relative to its tolerance, and its mend.
        let (mut worst, mut mend) = (1.0, None);
        let mut consider = |v: f64, tol: f64, m: Mend| {
            if v > worst * tol {
                worst = v / tol;
                mend = Some(m);
            }
        };
        for r in 0..nn {
            if f.active[r] {
                consider(-self.lam[r], tol_l, Mend::Row(r, false));
            } else {
                consider(-self.s[r], tol_s, Mend::Row(r, true));
            }
        }
        for (ci, cone) in self.cones.iter().enumerate() {
            let (o, dim) = (cone.off, cone.dim);
            match f.cone[ci] {
                ConeFace::Inside => {
                    consider(norm(&self.s[o + 1..o + dim]) - self.s[o], tol_s, Mend::Cone(ci, ConeFace::Boundary))
                }
                ConeFace::Apex => consider(norm(&self.lam[o + 1..o + dim]) - self.lam[o], tol_l, Mend::Fail),
                ConeFace::Boundary => {
                    consider(-f.nu[ci], tol_l, Mend::Cone(ci, ConeFace::Inside));
                    if self.s[o] <= 0.0 {
                        consider(f64::INFINITY, 1.0, Mend::Cone(ci, ConeFace::Apex));
                    }
                }
            }
        }
        match mend {
            None => {}
            Some(Mend::Fail) => return Verdict::Failed,
            Some(Mend::Row(r, active)) => {
                f.active[r] = active;
                self.lam[r] = 0.0;
                f.factored = false;
                return Verdict::Changed;
            }
            Some(Mend::Cone(ci, face)) => {
                let o = self.cones[ci].off;
                let dim = self.cones[ci].dim;
                match face {
                    ConeFace::Apex => {
                        // Its multiplier starts from the boundary's, ν(1, −ŝ₁).
                        for r in 0..dim {
                            self.lam[o + r] = if r == 0 { f.nu[ci] } else { -f.nu[ci] * f.s_hat[o + r] };
                        }
                    }
                    _ => f.nu[ci] = 0.0,
                }
                if face == ConeFace::Boundary && norm(&self.s[o + 1..o + dim]) == 0.0 {
                    return Verdict::Failed;
                }
                f.cone[ci] = face;
                f.factored = false;
                return Verdict::Changed;
            }
        }
        // The answer, on its face exactly.
        for r in 0..nn {
            if f.active[r] {
                self.s_best[r] = 0.0;
                self.lam_best[r] = self.lam[r].max(0.0);
            } else {
                self.s_best[r] = self.s[r].max(0.0);
                self.lam_best[r] = 0.0;
            }
        }
        for (ci, cone) in self.cones.iter().enumerate() {
            let (o, dim) = (cone.off, cone.dim);
            let (sb, lb) = (&mut self.s_best[o..o + dim], &mut self.lam_best[o..o + dim]);
            match f.cone[ci] {
                ConeFace::Inside => {
                    sb.copy_from_slice(&self.s[o..o + dim]);
                    lb.fill(0.0);
                }
                ConeFace::Apex => {
                    sb.fill(0.0);
                    lb.copy_from_slice(&self.lam[o..o + dim]);
                }
                ConeFace::Boundary => {
                    let nu = f.nu[ci].max(0.0);
                    sb.copy_from_slice(&self.s[o..o + dim]);
                    sb[0] = f.s1_norm[ci];
                    lb[0] = nu;
                    for (l, sh) in lb[1..].iter_mut().zip(&f.s_hat[o + 1..o + dim]) {
                        *l = -nu * sh;
                    }
                }
            }
        }
        self.z_best.copy_from_slice(&self.z);
        self.y_best.copy_from_slice(&self.y);
        let c = self.c;
        let pz = program.p.as_slice();
        let quad: f64 = (0..c).map(|j| self.z[j] * dot(&pz[j * c..(j + 1) * c], &self.z[..c])).sum();
        self.best_objective = (0.5 * quad + dot(&program.q, &self.z)).abs().max(1.0);
        Verdict::Accepted
    }
}

/// The full QR of `Aᵀ` for a row-major `k×len` block `A` (`k ≤ len`): `Aᵀ = Q[R; 0]`, `Q`
/// (`len×len`, column-major, orthogonal) and `R` (`k×k` upper, column-major with stride `len`),
/// by Householder reflections (`house`: `len×len` scratch); `false` if `A`'s rows are
/// (numerically) dependent.
fn qr_full(a: &[f64], len: usize, k: usize, q: &mut [f64], r: &mut [f64], house: &mut [f64]) -> bool {
    // Work on Aᵀ column-major (len×k): column j is row j of A, into r's storage (stride len).
    r[..k * len].copy_from_slice(&a[..k * len]);
    let scale = inf_norm(&r[..k * len]).max(f64::MIN_POSITIVE);
    for j in 0..k {
        let v = &mut house[j * len..(j + 1) * len];
        v.fill(0.0);
        let x = &r[j * len + j..(j + 1) * len];
        let xn = norm(x);
        if xn <= 1e-12 * scale {
            return false;
        }
        let alpha = if x[0] > 0.0 { -xn } else { xn };
        v[j..].copy_from_slice(x);
        v[j] -= alpha;
        let beta = dot(&v[j..], &v[j..]);
        // Apply I − 2vvᵀ/β to columns j..k.
        for col in j..k {
            let cj = &mut r[col * len..(col + 1) * len];
            let f = 2.0 * dot(&v[j..], &cj[j..]) / beta;
            for i in j..len {
                cj[i] -= f * v[i];
            }
        }
    }
    // Q = H_0 ⋯ H_{k−1} I.
    q[..len * len].fill(0.0);
    for i in 0..len {
        q[i * len + i] = 1.0;
    }
    for j in (0..k).rev() {
        let v = &house[j * len..(j + 1) * len];
        let beta = dot(&v[j..], &v[j..]);
        for col in 0..len {
            let qc = &mut q[col * len..(col + 1) * len];
            let f = 2.0 * dot(&v[j..], &qc[j..]) / beta;
            for i in j..len {
                qc[i] -= f * v[i];
            }
        }
    }
    true
}
