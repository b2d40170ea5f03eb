//! Writing kernel arrays into an `.npz` with the project's naming contract.

use duofm_kernel::io::npy::{NpyArray, NpyData};
use duofm_kernel::io::npz::NpzWriter;
use duofm_kernel::scalar::Scalar;
use duofm_kernel::sparse::Csr;
use duofm_kernel::Complex64;

/// Element types that go into an npz as their natural dtype.
pub trait ToNpy: Scalar {
    /// Wraps a vector of values.
    fn wrap(v: Vec<Self>) -> NpyData;
}
impl ToNpy for f64 {
    fn wrap(v: Vec<f64>) -> NpyData {
        NpyData::F64(v)
    }
}
impl ToNpy for Complex64 {
    fn wrap(v: Vec<Complex64>) -> NpyData {
        NpyData::C128(v)
    }
}

fn err(e: duofm_kernel::Error) -> String {
    e.to_string()
}

/// Adds a dense array.
pub fn dense(
    w: &mut NpzWriter,
    name: &str,
    shape: Vec<usize>,
    data: NpyData,
) -> Result<(), String> {
    w.add(name, &NpyArray::new(shape, data).map_err(err)?)
        .map_err(err)
}

/// Adds a sparse matrix as `NAME_indptr`, `NAME_indices`, `NAME_data`, `NAME_shape`
/// (scipy CSR layout, int64 indices).
pub fn csr<T: ToNpy>(w: &mut NpzWriter, name: &str, m: &Csr<T>) -> Result<(), String> {
    let ints = |v: &[usize]| NpyData::I64(v.iter().map(|&x| x as i64).collect());
    dense(
        w,
        &format!("{name}_indptr"),
        vec![m.indptr().len()],
        ints(m.indptr()),
    )?;
    dense(
        w,
        &format!("{name}_indices"),
        vec![m.nnz()],
        ints(m.indices()),
    )?;
    dense(
        w,
        &format!("{name}_data"),
        vec![m.nnz()],
        T::wrap(m.data().to_vec()),
    )?;
    dense(
        w,
        &format!("{name}_shape"),
        vec![2],
        NpyData::I64(vec![m.nrows() as i64, m.ncols() as i64]),
    )
}
