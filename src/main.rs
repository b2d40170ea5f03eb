//! `duofm`: the command-line tool of the duofm project.
//!
//! Every failure is reported as one line on stderr with exit status 2.

mod cache;
mod cmd;
mod heap;
mod progress;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[global_allocator]
static ALLOC: heap::HugePageAlloc = heap::HugePageAlloc;

/// Deep Orientation-Aware Functional Maps (DUO-FM) in Rust.
#[derive(Parser)]
#[command(name = "duofm", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a mesh's counts, topology and what the clean-up pass changes.
    Info {
        /// Mesh file (.off, .obj, .ply, .stl).
        mesh: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Compute DUO-FM's per-shape operators and write them to a NumPy .npz file.
    Operators {
        /// Mesh file (.off, .obj, .ply, .stl).
        mesh: PathBuf,
        /// Output .npz file.
        #[arg(long)]
        out: PathBuf,
        /// Keep the input coordinates (skip centring and scaling to unit area).
        #[arg(long)]
        no_normalize: bool,
        /// Also compute this many Laplacian eigenpairs (`evals`, `evecs`).
        #[arg(long, default_value_t = 0)]
        k: usize,
        /// Also compute this many connection-Laplacian eigenpairs (`cevals`, `cevecs`).
        #[arg(long, default_value_t = 0)]
        kq: usize,
    },
    /// Compute the operators and the spectra (a shape's whole precomputation) into a .npz.
    Spectrum {
        /// Mesh file (.off, .obj, .ply, .stl).
        mesh: PathBuf,
        /// Output .npz file.
        #[arg(long)]
        out: PathBuf,
        /// Number of Laplacian eigenpairs.
        #[arg(long, default_value_t = 128)]
        k: usize,
        /// Number of connection-Laplacian eigenpairs (0 to skip).
        #[arg(long, default_value_t = 20)]
        kq: usize,
        /// Keep the input coordinates (skip centring and scaling to unit area).
        #[arg(long)]
        no_normalize: bool,
    },
    /// Compute the WKS input and the network's output features of a precomputed shape.
    Features {
        /// A shape's precomputation (`duofm spectrum` output).
        shape: PathBuf,
        /// Model weights (.safetensors); default: a fresh initialisation from --seed.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Output .npz with `wks` and `features`.
        #[arg(long)]
        out: PathBuf,
        /// Seed of the fresh initialisation (without --model).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Write the network that was used (e.g. the fresh initialisation) here.
        #[arg(long)]
        save_init: Option<PathBuf>,
    },
    /// Train DUO-FM without supervision on all ordered pairs of a folder of meshes.
    Train {
        /// Folder of training meshes (.off, .obj, .ply, .stl).
        #[arg(long)]
        shapes: PathBuf,
        /// Output model (.safetensors); `MODEL.ckpt` and `MODEL.log` are written beside it.
        #[arg(long)]
        out: PathBuf,
        /// Number of epochs (each visits every ordered pair once). Default: 1.
        #[arg(long, conflicts_with = "steps")]
        epochs: Option<usize>,
        /// Number of steps in all (overrides --epochs).
        #[arg(long)]
        steps: Option<usize>,
        /// Continue from MODEL.ckpt.
        #[arg(long)]
        resume: bool,
        /// Seed of the initialisation, pair order and dropout masks.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Cache folder for the per-shape precomputations (default: $XDG_CACHE_HOME/duofm, else
        /// ~/.cache/duofm; the shapes folder is never written).
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Write a checkpoint every this many steps.
        #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..))]
        checkpoint_every: u64,
        /// Adam learning rate.
        #[arg(long, default_value_t = 1e-3)]
        lr: f64,
        /// Weight of the scalar-map orthogonality loss ‖CCᵀ − I‖².
        #[arg(long, default_value_t = 1.0)]
        w_c: f64,
        /// Weight of the complex-map orthogonality loss ‖QQᴴ − I‖² (0: no orientation term).
        #[arg(long, default_value_t = 1.0)]
        w_q: f64,
        /// Weight of the optional bijectivity loss ‖C₁₂C₂₁ − I‖² (0: off, as in DUO-FM).
        #[arg(long, default_value_t = 0.0)]
        w_bij: f64,
        /// Weight of the optional Laplacian-commutativity loss ‖CΛ₁ − Λ₂C‖², eigenvalues
        /// divided by their joint maximum (0: off, as in DUO-FM).
        #[arg(long, default_value_t = 0.0)]
        w_lap: f64,
        /// Weight of the optional coupling term ‖C − C_Π‖², C_Π = Φ₂⁺ Π₂₁ Φ₁ the functional
        /// map of the soft pointwise map Π₂₁ = softmax(F̂₂F̂₁ᵀ/τ) between the features (as in
        /// ULRSSM; 0: off, as in DUO-FM). Costs about 3× the step time on FAUST.
        #[arg(long, default_value_t = 0.0)]
        w_couple: f64,
        /// Temperature τ of the coupling term's soft map.
        #[arg(long, default_value_t = 0.07)]
        couple_tau: f64,
        /// Start from these weights instead of a fresh initialisation.
        #[arg(long)]
        init: Option<PathBuf>,
        /// Also keep a copy of the model every this many steps (MODEL.stepN.safetensors).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        snapshot_every: Option<u64>,
        /// Clip the gradient's global L2 norm to this value before the Adam update (off by
        /// default, as in the official code; a guard against the rare loss spikes that can
        /// derail a long run at lr 1e-3).
        #[arg(long)]
        clip_grad: Option<f64>,
        /// Dropout probability in the networks' MLPs while training (the official code's
        /// 0.5; 0 disables it). Like the loss weights, repeat it with `--resume`.
        #[arg(long, default_value_t = 0.5)]
        dropout: f64,
        /// Width of the network's blocks and MLP layers for a fresh initialisation (the
        /// official 128) [default: 128]. With `--init` the weights file sets it; repeat it
        /// with `--resume`.
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
        width: Option<u64>,
    },
    /// Match mesh A to mesh B: one target vertex index per source vertex.
    Match {
        /// Source mesh.
        a: PathBuf,
        /// Target mesh.
        b: PathBuf,
        /// Model weights (.safetensors); default: the model shipped with duofm.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Output map: one 0-based index of B's vertices per line, in A's vertex order.
        #[arg(long)]
        out: PathBuf,
        /// Also write B as a PLY coloured by the colours of A it is matched to.
        #[arg(long)]
        color_out: Option<PathBuf>,
        #[command(flatten)]
        refine: RefineArgs,
        #[command(flatten)]
        adapt: AdaptArgs,
        /// Print the result and the map's health report as JSON on stdout.
        #[arg(long)]
        json: bool,
        /// Working resolution: a mesh with more than ten times this many vertices is simplified
        /// to it, matched there, and the map brought back to every vertex (0: never).
        #[arg(long, default_value_t = 5000)]
        working_vertices: usize,
    },
    /// Score a model on a benchmark: geodesic error ×100 and mirror fraction per pair.
    Eval {
        /// Folder of meshes.
        #[arg(long)]
        shapes: PathBuf,
        /// Folder of ground-truth `NAME.vts` (and `NAME.sym.vts`) files.
        #[arg(long)]
        corres: PathBuf,
        /// Pairs to evaluate (two names per line); default: all ordered pairs.
        #[arg(long)]
        pairs: Option<PathBuf>,
        /// Model weights; default: the shipped model.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        refine: RefineArgs,
        #[command(flatten)]
        adapt: AdaptArgs,
        /// Cache folder for the precomputations (default: $XDG_CACHE_HOME/duofm, else
        /// ~/.cache/duofm; the shapes folder is never written).
        #[arg(long)]
        cache: Option<PathBuf>,
    },
    /// Show where the precomputation cache of `train` and `eval` is and what it holds, or
    /// empty it.
    Cache {
        /// The cache folder (default: $XDG_CACHE_HOME/duofm, else ~/.cache/duofm).
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Remove every cache entry (only files named like entries; nothing else).
        #[arg(long)]
        clear: bool,
    },
    /// The main job on the bundled default pair: write it, match it with the shipped model,
    /// colour the target, and score the map against the known ground truth.
    Demo {
        /// Folder for demo_a.off, demo_b.off, map.txt and demo_b_colored.ply.
        #[arg(long, default_value = "duofm-demo")]
        out_dir: PathBuf,
        /// Icosphere subdivision level of the pair (vertices = 10·4^level + 2).
        #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(3..=6))]
        level: u32,
        /// Model weights; default: the shipped model.
        #[arg(long)]
        model: Option<PathBuf>,
        #[command(flatten)]
        refine: RefineArgs,
    },
    /// Write the project's generated demo mesh (an asymmetric bumpy ellipsoid).
    DemoMesh {
        /// Output file; the extension picks the format (.off, .obj or .ply).
        #[arg(long, default_value = "demo.off")]
        out: PathBuf,
        /// Icosphere subdivision level (vertices = 10·4^level + 2).
        #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(0..=8))]
        level: u32,
    },
}

