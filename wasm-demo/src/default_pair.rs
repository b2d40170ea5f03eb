//! The page's bundled default pair: the same as `duofm demo`'s, the kernel's
//! [`demo_pair`](duofm_kernel::mesh::shapes::demo_pair) (a five-limbed figure made by the
//! project, nothing third-party, and the same figure with its limbs turned at their
//! joints). Both have the same connectivity and vertex order, so the ground-truth map is
//! the identity.

/// Subdivision level of the default pair (2 562 vertices, 5 120 triangles), as `duofm demo`.
pub const LEVEL: u32 = 4;

pub use duofm_kernel::mesh::shapes::demo_pair as pair;
