//! The subcommands, one file each.

mod cache;
mod demo;
mod demo_mesh;
mod eval;
mod features;
mod info;
mod matching;
mod operators;
pub mod train;

pub use cache::cache;
pub use demo::demo;
pub use demo_mesh::demo_mesh;
pub use eval::{eval, EvalArgs};
pub use features::features;
pub use info::info;
pub use matching::{match_meshes, MatchOptions};
pub use operators::{operators, precompute_npz};
pub use train::{train, TrainArgs};
