//! numpy ⇄ Rust at the boundary: every argument is checked here (type, shape, length, finite)
//! and copied into a small owned buffer, so the core only ever sees well-formed slices.
//!
//! Inputs: anything `numpy.asarray(x, dtype=float64)` accepts — lists, tuples, integer or
//! float32 arrays, C- or F-ordered or strided views. Outputs: fresh C-ordered float64 arrays.

use nalgebra::{DMatrix, DVector, Dim, Matrix, Matrix3, Matrix4, RawStorage, Vector3, Vector6};
use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayLikeDyn, PyArrayMethods,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use cc_core::Se3;

use crate::errors::Error;

/// Tolerance on `RᵀR − I` and `det R − 1` for a pose to count as rigid (the core's).
const RIGID_TOL: f64 = 1e-9;

/// `x` as a float64 array of any shape, or the conversion error naming `what`. A complex array
/// is a `TypeError`: numpy's cast to float64 would drop the imaginary part with only a warning.
pub(crate) fn as_f64_array<'py>(
    what: &str,
    x: &Bound<'py, PyAny>,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    if let Ok(a) = x.cast::<PyUntypedArray>()
        && a.dtype().kind() == b'c'
    {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}: expected real numbers (float64), got a complex array (dtype {}); pass .real explicitly if the imaginary part is zero",
            a.dtype()
        )));
    }
    x.extract::<PyArrayLikeDyn<'py, f64, AllowTypeChange>>().map_err(|e| {
        let py = x.py();
        // Keep numpy's exception type (TypeError, ValueError), add which argument it was.
        PyErr::from_type(
            e.get_type(py),
            format!("{what}: expected an array-like of float64, got {}: {e}", type_name(x)),
        )
    })
}

fn type_name(x: &Bound<'_, PyAny>) -> String {
    x.get_type().name().map_or_else(|_| "an object".to_string(), |n| format!("'{n}'"))
}

pub(crate) fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// The entries of `a` in row-major (numpy's C) order: one copy of the buffer when it is
/// C-contiguous (the common case), else element by element.
pub(crate) fn row_major(a: &PyArrayLikeDyn<'_, f64, AllowTypeChange>) -> Vec<f64> {
    let view = a.as_array();
    match view.as_slice() {
        Some(s) => s.to_vec(),
        None => view.iter().copied().collect(),
    }
}

/// A vector of length `n` with finite entries, copied out of `x`.
///
/// Errors (`ValueError`): `"q: expected length 7, got 6"`, `"q: expected shape (7,), got (2, 7)"`,
/// `"q[3] is nan; every entry must be finite"`.
pub fn vector(what: &str, x: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    // The common case, a contiguous float64 vector of the right length: one copy, no
    // conversion and no borrow bookkeeping.
    if let Ok(a) = x.cast::<PyArray1<f64>>()
        && a.len() == n
        && let Ok(out) = a.to_vec()
    {
        finite(what, &out)?;
        return Ok(out);
    }
    let a = as_f64_array(what, x)?;
    let shape = a.shape();
    if shape.len() != 1 {
        return Err(Error::value(format!("{what}: expected shape ({n},), got {}", shape_str(shape))).into());
    }
    if shape[0] != n {
        return Err(Error::value(format!("{what}: expected length {n}, got {}", shape[0])).into());
    }
    let out = row_major(&a);
    finite(what, &out)?;
    Ok(out)
}

/// A vector of any length ≥ `min_len` with finite entries (e.g. load shares).
pub fn vector_any(what: &str, x: &Bound<'_, PyAny>, min_len: usize) -> PyResult<Vec<f64>> {
    let a = as_f64_array(what, x)?;
    let shape = a.shape();
    if shape.len() != 1 || shape[0] < min_len {
        return Err(Error::value(format!(
            "{what}: expected a vector of length ≥ {min_len}, got shape {}",
            shape_str(shape)
        ))
        .into());
    }
    let out = row_major(&a);
    finite(what, &out)?;
    Ok(out)
}

/// The first non-finite entry of a flat vector as a `ValueError`.
fn finite(what: &str, x: &[f64]) -> PyResult<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::value(format!("{what}[{i}] is {}; every entry must be finite", x[i])).into()),
        None => Ok(()),
    }
}

/// A finite float.
pub fn scalar(what: &str, x: f64) -> PyResult<f64> {
    if x.is_finite() { Ok(x) } else { Err(Error::value(format!("{what} is {x}; it must be finite")).into()) }
}

/// A 3-vector, checked like [`vector`].
pub fn vector3(what: &str, x: &Bound<'_, PyAny>) -> PyResult<Vector3<f64>> {
    Ok(Vector3::from_column_slice(&vector(what, x, 3)?))
}

/// A 6-vector (e.g. a wrench `[f; n]`), checked like [`vector`].
pub fn vector6(what: &str, x: &Bound<'_, PyAny>) -> PyResult<Vector6<f64>> {
    Ok(Vector6::from_column_slice(&vector(what, x, 6)?))
}

