//! `closedchain.Distribution`: the designer's choice of load distribution (report eq. 9–31 and
//! DESIGN §4) — which Φ, which basis Ψ of null(L) and an optional constant post-multiplier of Ψ.
//!
//! A `Distribution` is a recipe, resolved into a [`DistributionSpec`] when a chain is built:
//! Example 1 needs the number of arms k, the non-squeezing split needs the object's mass and
//! inertia and, without explicit shares, the grasp points. Everything that can be checked
//! without the chain is checked at construction (`ValueError` with the core's reason); the rest
//! when the chain is built.

use nalgebra::{DMatrix, Matrix3, Vector3};
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use cc_core::chain::distribution::centroid_shares;
use cc_core::{DistributionSpec, Grasp, LoadDistribution, NullBasis};

use crate::convert::{matrix, matrix3, to_py_matrix, to_py_vector, vector_any};
use crate::errors::Error;
use crate::object::g;

/// How Φ is chosen, before the chain is known.
#[derive(Debug, Clone, PartialEq)]
enum Rule {
    /// Example 1 (eq. 21–24): arm 1 carries everything.
    Example1,
    /// Example 2 (eq. 25–28) generalised: `Φ = [c_1 L_1⁻¹; …; c_k L_k⁻¹]`.
    Example2(Vec<f64>),
    /// Example 3 (eq. 29–31), Moore–Penrose; `alias` is the constructor's name, for repr.
    MoorePenrose { alias: &'static str },
    /// The weighted split with virtual masses `s_i m_c` and inertias `s_i K_body`; shares from
    /// the grasp geometry (`centroid_shares`) when `None`.
    NonSqueezing(Option<Vec<f64>>),
    /// The weighted family with explicit virtual masses and inertias (object axes).
    Weighted { masses: Vec<f64>, inertias: Vec<Matrix3<f64>> },
    /// The general family of eq. (20) with constant β.
    Beta(DMatrix<f64>),
}

/// A load distribution: the rule for Φ (eq. 14–31 or the weighted family), the basis Ψ of
/// null(L) (eq. 13 or eq. 21) and an optional constant post-multiplier Q (Ψ ← ΨQ). Only ε and
/// conditioning depend on it; q̈ and the true contact wrenches do not.
#[pyclass(frozen, module = "closedchain._native", name = "Distribution")]
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution {
    rule: Rule,
    psi: NullBasis,
    psi_post: Option<DMatrix<f64>>,
}

/// A distribution that resolves to `spec`, with the warnings it raised.
pub struct Resolved {
    pub spec: DistributionSpec,
    pub recipe: Distribution,
    pub warnings: Vec<String>,
}

fn psi_name(p: NullBasis) -> &'static str {
    match p {
        NullBasis::Eq13 => "eq13",
        NullBasis::Eq21 => "eq21",
    }
}

fn parse_psi(psi: &str) -> PyResult<NullBasis> {
    match psi.to_ascii_lowercase().as_str() {
        "eq13" => Ok(NullBasis::Eq13),
        "eq21" => Ok(NullBasis::Eq21),
        _ => Err(Error::value(format!(
            "psi: expected 'eq13' (Ψ = [−L_1⁻¹; L_2⁻¹]) or 'eq21' (Ψ = [−L_1⁻¹L_2; I]), got {psi:?}"
        ))
        .into()),
    }
}

/// The core's reason as a `ValueError`.
fn invalid(e: cc_core::ModelError) -> PyErr {
    Error::value(e.to_string()).into()
}