/// How the network's map is refined: `--no-zoomout` and `--no-repair` (both on by default).
#[derive(clap::Args, Debug)]
struct RefineArgs {
    /// Refine a healthy map with ZoomOut (30 → 128 eigenvectors, step 4): the default,
    /// accepted for scripts written when it was not.
    #[arg(long, conflicts_with = "no_zoomout")]
    zoomout: bool,
    /// Hand over a healthy map as the network gives it, without ZoomOut (about a second
    /// faster on a 5 000-vertex pair; a flagged map still goes through the repair).
    #[arg(long)]
    no_zoomout: bool,
    /// No orientation repair, even when the network's map's health report says it looks
    /// mirrored or torn (by default such a map is repaired through the target's symmetry);
    /// with `--no-zoomout` too, the network's map is handed over as it is.
    #[arg(long)]
    no_repair: bool,
}

impl RefineArgs {
    /// The kernel's refinement these flags ask for.
    fn refinement(&self) -> duofm_kernel::matching::Refinement {
        duofm_kernel::matching::Refinement {
            zoomout: self.zoomout || !self.no_zoomout,
            repair: !self.no_repair,
        }
    }
}

/// The per-pair adaptation options of `match` and `eval`.
#[derive(clap::Args, Debug)]
struct AdaptArgs {
    /// Adapt the network to the pair first: this many Adam steps of the unsupervised loss
    /// (both directions in turn, from the shipped or given weights; about 0.12 s a step for
    /// a 5 000-vertex pair on two cores).
    #[arg(long, default_value_t = 0)]
    adapt: usize,
    /// Learning rate of the adaptation.
    #[arg(long, default_value_t = duofm::adapt::ADAPT_LR)]
    adapt_lr: f64,
    /// Seed of the adaptation's dropout masks.
    #[arg(long, default_value_t = duofm::adapt::ADAPT_SEED)]
    adapt_seed: u64,
}

