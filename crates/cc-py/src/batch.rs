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
/// checks `workers`, and runs `row(ws, [arg rows], [out rows])` on every row without the GIL
/// through [`par_rows`], a workspace from `make` per chunk; row b writes its `F` results into
/// its parts (of `widths`) of the `F` outputs, each one flat (B × width) buffer, allocated once.
pub fn map_rows<const A: usize, const F: usize, W, E, M, R>(
    py: Python<'_>,
    args: [(&str, &Bound<'_, PyAny>); A],
    n: usize,
    widths: [usize; F],
    workers: Option<usize>,
    make: M,
    row: R,
) -> PyResult<(usize, [Vec<f64>; F])>
where
    E: Into<Error> + Send,
    M: Fn() -> W + Sync + Send,
    R: Fn(&mut W, [&[f64]; A], [&mut [f64]; F]) -> Result<(), E> + Sync + Send,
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
    let out = crate::errors::run(py, || {
        par_rows(b, widths, workers, make, |ws, r, out| {
            row(ws, std::array::from_fn(|a| &data[a][r * n..(r + 1) * n]), out)
        })
    })?;
    Ok((b, out))
}

/// Runs `row(ws, b, outs)` for every row b < `rows`, in chunks of rows spread over `workers`
/// threads (None: rayon's pool, one per core), each chunk with its own workspace from `make`;
/// `outs[f]` is row b's part (`widths[f]` numbers) of output f, a flat (rows × widths[f])
/// buffer allocated once here and returned. The error is that of the first failing row, with
/// its index. Call without the GIL.
pub fn par_rows<const F: usize, W, E, M, R>(
    rows: usize,
    widths: [usize; F],
    workers: Option<usize>,
    make: M,
    row: R,
) -> Result<[Vec<f64>; F], Error>
where
    E: Into<Error> + Send,
    M: Fn() -> W + Sync,
    R: Fn(&mut W, usize, [&mut [f64]; F]) -> Result<(), E> + Sync,
{
    use rayon::prelude::*;
    let threads = workers.unwrap_or_else(rayon::current_num_threads).max(1);
    // A few chunks per thread (for balance), never chunks so small that making a workspace
    // costs more than the rows; one chunk on one thread when that is all there is.
    let chunks = if threads == 1 { 1 } else { (4 * threads).min(rows.div_ceil(16)).max(1) };
    let size = rows.div_ceil(chunks).max(1);
    let mut bufs: [Vec<f64>; F] = std::array::from_fn(|f| vec![0.0; rows * widths[f]]);
    {
        // Chunk c's part of every output: rows c·size.. of each buffer.
        let mut parts: Vec<_> = bufs.iter_mut().zip(widths).map(|(buf, w)| buf.chunks_mut((size * w).max(1))).collect();
        let pieces: Vec<(usize, Piece<'_, F>)> = (0..chunks)
            .map(|c| (c, std::array::from_fn(|f| (parts[f].next().unwrap_or_default(), widths[f]))))
            .collect();
        let run_chunk = |(c, mut piece): (usize, Piece<'_, F>)| -> Result<(), (usize, E)> {
            let mut ws = make();
            let first = c * size;
            for b in first..((c + 1) * size).min(rows) {
                let o = b - first;
                let outs = piece.each_mut().map(|(s, w)| &mut s[o * *w..(o + 1) * *w]);
                row(&mut ws, b, outs).map_err(|e| (b, e))?;
            }
            Ok(())
        };
        let per_chunk: Vec<Result<(), (usize, E)>> = if chunks == 1 {
            pieces.into_iter().map(run_chunk).collect()
        } else {
            let work = || pieces.into_par_iter().map(run_chunk).collect();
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
        for chunk in per_chunk {
            if let Err((b, e)) = chunk {
                return Err(Error::at_row(b, e.into()));
            }
        }
    }
    Ok(bufs)
}

/// A chunk's part of each of `F` outputs, with the output's width (numbers per row).
type Piece<'a, const F: usize> = [(&'a mut [f64], usize); F];

/// A read-only float64 array of `shape` over a batch's flat output buffer (no copy).
pub fn array<'py>(py: Python<'py>, shape: &[usize], flat: Vec<f64>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), flat).map_err(|e| Error::Internal(format!("batch shape: {e}")))?;
    Ok(read_only(a.into_pyarray(py)))
}
