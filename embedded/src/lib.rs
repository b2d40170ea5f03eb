//! # duofm-embedded
//!
//! The kernel on a microcontroller: the computation of the firmware in `src/main.rs`, as a
//! `no_std` library so that the same code also runs natively (the host build of the same
//! binary) and the two maps can be compared.
//!
//! [`match_pair`] does what `duofm match` does for a pair, with the kernel's shared glue
//! and one thread: each mesh is read from bytes (`io::read_mesh`), cleaned and scaled to
//! unit area, gets its operators and 128 Laplacian eigenpairs (`precompute`), goes through
//! the shipped DiffusionNet (`matching::prepare`), and the pair's functional map gives the
//! vertex map (`matching::vertex_map_and_fmap`, without ZoomOut). [`MESH_A`], [`MESH_B`]
//! (the pair of [`pair`], made by `build.rs`) and [`MODEL`] (`models/duofm-faust.safetensors`)
//! are embedded in the image.
#![no_std]
#![warn(missing_docs)]

extern crate alloc;

pub mod pair;
pub mod peak;

use alloc::vec::Vec;
use core::fmt::{self, Write};
use duofm_kernel::io::crc32::crc32;
use duofm_kernel::io::{read_mesh, MeshFormat, ReadLimits};
use duofm_kernel::matching::{match_params, prepare, vertex_map_and_fmap, Prepared};
use duofm_kernel::mesh::{clean, normalize_unit_area, TriMesh};
use duofm_kernel::nn::DiffusionNet;
use duofm_kernel::precompute::precompute;
use duofm_kernel::Result;

include!(concat!(env!("OUT_DIR"), "/config.rs"));

/// The shipped model (f32 safetensors, PyTorch DiffusionNet's names).
pub static MODEL: &[u8] = include_bytes!("../../models/duofm-faust.safetensors");
/// The pair's source mesh, binary PLY (see [`pair`]).
pub static MESH_A: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/a.ply"));
/// The pair's target mesh, binary PLY: the source in another pose, same connectivity.
pub static MESH_B: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/b.ply"));

/// Laplacian eigenpairs per shape, as `duofm match` computes them.
pub const K: usize = 128;

/// The result of [`match_pair`].
pub struct Outcome {
    /// Vertices of the source and the target after clean-up.
    pub vertices: (usize, usize),
    /// `T₁₂`: one target vertex per source vertex (cleaned vertex order).
    pub map: Vec<usize>,
    /// Side of the functional map `C` (`k × k`).
    pub fmap_k: usize,
    /// CRC-32 of `C`'s entries as little-endian `f64`s: equal only when every bit of the
    /// spectra, the features and the map layer is.
    pub fmap_crc32: u32,
    /// `‖CCᵀ − I‖²`.
    pub loss_c: f64,
}

/// CRC-32 of a vertex map as little-endian `u32`s.
pub fn map_crc32(map: &[usize]) -> u32 {
    let bytes: Vec<u8> = map.iter().flat_map(|&t| (t as u32).to_le_bytes()).collect();
    crc32(&bytes)
}

/// Reads a mesh from bytes (format sniffed), cleans it and scales it to unit area, as the
/// command-line tool does.
pub fn load(bytes: &[u8]) -> Result<TriMesh> {
    let read = read_mesh(bytes, MeshFormat::sniff(bytes), &ReadLimits::default())?;
    let (mut mesh, _) = clean(&read.mesh)?;
    normalize_unit_area(&mut mesh)?;
    Ok(mesh)
}

/// A step of [`match_pair_with`], reported when it is done.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The network read from the safetensors bytes.
    Model,
    /// Mesh `0` (source) or `1` (target) read, cleaned, and its operators and spectrum
    /// computed.
    Spectrum(usize),
    /// The network run on mesh `0` or `1`.
    Network(usize),
    /// The functional map solved and the vertex map extracted.
    Map,
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ab = |i: &usize| if *i == 0 { "source" } else { "target" };
        match self {
            Stage::Model => write!(f, "model"),
            Stage::Spectrum(i) => write!(f, "spectrum of the {}", ab(i)),
            Stage::Network(i) => write!(f, "network on the {}", ab(i)),
            Stage::Map => write!(f, "map"),
        }
    }
}

fn prepared(
    net: &DiffusionNet<f32>,
    bytes: &[u8],
    i: usize,
    done: &mut dyn FnMut(Stage),
) -> Result<Prepared> {
    let mesh = load(bytes)?;
    let data = precompute(&mesh, K, 0)?;
    drop(mesh);
    done(Stage::Spectrum(i));
    let p = prepare(net, data, 1)?;
    done(Stage::Network(i));
    Ok(p)
}

/// Matches mesh `a` to mesh `b` (file bytes) with the model `model` (safetensors bytes).
pub fn match_pair(a: &[u8], b: &[u8], model: &[u8]) -> Result<Outcome> {
    match_pair_with(a, b, model, &mut |_| {})
}

/// [`match_pair`], calling `done` after each [`Stage`] (for per-stage memory figures).
pub fn match_pair_with(
    a: &[u8],
    b: &[u8],
    model: &[u8],
    done: &mut dyn FnMut(Stage),
) -> Result<Outcome> {
    let (net, _) = DiffusionNet::<f32>::from_safetensors(model, 0.5)?;
    done(Stage::Model);
    let d = net.config.c_out;
    let pa = prepared(&net, a, 0, done)?;
    let pb = prepared(&net, b, 1, done)?;
    // The network's 2 MB of weights are not needed for the map.
    drop(net);
    let (map, fmap) = vertex_map_and_fmap(&pa, &pb, d, false)?;
    done(Stage::Map);
    let c: Vec<u8> = fmap.c.iter().flat_map(|v| v.to_le_bytes()).collect();
    Ok(Outcome {
        vertices: (pa.data.n(), pb.data.n()),
        map,
        fmap_k: match_params().k,
        fmap_crc32: crc32(&c),
        loss_c: fmap.loss_c,
    })
}

/// Writes the outcome as the lines that firmware and host print and `scripts/ci/embedded.sh`
/// compares: the vertex counts, the functional map's CRC-32 and `‖CCᵀ − I‖²`, then
/// [`report_map`]'s lines.
pub fn report(o: &Outcome, w: &mut impl Write) -> fmt::Result {
    writeln!(w, "vertices: {} -> {}", o.vertices.0, o.vertices.1)?;
    writeln!(
        w,
        "fmap: C {k}x{k}, crc32 {:08x}, |CC^T - I|^2 {}",
        o.fmap_crc32,
        o.loss_c,
        k = o.fmap_k
    )?;
    report_map(&o.map, w)
}

/// Writes a vertex map's length and CRC-32 ([`map_crc32`]), its first 8 entries, and how
/// many source vertices it sends to the target vertex of the same index (the example
/// pair's ground truth is the identity).
pub fn report_map(map: &[usize], w: &mut impl Write) -> fmt::Result {
    writeln!(
        w,
        "map: {} entries, crc32 {:08x}",
        map.len(),
        map_crc32(map)
    )?;
    write!(w, "map head:")?;
    for t in map.iter().take(8) {
        write!(w, " {t}")?;
    }
    writeln!(w)?;
    let identity = map.iter().enumerate().filter(|&(i, &t)| i == t).count();
    writeln!(w, "identity: {identity} of {}", map.len())
}