/// A 2-D array with finite entries; `shape` fixes rows and/or columns (`None`: any ≥ 1).
/// Errors name the expected shape (`"beta: expected shape (6, 6), got (3, 6)"`) or the first
/// bad entry (`"beta[2, 4] is nan; every entry must be finite"`).
pub fn matrix(what: &str, x: &Bound<'_, PyAny>, rows: Option<usize>, cols: Option<usize>) -> PyResult<DMatrix<f64>> {
    let a = as_f64_array(what, x)?;
    let shape = a.shape();
    let dim = |d: Option<usize>| d.map_or_else(|| "n".to_string(), |d| d.to_string());
    let ok = shape.len() == 2
        && rows.is_none_or(|r| shape[0] == r)
        && cols.is_none_or(|c| shape[1] == c)
        && shape[0] > 0
        && shape[1] > 0;
    if !ok {
        return Err(Error::value(format!(
            "{what}: expected shape ({}, {}), got {}",
            dim(rows),
            dim(cols),
            shape_str(shape)
        ))
        .into());
    }
    let view = a.as_array();
    let m = DMatrix::from_fn(shape[0], shape[1], |i, j| view[[i, j]]);
    // The first non-finite entry in row-major (numpy) order.
    let (r, c) = (m.nrows(), m.ncols());
    if let Some((i, j)) = (0..r).flat_map(|i| (0..c).map(move |j| (i, j))).find(|&(i, j)| !m[(i, j)].is_finite()) {
        return Err(Error::value(format!("{what}[{i}, {j}] is {}; every entry must be finite", m[(i, j)])).into());
    }
    Ok(m)
}

/// A 3×3 matrix (e.g. an inertia), checked like [`matrix`].
pub fn matrix3(what: &str, x: &Bound<'_, PyAny>) -> PyResult<Matrix3<f64>> {
    let m = matrix(what, x, Some(3), Some(3))?;
    Ok(Matrix3::from_fn(|i, j| m[(i, j)]))
}

/// A set of `k` wrenches `[f; n]`: a (k, 6) array (row i = wrench i) or its flat (6k,) form.
/// Returned flat (6k), wrench i in entries 6i..6i+6.
pub fn wrench_set(what: &str, x: &Bound<'_, PyAny>, k: usize) -> PyResult<DVector<f64>> {
    let a = as_f64_array(what, x)?;
    let shape = a.shape();
    if !(shape == [k, 6] || shape == [6 * k]) {
        return Err(Error::value(format!(
            "{what}: expected shape ({k}, 6) (one wrench [f; n] per grasp) or ({},), got {}",
            6 * k,
            shape_str(shape)
        ))
        .into());
    }
    // Row-major iteration of a (k, 6) array is the flat order.
    let out = row_major(&a);
    if let Some(i) = out.iter().position(|v| !v.is_finite()) {
        let at = if shape.len() == 2 { format!("[{}, {}]", i / 6, i % 6) } else { format!("[{i}]") };
        return Err(Error::value(format!("{what}{at} is {}; every entry must be finite", out[i])).into());
    }
    Ok(DVector::from_vec(out))
}

/// A 4×4 rigid homogeneous transform (rotation orthonormal with det +1, last row `0 0 0 1`).
pub fn rigid_pose(what: &str, x: &Bound<'_, PyAny>) -> PyResult<Se3> {
    let a = as_f64_array(what, x)?;
    let shape = a.shape();
    if shape != [4, 4] {
        return Err(Error::value(format!("{what}: expected shape (4, 4), got {}", shape_str(shape))).into());
    }
    let view = a.as_array();
    let m = Matrix4::from_fn(|i, j| view[[i, j]]);
    // The first non-finite entry in row-major (numpy) order.
    if let Some((i, j)) = (0..4).flat_map(|i| (0..4).map(move |j| (i, j))).find(|&(i, j)| !m[(i, j)].is_finite()) {
        return Err(Error::value(format!("{what}[{i}, {j}] is {}; every entry must be finite", m[(i, j)])).into());
    }
    let last_row_error = (m.row(3) - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0)).amax();
    if last_row_error > 1e-12 {
        return Err(Error::value(format!(
            "{what}: expected a homogeneous transform with last row [0, 0, 0, 1], got [{}, {}, {}, {}]",
            m[(3, 0)],
            m[(3, 1)],
            m[(3, 2)],
            m[(3, 3)]
        ))
        .into());
    }
    let pose = Se3::from_homogeneous(&m);
    if !pose.is_rigid(RIGID_TOL) {
        let r = &pose.rotation;
        let orth = (r.transpose() * r - nalgebra::Matrix3::identity()).amax();
        return Err(Error::value(format!(
            "{what}: expected a rigid transform (rotation orthonormal to {RIGID_TOL:e}, det +1), got \
             max |RᵀR − I| = {orth:.3e}, det R = {:.12}",
            r.determinant()
        ))
        .into());
    }
    Ok(pose)
}

/// A fresh 1-D float64 array.
pub fn to_py_vector<'py>(py: Python<'py>, x: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, x)
}

/// A fresh C-ordered 2-D float64 array with the entries of `m`.
pub fn to_py_matrix<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A pose as a 4×4 homogeneous matrix.
pub fn to_py_pose<'py>(py: Python<'py>, x: &Se3) -> Bound<'py, PyArray2<f64>> {
    to_py_matrix(py, &x.to_homogeneous())
}

/// A flat wrench set (6k) as a (k, 6) array, row i = wrench i `[f; n]`.
pub fn to_py_wrenches<'py>(py: Python<'py>, f: &[f64]) -> Bound<'py, PyArray2<f64>> {
    let k = f.len() / 6;
    Array2::from_shape_fn((k, 6), |(i, j)| f[6 * i + j]).into_pyarray(py)
}

/// The same array with numpy's `WRITEABLE` flag cleared: for the arrays held by frozen
/// result objects, so a result cannot be changed after the fact.
pub fn read_only<'py, T: numpy::Element, D: numpy::ndarray::Dimension>(
    a: Bound<'py, numpy::PyArray<T, D>>,
) -> Bound<'py, numpy::PyArray<T, D>> {
    if let Ok(rw) = a.try_readwrite() {
        rw.make_nonwriteable();
    }
    a
}
