//! Batches: one call over B states, with the GIL released and the states spread over the
//! cores — for sampling, learning and Monte-Carlo users.
//!
//! Each batch method (`ClosedChain.forward_dynamics_batch`, `Arm.rnea_batch`, `Arm.crba_batch`,
//! `Arm.jacobian_batch`) takes (B, N) arrays, checks them here (shape, finite; the first bad entry
//! is named `q[b, j]`), and runs the same core function as the single call on each row, in
//! chunks of rows with a workspace per chunk; the results are bit for bit those of a loop of
//! single calls (a test asserts it). A row whose state has no answer raises the single call's
//! error, prefixed with the row (`row 17: …`).

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::convert::read_only;
use crate::errors::Error;

/// B states of `n` numbers each, row-major, copied out of a (B, n) array-like.
///
/// Errors (`ValueError`): `"q: expected shape (B, 13), got (13,)"`, `"q[4, 2] is nan; every entry
/// must be finite"`.
pub fn rows(what: &str, x: &Bound<'_, PyAny>, n: usize) -> PyResult<(usize, Vec<f64>)> {
    let a = crate::convert::as_f64_array(what, x)?;
    let shape = a.shape();
    if shape.len() != 2 || shape[1] != n {
        return Err(Error::value(format!(
            "{what}: expected shape (B, {n}) (one state a row), got {}",
            crate::convert::shape_str(shape)
        ))
        .into());
    }
    // Row-major iteration of a (B, n) array is the flat order, whatever its memory layout.
    let out = crate::convert::row_major(&a);
    if let Some(i) = out.iter().position(|v| !v.is_finite()) {
        return Err(
            Error::value(format!("{what}[{}, {}] is {}; every entry must be finite", i / n, i % n, out[i])).into()
        );
    }
    Ok((shape[0], out))
}

/// The common number of rows of a batch's arguments, or the error naming the two that differ.
pub fn same_rows(args: &[(&str, usize)]) -> PyResult<usize> {
    let (first, b) = args[0];
    match args.iter().find(|(_, r)| *r != b) {
        Some((what, r)) => Err(Error::value(format!("{what}: has {r} rows, {first} has {b}; one state a row")).into()),
        None => Ok(b),
    }
}

/// A worker count: None (the cores) or ≥ 1.
pub fn check_workers(workers: Option<usize>) -> PyResult<()> {
    if workers == Some(0) {
        return Err(Error::value("workers: expected a number of threads ≥ 1 (or None: all cores), got 0").into());
    }
    Ok(())
}

/// A whole batch call: reads the `A` named (B, `n`) arguments (one state a row, the same B),
/// checks `workers`, and runs `row(ws, [arg rows])` on every row without the GIL through
/// [`par_rows`], a workspace from `make` per chunk; returns the rows' results in order.
pub fn map_rows<const A: usize, W, T, E, M, F>(
    py: Python<'_>,
    args: [(&str, &Bound<'_, PyAny>); A],
    n: usize,
    workers: Option<usize>,
    make: M,
    row: F,
) -> PyResult<Vec<T>>
where
    T: Send,
    E: Into<Error> + Send,
    M: Fn() -> W + Sync + Send,
    F: Fn(&mut W, [&[f64]; A]) -> Result<T, E> + Sync + Send,
{
    let mut counts = Vec::with_capacity(A);
    let mut data = Vec::with_capacity(A);
    for (what, x) in args {
        let (b, values) = rows(what, x, n)?;
        counts.push((what, b));
        data.push(values);
    }
    let b = same_rows(&counts)?;
    check_workers(workers)?;
    Ok(crate::errors::run(py, || {
        par_rows(b, workers, make, |ws, r| row(ws, std::array::from_fn(|a| &data[a][r * n..(r + 1) * n])))
    })?)
}

/// Runs `row(ws, b)` for every row b < `rows`, in chunks of rows spread over `workers` threads
/// (None: rayon's pool, one per core), each chunk with its own workspace from `make`; returns
/// the results in row order, or the error of the first failing row with its index. Call
/// without the GIL.
pub fn par_rows<W, T, E, M, F>(rows: usize, workers: Option<usize>, make: M, row: F) -> Result<Vec<T>, Error>
where
    T: Send,
    E: Into<Error> + Send,
    M: Fn() -> W + Sync,
    F: Fn(&mut W, usize) -> Result<T, E> + Sync,
{
    use rayon::prelude::*;
    let threads = workers.unwrap_or_else(rayon::current_num_threads).max(1);
    // A few chunks per thread (for balance), never chunks so small that making a workspace
    // costs more than the rows; one chunk on one thread when that is all there is.
    let chunks = if threads == 1 { 1 } else { (4 * threads).min(rows.div_ceil(16)).max(1) };
    let size = rows.div_ceil(chunks).max(1);
    let run_chunk = |c: usize| -> Result<Vec<T>, (usize, E)> {
        let mut ws = make();
        (c * size..((c + 1) * size).min(rows)).map(|b| row(&mut ws, b).map_err(|e| (b, e))).collect()
    };
    let per_chunk: Vec<Result<Vec<T>, (usize, E)>> = if chunks == 1 {
        vec![run_chunk(0)]
    } else {
        let work = || (0..chunks).into_par_iter().map(run_chunk).collect();
        match workers {
            None => work(),
            Some(w) => rayon::ThreadPoolBuilder::new()
                .num_threads(w)
                .thread_name(|i| format!("closedchain-batch-{i}"))
                .build()
                .map_err(|e| Error::Internal(format!("cannot start {w} worker threads: {e}")))?
                .install(work),
        }
    };
    let mut out = Vec::with_capacity(rows);
    for chunk in per_chunk {
        match chunk {
            Ok(v) => out.extend(v),
            Err((b, e)) => return Err(Error::at_row(b, e.into())),
        }
    }
    Ok(out)
}

/// A read-only float64 array of `shape` from the rows' flat parts, `part(t)` of each row.
pub fn stack<'py, T>(
    py: Python<'py>,
    shape: &[usize],
    rows: &[T],
    part: impl Fn(&T) -> &[f64],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut flat = Vec::with_capacity(shape.iter().product());
    for r in rows {
        flat.extend_from_slice(part(r));
    }
    let a = ArrayD::from_shape_vec(IxDyn(shape), flat).map_err(|e| Error::Internal(format!("batch shape: {e}")))?;
    Ok(read_only(a.into_pyarray(py)))
}
