//! # duofm-wasm-demo
//!
//! The duofm kernel for the in-browser matcher (`www/`): parse a mesh from bytes,
//! precompute its operators and spectrum, run the shipped DiffusionNet, solve the map
//! (optionally refined by ZoomOut), and fine-tune the network on one pair with the
//! unsupervised DUO-FM loss. The page runs all of it in Web Workers (`www/worker.js`).
//!
//! **The matching logic is the CLI's own source**, not a copy: `src/load.rs`,
//! `src/pipeline.rs`, `src/multires.rs`, `src/matcher.rs` and `src/report.rs` of the `duofm`
//! package are compiled into
//! this crate as modules (`#[path]`), so the browser's map is computed by exactly the code
//! behind `duofm match` (features → `C` → `T₁₂` → optional ZoomOut → the source file's
//! vertex order, indexing the target file's vertices). Only reading bytes instead of a
//! path ([`load_bytes`]) is written here.
//!
//! The JavaScript API (through wasm-bindgen): [`Model`], [`Shape`], [`match_shapes`] →
//! [`MatchResult`], [`FineTuner`], [`default_pair_off`], [`gemm_isa`]. Times are measured
//! on the JavaScript side (`performance.now()`; `std::time` does not exist on
//! `wasm32-unknown-unknown`).

// The CLI's modules: only part of each is used here (no file system in a browser).
#[allow(dead_code)]
#[path = "../../src/load.rs"]
mod load;
#[allow(dead_code)]
#[path = "../../src/matcher.rs"]
mod matcher;
#[allow(dead_code)]
#[path = "../../src/multires.rs"]
mod multires;
#[allow(dead_code)]
#[path = "../../src/pipeline.rs"]
mod pipeline;
#[allow(dead_code)]
#[path = "../../src/report.rs"]
mod report;

pub mod codec;
pub mod default_pair;

use duofm_kernel::adapt::{add_connection_spectrum, PairAdaptation, ADAPT_SEED};
use duofm_kernel::dense::GemmScalar;
use duofm_kernel::io::{read_mesh, write_ply, MeshFormat, ReadLimits};
use duofm_kernel::mesh::normalize_unit_area;
use duofm_kernel::nn::{DiffusionNet, Tape};
use duofm_kernel::precompute::precompute;
use duofm_kernel::Error;
use wasm_bindgen::prelude::*;

pub use load::Loaded;
pub use pipeline::Prepared;

/// Vertex limit of the page unless it asks for another (`?maxVertices=`). A mesh of up to
/// 50 000 vertices is matched as it is (about 16–19 MB per 1 000 vertices in a worker); a
/// larger one is simplified to the working resolution first, and then costs a few hundred
/// bytes per vertex (the file, the mesh, the simplification, the way back), so two meshes of
/// 2 000 000 vertices stay inside wasm32's 4 GB.
pub const DEFAULT_MAX_VERTICES: u32 = 2_000_000;

/// Size of the Laplacian basis (as `duofm match`).
pub const K_EIG: usize = 128;
/// Size of the complex basis for fine-tuning with the `Q` term (DUO-FM's `k_Q`).
pub const K_Q: usize = duofm_kernel::adapt::K_Q;

