//! The matching pipeline shared by `duofm match` and `duofm eval`: the shipped model, and
//! the kernel's matching glue (`duofm_kernel::matching`) with errors that name the shape.

use duofm_kernel::descriptors::WksParams;
use duofm_kernel::fmap::PairOutput;
use duofm_kernel::io::shape_npz::ShapeData;
use duofm_kernel::matching::match_params;
pub use duofm_kernel::matching::Prepared;
use duofm_kernel::nn::{DiffusionNet, Tape};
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

/// Runs the network on a precomputed shape (`duofm_kernel::matching::prepare_with`, on the
/// caller's tape: its threads, and its buffers reused from one shape to the next).
pub fn prepare(
    net: &DiffusionNet<f32>,
    data: ShapeData,
    what: &str,
    tape: &mut Tape<f32>,
) -> Result<Prepared, String> {
    let n = data.n();
    let k = match_params().k;
    if data.evals.len() < k {
        return Err(format!(
            "{what}: the mesh has {n} vertices ({} eigenpairs); matching needs at least {k} (the size of the functional map)",
            data.evals.len()
        ));
    }
    let ne = WksParams::default().n_energies;
    if net.config.c_in != ne {
        return Err(format!(
            "{what}: the model expects {} input channels, WKS has {ne}",
            net.config.c_in
        ));
    }
    duofm_kernel::matching::prepare_with(net, data, tape).map_err(|e| format!("{what}: {e}"))
}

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
    duofm_kernel::matching::vertex_map_and_fmap(a, b, d, refine).map_err(|e| e.to_string())
}