impl Distribution {
    /// Builds and checks a distribution; `k` is the number of arms when the rule implies it.
    fn build(rule: Rule, psi: &str, psi_post: Option<&Bound<'_, PyAny>>, k: Option<usize>) -> PyResult<Self> {
        let psi = parse_psi(psi)?;
        let psi_post = psi_post.map(|q| matrix("psi_post", q, None, None)).transpose()?;
        let mut k = k;
        if let Some(q) = &psi_post {
            let (r, c) = q.shape();
            let ok = r == c && r % 6 == 0 && r >= 6;
            let k_q = r / 6 + 1;
            if !ok || k.is_some_and(|k| k != k_q) {
                let want = k.map_or_else(|| "6(k−1)×6(k−1)".to_string(), |k| format!("{0}×{0}", 6 * (k - 1)));
                return Err(Error::value(format!("psi_post: expected a {want} matrix (Ψ ← ΨQ), got {r}×{c}")).into());
            }
            k = Some(k_q);
        }
        let d = Self { rule, psi, psi_post };
        if let Some(k) = k {
            // Everything the core can check without the object and grasps.
            let placeholder = Matrix3::identity();
            let spec = d.spec_with(k, 1.0, &placeholder, None);
            spec.validate(k).map_err(invalid)?;
        }
        Ok(d)
    }

    /// Example 3 (Moore–Penrose), the chain's default.
    pub fn default_example3() -> Self {
        Self { rule: Rule::MoorePenrose { alias: "example3" }, psi: NullBasis::Eq13, psi_post: None }
    }

    /// The recipe of a resolved core spec (e.g. a scenario's): Example 1 when Φ puts the whole
    /// load on arm 1 with Ψ of eq. (21), Example 2 for other shares, Moore–Penrose, the weighted
    /// family (a scenario's non-squeezing split is one), or β.
    pub fn from_spec(spec: &DistributionSpec) -> Self {
        let rule = match &spec.phi {
            LoadDistribution::Shares(c)
                if spec.psi == NullBasis::Eq21 && c.first() == Some(&1.0) && c[1..].iter().all(|x| *x == 0.0) =>
            {
                Rule::Example1
            }
            LoadDistribution::Shares(c) => Rule::Example2(c.clone()),
            LoadDistribution::MoorePenrose => Rule::MoorePenrose { alias: "example3" },
            LoadDistribution::Weighted { masses, inertias } => {
                Rule::Weighted { masses: masses.clone(), inertias: inertias.clone() }
            }
            LoadDistribution::Beta(b) => Rule::Beta(b.clone()),
        };
        Self { rule, psi: spec.psi, psi_post: spec.psi_post.clone() }
    }

    /// `Distribution.example2([0.3, 0.7], psi='eq21')`.
    pub fn repr(&self) -> String {
        let mut args: Vec<String> = match &self.rule {
            Rule::Example2(c) | Rule::NonSqueezing(Some(c)) => vec![list(c)],
            Rule::Weighted { masses, .. } => vec![list(masses), format!("inertias=<{}×3×3>", masses.len())],
            Rule::Beta(b) => vec![format!("beta=<{}×{}>", b.nrows(), b.ncols())],
            _ => vec![],
        };
        if self.psi != self.default_psi() {
            args.push(format!("psi='{}'", psi_name(self.psi)));
        }
        if let Some(q) = &self.psi_post {
            args.push(format!("psi_post=<{}×{}>", q.nrows(), q.ncols()));
        }
        format!("Distribution.{}({})", self.kind_name(), args.join(", "))
    }

    fn default_psi(&self) -> NullBasis {
        if matches!(self.rule, Rule::Example1) { NullBasis::Eq21 } else { NullBasis::Eq13 }
    }

    /// The spec for `k` arms and an object of `mass`, `inertia`; `shares` replaces missing
    /// non-squeezing shares (equal shares when `None`: only used for checks).
    fn spec_with(&self, k: usize, mass: f64, inertia: &Matrix3<f64>, shares: Option<&[f64]>) -> DistributionSpec {
        let mut spec = match &self.rule {
            Rule::Example1 => DistributionSpec::example1(k),
            Rule::Example2(c) => DistributionSpec::example2(c.clone()),
            Rule::MoorePenrose { .. } => DistributionSpec::example3(),
            Rule::NonSqueezing(s) => {
                let equal = vec![1.0 / k as f64; k];
                let s = s.as_deref().or(shares).unwrap_or(&equal);
                DistributionSpec::non_squeezing(s, inertia, mass)
            }
            Rule::Weighted { masses, inertias } => DistributionSpec {
                phi: LoadDistribution::Weighted { masses: masses.clone(), inertias: inertias.clone() },
                psi: NullBasis::Eq13,
                psi_post: None,
            },
            Rule::Beta(b) => DistributionSpec::beta(b.clone()),
        };
        spec.psi = self.psi;
        spec.psi_post = self.psi_post.clone();
        spec
    }