fn js_err(e: impl core::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// Installs the panic hook (panics become readable console errors).
#[wasm_bindgen(start)]
pub fn start() {
    console_error_panic_hook::set_once();
}

/// The GEMM micro-kernel this build uses (`"wasm-simd128"` when built with `+simd128`).
#[wasm_bindgen]
pub fn gemm_isa() -> String {
    <f32 as GemmScalar>::best_kernel().isa.to_string()
}

/// Vertices a `v` line declares in an OBJ (for the "too large" message: the streaming
/// reader stops at the limit without knowing the total).
fn count_obj_vertices(bytes: &[u8]) -> usize {
    bytes
        .split(|&c| c == b'\n')
        .filter(|l| {
            let l = l.trim_ascii_start();
            l.len() > 1 && l[0] == b'v' && (l[1] == b' ' || l[1] == b'\t')
        })
        .count()
}

/// One-line description of a reading error, naming the file; a mesh over the limits
/// says so plainly.
fn read_error(e: Error, bytes: &[u8], name: &str, fmt: Option<MeshFormat>) -> String {
    if let Error::LimitExceeded {
        what,
        limit,
        requested,
    } = e
    {
        if what == "vertices" || what == "faces" {
            let n = if what == "vertices" && fmt == Some(MeshFormat::Obj) {
                count_obj_vertices(bytes)
            } else {
                requested
            };
            let count = if n > limit + 1 {
                n.to_string()
            } else {
                format!("more than {limit}")
            };
            return format!(
                "{name}: mesh too large: {count} {what} (limit {limit} in this page; \
                 use the command line `duofm match` for bigger meshes)"
            );
        }
    }
    format!("{name}: {e}")
}

/// `crate::load::load` for bytes: read (format from the name's extension, else sniffed),
/// then `load::prepare` (topology, clean-up, unit-area normalisation).
pub fn load_bytes(bytes: &[u8], name: &str, max_vertices: usize) -> Result<Loaded, String> {
    if bytes.is_empty() {
        return Err(format!("{name}: the file is empty"));
    }
    let limits = ReadLimits {
        max_vertices,
        max_faces: max_vertices.saturating_mul(4).max(16),
        ..ReadLimits::default()
    };
    let fmt = MeshFormat::from_extension(name).or_else(|| MeshFormat::sniff(bytes));
    let read = read_mesh(bytes, fmt, &limits).map_err(|e| read_error(e, bytes, name, fmt))?;
    load::prepare(read, name, true)
}

/// A DiffusionNet (the shipped model or a fine-tuned one).
#[wasm_bindgen]
pub struct Model {
    net: DiffusionNet<f32>,
}

#[wasm_bindgen]
impl Model {
    /// Reads a `.safetensors` model (as `duofm match --model`; dropout 0.5 for training).
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8]) -> Result<Model, JsError> {
        DiffusionNet::from_safetensors(bytes, 0.5)
            .map(|(net, _)| Model { net })
            .map_err(|e| js_err(format!("model: {e}")))
    }

    /// Output channels (the feature dimension).
    pub fn c_out(&self) -> usize {
        self.net.config.c_out
    }

    /// The weights as `.safetensors` (a fine-tuned model can be saved and reused).
    pub fn to_safetensors(&self) -> Result<Vec<u8>, JsError> {
        self.net
            .to_safetensors(&[("duofm_source", "fine-tuned in the browser")])
            .map_err(js_err)
    }
}

/// One mesh: as read from its file, cleaned, and (after [`Shape::precompute`] and
/// [`Shape::compute_features`]) ready for matching.
#[wasm_bindgen]
pub struct Shape {
    name: String,
    loaded: Loaded,
    /// For each file vertex, its cleaned index (`matcher::file_to_clean`).
    f2c: Vec<usize>,
    /// The precomputation before features are computed.
    data: Option<duofm_kernel::io::shape_npz::ShapeData>,
    prepared: Option<Prepared>,
    /// The simplification matched instead of the mesh, for a mesh above ten times the
    /// working resolution (`multires::working_mesh`, as `duofm match`).
    simplified: Option<duofm_kernel::mesh::Simplified>,
}

impl Shape {
    fn take_data(&mut self) -> Result<duofm_kernel::io::shape_npz::ShapeData, JsError> {
        if let Some(d) = self.data.take() {
            return Ok(d);
        }
        self.prepared
            .take()
            .map(|p| p.data)
            .ok_or_else(|| js_err(format!("{}: not precomputed", self.name)))
    }

    fn prepared(&self) -> Result<&Prepared, JsError> {
        self.prepared
            .as_ref()
            .ok_or_else(|| js_err(format!("{}: features not computed", self.name)))
    }

    /// The loaded mesh (read, clean-up report, cleaned mesh).
    pub fn loaded(&self) -> &Loaded {
        &self.loaded
    }

    /// The mesh that is matched: the simplification's after [`Shape::simplify`] simplified
    /// it, else the cleaned mesh.
    fn working_mesh(&self) -> &duofm_kernel::mesh::TriMesh {
        self.simplified
            .as_ref()
            .map_or(&self.loaded.mesh, |s| &s.mesh)
    }
}

