//! NumPy `.npz` archives: a ZIP file of `.npy` members named `NAME.npy`.
//!
//! The writer produces an uncompressed (`STORED`) ZIP with CRC-32 checksums, readable by
//! `numpy.load`. The reader accepts STORED members, including the ZIP64 extra fields that
//! `numpy.savez` writes; it walks the central directory and verifies each CRC.
//! Compressed archives (`savez_compressed`) are refused with a clear error.

use super::npy::NpyArray;
use crate::error::{Error, Format, ParseErrorKind, Result};
use alloc::string::String;
use alloc::vec::Vec;

pub use super::crc32::{crc32, crc32_combine, crc32_threads};

/// Builds an `.npz` archive in memory.
#[derive(Default)]
pub struct NpzWriter {
    out: Vec<u8>,
    central: Vec<u8>,
    entries: u16,
    threads: usize,
}

impl NpzWriter {
    /// An empty archive.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty archive with room for about `bytes` of array data, so that adding that
    /// much never moves the archive.
    pub fn with_capacity(bytes: usize) -> Self {
        NpzWriter {
            out: Vec::with_capacity(bytes),
            ..Self::default()
        }
    }

    /// Checksums large arrays on up to `threads` threads (see [`crc32_threads`]; the same
    /// archive either way).
    pub fn with_threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// Adds `array` under `name` (stored as `name.npy`).
    pub fn add(&mut self, name: &str, array: &NpyArray) -> Result<()> {
        let fname = alloc::format!("{name}.npy");
        if self.entries == u16::MAX {
            return Err(Error::LimitExceeded {
                what: "arrays in an npz archive (ZIP64 is not written)",
                limit: u16::MAX as usize,
                requested: self.entries as usize + 1,
            });
        }
        // The local header is written with the CRC and sizes left zero, the data straight
        // after it (no intermediate copy), then the three fields are filled in.
        let offset = self.out.len();
        let n = fname.len() as u16;
        let local: [&[u8]; 11] = [
            &0x0403_4b50u32.to_le_bytes(),
            &20u16.to_le_bytes(),   // version needed
            &0u16.to_le_bytes(),    // flags
            &0u16.to_le_bytes(),    // method: stored
            &0u16.to_le_bytes(),    // time
            &0x21u16.to_le_bytes(), // date 1980-01-01
            &0u32.to_le_bytes(),    // CRC-32 (filled in below)
            &0u32.to_le_bytes(),    // compressed size (filled in below)
            &0u32.to_le_bytes(),    // size (filled in below)
            &n.to_le_bytes(),
            &0u16.to_le_bytes(),
        ];
        for p in local {
            self.out.extend_from_slice(p);
        }
        self.out.extend_from_slice(fname.as_bytes());
        let data_start = self.out.len();
        array.write_to(&mut self.out);
        let len = self.out.len() - data_start;
        if len > u32::MAX as usize - 1 || self.out.len() > u32::MAX as usize - 1 {
            self.out.truncate(offset);
            return Err(Error::LimitExceeded {
                what: "bytes in an npz archive (ZIP64 is not written)",
                limit: u32::MAX as usize,
                requested: offset + (fname.len() + 30) + len,
            });
        }
        let crc = crc32_threads(&self.out[data_start..], self.threads);
        let size = len as u32;
        self.out[offset + 14..offset + 18].copy_from_slice(&crc.to_le_bytes());
        self.out[offset + 18..offset + 22].copy_from_slice(&size.to_le_bytes());
        self.out[offset + 22..offset + 26].copy_from_slice(&size.to_le_bytes());
        let offset = offset as u32;
        let central: [&[u8]; 17] = [
            &0x0201_4b50u32.to_le_bytes(),
            &20u16.to_le_bytes(), // made by
            &20u16.to_le_bytes(), // needed
            &0u16.to_le_bytes(),
            &0u16.to_le_bytes(),
            &0u16.to_le_bytes(),
            &0x21u16.to_le_bytes(),
            &crc.to_le_bytes(),
            &size.to_le_bytes(),
            &size.to_le_bytes(),
            &n.to_le_bytes(),
            &0u16.to_le_bytes(), // extra
            &0u16.to_le_bytes(), // comment
            &0u16.to_le_bytes(), // disk
            &0u16.to_le_bytes(), // internal attrs
            &0u32.to_le_bytes(), // external attrs
            &offset.to_le_bytes(),
        ];
        for p in central {
            self.central.extend_from_slice(p);
        }
        self.central.extend_from_slice(fname.as_bytes());
        self.entries += 1;
        Ok(())
    }