    /// Resolves the recipe for a chain of `grasps.len()` arms holding `object`. Fails with a
    /// `ValueError` naming the reason (the core's) when it does not fit the chain.
    pub fn resolve(&self, object: &cc_core::RigidObject, grasps: &[Grasp]) -> PyResult<Resolved> {
        let k = grasps.len();
        let mut warnings = Vec::new();
        let mut recipe = self.clone();
        let mut shares = None;
        if let Rule::NonSqueezing(None) = &self.rule {
            let points: Vec<Vector3<f64>> = grasps.iter().map(|g| g.x_tool_object.inverse().translation).collect();
            let (s, distance) = centroid_shares(&points).map_err(invalid)?;
            let spread = points.iter().map(|p| p.norm()).fold(0.0, f64::max);
            if distance > 1e-9 * spread.max(1e-3) {
                warnings.push(format!(
                    "non-squeezing distribution: no load shares put the virtual grasp centroid on the \
                     CoM (it stays {distance:.4e} m off), so Σ m_i r_i ≠ 0; the split is still \
                     non-squeezing but not by the lever rule"
                ));
            }
            recipe.rule = Rule::NonSqueezing(Some(s.clone()));
            shares = Some(s);
        }
        if k >= 2 {
            self.check_arity(k)?;
        }
        let spec = self.spec_with(k, object.mass(), object.inertia(), shares.as_deref());
        if k >= 2 {
            spec.validate(k).map_err(invalid)?;
        }
        Ok(Resolved { spec, recipe, warnings })
    }

    /// The number of arms the recipe was made for, when it fixes one, must be `k`.
    fn check_arity(&self, k: usize) -> PyResult<()> {
        let (what, n) = match &self.rule {
            Rule::Example2(c) => ("example2 shares", c.len()),
            Rule::NonSqueezing(Some(s)) => ("non_squeezing shares", s.len()),
            Rule::Weighted { masses, .. } => ("weighted masses and inertias", masses.len()),
            Rule::Beta(b) => ("beta rows / 6 + 1", b.nrows() / 6 + 1),
            _ => return Ok(()),
        };
        if n != k {
            return Err(Error::value(format!("distribution: {what} are for {n} arms, the chain has {k}")).into());
        }
        Ok(())
    }

    fn kind_name(&self) -> &'static str {
        match &self.rule {
            Rule::Example1 => "example1",
            Rule::Example2(_) => "example2",
            Rule::MoorePenrose { alias } => alias,
            Rule::NonSqueezing(_) => "non_squeezing",
            Rule::Weighted { .. } => "weighted",
            Rule::Beta(_) => "beta",
        }
    }
}

fn list(x: &[f64]) -> String {
    format!("[{}]", x.iter().map(|v| g(*v)).collect::<Vec<_>>().join(", "))
}

fn non_squeezing_shares(shares: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let s = vector_any("shares", shares, 2)?;
    if let Some(i) = s.iter().position(|x| x.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)) {
        return Err(
            Error::value(format!("non_squeezing shares: every share must be > 0, shares[{i}] is {}", s[i])).into()
        );
    }
    let sum: f64 = s.iter().sum();
    if (sum - 1.0).abs() > 1e-9 {
        return Err(Error::value(format!("non_squeezing shares: must sum to 1, sum is {sum}")).into());
    }
    Ok(s)
}

#[pymethods]
impl Distribution {
    /// Example 1 (eq. 21–24): arm 1 carries the whole load, Φ = [L_1⁻¹; 0; …]; with the default
    /// Ψ of eq. (21), ε = [f_c2; …; f_ck].
    #[staticmethod]
    #[pyo3(signature = (*, psi="eq21", psi_post=None))]
    fn example1(psi: &str, psi_post: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Self::build(Rule::Example1, psi, psi_post, None)
    }

