//! The subcommands, one file each.

mod demo_mesh;
mod info;
mod operators;

pub use demo_mesh::demo_mesh;
pub use info::info;
pub use operators::operators;
