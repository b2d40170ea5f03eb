//! `duofm_model`: DiffusionNet weights (the shipped model, a `.safetensors` file or bytes)
//! and the network's features of a precomputed shape (`duofm features`).

use crate::buffers::{copy_out_query, elements, free_handle, handle, input, path, put, put_handle};
use crate::error::{guard, guard_free, Error, Result, Status};
use crate::operators::Shape;
use duofm::pipeline::SHIPPED_MODEL;
use duofm_kernel::descriptors::{wks, WksParams};
use duofm_kernel::nn::{DiffusionNet, Mode, ShapeInput, Tape};
use std::ffi::{c_char, c_int};

/// The dropout rate the weights are loaded with (inactive at inference; as the CLI).
const DROPOUT: f64 = 0.5;

/// The object behind `duofm_model*`.
pub struct Model {
    /// The network.
    pub net: DiffusionNet<f32>,
    /// Where it came from, for messages.
    pub name: String,
}

impl Model {
    /// A network from safetensors bytes (`Model` status when they are not one).
    pub fn from_bytes(bytes: &[u8], name: String) -> Result<Model> {
        let net = DiffusionNet::from_safetensors(bytes, DROPOUT)
            .map(|(n, _)| n)
            .map_err(|e| Error::new(Status::Model, format!("{name}: {e}")))?;
        Ok(Model { net, name })
    }

    /// The model shipped with duofm (`models/duofm-faust.safetensors`, compiled in).
    pub fn shipped() -> Result<Model> {
        Model::from_bytes(SHIPPED_MODEL, "the shipped model".to_string())
    }

    /// Fails unless the network takes WKS input (`Model` status).
    pub fn check_input(&self) -> Result<()> {
        let ne = WksParams::default().n_energies;
        if self.net.config.c_in != ne {
            return Err(Error::new(
                Status::Model,
                format!(
                    "{}: the model expects {} input channels, WKS has {ne}",
                    self.name, self.net.config.c_in
                ),
            ));
        }
        Ok(())
    }

    /// The network's output (`n × c_out`, row-major) on a shape with eigenpairs, as
    /// `duofm features` computes it (WKS of the spectrum, inference mode, two threads).
    pub fn features(&self, s: &Shape) -> Result<Vec<f32>> {
        let name = s.name.as_str();
        if s.evals.is_empty() {
            return Err(Error::new(
                Status::Mesh,
                format!(
                    "{name}: the shape has no eigenpairs (make it with duofm_spectrum and k > 0)"
                ),
            ));
        }
        self.check_input()?;
        let n = s.n();
        let at = |e| Error::kernel(e, name);
        let w = wks(&s.evals, &s.evecs, n, &WksParams::default()).map_err(at)?;
        let input = ShapeInput::<f32>::from_f64(
            &s.evecs,
            &s.evals,
            &s.ops.mass,
            &s.ops.grad_x,
            &s.ops.grad_y,
        )
        .map_err(at)?;
        let x: Vec<f32> = w.iter().map(|&v| v as f32).collect();
        let mut f = vec![0.0f32; elements::<f32>(n, self.net.config.c_out, "features")?];
        self.net
            .forward(&input, &x, Mode::Infer, &mut Tape::with_threads(2), &mut f)
            .map_err(at)?;
        Ok(f)
    }
}

/// Loads a model: `path` a `.safetensors` file, or NULL for the shipped model.
///
/// # Safety
/// `path` is NULL or NUL-terminated; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_model_load(p: *const c_char, out: *mut *mut Model) -> c_int {
    guard(|| {
        let make = || {
            if p.is_null() {
                return Model::shipped();
            }
            // SAFETY: the caller's contract.
            let file = unsafe { path(p, "path") }?;
            let name = file.display().to_string();
            let bytes = std::fs::read(&file)
                .map_err(|e| Error::new(Status::Io, format!("cannot read model {name}: {e}")))?;
            Model::from_bytes(&bytes, name)
        };
        // SAFETY: the caller's contract.
        unsafe { put_handle(out, "out", make) }
    })
}

/// A model from the bytes of a `.safetensors` file (copied; the caller keeps its buffer).
///
/// # Safety
/// `bytes` holds `len` bytes; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_model_from_memory(
    bytes: *const u8,
    len: usize,
    out: *mut *mut Model,
) -> c_int {
    guard(|| {
        if bytes.is_null() {
            return Err(Error::null("bytes"));
        }
        // SAFETY: the caller's contract.
        let b = unsafe { input(bytes, len, "bytes") }?;
        // SAFETY: the caller's contract.
        unsafe {
            put_handle(out, "out", || {
                Model::from_bytes(b, "the model given as bytes".into())
            })
        }
    })
}

/// Frees a model (NULL is accepted).
///
/// # Safety
/// `model` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn duofm_model_free(model: *mut Model) {
    // SAFETY: the caller's contract.
    guard_free(|| unsafe { free_handle(model) })
}

/// The network's input and output widths (each output may be NULL).
///
/// # Safety
/// `model` is NULL or a live handle; each output is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_model_channels(
    model: *const Model,
    c_in: *mut usize,
    c_out: *mut usize,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { handle(model, "model") }?;
        // SAFETY: the caller's contract.
        unsafe {
            put(c_in, m.net.config.c_in);
            put(c_out, m.net.config.c_out);
        }
        Ok(())
    })
}

/// The network's features of a shape (`n × c_out` floats, row-major) under the
/// size-query convention; `model` NULL is the shipped model.
///
/// # Safety
/// `model` is NULL or a live handle; `shape` is NULL or a live handle; `out` is NULL or
/// holds `len` floats; `needed` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_features(
    model: *const Model,
    shape: *const Shape,
    out: *mut f32,
    len: usize,
    needed: *mut usize,
) -> c_int {
    guard(|| {
        // SAFETY: the caller's contract.
        let s = unsafe { handle(shape, "shape") }?;
        let shipped;
        // SAFETY: the caller's contract.
        let m = match unsafe { model.as_ref() } {
            Some(m) => m,
            None => {
                shipped = Model::shipped()?;
                &shipped
            }
        };
        let count = elements::<f32>(s.n(), m.net.config.c_out, "features")?;
        // SAFETY: the caller's contract.
        unsafe { put(needed, count) };
        if out.is_null() && len == 0 {
            return Ok(());
        }
        if len < count {
            return Err(crate::buffers::too_small("features", len, count));
        }
        if out.is_null() {
            return Err(Error::null("out"));
        }
        let f = m.features(s)?;
        // SAFETY: the caller's contract.
        unsafe { copy_out_query(&f, out, len, needed, "features") }
    })
}