    /// Finishes the archive and returns its bytes.
    pub fn finish(mut self) -> Vec<u8> {
        let cd_offset = self.out.len() as u32;
        let cd_size = self.central.len() as u32;
        self.out.extend_from_slice(&self.central);
        self.out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        self.out.extend_from_slice(&[0, 0, 0, 0]);
        self.out.extend_from_slice(&self.entries.to_le_bytes());
        self.out.extend_from_slice(&self.entries.to_le_bytes());
        self.out.extend_from_slice(&cd_size.to_le_bytes());
        self.out.extend_from_slice(&cd_offset.to_le_bytes());
        self.out.extend_from_slice(&0u16.to_le_bytes());
        self.out
    }
}

fn zerr(kind: ParseErrorKind, at: usize) -> Error {
    Error::Parse {
        format: Format::Npz,
        line: at,
        binary: true,
        kind,
    }
}

// Offsets come from the file (a ZIP64 record holds 64-bit ones): the end of each read is
// computed with an overflow check.
fn u16_at(b: &[u8], i: usize) -> Result<u16> {
    i.checked_add(2)
        .and_then(|e| b.get(i..e))
        .map(|s| u16::from_le_bytes([s[0], s[1]]))
        .ok_or(zerr(ParseErrorKind::UnexpectedEof, i))
}
fn u32_at(b: &[u8], i: usize) -> Result<u32> {
    i.checked_add(4)
        .and_then(|e| b.get(i..e))
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
        .ok_or(zerr(ParseErrorKind::UnexpectedEof, i))
}
fn u64_at(b: &[u8], i: usize) -> Result<u64> {
    i.checked_add(8)
        .and_then(|e| b.get(i..e))
        .map(|s| u64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]]))
        .ok_or(zerr(ParseErrorKind::UnexpectedEof, i))
}

