//! Sparse LDLᴴ factorisation of Hermitian (real symmetric or complex Hermitian) matrices.
//!
//! `P A Pᵀ = L D Lᴴ` with `P` a fill-reducing permutation, `L` unit lower triangular
//! (stored by columns, diagonal implicit) and `D` real diagonal. The work is split as in
//! Davis' LDL package (*Algorithm 849*, ACM TOMS 2005):
//! - [`LdltSymbolic`]: ordering, elimination tree, the pattern of `L` and its supernodes;
//!   depends only on the pattern, so it is reused when only the values (or a diagonal
//!   shift) change;
//! - [`Ldlt::factor`] / [`Ldlt::refactor`]: the numeric phase, multifrontal over the
//!   supernodes (dense frontal matrices, register-tiled updates);
//! - [`Ldlt::solve_in_place`] and [`Ldlt::solve_block_in_place`]: `x ← A⁻¹ x` for one
//!   vector or a block of right-hand sides; [`Ldlt::solve_columns_scaled`]:
//!   `y ← A⁻¹ diag(s) x` for column-major blocks (the shift-invert operator's step).
//!
//! Only the lower triangle `A_kj, j ≤ k` of each row is read; the matrix is taken to be
//! Hermitian. Pivots are not exchanged, so the factorisation is for definite matrices
//! (any sign pattern of `D` is accepted and reported as the inertia; a zero pivot is an
//! error).

mod numeric;
mod solve;
mod symbolic;

pub use numeric::Ldlt;
pub use symbolic::LdltSymbolic;

#[cfg(test)]
mod tests;
