//! `duofm`: the command-line tool of the duofm project.
//!
//! Every failure is reported as one line on stderr with exit status 2.

mod cmd;
mod load;
mod npz_out;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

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

fn main() -> ExitCode {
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
