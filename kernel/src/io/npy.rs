//! NumPy `.npy` arrays (format version 1.0/2.0), read and written in memory.
//!
//! Layout: magic `\x93NUMPY`, major and minor version bytes, a little-endian header
//! length (`u16` for 1.0, `u32` for 2.0/3.0), an ASCII Python dict
//! `{'descr': '<f8', 'fortran_order': False, 'shape': (n, 3), }` padded with spaces and
//! a newline to a multiple of 64 bytes, then the raw data (C order; `fortran_order: True`
//! arrays are reordered to C order when read).
//! Supported dtypes: `f8`, `f4`, `i8`, `i4`, `u1`, `c16` (either byte order when read).

use crate::error::{Error, Format, ParseErrorKind, Result};
use alloc::string::String;
use alloc::vec::Vec;
use core::fmt::Write;
use num_complex::Complex64;

/// The data of an array, by element type.
#[derive(Clone, Debug, PartialEq)]
pub enum NpyData {
    /// `float64`.
    F64(Vec<f64>),
    /// `float32`.
    F32(Vec<f32>),
    /// `int64`.
    I64(Vec<i64>),
    /// `int32`.
    I32(Vec<i32>),
    /// `uint8`.
    U8(Vec<u8>),
    /// `complex128`.
    C128(Vec<Complex64>),
}

impl NpyData {
    fn len(&self) -> usize {
        match self {
            NpyData::F64(v) => v.len(),
            NpyData::F32(v) => v.len(),
            NpyData::I64(v) => v.len(),
            NpyData::I32(v) => v.len(),
            NpyData::U8(v) => v.len(),
            NpyData::C128(v) => v.len(),
        }
    }
    fn descr(&self) -> &'static str {
        match self {
            NpyData::F64(_) => "<f8",
            NpyData::F32(_) => "<f4",
            NpyData::I64(_) => "<i8",
            NpyData::I32(_) => "<i4",
            NpyData::U8(_) => "|u1",
            NpyData::C128(_) => "<c16",
        }
    }
}

/// A C-ordered n-dimensional array.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyArray {
    /// The shape (empty for a scalar).
    pub shape: Vec<usize>,
    /// The elements in C (row-major) order.
    pub data: NpyData,
}

impl NpyArray {
    /// Builds an array, checking that the shape's product equals the data length.
    pub fn new(shape: Vec<usize>, data: NpyData) -> Result<Self> {
        let n = shape.iter().try_fold(1usize, |a, &b| a.checked_mul(b));
        if n != Some(data.len()) {
            return Err(Error::ShapeMismatch {
                what: "npy shape vs data length",
                expected: n.unwrap_or(usize::MAX),
                got: data.len(),
            });
        }
        Ok(NpyArray { shape, data })
    }

