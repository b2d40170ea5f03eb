//! `duofm train --shapes DIR [--epochs N | --steps N] --out MODEL.safetensors [--resume]`:
//! unsupervised DUO-FM training over all ordered pairs of a folder of meshes (digest §4d),
//! shuffled per epoch from the seed, batch 1, Adam. No ground truth is read.
//!
//! Files beside `--out`: `MODEL.ckpt` (weights, Adam moments and the step, as safetensors;
//! written every `--checkpoint-every` steps and at the end, together with the model
//! itself) and `MODEL.log` (one tab-separated line per step: losses, elapsed seconds and
//! the gradient norm before any clipping). `--resume` continues
//! from `MODEL.ckpt`: the pair order and dropout masks depend only on the seed and the step,
//! so a resumed run takes the same steps as an uninterrupted one. The checkpoint before the
//! latest is kept as `MODEL.ckpt.prev` (copy it over `MODEL.ckpt` to resume from there), and
//! a warning is printed when the running loss climbs far above its lowest value (a run
//! that diverged); `--clip-grad` bounds the gradient norm against such spikes.

use crate::cache::precomputed;
use crate::progress;
use duofm_kernel::fmap::FmapParams;
use duofm_kernel::io::safetensors::{read_safetensors, write_safetensors};
use duofm_kernel::nn::rng::Rng;
use duofm_kernel::nn::{DiffusionNet, NetConfig};
use duofm_kernel::train::{TrainShape, Trainer};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `duofm train`.
pub struct TrainArgs {
    pub shapes: PathBuf,
    pub out: PathBuf,
    pub epochs: Option<usize>,
    pub steps: Option<usize>,
    pub resume: bool,
    pub seed: u64,
    pub cache: Option<PathBuf>,
    pub checkpoint_every: usize,
    pub lr: f64,
    pub w_c: f64,
    pub w_q: f64,
    pub w_bij: f64,
    pub w_lap: f64,
    /// Weight of the coupling term `‖C − C_Π‖²` and its soft map's temperature.
    pub w_couple: f64,
    pub couple_tau: f64,
    pub init: Option<PathBuf>,
    pub snapshot_every: Option<usize>,
    pub clip_grad: Option<f64>,
    /// Dropout probability of the MLPs in training mode.
    pub dropout: f64,
    /// Block and MLP width of a freshly initialised network (`None`: 128, or the width of
    /// `--init`'s weights).
    pub width: Option<usize>,
}

/// Mesh files of a folder, sorted by name.
pub fn mesh_files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let rd =
        std::fs::read_dir(dir).map_err(|e| format!("cannot read folder {}: {e}", dir.display()))?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .map(|e| {
                    matches!(
                        e.to_ascii_lowercase().as_str(),
                        "off" | "obj" | "ply" | "stl"
                    )
                })
                .unwrap_or(false)
        })
        .collect();
    v.sort();
    if v.is_empty() {
        return Err(format!(
            "{}: no mesh files (.off, .obj, .ply, .stl)",
            dir.display()
        ));
    }
    Ok(v)
}

