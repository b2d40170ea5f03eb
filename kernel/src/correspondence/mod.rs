//! Point-to-point correspondences: extracting them and scoring them.
//!
//! - [`kd_tree`]: an exact k-d tree for nearest neighbours in `d` dimensions (`d = 50` is
//!   the main use: DUO-FM turns a functional map into a vertex map by querying the rows of
//!   `Φ1[:, :50]` against those of `Φ2[:, :50]·C`, digest §4e);
//! - [`nearest`]: exact nearest neighbours in high dimension by blocked `f32` products with
//!   an `f64` re-check of close calls (the map extraction's search);
//! - [`extract`]: vertex maps from functional maps, and ZoomOut refinement;
//! - [`geodesic`]: exact Dijkstra distances on a mesh's edge graph (Euclidean edge
//!   lengths), one source at a time into caller memory, or a whole distance matrix;
//! - [`vts`]: the `.vts` ground-truth files (one 1-based vertex index per template point);
//! - [`health`]: a map's health without ground truth (orientation kept, coverage,
//!   continuity); [`distortion`]: how much a map changes geodesic distances;
//! - [`inverse`]: a map turned around (`T_AB` from `T_BA`); [`anchor_remap`]: a map
//!   remapped from the anchors it keeps consistent (geodesic distances to them);
//! - [`symmetry`]: a shape's intrinsic reflective symmetry; [`descriptor_map`]: an
//!   orientation-preserving map between two shapes from descriptors alone;
//!   [`orientation_repair`]: sending the reversed part of a map through the symmetry;
//! - [`geodesic_error`]: the benchmark score (digest §5): per-template-point geodesic
//!   error divided by `sqrt(area₂)`, its mean, and the fraction of template points sent to
//!   the mirror-symmetric side.
//!
//! Conventions shared by the module: shape 1 is the source and shape 2 the target; a map
//! `T12` is a slice with one target vertex (0-based) per source vertex; template point `k`
//! matches `vts1[k]` on shape 1 with `vts2[k]` on shape 2 (all 0-based once parsed).

pub mod anchor_remap;
pub mod descriptor_map;
pub mod distortion;
pub mod extract;
pub mod geodesic;
pub mod geodesic_error;
pub mod health;
pub mod inverse;
pub mod kd_tree;
pub mod nearest;
pub mod orientation_repair;
pub mod symmetry;
pub mod vts;

pub use anchor_remap::{anchor_remap, AnchorParams};
pub use descriptor_map::{descriptor_map, Described};
pub use distortion::geodesic_distortion;
pub use extract::{map_from_fmap, nearest_rows, zoomout};
pub use geodesic::{geodesic_distances, geodesic_matrix, DijkstraWork, EdgeGraph};
pub use geodesic_error::{
    geodesic_errors, mirror_fraction, DijkstraOracle, DistanceMatrix, DistanceOracle, FnOracle,
    MirrorReport,
};
pub use health::{map_health, MapHealth};
pub use inverse::invert_map;
pub use kd_tree::{squared_distance, KdTree, Nearest, DEFAULT_LEAF_SIZE};
pub use nearest::nearest_exact;
pub use orientation_repair::{low_pass, repair_with_symmetry, vertex_orientation};
pub use symmetry::{self_symmetry, SymmetryParams};
pub use vts::parse_vts;
