//! Test-time adaptation of the network to one pair (`--adapt N` of `duofm match` and
//! `duofm eval`): the kernel's [`PairAdaptation`] (the page's fine-tuning runs the same
//! type) on the two prepared shapes, then both shapes' features again with the adapted
//! weights. The shipped weights are not changed.

use duofm_kernel::adapt::{add_connection_spectrum, is_closed_manifold, PairAdaptation};
use duofm_kernel::matching::{network_features, Prepared};
use duofm_kernel::nn::{DiffusionNet, Tape};
use duofm_kernel::train::StepReport;
use std::time::Instant;

pub use duofm_kernel::adapt::{ADAPT_LR, ADAPT_SEED};

/// Settings of an adaptation.
#[derive(Clone, Copy, Debug)]
pub struct AdaptOptions {
    /// Adam steps (alternating the two directions).
    pub steps: usize,
    /// Learning rate.
    pub lr: f64,
    /// Seed of the dropout masks.
    pub seed: u64,
    /// Use the orientation-aware `‖QQᴴ − I‖²` term when both meshes are closed manifolds.
    pub use_q: bool,
}

impl AdaptOptions {
    /// `steps` steps with the defaults ([`ADAPT_LR`], [`ADAPT_SEED`], the `Q` term).
    pub fn steps(steps: usize) -> Self {
        AdaptOptions {
            steps,
            lr: ADAPT_LR,
            seed: ADAPT_SEED,
            use_q: true,
        }
    }
}

/// What an adaptation did.
#[derive(Clone, Debug)]
pub struct Adapted {
    /// The adapted network.
    pub net: DiffusionNet<f32>,
    /// Whether the loss had the `Q` term.
    pub with_q: bool,
    /// The pair's loss (source → target, evaluation mode) before and after.
    pub loss: (f64, f64),
    /// Seconds for the steps (without the set-up).
    pub seconds: f64,
    /// Seconds for the set-up (complex spectra, conversions) and the features again.
    pub setup_seconds: f64,
}

/// Adapts `net` to the pair `(a, b)` and replaces both shapes' features by the adapted
/// network's; `progress(i, report)` is called after step `i` (1-based).
pub fn adapt_pair(
    net: &DiffusionNet<f32>,
    a: &mut Prepared,
    b: &mut Prepared,
    o: &AdaptOptions,
    progress: &mut dyn FnMut(usize, &StepReport),
) -> Result<Adapted, String> {
    let t0 = Instant::now();
    let with_q = o.use_q
        && is_closed_manifold(&a.data).map_err(|e| e.to_string())?
        && is_closed_manifold(&b.data).map_err(|e| e.to_string())?;
    if with_q {
        for p in [&mut *a, &mut *b] {
            if p.data.cevals.is_empty() {
                add_connection_spectrum(&mut p.data)
                    .map_err(|e| format!("adaptation, complex spectrum: {e}"))?;
            }
        }
    }
    let mut ad = PairAdaptation::new(net, &a.data, &b.data, o.lr, with_q, o.seed)
        .map_err(|e| format!("adaptation: {e}"))?;
    let before = ad.evaluate().map_err(|e| e.to_string())?.loss;
    let setup = t0.elapsed().as_secs_f64();
    let t = Instant::now();
    for i in 0..o.steps {
        let r = ad
            .step()
            .map_err(|e| format!("adaptation step {}: {e}", i + 1))?;
        progress(i + 1, &r);
    }
    let seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let after = ad.evaluate().map_err(|e| e.to_string())?.loss;
    let adapted = ad.net().clone();
    let mut tape = Tape::with_threads(2);
    for p in [&mut *a, &mut *b] {
        p.features = network_features(&adapted, &p.data, &mut tape).map_err(|e| e.to_string())?;
    }
    Ok(Adapted {
        net: adapted,
        with_q,
        loss: (before, after),
        seconds,
        setup_seconds: setup + t.elapsed().as_secs_f64(),
    })
}
