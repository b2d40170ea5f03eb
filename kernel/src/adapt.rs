//! Per-pair test-time adaptation: a few Adam steps of the unsupervised DUO-FM loss on the
//! pair being matched, starting from the trained weights (as ULRSSM, Cao, Roetzer &
//! Bernard 2023, fine-tunes on each test pair).
//!
//! The loss is the training loss of `train` on the two shapes: `‖CCᵀ − I‖²` and, when both
//! meshes are closed manifolds and `with_q`, the orientation-aware `‖QQᴴ − I‖²` of the
//! complex map (DUO-FM eq. 3; it needs the connection-Laplacian spectrum, which
//! [`add_connection_spectrum`] adds to a matching precomputation). Steps alternate the two
//! orders of the pair (even steps source → target, odd steps target → source), so the
//! network is adapted to both directions; step `i`'s dropout masks are drawn from
//! `seed ^ i·0x9E3779B97F4A7C15`, so a run is reproducible bit for bit for a given seed and
//! thread count. The CLI (`duofm match --adapt N`, `duofm eval --adapt N`), the page's
//! fine-tuning and the Python package all step this one type.

use alloc::vec::Vec;

use crate::eigen::{generalized_smallest, SpectrumParams};
use crate::error::Result;
use crate::fmap::FmapParams;
use crate::geometry::ShapeOperators;
use crate::io::shape_npz::ShapeData;
use crate::mesh::{topology, TriMesh};
use crate::nn::DiffusionNet;
use crate::train::{StepReport, TrainShape, Trainer};

/// Size of the complex basis the adaptation's `Q` term uses (DUO-FM's `k_Q`).
pub const K_Q: usize = 20;

/// The default learning rate of an adaptation (a tenth of training's).
pub const ADAPT_LR: f64 = 1e-4;

/// The default seed of an adaptation's dropout masks.
pub const ADAPT_SEED: u64 = 0xD00F;

fn mesh_of(data: &ShapeData) -> Result<TriMesh> {
    let faces: Vec<[u32; 3]> = data.faces.iter().map(|f| f.map(|i| i as u32)).collect();
    TriMesh::new(data.vertices.clone(), faces)
}

/// Whether a precomputation's mesh is one closed, manifold piece (what the `Q` term needs).
pub fn is_closed_manifold(data: &ShapeData) -> Result<bool> {
    let t = topology(&mesh_of(data)?);
    Ok(t.boundary_edges == 0 && t.nonmanifold_edges == 0 && t.components == 1)
}

/// Adds the connection-Laplacian spectrum (`K_Q` eigenpairs, Voronoi mass) and the complex
/// gradient to a precomputation made without them (`kq = 0`), from its own cleaned mesh.
pub fn add_connection_spectrum(data: &mut ShapeData) -> Result<()> {
    let mesh = mesh_of(data)?;
    let ops = ShapeOperators::compute(&mesh)?;
    let c = generalized_smallest(
        &ops.connection_laplacian,
        &ops.mass_voronoi,
        &SpectrumParams::connection(K_Q.min(mesh.n_vertices())),
    )?;
    data.cevals = c.values;
    data.cevecs = c.vectors;
    data.grad_c = Some(ops.grad_complex);
    data.mass_voronoi = ops.mass_voronoi;
    Ok(())
}

/// An adaptation in progress: the network, its optimiser and the two shapes.
pub struct PairAdaptation {
    trainer: Trainer,
    a: TrainShape,
    b: TrainShape,
    steps: u64,
    seed: u64,
    with_q: bool,
}

impl PairAdaptation {
    /// Starts from `net` on the precomputed shapes `a` and `b`, with learning rate `lr`.
    /// With `with_q`, both shapes must carry the complex spectrum
    /// ([`add_connection_spectrum`]) and the loss has the `Q` term.
    pub fn new(
        net: &DiffusionNet<f32>,
        a: &ShapeData,
        b: &ShapeData,
        lr: f64,
        with_q: bool,
        seed: u64,
    ) -> Result<Self> {
        let fm = FmapParams {
            kq: if with_q { K_Q } else { 0 },
            ..FmapParams::default()
        };
        let ta = TrainShape::new(a, &fm)?;
        let tb = TrainShape::new(b, &fm)?;
        let mut trainer = Trainer::new(net.clone(), fm);
        trainer.adam.lr = lr;
        Ok(PairAdaptation {
            trainer,
            a: ta,
            b: tb,
            steps: 0,
            seed,
            with_q,
        })
    }

    /// Whether the loss has the `Q` term.
    pub fn with_q(&self) -> bool {
        self.with_q
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// One Adam step (module docs: order and seed); returns its loss terms.
    pub fn step(&mut self) -> Result<StepReport> {
        let seed = self.seed ^ self.steps.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let r = if self.steps.is_multiple_of(2) {
            self.trainer.step(&self.a, &self.b, seed)
        } else {
            self.trainer.step(&self.b, &self.a, seed)
        }?;
        self.steps += 1;
        Ok(r)
    }

    /// The pair's loss (source → target) in evaluation mode.
    pub fn evaluate(&mut self) -> Result<StepReport> {
        self.trainer.evaluate(&self.a, &self.b)
    }

    /// The network as adapted so far.
    pub fn net(&self) -> &DiffusionNet<f32> {
        &self.trainer.net
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::normalize_unit_area;
    use crate::mesh::shapes::demo_pair;
    use crate::nn::NetConfig;
    use crate::precompute::precompute;
    use alloc::vec;

    fn pair() -> (ShapeData, ShapeData) {
        let (mut a, mut b) = demo_pair(2);
        normalize_unit_area(&mut a).unwrap();
        normalize_unit_area(&mut b).unwrap();
        let mut da = precompute(&a, 60, 0).unwrap();
        let mut db = precompute(&b, 60, 0).unwrap();
        add_connection_spectrum(&mut da).unwrap();
        add_connection_spectrum(&mut db).unwrap();
        (da, db)
    }

    #[test]
    fn adaptation_is_reproducible_and_lowers_the_loss() {
        let (a, b) = pair();
        assert!(is_closed_manifold(&a).unwrap());
        assert_eq!(a.cevals.len(), K_Q);
        let cfg = NetConfig {
            c_in: 128,
            c_out: 16,
            width: 16,
            n_blocks: 1,
            mlp_hidden: vec![16],
            dropout: 0.5,
        };
        let net = DiffusionNet::<f32>::new(cfg, 1).unwrap();
        let run = || {
            let mut ad = PairAdaptation::new(&net, &a, &b, 1e-3, true, 7).unwrap();
            let before = ad.evaluate().unwrap().loss;
            for _ in 0..12 {
                ad.step().unwrap();
            }
            let after = ad.evaluate().unwrap().loss;
            assert_eq!(ad.steps(), 12);
            (before, after, ad.net().params.clone())
        };
        let (b1, a1, p1) = run();
        let (b2, a2, p2) = run();
        assert_eq!((b1, a1), (b2, a2));
        assert_eq!(p1, p2);
        assert!(a1 < b1, "loss {b1} → {a1}");
    }
}
