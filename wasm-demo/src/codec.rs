//! A shape's precomputation and features as bytes, so that one worker can precompute
//! the target while another does the source, and hand it over (`postMessage` of an
//! `ArrayBuffer`). Little-endian; every array is length-prefixed. Only the parts that
//! matching and fine-tuning with `k_Q = 0` read travel (the complex spectrum is
//! recomputed where it is needed).

use duofm_kernel::fmap::{FmapParams, PairShape};
use duofm_kernel::io::shape_npz::ShapeData;
use duofm_kernel::sparse::Csr;

use crate::pipeline::Prepared;

const MAGIC: &[u8; 8] = b"DUOFMPS1";

struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, x: usize) {
        self.0.extend_from_slice(&(x as u64).to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len());
        self.0.reserve(v.len() * 8);
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }
    fn usizes(&mut self, v: impl ExactSizeIterator<Item = usize>) {
        self.u64(v.len());
        for x in v {
            self.0.extend_from_slice(&(x as u64).to_le_bytes());
        }
    }
    fn csr(&mut self, m: &Csr<f64>) {
        self.u64(m.nrows());
        self.u64(m.ncols());
        self.usizes(m.indptr().iter().copied());
        self.usizes(m.indices().iter().copied());
        self.f64s(m.data());
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

const TRUNCATED: &str = "precomputation bytes: truncated or corrupt";

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).ok_or(TRUNCATED)?;
        let s = self.b.get(self.at..end).ok_or(TRUNCATED)?;
        self.at = end;
        Ok(s)
    }
    fn u64(&mut self) -> Result<usize, String> {
        let s = self.take(8)?;
        let v = u64::from_le_bytes(s.try_into().map_err(|_| TRUNCATED)?);
        usize::try_from(v).map_err(|_| TRUNCATED.to_string())
    }
    fn len(&mut self) -> Result<usize, String> {
        let n = self.u64()?;
        if n > (self.b.len() - self.at) / 8 {
            return Err(TRUNCATED.into());
        }
        Ok(n)
    }
    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.len()?;
        let s = self.take(n * 8)?;
        Ok(s.chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect())
    }
    fn usizes(&mut self) -> Result<Vec<usize>, String> {
        let n = self.len()?;
        let s = self.take(n * 8)?;
        s.chunks_exact(8)
            .map(|c| {
                let v = u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
                usize::try_from(v).map_err(|_| TRUNCATED.to_string())
            })
            .collect()
    }
    fn csr(&mut self) -> Result<Csr<f64>, String> {
        let (r, c) = (self.u64()?, self.u64()?);
        let (p, i, d) = (self.usizes()?, self.usizes()?, self.f64s()?);
        Csr::from_parts(r, c, p, i, d).map_err(|e| format!("precomputation bytes: {e}"))
    }
}

/// Encodes what matching needs of a prepared shape.
pub fn encode(d: &ShapeData, features: &[f64]) -> Vec<u8> {
    let mut w = Writer(Vec::with_capacity(
        8 * (d.evecs.len() + features.len() + 8 * d.n() + 64),
    ));
    w.0.extend_from_slice(MAGIC);
    let flat: Vec<f64> = d.vertices.iter().flatten().copied().collect();
    w.f64s(&flat);
    w.usizes(
        d.faces
            .iter()
            .flatten()
            .copied()
            .collect::<Vec<_>>()
            .into_iter(),
    );
    w.f64s(&d.evals);
    w.f64s(&d.evecs);
    w.f64s(&d.mass);
    w.f64s(&d.mass_voronoi);
    w.csr(&d.grad_x);
    w.csr(&d.grad_y);
    w.f64s(features);
    w.0
}

/// Decodes [`encode`]'s bytes.
pub fn decode(b: &[u8]) -> Result<(ShapeData, Vec<f64>), String> {
    if b.len() < 8 || &b[..8] != MAGIC {
        return Err("precomputation bytes: not made by this version".into());
    }
    let mut r = Reader { b, at: 8 };
    let v = r.f64s()?;
    let f = r.usizes()?;
    if v.len() % 3 != 0 || f.len() % 3 != 0 {
        return Err(TRUNCATED.into());
    }
    let d = ShapeData {
        vertices: v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        faces: f.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        vertex_map: Vec::new(),
        evals: r.f64s()?,
        evecs: r.f64s()?,
        mass: r.f64s()?,
        mass_voronoi: r.f64s()?,
        grad_x: r.csr()?,
        grad_y: r.csr()?,
        cevals: Vec::new(),
        cevecs: Vec::new(),
        grad_c: None,
    };
    let features = r.f64s()?;
    let n = d.n();
    let k = d.evals.len();
    if d.evecs.len() != n * k
        || d.mass.len() != n
        || d.mass_voronoi.len() != n
        || n == 0
        || features.len() % n != 0
    {
        return Err(TRUNCATED.into());
    }
    Ok((d, features))
}

/// A [`Prepared`] from decoded parts: the map-layer data is rebuilt exactly as
/// `pipeline::prepare` builds it (`k_Q = 0`).
pub fn prepared(data: ShapeData, features: Vec<f64>) -> Result<Prepared, String> {
    let fm = FmapParams {
        kq: 0,
        ..FmapParams::default()
    };
    let pair = PairShape::new(&data.evecs, &data.evals, &data.mass, Vec::new(), &[], &fm)
        .map_err(|e| e.to_string())?;
    Ok(Prepared {
        data,
        features,
        pair,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let mesh = duofm_kernel::mesh::shapes::icosphere(1);
        let d = duofm_kernel::precompute::precompute(&mesh, 8, 0).unwrap();
        let feats: Vec<f64> = (0..d.n() * 4).map(|i| i as f64 * 0.5).collect();
        let bytes = encode(&d, &feats);
        let (e, f) = decode(&bytes).unwrap();
        assert_eq!(f, feats);
        assert_eq!(e.vertices, d.vertices);
        assert_eq!(e.faces, d.faces);
        assert_eq!(e.evecs, d.evecs);
        assert_eq!(e.grad_x, d.grad_x);
        assert_eq!(e.grad_y, d.grad_y);
        for cut in [0, 7, 9, bytes.len() / 2, bytes.len() - 1] {
            assert!(decode(&bytes[..cut]).is_err());
        }
    }
}