    /// The data as `f64`, converting `f32`/integers; `None` for complex.
    pub fn to_f64(&self) -> Option<Vec<f64>> {
        Some(match &self.data {
            NpyData::F64(v) => v.clone(),
            NpyData::F32(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::I64(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::I32(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::U8(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::C128(_) => return None,
        })
    }

    /// The data as `i64` when integral.
    pub fn to_i64(&self) -> Option<Vec<i64>> {
        Some(match &self.data {
            NpyData::I64(v) => v.clone(),
            NpyData::I32(v) => v.iter().map(|&x| x as i64).collect(),
            NpyData::U8(v) => v.iter().map(|&x| x as i64).collect(),
            _ => return None,
        })
    }

    /// The data as complex (real arrays get a zero imaginary part).
    pub fn to_c128(&self) -> Option<Vec<Complex64>> {
        match &self.data {
            NpyData::C128(v) => Some(v.clone()),
            _ => Some(
                self.to_f64()?
                    .into_iter()
                    .map(|x| Complex64::new(x, 0.0))
                    .collect(),
            ),
        }
    }

    /// Serialises to `.npy` bytes (format 1.0, little endian).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        self.write_to(&mut out);
        out
    }

    /// Appends the `.npy` bytes of [`to_bytes`](Self::to_bytes) to `out` (reserving
    /// exactly what they need).
    pub fn write_to(&self, out: &mut Vec<u8>) {
        let mut dict = String::new();
        let _ = write!(
            dict,
            "{{'descr': '{}', 'fortran_order': False, 'shape': (",
            self.data.descr()
        );
        for (i, d) in self.shape.iter().enumerate() {
            let _ = write!(dict, "{d}");
            if i + 1 < self.shape.len() || self.shape.len() == 1 {
                dict.push_str(", ");
            }
        }
        dict.push_str("), }");
        let total = 10 + dict.len() + 1;
        let pad = (64 - total % 64) % 64;
        for _ in 0..pad {
            dict.push(' ');
        }
        dict.push('\n');
        let width = match &self.data {
            NpyData::F64(_) | NpyData::I64(_) => 8,
            NpyData::F32(_) | NpyData::I32(_) => 4,
            NpyData::U8(_) => 1,
            NpyData::C128(_) => 16,
        };
        out.reserve(10 + dict.len() + self.data.len() * width);
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        out.extend_from_slice(dict.as_bytes());
        // Each element's little-endian bytes into a pre-sized tail (one pass the compiler
        // turns into a plain copy on little-endian targets).
        fn put<const W: usize, X: Copy>(out: &mut Vec<u8>, v: &[X], f: impl Fn(X) -> [u8; W]) {
            let start = out.len();
            out.resize(start + v.len() * W, 0);
            for (dst, &x) in out[start..].chunks_exact_mut(W).zip(v) {
                dst.copy_from_slice(&f(x));
            }
        }
        match &self.data {
            NpyData::F64(v) => put(out, v, f64::to_le_bytes),
            NpyData::F32(v) => put(out, v, f32::to_le_bytes),
            NpyData::I64(v) => put(out, v, i64::to_le_bytes),
            NpyData::I32(v) => put(out, v, i32::to_le_bytes),
            NpyData::U8(v) => out.extend_from_slice(v),
            NpyData::C128(v) => put(out, v, |x: Complex64| {
                let mut b = [0u8; 16];
                b[..8].copy_from_slice(&x.re.to_le_bytes());
                b[8..].copy_from_slice(&x.im.to_le_bytes());
                b
            }),
        }
    }

    /// Parses `.npy` bytes.
    pub fn from_bytes(b: &[u8]) -> Result<Self> {
        let e = |kind| Error::Parse {
            format: Format::Npy,
            line: 0,
            binary: true,
            kind,
        };
        if b.len() < 10 || &b[..6] != b"\x93NUMPY" {
            return Err(e(ParseErrorKind::BadHeader));
        }
        let (hlen, start): (usize, usize) = match b[6] {
            1 => (u16::from_le_bytes([b[8], b[9]]) as usize, 10),
            2 | 3 => {
                if b.len() < 12 {
                    return Err(e(ParseErrorKind::UnexpectedEof));
                }
                (u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize, 12)
            }
            _ => return Err(e(ParseErrorKind::Unsupported("npy version"))),
        };
        let end = start.checked_add(hlen).filter(|&x| x <= b.len());
        let end = end.ok_or(e(ParseErrorKind::UnexpectedEof))?;
        let header =
            core::str::from_utf8(&b[start..end]).map_err(|_| e(ParseErrorKind::BadHeader))?;
        let field = |key: &str| -> Option<&str> {
            let k = header.find(key)?;
            let rest = &header[k + key.len()..];
            let colon = rest.find(':')?;
            Some(rest[colon + 1..].trim_start())
        };
        let descr = field("'descr'").ok_or(e(ParseErrorKind::BadHeader))?;
        let descr = descr
            .strip_prefix('\'')
            .and_then(|d| d.split('\'').next())
            .ok_or(e(ParseErrorKind::BadHeader))?;
        let fortran = field("'fortran_order'").ok_or(e(ParseErrorKind::BadHeader))?;
        let fortran = fortran.starts_with("True");
        let shape_s = field("'shape'").ok_or(e(ParseErrorKind::BadHeader))?;
        let shape_s = shape_s
            .strip_prefix('(')
            .and_then(|s| s.split(')').next())
            .ok_or(e(ParseErrorKind::BadHeader))?;
        let mut shape = Vec::new();
        for part in shape_s.split(',') {
            let p = part.trim();
            if p.is_empty() {
                continue;
            }
            shape.push(
                p.parse::<usize>()
                    .map_err(|_| e(ParseErrorKind::BadHeader))?,
            );
        }
        let count = shape
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .ok_or(e(ParseErrorKind::Invalid("shape overflows")))?;
        if descr.len() < 2 || !descr.is_char_boundary(1) {
            return Err(e(ParseErrorKind::BadHeader));
        }
        let (order, ty) = descr.split_at(1);
        let big = match order {
            "<" | "|" | "=" => false,
            ">" => true,
            _ => return Err(e(ParseErrorKind::BadHeader)),
        };
        let size = match ty {
            "f8" | "i8" => 8,
            "f4" | "i4" => 4,
            "u1" | "b1" => 1,
            "c16" => 16,
            _ => return Err(e(ParseErrorKind::Unsupported("npy dtype"))),
        };
        let body = &b[end..];
        if count.checked_mul(size).is_none_or(|n| n > body.len()) {
            return Err(e(ParseErrorKind::UnexpectedEof));
        }
        let word = |i: usize, n: usize| -> [u8; 8] {
            let mut w = [0u8; 8];
            w[..n].copy_from_slice(&body[i..i + n]);
            if big {
                w[..n].reverse();
            }
            w
        };
        let data = match ty {
            "f8" => NpyData::F64(
                (0..count)
                    .map(|i| f64::from_le_bytes(word(8 * i, 8)))
                    .collect(),
            ),
            "i8" => NpyData::I64(
                (0..count)
                    .map(|i| i64::from_le_bytes(word(8 * i, 8)))
                    .collect(),
            ),
            "f4" => NpyData::F32(
                (0..count)
                    .map(|i| {
                        let w = word(4 * i, 4);
                        f32::from_le_bytes([w[0], w[1], w[2], w[3]])
                    })
                    .collect(),
            ),
            "i4" => NpyData::I32(
                (0..count)
                    .map(|i| {
                        let w = word(4 * i, 4);
                        i32::from_le_bytes([w[0], w[1], w[2], w[3]])
                    })
                    .collect(),
            ),
            "c16" => NpyData::C128(
                (0..count)
                    .map(|i| {
                        Complex64::new(
                            f64::from_le_bytes(word(16 * i, 8)),
                            f64::from_le_bytes(word(16 * i + 8, 8)),
                        )
                    })
                    .collect(),
            ),
            _ => NpyData::U8(body[..count].to_vec()),
        };
        let data = if fortran && shape.len() > 1 {
            match data {
                NpyData::F64(v) => NpyData::F64(fortran_to_c(&v, &shape)),
                NpyData::F32(v) => NpyData::F32(fortran_to_c(&v, &shape)),
                NpyData::I64(v) => NpyData::I64(fortran_to_c(&v, &shape)),
                NpyData::I32(v) => NpyData::I32(fortran_to_c(&v, &shape)),
                NpyData::U8(v) => NpyData::U8(fortran_to_c(&v, &shape)),
                NpyData::C128(v) => NpyData::C128(fortran_to_c(&v, &shape)),
            }
        } else {
            data
        };
        NpyArray::new(shape, data)
    }
}

/// Reorders column-major (`fortran_order`) data into row-major order.
fn fortran_to_c<T: Copy>(v: &[T], shape: &[usize]) -> Vec<T> {
    let d = shape.len();
    // Fortran strides: axis 0 fastest.
    let mut fstride = alloc::vec![1usize; d];
    for a in 1..d {
        fstride[a] = fstride[a - 1] * shape[a - 1];
    }
    let mut out = Vec::with_capacity(v.len());
    let mut idx = alloc::vec![0usize; d];
    for _ in 0..v.len() {
        let f: usize = idx.iter().zip(&fstride).map(|(i, s)| i * s).sum();
        out.push(v[f]);
        // Advance the C-order multi-index (last axis fastest).
        for a in (0..d).rev() {
            idx[a] += 1;
            if idx[a] < shape[a] {
                break;
            }
            idx[a] = 0;
        }
    }
    out
}
