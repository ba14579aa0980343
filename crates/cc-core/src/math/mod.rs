//! Hand-written numeric kernels behind the dynamics (crate-private): small dense Cholesky
//! factorisations and triangular sweeps specialised by size, and a branch-free batch of sines
//! and cosines for forward kinematics. Each kernel's doc says what it beats and why it is kept.

pub(crate) mod linalg;
pub(crate) mod trig;
