//! Triangle meshes: the container, its topology report, clean-up, normalisation and
//! simplification ([`simplify`]: quadric-error edge collapse to a target vertex count).
//!
//! The pipeline every operator sees is: parse ([`crate::io`]) → [`TriMesh::new`] (validates
//! indices and coordinates) → [`clean`] (drops degenerate and duplicate faces and
//! unreferenced vertices, keeping the index map) → [`normalize_unit_area`].

mod clean;
mod normalize;
pub mod shapes;
pub mod simplify;
mod topology;
pub(crate) mod tri_mesh;
pub(crate) use tri_mesh as tri_mesh_ops;

pub use clean::{clean, CleanReport};
pub use normalize::{normalize_unit_area, Normalization};
pub use simplify::{simplify, Simplified, SurfacePoint};
pub use topology::{topology, Topology};
pub use tri_mesh::TriMesh;