#[wasm_bindgen]
impl Shape {
    /// Reads and cleans a mesh (OFF, OBJ, PLY, STL); `name` is the file name (its
    /// extension picks the format, else the content is sniffed). Meshes with more than
    /// `max_vertices` vertices are refused with "mesh too large".
    pub fn parse(bytes: &[u8], name: &str, max_vertices: u32) -> Result<Shape, JsError> {
        let loaded = load_bytes(bytes, name, max_vertices as usize).map_err(js_err)?;
        let f2c = matcher::file_to_clean(&loaded);
        Ok(Shape {
            name: name.to_string(),
            loaded,
            f2c,
            data: None,
            prepared: None,
            simplified: None,
        })
    }

    /// Simplifies the mesh to the working resolution when it has more than ten times as
    /// many vertices (`duofm match`'s `multires::working_mesh`); returns whether it did.
    pub fn simplify(&mut self) -> Result<bool, JsError> {
        self.simplified = multires::working_mesh(&self.loaded.mesh, multires::WORKING_VERTICES)
            .map_err(|e| js_err(format!("{}: {e}", self.name)))?;
        self.data = None;
        self.prepared = None;
        Ok(self.simplified.is_some())
    }

    /// The file name given to [`Shape::parse`].
    pub fn name(&self) -> String {
        self.name.clone()
    }

    /// Vertices in the file.
    pub fn n_file_vertices(&self) -> usize {
        self.loaded.read.mesh.n_vertices()
    }

    /// Vertices after clean-up.
    pub fn n_vertices(&self) -> usize {
        self.loaded.mesh.n_vertices()
    }

    /// Whether the cleaned mesh is closed, manifold and connected (needed for the `Q` term
    /// of fine-tuning).
    pub fn is_closed_manifold(&self) -> bool {
        let t = &self.loaded.topology;
        t.boundary_edges == 0 && t.nonmanifold_edges == 0 && t.components == 1
    }

    /// The mesh's statistics and clean-up as JSON (counts as read, what the clean-up
    /// removed, topology after clean-up, normalisation scale).
    pub fn info_json(&self) -> String {
        let l = &self.loaded;
        let t = &l.topology;
        let r = &l.report;
        let (scale, cx, cy, cz) = l
            .normalization
            .as_ref()
            .map(|n| (n.scale, n.centroid[0], n.centroid[1], n.centroid[2]))
            .unwrap_or((1.0, 0.0, 0.0, 0.0));
        format!(
            concat!(
                "{{\"vertices\":{},\"triangles\":{},\"source_faces\":{},\"polygons\":{},",
                "\"colors\":{},",
                "\"removed_degenerate_faces\":{},\"removed_duplicate_faces\":{},",
                "\"removed_unreferenced_vertices\":{},",
                "\"clean_vertices\":{},\"clean_triangles\":{},",
                "\"edges\":{},\"boundary_edges\":{},\"boundary_loops\":{},",
                "\"nonmanifold_edges\":{},\"components\":{},\"euler\":{},\"area\":{},",
                "\"closed_manifold\":{},\"scale\":{},\"centroid\":[{},{},{}]}}"
            ),
            l.read.mesh.n_vertices(),
            l.read.mesh.n_faces(),
            l.read.source_faces,
            l.read.polygons,
            l.read.colors.is_some(),
            r.removed_degenerate_faces,
            r.removed_duplicate_faces,
            r.removed_unreferenced_vertices,
            l.mesh.n_vertices(),
            l.mesh.n_faces(),
            t.edges,
            t.boundary_edges,
            t.boundary_loops,
            t.nonmanifold_edges,
            t.components,
            t.euler,
            finite(t.area),
            self.is_closed_manifold(),
            finite(scale),
            finite(cx),
            finite(cy),
            finite(cz),
        )
    }

    /// The file's vertices (`x y z` per vertex, file order) for drawing.
    pub fn positions(&self) -> Vec<f32> {
        self.loaded
            .read
            .mesh
            .vertices()
            .iter()
            .flat_map(|p| p.map(|x| x as f32))
            .collect()
    }

