//! Reading one shape's precomputation back from the `.npz` that `duofm spectrum` writes
//! (array names are the CLI contract: `evals`, `evecs`, `mass`, `gradX_*`, `gradY_*`,
//! `cevals`, `cevecs`, `gradC_*`, `mass_voronoi`, `vertices`, `faces`, `vertex_map`; sparse
//! matrices in SciPy CSR layout as `NAME_indptr`, `NAME_indices`, `NAME_data`, `NAME_shape`).

use alloc::string::String;
use alloc::vec::Vec;

use crate::error::{Error, Result};
use crate::io::npy::NpyArray;
use crate::io::npz::read_npz;
use crate::sparse::Csr;
use crate::Complex64;

/// A shape's precomputed operators and spectra.
#[derive(Clone, Debug)]
pub struct ShapeData {
    /// Vertices (after clean-up and normalisation).
    pub vertices: Vec<[f64; 3]>,
    /// Triangles.
    pub faces: Vec<[usize; 3]>,
    /// For each vertex after clean-up, its index in the input file (length `n`, every
    /// entry in `[0, 2³²)`); empty if the archive has none.
    pub vertex_map: Vec<i64>,
    /// Laplacian eigenvalues (`k`).
    pub evals: Vec<f64>,
    /// Eigenvectors, `n × k` row-major.
    pub evecs: Vec<f64>,
    /// Lumped mass.
    pub mass: Vec<f64>,
    /// `∇_x`.
    pub grad_x: Csr<f64>,
    /// `∇_y`.
    pub grad_y: Csr<f64>,
    /// Connection-Laplacian eigenvalues (`k_Q`, possibly 0).
    pub cevals: Vec<f64>,
    /// Connection-Laplacian eigenvectors, `n × k_Q`.
    pub cevecs: Vec<Complex64>,
    /// Complex 1-ring gradient `G_c` (present when `cevecs` is).
    pub grad_c: Option<Csr<Complex64>>,
    /// Voronoi mass.
    pub mass_voronoi: Vec<f64>,
}

fn missing(_name: &str) -> Error {
    Error::InvalidParameter {
        what: "the .npz lacks an array of `duofm spectrum` (evals, evecs, mass, gradX, gradY, vertices, faces)",
    }
}

fn get<'a>(arrays: &'a [(String, NpyArray)], name: &str) -> Option<&'a NpyArray> {
    arrays.iter().find(|(n, _)| n == name).map(|(_, a)| a)
}

fn f64s(arrays: &[(String, NpyArray)], name: &str) -> Result<Vec<f64>> {
    get(arrays, name)
        .and_then(|a| a.to_f64())
        .ok_or_else(|| missing(name))
}

fn usizes(arrays: &[(String, NpyArray)], name: &str) -> Result<Vec<usize>> {
    let v = get(arrays, name)
        .and_then(|a| a.to_i64())
        .ok_or_else(|| missing(name))?;
    v.into_iter()
        .map(|x| {
            usize::try_from(x).map_err(|_| Error::InvalidParameter {
                what: "negative index in a sparse matrix",
            })
        })
        .collect()
}

fn csr_f64(arrays: &[(String, NpyArray)], name: &str) -> Result<Csr<f64>> {
    let shape = usizes(arrays, &alloc::format!("{name}_shape"))?;
    if shape.len() != 2 {
        return Err(missing(name));
    }
    Csr::from_parts(
        shape[0],
        shape[1],
        usizes(arrays, &alloc::format!("{name}_indptr"))?,
        usizes(arrays, &alloc::format!("{name}_indices"))?,
        f64s(arrays, &alloc::format!("{name}_data"))?,
    )
}

fn csr_c128(arrays: &[(String, NpyArray)], name: &str) -> Result<Csr<Complex64>> {
    let shape = usizes(arrays, &alloc::format!("{name}_shape"))?;
    if shape.len() != 2 {
        return Err(missing(name));
    }
    let data = get(arrays, &alloc::format!("{name}_data"))
        .and_then(|a| a.to_c128())
        .ok_or_else(|| missing(name))?;
    Csr::from_parts(
        shape[0],
        shape[1],
        usizes(arrays, &alloc::format!("{name}_indptr"))?,
        usizes(arrays, &alloc::format!("{name}_indices"))?,
        data,
    )
}

