//! A pair matched in memory, as `duofm match` matches two files: each side's working mesh
//! (its simplification when it is large, `crate::multires`), precomputed and run through
//! the network (`crate::pipeline`), the map between the working meshes, lifted back to every
//! cleaned vertex and then to the files' own vertex order, with the map's health report
//! (`crate::report`). The command line, the C library and the Python package call these.

use crate::load::Loaded;
use crate::multires::{lift, working_mesh};
use crate::pipeline::{prepare, Prepared};
use crate::report::Report;
use duofm_kernel::matching::{vertex_map_refined, Refinement};
use duofm_kernel::mesh::{Simplified, TriMesh};
use duofm_kernel::nn::{DiffusionNet, Tape};
use duofm_kernel::precompute::precompute;

/// Size of the Laplacian basis of a matched shape.
pub const K_EIG: usize = 128;

/// For each vertex of the input file, its cleaned index (dropped vertices take their
/// nearest kept vertex, by the file's coordinates).
pub fn file_to_clean(l: &Loaded) -> Vec<usize> {
    let nin = l.read.mesh.n_vertices();
    let inv = l.report.inverse_map(nin);
    let verts = l.read.mesh.vertices();
    let kept: Vec<usize> = (0..nin).filter(|&v| inv[v].is_some()).collect();
    (0..nin)
        .map(|v| match inv[v] {
            Some(c) => c as usize,
            None => {
                let p = verts[v];
                let best = kept
                    .iter()
                    .min_by(|&&a, &&b| {
                        let d = |q: [f64; 3]| (0..3).map(|i| (q[i] - p[i]).powi(2)).sum::<f64>();
                        d(verts[a]).total_cmp(&d(verts[b]))
                    })
                    .copied()
                    .unwrap_or(0);
                inv[best].map(|c| c as usize).unwrap_or(0)
            }
        })
        .collect()
}

/// A smooth colour of a mesh's coordinates (each axis of the bounding box to one channel).
pub fn coordinate_colors(v: &[[f64; 3]]) -> Vec<[u8; 3]> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in v {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    v.iter()
        .map(|p| {
            let mut c = [0u8; 3];
            for i in 0..3 {
                let t = if hi[i] > lo[i] {
                    (p[i] - lo[i]) / (hi[i] - lo[i])
                } else {
                    0.5
                };
                c[i] = (30.0 + 210.0 * t).round() as u8;
            }
            c
        })
        .collect()
}

/// One side of a pair: the mesh as loaded (cleaned, unit area), its simplification when it
/// is larger than the working resolution, and the working mesh prepared for matching.
pub struct Side {
    /// The mesh as read and cleaned.
    pub loaded: Loaded,
    /// Its simplification, when the working mesh is not the mesh itself.
    pub simplified: Option<Simplified>,
    /// The working mesh's precomputation and features.
    pub prepared: Prepared,
}

impl Side {
    /// Simplifies `loaded` when it is larger than `working` (`crate::multires`; 0: never),
    /// then [`Side::prepare`]s it (`threads` for the network's products).
    pub fn new(
        loaded: Loaded,
        working: usize,
        net: &DiffusionNet<f32>,
        name: &str,
        threads: usize,
    ) -> Result<Side, String> {
        let simplified = working_mesh(&loaded.mesh, working).map_err(|e| format!("{name}: {e}"))?;
        Side::prepare(loaded, simplified, net, name, threads)
    }

    /// The operators and spectrum of the working mesh ([`K_EIG`] eigenpairs, one thread)
    /// and its features from `net` (`threads` for the network's products).
    pub fn prepare(
        loaded: Loaded,
        simplified: Option<Simplified>,
        net: &DiffusionNet<f32>,
        name: &str,
        threads: usize,
    ) -> Result<Side, String> {
        let mesh = simplified.as_ref().map_or(&loaded.mesh, |s| &s.mesh);
        let d = precompute(mesh, K_EIG, 0).map_err(|e| format!("{name}: {e}"))?;
        let prepared = prepare(net, d, name, &mut Tape::with_threads(threads))?;
        Ok(Side {
            loaded,
            simplified,
            prepared,
        })
    }