impl AdaptArgs {
    /// The adaptation asked for (`None` for 0 steps).
    fn options(&self) -> Option<duofm::adapt::AdaptOptions> {
        (self.adapt > 0).then_some(duofm::adapt::AdaptOptions {
            steps: self.adapt,
            lr: self.adapt_lr,
            seed: self.adapt_seed,
            use_q: true,
        })
    }
}

fn main() -> ExitCode {
    heap::tune();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info { mesh, json } => cmd::info(&mesh, json),
        Command::Operators {
            mesh,
            out,
            no_normalize,
            k,
            kq,
        } => cmd::operators(&mesh, &out, !no_normalize, k, kq),
        Command::Spectrum {
            mesh,
            out,
            k,
            kq,
            no_normalize,
        } => cmd::operators(&mesh, &out, !no_normalize, k, kq),
        Command::DemoMesh { out, level } => cmd::demo_mesh(&out, level),
        Command::Demo {
            out_dir,
            level,
            model,
            refine,
        } => cmd::demo(&out_dir, level, model.as_deref(), refine.refinement()),
        Command::Features {
            shape,
            model,
            out,
            seed,
            save_init,
        } => cmd::features(&shape, model.as_deref(), &out, seed, save_init.as_deref()),
        Command::Match {
            a,
            b,
            model,
            out,
            color_out,
            refine,
            adapt,
            json,
            working_vertices,
        } => cmd::match_meshes(
            &a,
            &b,
            &out,
            &cmd::MatchOptions {
                model: model.as_deref(),
                color_out: color_out.as_deref(),
                refine: refine.refinement(),
                adapt: adapt.options(),
                json,
                working: working_vertices,
            },
        ),
        Command::Eval {
            shapes,
            corres,
            pairs,
            model,
            json,
            refine,
            adapt,
            cache,
        } => cmd::eval(cmd::EvalArgs {
            shapes,
            corres,
            pairs,
            model,
            json,
            refine: refine.refinement(),
            adapt: adapt.options(),
            cache,
        }),
        Command::Cache { cache, clear } => cmd::cache(cache.as_deref(), clear),
        Command::Train {
            shapes,
            out,
            epochs,
            steps,
            resume,
            seed,
            cache,
            checkpoint_every,
            lr,
            w_c,
            w_q,
            w_bij,
            w_lap,
            w_couple,
            couple_tau,
            init,
            snapshot_every,
            clip_grad,
            dropout,
            width,
        } => cmd::train(cmd::TrainArgs {
            shapes,
            out,
            epochs,
            steps,
            resume,
            seed,
            cache,
            checkpoint_every: checkpoint_every as usize,
            lr,
            w_c,
            w_q,
            w_bij,
            w_lap,
            w_couple,
            couple_tau,
            init,
            snapshot_every: snapshot_every.map(|v| v as usize),
            clip_grad,
            dropout,
            width: width.map(|w| w as usize),
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let msg = e.replace('\n', " ");
            eprintln!("duofm: error: {msg}");
            ExitCode::from(2)
        }
    }
}