/// Precomputes (through the cache) and prepares every shape, on two threads.
pub fn prepare_shapes(
    files: &[PathBuf],
    cache: &Path,
    fmap: &FmapParams,
) -> Result<Vec<TrainShape>, String> {
    let t0 = Instant::now();
    let total = files.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<TrainShape, String>> = std::thread::scope(|sc| {
        let chunks: Vec<&[PathBuf]> = files.chunks(total.div_ceil(2).max(1)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                let done = &done;
                sc.spawn(move || {
                    chunk
                        .iter()
                        .map(|f| {
                            let (d, _) = precomputed(
                                f,
                                cache,
                                128,
                                if fmap.kq > 0 { 20.max(fmap.kq) } else { 0 },
                            )?;
                            let s = TrainShape::new(&d, fmap)
                                .map_err(|e| format!("{}: {e}", f.display()))?;
                            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                            progress::update(k, total, || {
                                format!("precomputing shapes {k}/{total}")
                            });
                            Ok(s)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| {
                h.join()
                    .unwrap_or_else(|_| vec![Err("worker panicked".into())])
            })
            .collect()
    });
    progress::finish(&format!(
        "{total} shapes ready in {:.1} s",
        t0.elapsed().as_secs_f64()
    ));
    results.into_iter().collect()
}

fn side_path(out: &Path, ext: &str) -> PathBuf {
    let mut p = out.as_os_str().to_owned();
    p.push(ext);
    PathBuf::from(p)
}

fn save_checkpoint(
    tr: &Trainer,
    step: usize,
    args: &TrainArgs,
    n_shapes: usize,
) -> Result<(), String> {
    let net = &tr.net;
    let meta_step = step.to_string();
    let meta_t = tr.adam.t.to_string();
    let meta_seed = args.seed.to_string();
    let meta_n = n_shapes.to_string();
    let meta = [
        ("step", meta_step.as_str()),
        ("adam_t", meta_t.as_str()),
        ("seed", meta_seed.as_str()),
        ("shapes", meta_n.as_str()),
    ];
    let mut list = net.named_tensors();
    let len = [net.layout.total];
    list.push(("adam.m", &len, &tr.adam.m));
    list.push(("adam.v", &len, &tr.adam.v));
    let ck = write_safetensors(&list, &meta).map_err(|e| e.to_string())?;
    let ckp = side_path(&args.out, ".ckpt");
    let tmp = side_path(&args.out, ".ckpt.tmp");
    std::fs::write(&tmp, ck).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    if ckp.exists() {
        let prev = side_path(&args.out, ".ckpt.prev");
        std::fs::rename(&ckp, &prev)
            .map_err(|e| format!("cannot write {}: {e}", prev.display()))?;
    }
    std::fs::rename(&tmp, &ckp).map_err(|e| format!("cannot write {}: {e}", ckp.display()))?;
    let model = net
        .to_safetensors(&[
            ("format", "pt"),
            ("duofm_step", meta_step.as_str()),
            ("duofm_seed", meta_seed.as_str()),
        ])
        .map_err(|e| e.to_string())?;
    let tmp = side_path(&args.out, ".tmp");
    std::fs::write(&tmp, model).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &args.out)
        .map_err(|e| format!("cannot write {}: {e}", args.out.display()))?;
    Ok(())
}

fn load_checkpoint(tr: &mut Trainer, path: &Path) -> Result<usize, String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("cannot read checkpoint {}: {e}", path.display()))?;
    let st = read_safetensors(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let meta = |k: &str| -> Result<u64, String> {
        st.metadata
            .iter()
            .find(|(a, _)| a == k)
            .and_then(|(_, v)| v.parse().ok())
            .ok_or(format!("{}: checkpoint lacks `{k}`", path.display()))
    };
    let step = meta("step")? as usize;
    tr.adam.t = meta("adam_t")?;
    for t in tr.net.layout.tensors.clone() {
        let v = st
            .get(&t.name)
            .ok_or(format!("{}: checkpoint lacks {}", path.display(), t.name))?
            .to_f32()
            .map_err(|e| e.to_string())?;
        if v.len() != t.len() {
            return Err(format!(
                "{}: {} has the wrong size (was the run started with another --width?)",
                path.display(),
                t.name
            ));
        }
        tr.net.params[t.offset..t.offset + t.len()].copy_from_slice(&v);
    }
    for (name, dst) in [("adam.m", &mut tr.adam.m), ("adam.v", &mut tr.adam.v)] {
        let v = st
            .get(name)
            .ok_or(format!("{}: checkpoint lacks {name}", path.display()))?
            .to_f32()
            .map_err(|e| e.to_string())?;
        if v.len() != dst.len() {
            return Err(format!("{}: {name} has the wrong size", path.display()));
        }
        dst.copy_from_slice(&v);
    }
    // A damaged file (or a run that diverged before it was written) must not be resumed:
    // NaN weights or moments would poison every later step without an error.
    let bad = if !tr.net.params.iter().all(|x| x.is_finite()) {
        Some("weights")
    } else if !tr.adam.m.iter().all(|x| x.is_finite()) {
        Some("adam.m")
    } else if !tr.adam.v.iter().all(|x| x.is_finite() && *x >= 0.0) {
        Some("adam.v")
    } else {
        None
    };
    if let Some(what) = bad {
        return Err(format!(
            "{}: {what} in the checkpoint holds non-finite (or, for adam.v, negative) values; \
             it cannot be resumed (restart without --resume, or from an earlier checkpoint)",
            path.display()
        ));
    }
    Ok(step)
}

/// The ordered pair of step `step`: epoch `step / P` shuffles all `P = n(n−1)` ordered
/// pairs with the seed's stream for that epoch.
pub struct PairOrder {
    n: usize,
    seed: u64,
    epoch: Option<usize>,
    order: Vec<(u32, u32)>,
}

impl PairOrder {
    pub fn new(n: usize, seed: u64) -> Self {
        PairOrder {
            n,
            seed,
            epoch: None,
            order: Vec::new(),
        }
    }

    pub fn per_epoch(&self) -> usize {
        self.n * (self.n - 1)
    }

    pub fn pair(&mut self, step: usize) -> (usize, usize) {
        let p = self.per_epoch();
        let e = step / p;
        if self.epoch != Some(e) {
            self.order.clear();
            for i in 0..self.n as u32 {
                for j in 0..self.n as u32 {
                    if i != j {
                        self.order.push((i, j));
                    }
                }
            }
            Rng::stream(self.seed, e as u64 + 1).shuffle(&mut self.order);
            self.epoch = Some(e);
        }
        let (i, j) = self.order[step % p];
        (i as usize, j as usize)
    }
}

/// Runs `duofm train`.
pub fn train(args: TrainArgs) -> Result<(), String> {
    let files = mesh_files(&args.shapes)?;
    if files.len() < 2 {
        return Err(format!(
            "{}: training needs at least 2 shapes",
            args.shapes.display()
        ));
    }
    let fmap = FmapParams {
        w_c: args.w_c,
        w_q: args.w_q,
        w_bij: args.w_bij,
        w_lap: args.w_lap,
        w_couple: args.w_couple,
        tau: args.couple_tau,
        ..FmapParams::default()
    };
    let cache = crate::cache::resolve(args.cache.as_deref())?;
    for (flag, w) in [
        ("--w-c", args.w_c),
        ("--w-q", args.w_q),
        ("--w-bij", args.w_bij),
        ("--w-lap", args.w_lap),
        ("--w-couple", args.w_couple),
    ] {
        // A negative weight would make the optimiser maximise its term.
        if !(w.is_finite() && w >= 0.0) {
            return Err(format!(
                "{flag} must be a finite weight ≥ 0 (0 turns the term off), not {w}"
            ));
        }
    }
    if !(args.couple_tau.is_finite() && args.couple_tau > 0.0) {
        return Err(format!(
            "--couple-tau must be a finite temperature > 0, not {}",
            args.couple_tau
        ));
    }
    if !(0.0..1.0).contains(&args.dropout) {
        return Err(format!(
            "--dropout must be a probability in [0, 1), not {}",
            args.dropout
        ));
    }
    crate::cache::announce(&cache);
    let shapes = prepare_shapes(&files, &cache, &fmap)?;
    let net = match &args.init {
        Some(p) => {
            let b = std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            let net = DiffusionNet::from_safetensors(&b, args.dropout)
                .map_err(|e| format!("{}: {e}", p.display()))?
                .0;
            if let Some(w) = args.width.filter(|&w| w != net.config.width) {
                return Err(format!(
                    "--width {w} contradicts --init {}, a network of width {}",
                    p.display(),
                    net.config.width
                ));
            }
            net
        }
        None => DiffusionNet::new(
            NetConfig {
                dropout: args.dropout,
                width: args.width.unwrap_or(128),
                mlp_hidden: vec![args.width.unwrap_or(128); 2],
                ..NetConfig::default()
            },
            args.seed,
        )
        .map_err(|e| e.to_string())?,
    };
    let mut tr = Trainer::new(net, fmap);
    tr.adam.lr = args.lr;
    if let Some(c) = args.clip_grad {
        if !(c.is_finite() && c > 0.0) {
            return Err(format!("--clip-grad must be a positive number, not {c}"));
        }
        tr.clip_grad = Some(c);
    }
    let mut order = PairOrder::new(shapes.len(), args.seed);
    let total = match (args.steps, args.epochs) {
        (Some(s), _) => s,
        (None, Some(e)) => e * order.per_epoch(),
        (None, None) => order.per_epoch(),
    };
    let mut step = 0;
    let ckpt = side_path(&args.out, ".ckpt");
    if args.resume {
        step = load_checkpoint(&mut tr, &ckpt)?;
        eprintln!("duofm: resumed from {} at step {step}", ckpt.display());
    }
    let log_path = side_path(&args.out, ".log");
    let mut log = std::fs::OpenOptions::new()
        .create(true)
        .append(args.resume)
        .write(true)
        .truncate(!args.resume)
        .open(&log_path)
        .map_err(|e| format!("cannot open {}: {e}", log_path.display()))?;
    if !args.resume {
        writeln!(
            log,
            "step\tepoch\tsource\ttarget\tloss\tloss_c\tloss_q\tseconds\tgrad_norm"
        )
        .map_err(|e| e.to_string())?;
    }
    eprintln!(
        "duofm: training on {} shapes ({} ordered pairs per epoch), steps {step}..{total}, seed {}",
        shapes.len(),
        order.per_epoch(),
        args.seed
    );
    let t0 = Instant::now();
    let start = step;
    let mut ema: Option<f64> = None;
    // Lowest running loss after the first steps, for the divergence warning.
    let mut best: Option<(f64, usize)> = None;
    let mut warned = false;
    while step < total {
        let (i, j) = order.pair(step);
        let seed = args.seed ^ (step as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let rep = tr.step(&shapes[i], &shapes[j], seed).map_err(|e| {
            format!(
                "step {step} ({} → {}): {e}",
                files[i].display(),
                files[j].display()
            )
        })?;
        step += 1;
        let el = t0.elapsed().as_secs_f64();
        writeln!(
            log,
            "{step}\t{}\t{i}\t{j}\t{:.6}\t{:.6}\t{:.6}\t{el:.2}\t{:.6e}",
            (step - 1) / order.per_epoch(),
            rep.loss,
            rep.loss_c,
            rep.loss_q,
            rep.grad_norm
        )
        .map_err(|e| e.to_string())?;
        ema = Some(match ema {
            None => rep.loss,
            Some(e) => 0.98 * e + 0.02 * rep.loss,
        });
        if let Some(e) = ema {
            if step - start >= 200 {
                if best.is_none_or(|(b, _)| e < b) {
                    best = Some((e, step));
                }
                if let Some((b, at)) = best {
                    if !warned && e > 3.0 * b {
                        warned = true;
                        eprintln!(
                            "\nduofm: warning: the running loss ({e:.3}) is over 3× its lowest \
                             ({b:.3} at step {at}): the run may have diverged; {} holds the \
                             checkpoint before the latest",
                            side_path(&args.out, ".ckpt.prev").display()
                        );
                    }
                }
            }
        }
        if !progress::live() || step % 10 == 0 || step == total {
            let rate = (step - start) as f64 / el.max(1e-9);
            let eta = (total - step) as f64 / rate.max(1e-9);
            progress::update(step, total, || {
                format!(
                    "step {step}/{total}  loss {:.3} (avg {:.3})  {rate:.2} steps/s  ETA {}   ",
                    rep.loss,
                    ema.unwrap_or(0.0),
                    fmt_secs(eta)
                )
            });
        }
        if step % args.checkpoint_every == 0 || step == total {
            save_checkpoint(&tr, step, &args, shapes.len())?;
            log.flush().map_err(|e| e.to_string())?;
        }
        if let Some(every) = args.snapshot_every {
            if step % every == 0 {
                let p = side_path(&args.out, &format!(".step{step}.safetensors"));
                let seed_s = args.seed.to_string();
                let step_s = step.to_string();
                let b = tr
                    .net
                    .to_safetensors(&[
                        ("format", "pt"),
                        ("duofm_step", step_s.as_str()),
                        ("duofm_seed", seed_s.as_str()),
                    ])
                    .map_err(|e| e.to_string())?;
                std::fs::write(&p, b).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
            }
        }
    }
    progress::end();
    eprintln!(
        "duofm: trained {} steps in {}; model {} (checkpoint {}, log {})",
        step - start,
        fmt_secs(t0.elapsed().as_secs_f64()),
        args.out.display(),
        ckpt.display(),
        log_path.display()
    );
    Ok(())
}

fn fmt_secs(s: f64) -> String {
    let s = s.max(0.0) as u64;
    format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}
