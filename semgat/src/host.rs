//! Reading a tensor's values back to the host.

use crate::{Error, Result};
use burn::prelude::*;

/// The values of a float tensor on the host, as `f32`.
///
/// # Errors
/// [`Error::TensorRead`] when the backend cannot read the tensor or its values are not
/// floats.
pub(crate) fn to_host<B: Backend, const D: usize>(t: Tensor<B, D>) -> Result<Vec<f32>> {
    // burn-ndarray hands a tensor's buffer over only when nothing else holds it, and copies a
    // shared one element by element with an index per element (a twentieth of an encoding,
    // for a batch's inputs). Times one is a fresh tensor with the same bits, made in one pass.
    t.mul_scalar(1.0)
        .try_into_data()
        .map_err(|e| Error::TensorRead(format!("{e:?}")))?
        .convert::<f32>()
        .into_vec()
        .map_err(|e| Error::TensorRead(format!("{e:?}")))
}