    /// The mesh the network saw.
    pub fn working_mesh(&self) -> &TriMesh {
        self.simplified
            .as_ref()
            .map_or(&self.loaded.mesh, |s| &s.mesh)
    }
}

/// A side and the seconds it took.
pub type Timed = (Side, f64);

/// Both sides of a pair: `load_a` / `load_b` read and clean each mesh, which is then
/// simplified when large and precomputed, both at once on one thread each (the spectrum is
/// one thread's work, so two side by side use both cores); then the network runs on one
/// side after the other with both threads and one tape, whose memory the second side
/// reuses. Returns each side with the seconds it took (the first stage overlaps).
pub fn prepare_pair<A, B>(
    load_a: A,
    load_b: B,
    working: usize,
    net: &DiffusionNet<f32>,
    names: (&str, &str),
) -> Result<(Timed, Timed), String>
where
    A: FnOnce() -> Result<Loaded, String> + Send,
    B: FnOnce() -> Result<Loaded, String> + Send,
{
    let stage = |load: Result<Loaded, String>, name: &str, t: std::time::Instant| {
        let loaded = load?;
        let simplified = working_mesh(&loaded.mesh, working).map_err(|e| format!("{name}: {e}"))?;
        let mesh = simplified.as_ref().map_or(&loaded.mesh, |s| &s.mesh);
        let d = precompute(mesh, K_EIG, 0).map_err(|e| format!("{name}: {e}"))?;
        Ok::<_, String>((loaded, simplified, d, t.elapsed().as_secs_f64()))
    };
    let (ra, rb) = std::thread::scope(|sc| {
        let hb = sc.spawn(|| {
            let t = std::time::Instant::now();
            stage(load_b(), names.1, t)
        });
        let t = std::time::Instant::now();
        let ra = stage(load_a(), names.0, t);
        let rb = hb
            .join()
            .unwrap_or_else(|_| Err(format!("{}: worker thread panicked", names.1)));
        (ra, rb)
    });
    let mut tape = Tape::with_threads(2);
    let mut side = |(loaded, simplified, d, secs): (Loaded, Option<Simplified>, _, f64),
                    name: &str| {
        let t = std::time::Instant::now();
        let prepared = prepare(net, d, name, &mut tape)?;
        let side = Side {
            loaded,
            simplified,
            prepared,
        };
        Ok::<_, String>((side, secs + t.elapsed().as_secs_f64()))
    };
    let a = side(ra?, names.0)?;
    let b = side(rb?, names.1)?;
    Ok((a, b))
}

/// A solved direction `a → b`.
pub struct Matched {
    /// One cleaned vertex of `b` per cleaned vertex of `a`.
    pub clean: Vec<usize>,
    /// The health report of the map between the working meshes.
    pub report: Report,
}

impl Matched {
    /// The map in the files' terms: one 0-based vertex of `b`'s file per vertex of `a`'s
    /// file, in `a`'s file order (`duofm match`'s output).
    pub fn file_map(&self, a: &Side, b: &Side) -> Vec<u32> {
        file_to_clean(&a.loaded)
            .into_iter()
            .map(|c| b.loaded.report.vertex_map[self.clean[c]])
            .collect()
    }
}

/// The map `a → b` (`d`: the network's output width, `refine`: ZoomOut; broken maps are
/// repaired, the default [`Refinement`]) between the working meshes, its health report,
/// and the map lifted back to every cleaned vertex.
pub fn match_sides(a: &Side, b: &Side, d: usize, refine: bool) -> Result<Matched, String> {
    let r = Refinement {
        zoomout: refine,
        ..Refinement::default()
    };
    match_sides_with(a, b, d, r)
}

/// [`match_sides`] with its refinement chosen.
pub fn match_sides_with(a: &Side, b: &Side, d: usize, r: Refinement) -> Result<Matched, String> {
    let (tc, fmap, repair) =
        vertex_map_refined(&a.prepared, &b.prepared, d, r).map_err(|e| e.to_string())?;
    let report = Report::new(&a.prepared.data, &b.prepared.data, &tc, &fmap)?.with_repair(repair);
    let clean = lift(
        &a.loaded.mesh,
        a.simplified.as_ref(),
        &b.loaded.mesh,
        b.simplified.as_ref(),
        &tc,
    )?;
    Ok(Matched { clean, report })
}
