//! Sparse × dense products `Y (+)= A X` for a CSR matrix `A` and row-major `X` (`n × c`),
//! used for the gradient operators (`∇_x x_d`, `∇_y x_d`) and their transposes in the
//! backward pass. Each output row is a sum of scaled input rows, a loop the compiler
//! vectorises over the `c` channels.

use crate::error::{Error, Result};
use crate::nn::NnFloat;
use crate::sparse::Csr;

/// `y[i, :] (+)= Σ_j a_ij x[j, :]`; `x` has `a.ncols()` rows of width `c` (stride `ldx`),
/// `y` has `a.nrows()` rows (stride `ldy`).
pub fn spmm<T: NnFloat>(
    a: &Csr<T>,
    x: &[T],
    ldx: usize,
    c: usize,
    y: &mut [T],
    ldy: usize,
    accumulate: bool,
) -> Result<()> {
    let (nr, nc) = (a.nrows(), a.ncols());
    if (nc > 0 && x.len() < (nc - 1) * ldx + c) || (nr > 0 && y.len() < (nr - 1) * ldy + c) {
        return Err(Error::ShapeMismatch {
            what: "spmm operand",
            expected: nc * c,
            got: x.len(),
        });
    }
    let (ip, ix, data) = (a.indptr(), a.indices(), a.data());
    for i in 0..nr {
        let yi = &mut y[i * ldy..i * ldy + c];
        if !accumulate {
            yi.fill(T::ZERO);
        }
        for p in ip[i]..ip[i + 1] {
            let v = data[p];
            let xj = &x[ix[p] * ldx..ix[p] * ldx + c];
            for (o, &s) in yi.iter_mut().zip(xj) {
                *o += v * s;
            }
        }
    }
    Ok(())
}