    /// Example 2 (eq. 25–28), k arms: Φ = [c_1 L_1⁻¹; …; c_k L_k⁻¹] with shares c (Σ c = 1).
    #[staticmethod]
    #[pyo3(signature = (shares, *, psi="eq13", psi_post=None))]
    fn example2(shares: &Bound<'_, PyAny>, psi: &str, psi_post: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let c = vector_any("shares", shares, 2)?;
        let k = c.len();
        Self::build(Rule::Example2(c), psi, psi_post, Some(k))
    }

    /// Example 3 (eq. 29–31): Moore–Penrose, Φ = Lᵀ(LLᵀ)⁻¹, M = (ΨᵀΨ)⁻¹Ψᵀ, ΦᵀΨ = 0. Squeezes
    /// the object and depends on the length unit when the CoM is off the grasp centroid (the
    /// chain then warns).
    #[staticmethod]
    #[pyo3(signature = (*, psi="eq13", psi_post=None))]
    fn example3(psi: &str, psi_post: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Self::build(Rule::MoorePenrose { alias: "example3" }, psi, psi_post, None)
    }

    /// The same as `example3()`.
    #[staticmethod]
    #[pyo3(signature = (*, psi="eq13", psi_post=None))]
    fn moore_penrose(psi: &str, psi_post: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Self::build(Rule::MoorePenrose { alias: "moore_penrose" }, psi, psi_post, None)
    }

    /// The consistent, non-squeezing split (Erhart & Hirche 2015): Φ_W = W Lᵀ(L W Lᵀ)⁻¹ with
    /// virtual masses s_i m_c and inertias s_i K_body. `shares` (> 0, Σ = 1); None → the
    /// shares that put the virtual grasp centroid on the CoM (lever rule), computed from the
    /// grasps when the chain is built.
    #[staticmethod]
    #[pyo3(signature = (shares=None, *, psi="eq13", psi_post=None))]
    fn non_squeezing(
        shares: Option<&Bound<'_, PyAny>>,
        psi: &str,
        psi_post: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let s = shares.map(non_squeezing_shares).transpose()?;
        let k = s.as_ref().map(Vec::len);
        Self::build(Rule::NonSqueezing(s), psi, psi_post, k)
    }

    /// The weighted family Φ_W = W Lᵀ(L W Lᵀ)⁻¹, W = blockdiag(m_i I₃, R_o J_i R_oᵀ): virtual
    /// masses (k,) > 0 and inertias (k, 3, 3) symmetric positive definite, object axes.
    #[staticmethod]
    #[pyo3(signature = (masses, inertias, *, psi="eq13", psi_post=None))]
    fn weighted(
        masses: &Bound<'_, PyAny>,
        inertias: &Bound<'_, PyAny>,
        psi: &str,
        psi_post: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let masses = vector_any("masses", masses, 2)?;
        let mut js = Vec::new();
        for (i, item) in inertias.try_iter()?.enumerate() {
            js.push(matrix3(&format!("inertias[{i}]"), &item?)?);
        }
        if js.len() != masses.len() {
            return Err(Error::value(format!(
                "weighted: need one inertia per mass: {} masses, {} inertias",
                masses.len(),
                js.len()
            ))
            .into());
        }
        let k = masses.len();
        Self::build(Rule::Weighted { masses, inertias: js }, psi, psi_post, Some(k))
    }

    /// The general family of eq. (19–20), M = βL + (ΨᵀΨ)⁻¹Ψᵀ, for a constant β of shape
    /// (6(k−1), 6); then Φ = L⁺ − Ψβ.
    #[staticmethod]
    #[pyo3(signature = (beta, psi="eq13", *, psi_post=None))]
    fn beta(beta: &Bound<'_, PyAny>, psi: &str, psi_post: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let b = matrix("beta", beta, None, Some(6))?;
        let r = b.nrows();
        if r % 6 != 0 {
            return Err(Error::value(format!("beta: expected shape (6(k−1), 6), got ({r}, 6)")).into());
        }
        Self::build(Rule::Beta(b), psi, psi_post, Some(r / 6 + 1))
    }

