//! `duofm features [--model M.safetensors] SHAPE.npz --out F.npz [--seed S]
//! [--save-init M.safetensors]`: the network's input (`wks`, n × 128) and output
//! (`features`, n × 128) for a shape precomputed by `duofm spectrum`. Without `--model`, a
//! network freshly initialised from `--seed` (PyTorch's default initialisation) is used.

use duofm::npz_out::dense;
use duofm_kernel::descriptors::{wks, WksParams};
use duofm_kernel::io::npy::NpyData;
use duofm_kernel::io::npz::NpzWriter;
use duofm_kernel::io::shape_npz::ShapeData;
use duofm_kernel::nn::{DiffusionNet, Mode, NetConfig, ShapeInput, Tape};
use std::path::Path;
use std::time::Instant;

/// Runs `duofm features`.
pub fn features(
    shape: &Path,
    model: Option<&Path>,
    out: &Path,
    seed: u64,
    save_init: Option<&Path>,
) -> Result<(), String> {
    let t0 = Instant::now();
    let name = shape.display();
    let bytes = std::fs::read(shape).map_err(|e| format!("cannot read {name}: {e}"))?;
    let d = ShapeData::from_npz(&bytes).map_err(|e| format!("{name}: {e}"))?;
    let net = match model {
        Some(m) => {
            let b = std::fs::read(m).map_err(|e| format!("cannot read {}: {e}", m.display()))?;
            DiffusionNet::from_safetensors(&b, 0.5)
                .map_err(|e| format!("{}: {e}", m.display()))?
                .0
        }
        None => DiffusionNet::new(NetConfig::default(), seed).map_err(|e| e.to_string())?,
    };
    if let Some(p) = save_init {
        let seed_s = seed.to_string();
        let b = net
            .to_safetensors(&[("format", "pt"), ("duofm_init_seed", seed_s.as_str())])
            .map_err(|e| e.to_string())?;
        std::fs::write(p, b).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    }
    let n = d.n();
    let w =
        wks(&d.evals, &d.evecs, n, &WksParams::default()).map_err(|e| format!("{name}: {e}"))?;
    let ne = w.len() / n;
    if ne != net.config.c_in {
        return Err(format!(
            "{name}: the model takes {} input channels but the WKS has {ne}",
            net.config.c_in
        ));
    }
    let input = ShapeInput::<f32>::from_f64(&d.evecs, &d.evals, &d.mass, &d.grad_x, &d.grad_y)
        .map_err(|e| format!("{name}: {e}"))?;
    let x: Vec<f32> = w.iter().map(|&v| v as f32).collect();
    let mut f = vec![0.0f32; n * net.config.c_out];
    let t = Instant::now();
    net.forward(&input, &x, Mode::Infer, &mut Tape::with_threads(2), &mut f)
        .map_err(|e| format!("{name}: {e}"))?;
    let tnet = t.elapsed().as_secs_f64();
    let mut z = NpzWriter::new();
    dense(&mut z, "wks", vec![n, ne], NpyData::F64(w))?;
    dense(
        &mut z,
        "features",
        vec![n, net.config.c_out],
        NpyData::F32(f),
    )?;
    std::fs::write(out, z.finish()).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    eprintln!(
        "duofm: {n} vertices -> {} (network {tnet:.3} s, total {:.3} s)",
        out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