impl ShapeData {
    /// Parses the bytes of a `duofm spectrum` archive and checks that sizes agree.
    pub fn from_npz(bytes: &[u8]) -> Result<ShapeData> {
        let a = read_npz(bytes)?;
        let v = f64s(&a, "vertices")?;
        if v.len() % 3 != 0 {
            return Err(missing("vertices"));
        }
        let vertices: Vec<[f64; 3]> = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let n = vertices.len();
        let f = usizes(&a, "faces")?;
        if f.len() % 3 != 0 || f.iter().any(|&i| i >= n) {
            return Err(Error::InvalidParameter {
                what: "faces in the .npz are malformed",
            });
        }
        let faces = f.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let evals = f64s(&a, "evals")?;
        let evecs = f64s(&a, "evecs")?;
        let mass = f64s(&a, "mass")?;
        if mass.len() != n || evecs.len() != n * evals.len() {
            return Err(Error::ShapeMismatch {
                what: "evecs/mass vs vertices in the .npz",
                expected: n,
                got: mass.len(),
            });
        }
        let cevals = get(&a, "cevals")
            .and_then(|x| x.to_f64())
            .unwrap_or_default();
        let cevecs = get(&a, "cevecs")
            .and_then(|x| x.to_c128())
            .unwrap_or_default();
        if cevecs.len() != n * cevals.len() {
            return Err(Error::ShapeMismatch {
                what: "cevecs vs vertices in the .npz",
                expected: n * cevals.len(),
                got: cevecs.len(),
            });
        }
        let grad_c = if cevals.is_empty() {
            None
        } else {
            Some(csr_c128(&a, "gradC")?)
        };
        let vertex_map = get(&a, "vertex_map")
            .and_then(|x| x.to_i64())
            .unwrap_or_default();
        if !vertex_map.is_empty()
            && (vertex_map.len() != n || vertex_map.iter().any(|&v| !(0..1 << 32).contains(&v)))
        {
            return Err(Error::InvalidParameter {
                what: "vertex_map in the .npz is malformed (length n, entries in [0, 2^32))",
            });
        }
        Ok(ShapeData {
            vertices,
            faces,
            vertex_map,
            evals,
            evecs,
            mass,
            grad_x: csr_f64(&a, "gradX")?,
            grad_y: csr_f64(&a, "gradY")?,
            cevals,
            cevecs,
            grad_c,
            mass_voronoi: get(&a, "mass_voronoi")
                .and_then(|x| x.to_f64())
                .unwrap_or_default(),
        })
    }

    /// Number of vertices.
    pub fn n(&self) -> usize {
        self.vertices.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::npy::NpyData;
    use crate::io::npz::NpzWriter;
    use alloc::vec;

    /// A one-triangle archive with the given `vertex_map` and gradients that are zero.
    fn archive(vertex_map: Vec<i64>) -> Vec<u8> {
        let mut w = NpzWriter::new();
        let arr = |shape: Vec<usize>, data: NpyData| NpyArray::new(shape, data).unwrap();
        w.add(
            "vertices",
            &arr(
                vec![3, 3],
                NpyData::F64(vec![0., 0., 0., 1., 0., 0., 0., 1., 0.]),
            ),
        )
        .unwrap();
        w.add("faces", &arr(vec![1, 3], NpyData::I64(vec![0, 1, 2])))
            .unwrap();
        w.add("evals", &arr(vec![1], NpyData::F64(vec![0.0])))
            .unwrap();
        w.add("evecs", &arr(vec![3, 1], NpyData::F64(vec![1.0; 3])))
            .unwrap();
        w.add("mass", &arr(vec![3], NpyData::F64(vec![1.0; 3])))
            .unwrap();
        for g in ["gradX", "gradY"] {
            w.add(
                &alloc::format!("{g}_shape"),
                &arr(vec![2], NpyData::I64(vec![3, 3])),
            )
            .unwrap();
            w.add(
                &alloc::format!("{g}_indptr"),
                &arr(vec![4], NpyData::I64(vec![0; 4])),
            )
            .unwrap();
            w.add(
                &alloc::format!("{g}_indices"),
                &arr(vec![0], NpyData::I64(vec![])),
            )
            .unwrap();
            w.add(
                &alloc::format!("{g}_data"),
                &arr(vec![0], NpyData::F64(vec![])),
            )
            .unwrap();
        }
        let len = vertex_map.len();
        w.add("vertex_map", &arr(vec![len], NpyData::I64(vertex_map)))
            .unwrap();
        w.finish()
    }

    #[test]
    fn vertex_map_is_checked() {
        let d = ShapeData::from_npz(&archive(vec![0, 2, 5])).unwrap();
        assert_eq!((d.n(), d.vertex_map.as_slice()), (3, &[0i64, 2, 5][..]));
        assert!(ShapeData::from_npz(&archive(vec![]))
            .unwrap()
            .vertex_map
            .is_empty());
        // Negative, beyond 2^32, or not one entry per vertex: an error, not a later panic.
        for bad in [
            vec![0, -1, 2],
            vec![0, 1, 1 << 32],
            vec![0, 1],
            vec![0, 1, 2, 3],
        ] {
            assert!(
                ShapeData::from_npz(&archive(bad.clone())).is_err(),
                "{bad:?}"
            );
        }
    }
}