    /// The constructor's name: 'example1', 'example2', 'example3', 'moore_penrose',
    /// 'non_squeezing', 'weighted' or 'beta'.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind_name()
    }

    /// The basis of null(L): 'eq13' or 'eq21'.
    #[getter]
    fn psi(&self) -> &'static str {
        psi_name(self.psi)
    }

    /// The constant post-multiplier Q of Ψ (6(k−1) square), or None.
    #[getter]
    fn psi_post<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.psi_post.as_ref().map(|q| to_py_matrix(py, q))
    }

    /// The rule's parameters: {'shares'} (example2, non_squeezing once resolved),
    /// {'masses', 'inertias'} (weighted), {'beta'}, or {}.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match &self.rule {
            Rule::Example2(c) | Rule::NonSqueezing(Some(c)) => d.set_item("shares", to_py_vector(py, c))?,
            Rule::Weighted { masses, inertias } => {
                d.set_item("masses", to_py_vector(py, masses))?;
                let flat: Vec<f64> = inertias.iter().flat_map(|j| (0..9).map(move |n| j[(n / 3, n % 3)])).collect();
                let a =
                    numpy::ndarray::Array3::from_shape_fn((inertias.len(), 3, 3), |(i, r, c)| flat[9 * i + 3 * r + c]);
                d.set_item("inertias", numpy::IntoPyArray::into_pyarray(a, py))?;
            }
            Rule::Beta(b) => d.set_item("beta", to_py_matrix(py, b))?,
            _ => {}
        }
        Ok(d)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<Self>().is_ok_and(|o| *o.get() == *self)
    }

    /// Pickles as `Distribution._restore(kind, psi, psi_post, shares, masses, inertias, beta)`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, pyo3::types::PyTuple>)> {
        let py = slf.py();
        let d = slf.get();
        let (mut shares, mut masses, mut inertias, mut beta) = (None, None, None, None);
        match &d.rule {
            Rule::Example2(c) | Rule::NonSqueezing(Some(c)) => shares = Some(c.clone()),
            Rule::Weighted { masses: m, inertias: j } => {
                masses = Some(m.clone());
                inertias = Some(j.iter().map(|j| to_py_matrix(py, j)).collect::<Vec<_>>());
            }
            Rule::Beta(b) => beta = Some(to_py_matrix(py, b)),
            _ => {}
        }
        let psi_post = d.psi_post.as_ref().map(|q| to_py_matrix(py, q));
        let args = (d.kind_name(), psi_name(d.psi), psi_post, shares, masses, inertias, beta).into_pyobject(py)?;
        Ok((slf.get_type().getattr("_restore")?, args))
    }

    /// Rebuilds a pickled distribution (checked as its constructor checks it).
    #[staticmethod]
    #[pyo3(name = "_restore", signature = (kind, psi, psi_post=None, shares=None, masses=None, inertias=None, beta=None))]
    #[allow(clippy::too_many_arguments)]
    fn restore(
        kind: &str,
        psi: &str,
        psi_post: Option<&Bound<'_, PyAny>>,
        shares: Option<&Bound<'_, PyAny>>,
        masses: Option<&Bound<'_, PyAny>>,
        inertias: Option<&Bound<'_, PyAny>>,
        beta: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let missing = |what: &str| Error::value(format!("Distribution._restore: {kind} needs {what}"));
        match kind {
            "example1" => Self::example1(psi, psi_post),
            "example2" => Self::example2(shares.ok_or_else(|| missing("shares"))?, psi, psi_post),
            "example3" => Self::example3(psi, psi_post),
            "moore_penrose" => Self::moore_penrose(psi, psi_post),
            "non_squeezing" => Self::non_squeezing(shares, psi, psi_post),
            "weighted" => Self::weighted(
                masses.ok_or_else(|| missing("masses"))?,
                inertias.ok_or_else(|| missing("inertias"))?,
                psi,
                psi_post,
            ),
            "beta" => Self::beta(beta.ok_or_else(|| missing("beta"))?, psi, psi_post),
            _ => Err(Error::value(format!(
                "Distribution._restore: kind: expected one of example1, example2, example3, moore_penrose, \
                 non_squeezing, weighted, beta; got {kind:?}"
            ))
            .into()),
        }
    }

    fn __repr__(&self) -> String {
        self.repr()
    }
}