    /// The file's triangles (polygons fan-triangulated), indexing [`Shape::positions`].
    pub fn triangles(&self) -> Vec<u32> {
        self.loaded
            .read
            .mesh
            .faces()
            .iter()
            .flat_map(|f| *f)
            .collect()
    }

    /// For each file vertex, its position on the cleaned unit-area mesh (`x y z`): the
    /// frame in which the page computes errors and texture coordinates.
    pub fn normalized_positions(&self) -> Vec<f32> {
        let v = self.loaded.mesh.vertices();
        self.f2c
            .iter()
            .flat_map(|&c| v[c].map(|x| x as f32))
            .collect()
    }

    /// Operators and the 128 smallest Laplacian eigenpairs (`precompute(mesh, 128, 0)`,
    /// as `duofm match`).
    pub fn precompute(&mut self) -> Result<(), JsError> {
        let d = precompute(self.working_mesh(), K_EIG, 0)
            .map_err(|e| js_err(format!("{}: {e}", self.name)))?;
        self.data = Some(d);
        self.prepared = None;
        Ok(())
    }

    /// Runs the network (`pipeline::prepare`): features for matching.
    pub fn compute_features(&mut self, model: &Model) -> Result<(), JsError> {
        let data = self.take_data()?;
        self.prepared = Some(
            pipeline::prepare(&model.net, data, &self.name, &mut Tape::new()).map_err(js_err)?,
        );
        Ok(())
    }

    /// The precomputation and features as bytes ([`codec`]), for the worker that
    /// solves the map.
    pub fn export_prepared(&self) -> Result<Vec<u8>, JsError> {
        if self.simplified.is_some() {
            return Err(js_err(format!(
                "{}: a simplified shape is matched in the worker that prepared it",
                self.name
            )));
        }
        let p = self.prepared()?;
        Ok(codec::encode(&p.data, &p.features))
    }

    /// Takes the precomputation and features made by another worker from the same file.
    pub fn import_prepared(&mut self, bytes: &[u8]) -> Result<(), JsError> {
        let (data, features) = codec::decode(bytes).map_err(js_err)?;
        if data.n() != self.n_vertices() || data.vertices != self.loaded.mesh.vertices() {
            return Err(js_err(format!(
                "{}: the imported precomputation is of another mesh",
                self.name
            )));
        }
        self.prepared = Some(codec::prepared(data, features).map_err(js_err)?);
        Ok(())
    }
}

