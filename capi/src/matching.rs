//! `duofm_match`: two meshes matched as `duofm match` matches two files
//! (`duofm::matcher`), the map in the files' vertex order and its health report.

use crate::buffers::{copy_out, copy_str, free_handle, handle, put_handle, put_required};
use crate::error::{guard, guard_free, Error, Result, Status};
use crate::mesh::Mesh;
use crate::model::Model;
use duofm::matcher::{match_sides, prepare_pair};
use duofm::multires::WORKING_VERTICES;
use duofm::report::Report;
use duofm_kernel::matching::match_params;
use std::ffi::{c_char, c_int};

/// `duofm_match_options`: what `duofm match`'s flags set.
#[repr(C)]
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct MatchOptions {
    /// Nonzero: refine a healthy map with ZoomOut (0: `--no-zoomout`). Default 1.
    pub zoomout: c_int,
    /// The working resolution (`--working-vertices`; 0: always the full meshes). Default
    /// 5000.
    pub working_vertices: usize,
}

impl Default for MatchOptions {
    fn default() -> Self {
        MatchOptions {
            zoomout: 1,
            working_vertices: WORKING_VERTICES,
        }
    }
}

/// `duofm_health`: the health report's figures.
#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Health {
    /// Area share of source triangles whose image keeps orientation.
    pub orientation_kept: f64,
    /// Estimated mirrored share of the surface.
    pub mirrored: f64,
    /// Area share of source triangles whose image is collapsed.
    pub collapsed: f64,
    /// Share of the target's area the map reaches.
    pub coverage: f64,
    /// Median edge stretch.
    pub stretch_median: f64,
    /// Share of source edges torn apart.
    pub jumps: f64,
    /// `‖CCᵀ − I‖²` of the functional map.
    pub loss_c: f64,
    /// `‖CΛ̂₁ − Λ̂₂C‖²` of the functional map.
    pub loss_lap: f64,
    /// 1 when a figure is out of bounds (the JSON's `"ok": false`), else 0.
    pub flagged: c_int,
    /// The number of warnings (`duofm_match_warning`).
    pub n_warnings: usize,
}

/// The object behind `duofm_match_result*`.
pub struct Matched {
    /// One 0-based vertex of B's file per vertex of A's file.
    pub map: Vec<u32>,
    /// The map's health report.
    pub report: Report,
}

impl Matched {
    /// Matches `a` to `b` with `model` (`None`: the shipped model) as `duofm match` does.
    pub fn new(a: &Mesh, b: &Mesh, model: Option<&Model>, o: &MatchOptions) -> Result<Matched> {
        let k = match_params().k;
        if (1..k).contains(&o.working_vertices) {
            return Err(Error::invalid(format!(
                "working_vertices is {}: 0 (never simplify) or at least {k} (the size of the functional map)",
                o.working_vertices
            )));
        }
        let shipped;
        let m = match model {
            Some(m) => m,
            None => {
                shipped = Model::shipped()?;
                &shipped
            }
        };
        m.check_input()?;
        for s in [a, b] {
            let n = s.loaded.mesh.n_vertices();
            if n < k {
                return Err(Error::new(
                    Status::Mesh,
                    format!(
                        "{}: the mesh has {n} vertices after clean-up; matching needs at least {k} (the size of the functional map)",
                        s.name
                    ),
                ));
            }
        }
        let (la, lb) = (a.prepared(true)?, b.prepared(true)?);
        let ((sa, _), (sb, _)) = prepare_pair(
            move || Ok(la),
            move || Ok(lb),
            o.working_vertices,
            &m.net,
            (&a.name, &b.name),
        )
        .map_err(|e| Error::new(Status::Compute, e))?;
        let matched = match_sides(&sa, &sb, m.net.config.c_out, o.zoomout != 0)
            .map_err(|e| Error::new(Status::Compute, e))?;
        Ok(Matched {
            map: matched.file_map(&sa, &sb),
            report: matched.report,
        })
    }

    /// The report's figures.
    pub fn health(&self) -> Health {
        let h = &self.report.health;
        Health {
            orientation_kept: h.orientation_kept,
            mirrored: h.mirrored,
            collapsed: h.collapsed,
            coverage: h.coverage,
            stretch_median: h.stretch_median,
            jumps: h.jumps,
            loss_c: self.report.loss_c,
            loss_lap: self.report.loss_lap,
            flagged: (!self.report.ok()) as c_int,
            n_warnings: self.report.warnings.len(),
        }
    }
}

