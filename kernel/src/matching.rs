//! Matching a pair with a trained network: the glue every host shares (the CLI, the page,
//! the C library, the Python package and the microcontroller example).
//!
//! For each shape: the WKS descriptors of its spectrum (`descriptors::wks`) go through the
//! DiffusionNet (`nn`), giving features `F` (`n × d`). For the pair, the regularised
//! functional-map layer (`fmap::pair_loss`, DUO-FM eq. 1 with the resolvent mask) solves
//! `C₂₁` from the spectral coefficients of `F₁`, `F₂`, and the vertex map `T₁₂` is the
//! nearest neighbour of each row of `Φ₁ C₂₁ᵀ` among the rows of `Φ₂`
//! (`correspondence::map_from_fmap`), optionally refined by ZoomOut (Melzi et al. 2019).
//! Matching reads only the Laplacian basis: the complex one is not needed (`kq = 0`).

use crate::correspondence::{map_from_fmap, zoomout};
use crate::descriptors::{wks, WksParams};
use crate::fmap::{pair_loss, FmapParams, PairOutput, PairShape};
use crate::io::shape_npz::ShapeData;
use crate::nn::{DiffusionNet, Mode, ShapeInput, Tape};
use crate::{Error, Result};
use alloc::vec;
use alloc::vec::Vec;

/// ZoomOut settings of a refined match `(k_init, k_final, step)`: the DUO-FM reference's
/// commented-out variant.
pub const ZOOMOUT: (usize, usize, usize) = (30, 100, 3);

/// The map layer's settings for matching: the defaults without the complex basis.
pub fn match_params() -> FmapParams {
    FmapParams {
        kq: 0,
        ..FmapParams::default()
    }
}

/// A shape ready for matching: its precomputation, features and map-layer data.
pub struct Prepared {
    /// The precomputation (cleaned, unit-area mesh).
    pub data: ShapeData,
    /// Network output, `n × c_out`.
    pub features: Vec<f64>,
    /// Map-layer data (no complex basis).
    pub pair: PairShape,
}

/// Runs the network on a precomputed shape (`threads`: for its products; 1 without the
/// `parallel` feature).
///
/// Fails with [`Error::InvalidParameter`] when the shape has fewer eigenpairs than the
/// functional map's size or WKS has another width than the network's input.
pub fn prepare(net: &DiffusionNet<f32>, data: ShapeData, threads: usize) -> Result<Prepared> {
    prepare_with(net, data, &mut Tape::with_threads(threads))
}

/// [`prepare`] with a caller's tape (its threads; its buffers grow to the largest shape and
/// are reused, so shapes prepared one after the other fault in no new memory).
pub fn prepare_with(
    net: &DiffusionNet<f32>,
    data: ShapeData,
    tape: &mut Tape<f32>,
) -> Result<Prepared> {
    let n = data.n();
    if data.evals.len() < match_params().k {
        return Err(Error::InvalidParameter {
            what: "matching needs at least as many eigenpairs as the functional map's size",
        });
    }
    let input = ShapeInput::<f32>::from_f64(
        &data.evecs,
        &data.evals,
        &data.mass,
        &data.grad_x,
        &data.grad_y,
    )?;
    let w: Vec<f32> = wks(&data.evals, &data.evecs, n, &WksParams::default())?
        .iter()
        .map(|&v| v as f32)
        .collect();
    if net.config.c_in * n != w.len() {
        return Err(Error::InvalidParameter {
            what: "the model's input channels differ from the WKS width",
        });
    }
    let mut out = vec![0.0f32; n * net.config.c_out];
    net.forward(&input, &w, Mode::Infer, tape, &mut out)?;
    let pair = PairShape::new(
        &data.evecs,
        &data.evals,
        &data.mass,
        Vec::new(),
        &[],
        &match_params(),
    )?;
    Ok(Prepared {
        features: out.iter().map(|&v| v as f64).collect(),
        pair,
        data,
    })
}

/// The vertex map `T₁₂` (one target vertex per source vertex, both as prepared) and the
/// map layer's output it came from (`C` and the pair's loss terms); `d` is the feature
/// width, `refine` adds ZoomOut ([`ZOOMOUT`]).
pub fn vertex_map_and_fmap(
    a: &Prepared,
    b: &Prepared,
    d: usize,
    refine: bool,
) -> Result<(Vec<usize>, PairOutput)> {
    let fm = match_params();
    let o = pair_loss(&a.pair, &b.pair, &a.features, &b.features, d, &fm, None)?;
    let (ka, kb) = (a.data.evals.len(), b.data.evals.len());
    let mut t = map_from_fmap(
        &a.data.evecs,
        a.data.n(),
        ka,
        &b.data.evecs,
        b.data.n(),
        kb,
        &o.c,
        fm.k,
    )?;
    if refine {
        let (k0, k1, step) = ZOOMOUT;
        let k1 = k1.min(ka).min(kb);
        zoomout(
            &a.data.evecs,
            a.data.n(),
            ka,
            &a.data.mass,
            &b.data.evecs,
            b.data.n(),
            kb,
            &mut t,
            k0.min(k1),
            k1,
            step,
        )?;
    }
    Ok((t, o))
}