fn finite(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// A solved pair: `T₁₂` (the contract) and, after [`MatchResult::add_reverse`], `T₂₁`
/// (for colour and texture transfer and picking on the target).
#[wasm_bindgen]
pub struct MatchResult {
    /// Source file vertex → target file vertex (`duofm match`'s output).
    map: Vec<u32>,
    /// Cleaned target vertex → cleaned source vertex.
    t21: Option<Vec<usize>>,
    refine: bool,
    /// The map's health report (`duofm match`'s `MAP.health.json`).
    health: String,
}

/// Solves `T₁₂` as `duofm match` does (`refine`: ZoomOut 30 → 128, step 4): one target
/// file vertex per source file vertex.
#[wasm_bindgen]
pub fn match_shapes(
    a: &Shape,
    b: &Shape,
    model: &Model,
    refine: bool,
) -> Result<MatchResult, JsError> {
    let (pa, pb) = (a.prepared()?, b.prepared()?);
    // ZoomOut when `refine`; the orientation repair of a broken map, as `duofm match`.
    let r = duofm_kernel::matching::Refinement {
        zoomout: refine,
        ..Default::default()
    };
    let (tc, fmap, repair) =
        duofm_kernel::matching::vertex_map_refined(pa, pb, model.net.config.c_out, r)
            .map_err(js_err)?;
    // The same health report as `duofm match` writes beside its map.
    let health = report::Report::new(&pa.data, &pb.data, &tc, &fmap)
        .map_err(js_err)?
        .with_repair(repair)
        .to_json();
    // Back to every vertex of both cleaned meshes (as `duofm match`).
    let t12 = multires::lift(
        &a.loaded.mesh,
        a.simplified.as_ref(),
        &b.loaded.mesh,
        b.simplified.as_ref(),
        &tc,
    )
    .map_err(js_err)?;
    let map: Vec<u32> = a
        .f2c
        .iter()
        .map(|&c| b.loaded.report.vertex_map[t12[c]])
        .collect();
    Ok(MatchResult {
        map,
        t21: None,
        refine,
        health,
    })
}

impl MatchResult {
    fn t21(&self) -> Result<&[usize], JsError> {
        self.t21
            .as_deref()
            .ok_or_else(|| js_err("the reverse map is not computed (add_reverse)"))
    }

    /// Checks that `a`, `b` are the pair this result belongs to (by vertex counts).
    fn check(&self, a: &Shape, b: &Shape) -> Result<&[usize], JsError> {
        let t21 = self.t21()?;
        if a.f2c.len() != self.map.len() || b.n_vertices() != t21.len() {
            return Err(js_err("not the pair of this match"));
        }
        Ok(t21)
    }
}

#[wasm_bindgen]
impl MatchResult {
    /// One 0-based target file vertex per source file vertex (the `duofm match` contract).
    pub fn map(&self) -> Vec<u32> {
        self.map.clone()
    }

    /// The map's health report as JSON, the object `duofm match` writes to
    /// `MAP.health.json` (orientation kept, mirrored share, coverage, jumps, warnings, …).
    pub fn health_json(&self) -> String {
        self.health.clone()
    }

    /// Whether `T₂₁` is computed.
    pub fn has_reverse(&self) -> bool {
        self.t21.is_some()
    }

    /// Computes `T₂₁` (as `duofm match --color-out` does, same refinement).
    pub fn add_reverse(&mut self, a: &Shape, b: &Shape, model: &Model) -> Result<(), JsError> {
        let (pa, pb) = (a.prepared()?, b.prepared()?);
        let tc =
            pipeline::vertex_map(pb, pa, model.net.config.c_out, self.refine).map_err(js_err)?;
        let t21 = multires::lift(
            &b.loaded.mesh,
            b.simplified.as_ref(),
            &a.loaded.mesh,
            a.simplified.as_ref(),
            &tc,
        )
        .map_err(js_err)?;
        self.t21 = Some(t21);
        Ok(())
    }

    /// One 0-based source file vertex per target file vertex (`T₂₁` in file order).
    pub fn reverse_map(&self, a: &Shape, b: &Shape) -> Result<Vec<u32>, JsError> {
        let t21 = self.check(a, b)?;
        Ok(b.f2c
            .iter()
            .map(|&c| a.loaded.report.vertex_map[t21[c]])
            .collect())
    }

    /// RGB per source file vertex: the colour of its cleaned position
    /// (`matcher::coordinate_colors`, as `duofm match --color-out`).
    pub fn source_colors(&self, a: &Shape) -> Vec<u8> {
        let ca = matcher::coordinate_colors(a.loaded.mesh.vertices());
        a.f2c.iter().flat_map(|&c| ca[c]).collect()
    }

    /// RGB per target file vertex: the colour of its match on the source.
    pub fn target_colors(&self, a: &Shape, b: &Shape) -> Result<Vec<u8>, JsError> {
        let t21 = self.check(a, b)?;
        let ca = matcher::coordinate_colors(a.loaded.mesh.vertices());
        Ok(b.f2c.iter().flat_map(|&c| ca[t21[c]]).collect())
    }

    /// Per target file vertex, the unit-area source position of its match (the texture
    /// coordinates of the transfer; the source's own are
    /// [`Shape::normalized_positions`]).
    pub fn target_reference(&self, a: &Shape, b: &Shape) -> Result<Vec<f32>, JsError> {
        let t21 = self.check(a, b)?;
        let v = a.loaded.mesh.vertices();
        Ok(b.f2c
            .iter()
            .flat_map(|&c| v[t21[c]].map(|x| x as f32))
            .collect())
    }

    /// The target mesh as read, coloured by the transfer, as binary PLY (the file
    /// `duofm match --color-out` writes).
    pub fn colored_target_ply(&self, a: &Shape, b: &Shape) -> Result<Vec<u8>, JsError> {
        let t21 = self.check(a, b)?;
        let ca = matcher::coordinate_colors(a.loaded.mesh.vertices());
        let colors: Vec<[u8; 3]> = b.f2c.iter().map(|&c| ca[t21[c]]).collect();
        write_ply(&b.loaded.read.mesh, Some(&colors)).map_err(js_err)
    }
}

/// Unsupervised fine-tuning of the network on one pair with the DUO-FM loss (no ground
/// truth): the kernel's [`PairAdaptation`] (`duofm match --adapt`'s code path), Adam steps
/// alternating the two orders of the pair.
#[wasm_bindgen]
pub struct FineTuner {
    adaptation: PairAdaptation,
}

#[wasm_bindgen]
impl FineTuner {
    /// Starts from `model`. With `use_q` (both meshes closed manifolds), the complex
    /// spectra are computed first (k_Q = 20) and the loss has its orientation-aware
    /// `‖QQᴴ − I‖²` term; without, only `‖CCᵀ − I‖²`.
    #[wasm_bindgen(constructor)]
    pub fn new(
        model: &Model,
        a: &mut Shape,
        b: &mut Shape,
        lr: f64,
        use_q: bool,
    ) -> Result<FineTuner, JsError> {
        let with_q = use_q && a.is_closed_manifold() && b.is_closed_manifold();
        if with_q {
            for s in [&mut *a, &mut *b] {
                let name = s.name.clone();
                let p = s
                    .prepared
                    .as_mut()
                    .ok_or_else(|| js_err(format!("{name}: features not computed")))?;
                if p.data.cevals.is_empty() {
                    add_connection_spectrum(&mut p.data)
                        .map_err(|e| js_err(format!("{name}: {e}")))?;
                }
            }
        }
        let adaptation = PairAdaptation::new(
            &model.net,
            &a.prepared()?.data,
            &b.prepared()?.data,
            lr,
            with_q,
            ADAPT_SEED,
        )
        .map_err(js_err)?;
        Ok(FineTuner { adaptation })
    }

    /// Whether the loss includes the `Q` term.
    pub fn with_q(&self) -> bool {
        self.adaptation.with_q()
    }

    /// One step (even steps source → target, odd steps target → source); returns
    /// `[loss, loss_c, loss_q]`.
    pub fn step(&mut self) -> Result<Vec<f64>, JsError> {
        let r = self.adaptation.step().map_err(js_err)?;
        Ok(vec![r.loss, r.loss_c, r.loss_q])
    }

    /// The loss of the pair (source → target) in evaluation mode.
    pub fn evaluate(&mut self) -> Result<Vec<f64>, JsError> {
        let r = self.adaptation.evaluate().map_err(js_err)?;
        Ok(vec![r.loss, r.loss_c, r.loss_q])
    }

    /// The network as trained so far.
    pub fn model(&self) -> Model {
        Model {
            net: self.adaptation.net().clone(),
        }
    }
}

/// Runs the whole pipeline once on a 162-vertex blob (about 0.1 s once compiled), so that
/// the engine compiles the hot functions with its optimising tier before a real mesh
/// arrives: V8 starts WebAssembly in its baseline compiler and a long first call (one
/// factorisation of a 5k-vertex mesh) would otherwise run there from start to end.
#[wasm_bindgen]
pub fn warm_up(model: &Model) -> Result<(), JsError> {
    let mut mesh = duofm_kernel::mesh::shapes::demo_blob(2);
    normalize_unit_area(&mut mesh).map_err(js_err)?;
    let d = precompute(&mesh, K_EIG, 0).map_err(js_err)?;
    let p = pipeline::prepare(&model.net, d, "warm-up", &mut Tape::new()).map_err(js_err)?;
    pipeline::vertex_map(&p, &p, model.net.config.c_out, true).map_err(js_err)?;
    Ok(())
}

/// The bundled default pair as OFF bytes: `which = 0` the source (the demo figure),
/// `1` the figure in another pose (same connectivity: the ground truth is the identity
/// map). See [`default_pair`].
#[wasm_bindgen]
pub fn default_pair_off(which: u32) -> Vec<u8> {
    let (a, b) = default_pair::pair(default_pair::LEVEL);
    duofm_kernel::io::write_off(if which == 0 { &a } else { &b })
}
