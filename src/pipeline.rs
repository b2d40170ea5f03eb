//! The matching pipeline shared by `duofm match` and `duofm eval`: a shape's features
//! from the network, the functional map of a pair, and the vertex map (optionally refined
//! by ZoomOut).

use duofm_kernel::correspondence::{map_from_fmap, zoomout};
use duofm_kernel::descriptors::{wks, WksParams};
use duofm_kernel::fmap::{pair_loss, FmapParams, PairOutput, PairShape};
use duofm_kernel::io::shape_npz::ShapeData;
use duofm_kernel::nn::{DiffusionNet, Mode, ShapeInput, Tape};
use std::path::Path;

/// The model shipped with the project (`models/duofm-faust.safetensors`).
pub const SHIPPED_MODEL: &[u8] = include_bytes!("../models/duofm-faust.safetensors");

/// Loads `--model` or the shipped model.
pub fn load_model(path: Option<&Path>) -> Result<DiffusionNet<f32>, String> {
    let (bytes, name) = match path {
        Some(p) => (
            std::fs::read(p).map_err(|e| format!("cannot read model {}: {e}", p.display()))?,
            p.display().to_string(),
        ),
        None => (SHIPPED_MODEL.to_vec(), "the shipped model".to_string()),
    };
    DiffusionNet::from_safetensors(&bytes, 0.5)
        .map(|(n, _)| n)
        .map_err(|e| format!("{name}: {e}"))
}

/// A shape ready for matching: its precomputation, features and map-layer data.
pub struct Prepared {
    /// The precomputation (cleaned, unit-area mesh).
    pub data: ShapeData,
    /// Network output, `n × 128`.
    pub features: Vec<f64>,
    /// Map-layer data (no complex basis).
    pub pair: PairShape,
}

/// Runs the network on a precomputed shape.
pub fn prepare(net: &DiffusionNet<f32>, data: ShapeData, what: &str) -> Result<Prepared, String> {
    let n = data.n();
    let e = |err: duofm_kernel::Error| format!("{what}: {err}");
    let k = FmapParams::default().k;
    if data.evals.len() < k {
        return Err(format!(
            "{what}: the mesh has {n} vertices ({} eigenpairs); matching needs at least {k} (the size of the functional map)",
            data.evals.len()
        ));
    }
    let input = ShapeInput::<f32>::from_f64(
        &data.evecs,
        &data.evals,
        &data.mass,
        &data.grad_x,
        &data.grad_y,
    )
    .map_err(e)?;
    let w: Vec<f32> = wks(&data.evals, &data.evecs, n, &WksParams::default())
        .map_err(e)?
        .iter()
        .map(|&v| v as f32)
        .collect();
    if net.config.c_in != w.len() / n.max(1) {
        return Err(format!(
            "{what}: the model expects {} input channels, WKS has {}",
            net.config.c_in,
            w.len() / n.max(1)
        ));
    }
    let mut out = vec![0.0f32; n * net.config.c_out];
    // The shapes are prepared one after the other: the network's products may use both
    // threads.
    net.forward(
        &input,
        &w,
        Mode::Infer,
        &mut Tape::with_threads(2),
        &mut out,
    )
    .map_err(e)?;
    let fm = FmapParams {
        kq: 0,
        ..FmapParams::default()
    };
    let pair =
        PairShape::new(&data.evecs, &data.evals, &data.mass, Vec::new(), &[], &fm).map_err(e)?;
    Ok(Prepared {
        features: out.iter().map(|&v| v as f64).collect(),
        pair,
        data,
    })
}

/// ZoomOut settings (`--zoomout`): the reference's commented-out variant.
pub const ZOOMOUT: (usize, usize, usize) = (30, 100, 3);

/// The vertex map `T₁₂` (one cleaned target vertex per cleaned source vertex).
pub fn vertex_map(
    a: &Prepared,
    b: &Prepared,
    d: usize,
    refine: bool,
) -> Result<Vec<usize>, String> {
    vertex_map_and_fmap(a, b, d, refine).map(|(t, _)| t)
}

/// [`vertex_map`] and the map layer's output it came from (`C` and the pair's loss terms).
pub fn vertex_map_and_fmap(
    a: &Prepared,
    b: &Prepared,
    d: usize,
    refine: bool,
) -> Result<(Vec<usize>, PairOutput), String> {
    let fm = FmapParams {
        kq: 0,
        ..FmapParams::default()
    };
    let o = pair_loss(&a.pair, &b.pair, &a.features, &b.features, d, &fm, None)
        .map_err(|e| e.to_string())?;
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
    )
    .map_err(|e| e.to_string())?;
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
        )
        .map_err(|e| e.to_string())?;
    }
    Ok((t, o))
}