/// Reads every member of an `.npz` archive, as `(name without ".npy", array)`.
pub fn read_npz(b: &[u8]) -> Result<Vec<(String, NpyArray)>> {
    // Find the end-of-central-directory record (it may be followed by a comment).
    let min = b.len().saturating_sub(22 + 65535);
    let eocd = (min..=b.len().saturating_sub(22))
        .rev()
        .find(|&i| b.len() >= 22 && b[i..i + 4] == 0x0605_4b50u32.to_le_bytes())
        .ok_or(zerr(ParseErrorKind::BadHeader, 0))?;
    let mut entries = u16_at(b, eocd + 10)? as u64;
    let mut cd = u32_at(b, eocd + 16)? as u64;
    // ZIP64 end-of-central-directory locator, if present.
    if eocd >= 20 && u32_at(b, eocd - 20)? == 0x0706_4b50 {
        let z = u64_at(b, eocd - 20 + 8)? as usize;
        if u32_at(b, z)? != 0x0606_4b50 {
            return Err(zerr(ParseErrorKind::BadHeader, z));
        }
        entries = u64_at(b, z + 32)?;
        cd = u64_at(b, z + 48)?;
    }
    let mut pos = usize::try_from(cd).map_err(|_| zerr(ParseErrorKind::BadHeader, eocd))?;
    let mut out = Vec::new();
    for _ in 0..entries {
        if u32_at(b, pos)? != 0x0201_4b50 {
            return Err(zerr(ParseErrorKind::BadHeader, pos));
        }
        let method = u16_at(b, pos + 10)?;
        let crc = u32_at(b, pos + 16)?;
        let mut csize = u32_at(b, pos + 20)? as u64;
        let usize_ = u32_at(b, pos + 24)? as u64;
        let nlen = u16_at(b, pos + 28)? as usize;
        let xlen = u16_at(b, pos + 30)? as usize;
        let clen = u16_at(b, pos + 32)? as usize;
        let mut local = u32_at(b, pos + 42)? as u64;
        let name = b
            .get(pos + 46..pos + 46 + nlen)
            .ok_or(zerr(ParseErrorKind::UnexpectedEof, pos))?;
        let extra = b
            .get(pos + 46 + nlen..pos + 46 + nlen + xlen)
            .ok_or(zerr(ParseErrorKind::UnexpectedEof, pos))?;
        // ZIP64 extended information: present fields are those stored as 0xFFFFFFFF.
        let mut x = 0;
        while x + 4 <= extra.len() {
            let id = u16::from_le_bytes([extra[x], extra[x + 1]]);
            let len = u16::from_le_bytes([extra[x + 2], extra[x + 3]]) as usize;
            if id == 1 {
                let mut f = x + 4;
                let mut take = |v: &mut u64| -> Result<()> {
                    if *v == 0xFFFF_FFFF {
                        *v = u64_at(extra, f)?;
                        f += 8;
                    }
                    Ok(())
                };
                let mut us = usize_;
                take(&mut us)?;
                take(&mut csize)?;
                take(&mut local)?;
            }
            x += 4 + len;
        }
        if method != 0 {
            return Err(zerr(
                ParseErrorKind::Unsupported("compressed npz member (write it with numpy.savez)"),
                pos,
            ));
        }
        let l = usize::try_from(local).map_err(|_| zerr(ParseErrorKind::BadHeader, pos))?;
        if u32_at(b, l)? != 0x0403_4b50 {
            return Err(zerr(ParseErrorKind::BadHeader, l));
        }
        let start = l + 30 + u16_at(b, l + 26)? as usize + u16_at(b, l + 28)? as usize;
        let len = usize::try_from(csize).map_err(|_| zerr(ParseErrorKind::BadHeader, pos))?;
        let data = start
            .checked_add(len)
            .and_then(|e| b.get(start..e))
            .ok_or(zerr(ParseErrorKind::UnexpectedEof, start))?;
        if crc32(data) != crc {
            return Err(zerr(ParseErrorKind::Invalid("CRC mismatch"), start));
        }
        let name = core::str::from_utf8(name).map_err(|_| zerr(ParseErrorKind::BadHeader, pos))?;
        let name = name.strip_suffix(".npy").unwrap_or(name);
        out.push((String::from(name), NpyArray::from_bytes(data)?));
        pos += 46 + nlen + xlen + clen;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::npy::NpyData;
    use num_complex::Complex64;

    #[test]
    fn round_trip() {
        let a = NpyArray::new(
            alloc::vec![2, 3],
            NpyData::F64(alloc::vec![1.0, 2.0, 3.0, 4.0, 5.0, -6.5]),
        )
        .unwrap();
        let c = NpyArray::new(
            alloc::vec![2],
            NpyData::C128(alloc::vec![
                Complex64::new(1.0, -2.0),
                Complex64::new(0.5, 3.0)
            ]),
        )
        .unwrap();
        let i = NpyArray::new(alloc::vec![1, 3], NpyData::I64(alloc::vec![7, -8, 9])).unwrap();
        let mut w = NpzWriter::new();
        w.add("a", &a).unwrap();
        w.add("c", &c).unwrap();
        w.add("faces", &i).unwrap();
        let bytes = w.finish();
        let r = read_npz(&bytes).unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!(r[0], (String::from("a"), a));
        assert_eq!(r[1], (String::from("c"), c));
        assert_eq!(r[2], (String::from("faces"), i));
        let mut bad = bytes.clone();
        bad[60] ^= 1;
        assert!(read_npz(&bad).is_err());
        assert!(read_npz(&bytes[..bytes.len() - 5]).is_err());
    }

    /// Regression (found by `cargo fuzz run read_npz`): an empty `descr` string.
    #[test]
    fn empty_descr_is_an_error() {
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        let h = b"{'descr':'', 'fortran_order': False, 'shape': (0,), }\n";
        b.extend_from_slice(&(h.len() as u16).to_le_bytes());
        b.extend_from_slice(h);
        assert!(NpyArray::from_bytes(&b).is_err());
    }

    /// Regression (found while reviewing for the fuzz work, reproduced with the `read_npz`
    /// target): ZIP64 offsets near `u64::MAX` overflowed `offset + 4` (a panic in builds
    /// with overflow checks).
    #[test]
    fn zip64_offsets_near_the_limit_are_errors() {
        let eocd = |b: &mut Vec<u8>| {
            b.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
            b.extend_from_slice(&[0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        };
        let locator = |b: &mut Vec<u8>, z: u64| {
            b.extend_from_slice(&0x0706_4b50u32.to_le_bytes());
            b.extend_from_slice(&0u32.to_le_bytes());
            b.extend_from_slice(&z.to_le_bytes());
            b.extend_from_slice(&1u32.to_le_bytes());
        };
        // The locator points past the end of memory.
        for z in [u64::MAX, u64::MAX - 1, u64::MAX - 3] {
            let mut b = Vec::new();
            locator(&mut b, z);
            eocd(&mut b);
            assert!(read_npz(&b).is_err());
        }
        // A ZIP64 end record whose central-directory offset is near the limit.
        for cd in [u64::MAX, u64::MAX - 16] {
            let mut b = 0x0606_4b50u32.to_le_bytes().to_vec();
            b.extend_from_slice(&44u64.to_le_bytes());
            b.extend_from_slice(&[45, 0, 45, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
            b.extend_from_slice(&1u64.to_le_bytes());
            b.extend_from_slice(&1u64.to_le_bytes());
            b.extend_from_slice(&0u64.to_le_bytes());
            b.extend_from_slice(&cd.to_le_bytes());
            locator(&mut b, 0);
            eocd(&mut b);
            assert!(read_npz(&b).is_err());
        }
    }

    #[test]
    fn header_is_64_aligned() {
        let a = NpyArray::new(alloc::vec![5], NpyData::F32(alloc::vec![0.0; 5])).unwrap();
        let b = a.to_bytes();
        let h = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + h) % 64, 0);
        assert_eq!(NpyArray::from_bytes(&b).unwrap(), a);
    }
}