/// Fills `options` with the defaults (`duofm match`'s: no ZoomOut, 5000 working
/// vertices).
///
/// # Safety
/// `options` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_match_options_init(options: *mut MatchOptions) -> c_int {
    // SAFETY: the caller's contract.
    guard(|| unsafe { put_required(options, MatchOptions::default(), "options") })
}

/// Matches mesh `a` to mesh `b`.
///
/// # Safety
/// `a`, `b` are NULL or live meshes; `model` is NULL (the shipped model) or a live model;
/// `options` is NULL (the defaults) or points to a `duofm_match_options`; `out` is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_match(
    a: *const Mesh,
    b: *const Mesh,
    model: *const Model,
    options: *const MatchOptions,
    out: *mut *mut Matched,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract (for all four).
        let (ma, mb) = unsafe { (handle(a, "a")?, handle(b, "b")?) };
        // SAFETY: as above.
        let (model, o) = unsafe { (model.as_ref(), options.as_ref().copied()) };
        let o = o.unwrap_or_default();
        // SAFETY: the caller's contract.
        unsafe { put_handle(out, "out", || Matched::new(ma, mb, model, &o)) }
    })
}

/// Frees a match (NULL is accepted).
///
/// # Safety
/// `result` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn duofm_match_free(result: *mut Matched) {
    // SAFETY: the caller's contract.
    guard_free(|| unsafe { free_handle(result) })
}

/// The map's length: the vertex count of A's file.
///
/// # Safety
/// `result` is NULL or a live handle; `len` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_match_map_len(result: *const Matched, len: *mut usize) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let r = unsafe { handle(result, "result") }?;
        // SAFETY: the caller's contract.
        unsafe { put_required(len, r.map.len(), "len") }
    })
}

/// Copies the map (one 0-based vertex of B's file per vertex of A's file) into `out`.
///
/// # Safety
/// `result` is NULL or a live handle; `out` is NULL or holds `len` indices.
#[no_mangle]
pub unsafe extern "C" fn duofm_match_map(
    result: *const Matched,
    out: *mut u32,
    len: usize,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let r = unsafe { handle(result, "result") }?;
        // SAFETY: the caller's contract.
        unsafe { copy_out(&r.map, out, len, "map") }
    })
}

/// Fills `out` with the health report's figures.
///
/// # Safety
/// `result` is NULL or a live handle; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_match_health(result: *const Matched, out: *mut Health) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let r = unsafe { handle(result, "result") }?;
        // SAFETY: the caller's contract.
        unsafe { put_required(out, r.health(), "out") }
    })
}

/// A text of the result `result`, made by `text`, copied under the string size-query
/// convention (the body of the string getters below).
///
/// # Safety
/// As [`duofm_match_health_json`].
unsafe fn result_text(
    result: *const Matched,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
    what: &str,
    text: impl FnOnce(&Matched) -> Result<String>,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let r = unsafe { handle(result, "result") }?;
        let s = text(r)?;
        // SAFETY: the caller's contract.
        unsafe { copy_str(&s, buf, len, needed, what) }
    })
}

/// The health report as JSON (`MAP.txt.health.json` without its newline), under the
/// string size-query convention.
///
/// # Safety
/// `result` is NULL or a live handle; `buf` is NULL or holds `len` bytes; `needed` is NULL
/// or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_match_health_json(
    result: *const Matched,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> c_int {
    // SAFETY: the caller's contract.
    unsafe {
        result_text(result, buf, len, needed, "health JSON", |r| {
            Ok(r.report.to_json())
        })
    }
}

/// The report's one-line summary (`duofm match`'s `duofm: health: ...` line without
/// its prefix), under the string size-query convention.
///
/// # Safety
/// As [`duofm_match_health_json`].
#[no_mangle]
pub unsafe extern "C" fn duofm_match_summary(
    result: *const Matched,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> c_int {
    // SAFETY: the caller's contract.
    unsafe {
        result_text(result, buf, len, needed, "summary", |r| {
            Ok(r.report.summary())
        })
    }
}

/// Warning `i` (`0 ≤ i < n_warnings`), under the string size-query convention.
///
/// # Safety
/// As [`duofm_match_health_json`].
#[no_mangle]
pub unsafe extern "C" fn duofm_match_warning(
    result: *const Matched,
    i: usize,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> c_int {
    // SAFETY: the caller's contract.
    unsafe {
        result_text(result, buf, len, needed, "warning", |r| {
            r.report.warnings.get(i).cloned().ok_or_else(|| {
                Error::invalid(format!(
                    "warning {i} does not exist (the report has {})",
                    r.report.warnings.len()
                ))
            })
        })
    }
}
