//! The example's pair, made by the project's own generator (nothing third-party): the
//! bundled default pair of `duofm demo` (`duofm_kernel::mesh::shapes::demo_pair`, a
//! five-limbed figure and the same figure in another pose) at the icosphere level whose
//! vertex count `10·4^L + 2` is the first at least the one asked for, brought down to that
//! count by quadric edge collapse (`duofm_kernel::mesh::simplify`) when it is not exact.
//! The copy is deformed after the simplification, so both shapes keep one connectivity and
//! vertex order: the ground-truth map is the identity.
//!
//! This file is compiled twice: by `build.rs` (which writes the pair as binary PLY for the
//! firmware to embed) and in the library (for the host's `--vertices N` runs).

use alloc::vec::Vec;
use duofm_kernel::io::write_ply;
use duofm_kernel::mesh::shapes::{demo_figure, demo_pose};
use duofm_kernel::mesh::{simplify, TriMesh};
use duofm_kernel::{Error, Result};

/// Vertices of the pair embedded by default (the bundled default pair at level 3).
pub const DEFAULT_VERTICES: usize = 642;

/// Vertex count of the icosphere (and demo figure) at `level`.
pub const fn level_vertices(level: u32) -> usize {
    10 * (1 << (2 * level)) + 2
}

/// The pair with `n` vertices each (`n` at least 4 and at most 163 842, level 7).
pub fn pair(n: usize) -> Result<(TriMesh, TriMesh)> {
    let level = (0..=7u32)
        .find(|&l| level_vertices(l) >= n)
        .ok_or(Error::InvalidParameter {
            what: "the example's pair has at most 163 842 vertices",
        })?;
    let figure = demo_figure(level);
    let a = if level_vertices(level) == n {
        figure
    } else {
        simplify(&figure, n)?.mesh
    };
    let moved: Vec<[f64; 3]> = a.vertices().iter().map(|&p| demo_pose(p)).collect();
    let b = TriMesh::new(moved, a.faces().to_vec())?;
    Ok((a, b))
}

/// The pair with `n` vertices as two binary little-endian PLY files (`double` coordinates).
pub fn pair_ply(n: usize) -> Result<(Vec<u8>, Vec<u8>)> {
    let (a, b) = pair(n)?;
    Ok((write_ply(&a, None)?, write_ply(&b, None)?))
}
