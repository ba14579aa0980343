//! A user's pseudovelocities for the tests: the built-in ones premultiplied by a constant
//! nonsingular matrix, `B = T B_obj` (eq. 52), so that `Γ` and `Υ` come from inverting `U`
//! (the general route) unless the built-in closed form is asked for.

use cc_core::DynamicsError;
use cc_core::chain::{ClosedChainData, ClosedChainModel};
use cc_core::reduced::{ObjectTwist, Pseudovelocity, ReducedData};
use nalgebra::DMatrix;

/// `B = T B_obj`, `Ḃq̇ = T Ḃ_obj q̇`; with `closed_form` (meant for `T = I`) the built-in
/// closed form of `Γ`, `Υ`, else none.
pub struct Mixed {
    inner: ObjectTwist,
    t: DMatrix<f64>,
    tmp: ReducedData,
    closed_form: bool,
}

impl Mixed {
    /// `B = T B_obj` for a p×p `t` (p = N − 6(k−1)).
    pub fn new(model: &ClosedChainModel, t: DMatrix<f64>, closed_form: bool) -> Self {
        Self { inner: ObjectTwist::new(model), t, tmp: ReducedData::new(model), closed_form }
    }

    /// `T = blockdiag(I₆, t_self)`: the object twist kept as the first six rows, the
    /// self-motion coordinates mixed.
    pub fn self_motion(model: &ClosedChainModel, t_self: DMatrix<f64>, closed_form: bool) -> Self {
        let p = model.dof() - model.constraint_dim();
        let mut t = DMatrix::identity(p, p);
        t.view_mut((6, 6), (p - 6, p - 6)).copy_from(&t_self);
        Self::new(model, t, closed_form)
    }
}

impl Pseudovelocity for Mixed {
    fn evaluate(
        &mut self,
        model: &ClosedChainModel,
        chain: &ClosedChainData,
        qd: &[f64],
        red: &mut ReducedData,
    ) -> Result<(), DynamicsError> {
        self.inner.evaluate(model, chain, qd, &mut self.tmp)?;
        red.b.copy_from(&(&self.t * &self.tmp.b));
        red.bdot_qdot.copy_from(&(&self.t * &self.tmp.bdot_qdot));
        Ok(())
    }

    fn closed_form_inverse(
        &mut self,
        model: &ClosedChainModel,
        chain: &ClosedChainData,
        red: &mut ReducedData,
    ) -> Result<bool, DynamicsError> {
        if self.closed_form { self.inner.closed_form_inverse(model, chain, red) } else { Ok(false) }
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}
