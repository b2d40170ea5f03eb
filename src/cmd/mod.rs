//! The subcommands, one file each.

mod demo_mesh;
mod info;
mod operators;
mod train;

pub use demo_mesh::demo_mesh;
pub use info::info;
pub use operators::{operators, precompute_npz};
pub use train::{train, TrainArgs};
