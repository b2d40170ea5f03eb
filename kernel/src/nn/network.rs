//! The whole DiffusionNet (`first_lin` → blocks → `last_lin`), its parameter layout named
//! like PyTorch's `state_dict`, PyTorch's default initialisation, and the forward and
//! backward passes over a [`Tape`] of activations that is reused across calls.
//!
//! Parameters live in one flat vector; [`Layout::tensors`] lists each tensor's PyTorch
//! name, shape and offset, so weights move to and from safetensors files without
//! conversion. In each block `A_re.weight` is stored directly before `A_im.weight`, which
//! lets the gradient-feature layer use them as one `2C × C` matrix.

use alloc::format;
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

use crate::error::{Error, Result};
use crate::nn::block::{self, BlockLayout, BlockTape, Scratch};
use crate::nn::rng::Rng;
use crate::nn::{linear, NnFloat, ShapeInput};

/// The network's hyper-parameters (defaults: DUO-FM's, 493 824 parameters).
#[derive(Clone, Debug, PartialEq)]
pub struct NetConfig {
    /// Input channels (128 WKS energies).
    pub c_in: usize,
    /// Output channels.
    pub c_out: usize,
    /// Width `C` of the blocks.
    pub width: usize,
    /// Number of blocks.
    pub n_blocks: usize,
    /// Hidden widths of each block's MLP (`3C → H₁ → … → C`).
    pub mlp_hidden: Vec<usize>,
    /// Dropout probability in the MLPs in training mode (`0` disables it).
    pub dropout: f64,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig {
            c_in: 128,
            c_out: 128,
            width: 128,
            n_blocks: 4,
            mlp_hidden: vec![128, 128],
            dropout: 0.5,
        }
    }
}

/// A named tensor inside the flat parameter vector.
#[derive(Clone, Debug, PartialEq)]
pub struct TensorInfo {
    /// PyTorch `state_dict` key.
    pub name: String,
    /// Shape (PyTorch order: `(out, in)` for weights).
    pub shape: Vec<usize>,
    /// Offset in the flat vector.
    pub offset: usize,
}

impl TensorInfo {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// Whether the tensor is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Where every tensor lives.
#[derive(Clone, Debug)]
pub struct Layout {
    /// `first_lin` weight offset (bias follows).
    pub first: usize,
    /// The blocks.
    pub blocks: Vec<BlockLayout>,
    /// `last_lin` weight offset (bias follows).
    pub last: usize,
    /// Total number of parameters.
    pub total: usize,
    /// All tensors, in storage order.
    pub tensors: Vec<TensorInfo>,
}

const TOO_LARGE: Error = Error::InvalidParameter {
    what: "network too large (its parameter count overflows)",
};

impl Layout {
    /// The layout of a configuration.
    ///
    /// Errors: [`Error::InvalidParameter`] for a zero width, a dropout outside `[0, 1)`, or
    /// sizes whose parameter count overflows `usize`.
    pub fn new(cfg: &NetConfig) -> Result<Layout> {
        let c = cfg.width;
        if c == 0 || cfg.c_in == 0 || cfg.c_out == 0 || cfg.mlp_hidden.contains(&0) {
            return Err(Error::InvalidParameter {
                what: "network widths must be positive",
            });
        }
        if !(0.0..1.0).contains(&cfg.dropout) {
            return Err(Error::InvalidParameter {
                what: "dropout probability must be in [0, 1)",
            });
        }
        // Widths may come from an untrusted weights file: every size is overflow-checked.
        let c3 = c.checked_mul(3).ok_or(TOO_LARGE)?;
        let mut tensors = Vec::new();
        let mut off = 0usize;
        let mut overflow = false;
        let mut push = |name: String, shape: Vec<usize>, tensors: &mut Vec<TensorInfo>| {
            let o = off;
            match shape
                .iter()
                .try_fold(1usize, |a, &d| a.checked_mul(d))
                .and_then(|n| off.checked_add(n))
            {
                Some(end) => off = end,
                None => overflow = true,
            }
            tensors.push(TensorInfo {
                name,
                shape,
                offset: o,
            });
            o
        };
        let first = push("first_lin.weight".into(), vec![c, cfg.c_in], &mut tensors);
        push("first_lin.bias".into(), vec![c], &mut tensors);
        let mut blocks = Vec::new();
        for b in 0..cfg.n_blocks {
            let time = push(
                format!("block_{b}.diffusion.diffusion_time"),
                vec![c],
                &mut tensors,
            );
            let a = push(
                format!("block_{b}.gradient_features.A_re.weight"),
                vec![c, c],
                &mut tensors,
            );
            push(
                format!("block_{b}.gradient_features.A_im.weight"),
                vec![c, c],
                &mut tensors,
            );
            let mut dims = vec![c3];
            dims.extend_from_slice(&cfg.mlp_hidden);
            dims.push(c);
            let mut mlp = Vec::new();
            for l in 0..dims.len() - 1 {
                let (i, o) = (dims[l], dims[l + 1]);
                let w = push(
                    format!("block_{b}.mlp.miniMLP_mlp_layer_{l:03}.weight"),
                    vec![o, i],
                    &mut tensors,
                );
                push(
                    format!("block_{b}.mlp.miniMLP_mlp_layer_{l:03}.bias"),
                    vec![o],
                    &mut tensors,
                );
                mlp.push((w, o, i));
            }
            blocks.push(BlockLayout { time, a, mlp });
        }
        let last = push("last_lin.weight".into(), vec![cfg.c_out, c], &mut tensors);
        push("last_lin.bias".into(), vec![cfg.c_out], &mut tensors);
        if overflow {
            return Err(TOO_LARGE);
        }
        Ok(Layout {
            first,
            blocks,
            last,
            total: off,
            tensors,
        })
    }

    /// The tensor called `name`.
    pub fn find(&self, name: &str) -> Option<&TensorInfo> {
        self.tensors.iter().find(|t| t.name == name)
    }
}

/// Forward mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Evaluation: no dropout; the tape keeps every block's activations, so
    /// [`DiffusionNet::backward`] may follow (deterministic gradients).
    Eval,
    /// Inference: as [`Mode::Eval`], but the blocks share one set of activation buffers,
    /// so the tape needs about `1/n_blocks` of the memory (see
    /// [`Tape::elements_needed_infer`]) and no backward pass can follow.
    Infer,
    /// Training: dropout masks drawn from this seed (reproducible).
    Train {
        /// Seed of the dropout masks.
        seed: u64,
    },
}

/// Activations and scratch of one shape's forward pass, reused across calls: buffers grow
/// to the largest shape seen and are never shrunk, so after warm-up a training step
/// allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Tape<T> {
    n: usize,
    /// Block width `C` of the last forward pass.
    width: usize,
    threads: usize,
    mode: Option<Mode>,
    blocks: Vec<BlockTape<T>>,
    /// Output of the last block (input of `last_lin`), `n × C`.
    x_final: Vec<T>,
    scratch: Scratch<T>,
    /// Two `n × C` gradient buffers.
    dx: [Vec<T>; 2],
}

impl<T: NnFloat> Tape<T> {
    /// An empty tape.
    pub fn new() -> Self {
        Tape {
            n: 0,
            width: 0,
            threads: 1,
            mode: None,
            blocks: Vec::new(),
            x_final: Vec::new(),
            scratch: Scratch::default(),
            dx: [Vec::new(), Vec::new()],
        }
    }

    /// A tape whose dense products use `threads` threads (with the `parallel` feature; use
    /// 1 when several shapes already run in parallel, as in training).
    pub fn with_threads(threads: usize) -> Self {
        Tape {
            threads: threads.max(1),
            ..Tape::new()
        }
    }

    /// Elements of memory a tape needs for `n` vertices and `k` eigenpairs (training and
    /// evaluation modes), GEMM workspace for one thread included.
    pub fn elements_needed(cfg: &NetConfig, n: usize, k: usize) -> usize {
        Self::elements_for(cfg, n, k, cfg.n_blocks, true)
    }

    /// Elements of memory a tape needs in [`Mode::Infer`] (one block's activations and no
    /// gradient buffers), GEMM workspace for one thread included.
    pub fn elements_needed_infer(cfg: &NetConfig, n: usize, k: usize) -> usize {
        Self::elements_for(cfg, n, k, cfg.n_blocks.min(1), false)
    }

    fn elements_for(cfg: &NetConfig, n: usize, k: usize, blocks: usize, backward: bool) -> usize {
        let c = cfg.width;
        let h: usize = cfg.mlp_hidden.iter().sum();
        let hmax = cfg.mlp_hidden.iter().copied().max().unwrap_or(c).max(c);
        // x, xd, g; xs; gxy; b; the MLP's hidden outputs.
        let per_block = 3 * n * c + k * c + 2 * n * c + 2 * n * c + n * h;
        // Scratch: nc, ks, dy (forward); ko, kd, kz, dg, dxz, dh (backward); x_final; dx.
        let forward = n * c + k * c + 4 * n * c;
        let gradients = k * hmax + k * c + 3 * k * c + n * c + 3 * n * c + 2 * n * hmax + 2 * n * c;
        blocks * per_block
            + n * c
            + forward
            + if backward { gradients } else { 0 }
            + crate::dense::gemm_req()
    }

    /// Elements this tape holds now (every buffer's length).
    pub fn elements(&self) -> usize {
        self.blocks.iter().map(|b| b.elements()).sum::<usize>()
            + self.x_final.len()
            + self.scratch.elements()
            + self.dx[0].len()
            + self.dx[1].len()
    }

    /// The last block's output `X` (`n × C`) of the last forward pass (the input of the
    /// output layer).
    pub fn hidden(&self) -> &[T] {
        &self.x_final[..self.n * self.width()]
    }

    /// Where [`DiffusionNet::backward_hidden`] reads `∂X` (`n × C`, for the `n` of the last
    /// forward pass).
    pub fn hidden_grad_mut(&mut self) -> &mut [T] {
        let len = self.n * self.width();
        if self.dx[0].len() < len {
            self.dx[0].resize(len, T::ZERO);
        }
        &mut self.dx[0][..len]
    }

    fn width(&self) -> usize {
        self.width
    }

    /// Makes room for `n` vertices and the activations of `blocks` blocks (grows only), and
    /// for the gradients when a backward pass may follow.
    fn prepare(&mut self, cfg: &NetConfig, n: usize, k: usize, blocks: usize, backward: bool) {
        let c = cfg.width;
        if self.blocks.len() < blocks {
            self.blocks.resize(blocks, BlockTape::default());
        }
        for b in &mut self.blocks[..blocks] {
            b.prepare(n, k, c, &cfg.mlp_hidden);
        }
        let hmax = cfg.mlp_hidden.iter().copied().max().unwrap_or(c);
        self.scratch.prepare(n, k, c, hmax, self.threads, backward);
        if self.x_final.len() < n * c {
            self.x_final.resize(n * c, T::ZERO);
        }
        if backward {
            for v in &mut self.dx {
                if v.len() < n * c {
                    v.resize(n * c, T::ZERO);
                }
            }
        }
        self.n = n;
        self.width = c;
    }
}

/// DiffusionNet: configuration, layout and the flat parameter vector.
#[derive(Clone, Debug)]
pub struct DiffusionNet<T> {
    /// Hyper-parameters.
    pub config: NetConfig,
    /// Tensor layout.
    pub layout: Layout,
    /// Flat parameters (see [`Layout::tensors`]).
    pub params: Vec<T>,
}

impl<T: NnFloat> DiffusionNet<T> {
    /// A network with PyTorch's default initialisation drawn from `seed`: every `Linear`
    /// weight and bias uniform in `±1/√fan_in` (Kaiming-uniform with `a = √5`), diffusion
    /// times 0 (clamped to `1e-8` when used).
    pub fn new(config: NetConfig, seed: u64) -> Result<Self> {
        let layout = Layout::new(&config)?;
        let mut params = vec![T::ZERO; layout.total];
        let mut rng = Rng::new(seed);
        for t in &layout.tensors {
            if t.name.ends_with("diffusion_time") {
                continue;
            }
            // fan_in: the input width of the layer this tensor belongs to.
            let fan_in = if t.shape.len() == 2 {
                t.shape[1]
            } else {
                let w = layout
                    .tensors
                    .iter()
                    .find(|w| w.name == t.name.replace(".bias", ".weight"))
                    .map(|w| w.shape[1])
                    .unwrap_or(1);
                w
            };
            let bound = 1.0 / libm::sqrt(fan_in as f64);
            for p in &mut params[t.offset..t.offset + t.len()] {
                *p = T::from_f64(rng.uniform_in(-bound, bound));
            }
        }
        Ok(DiffusionNet {
            config,
            layout,
            params,
        })
    }

    /// A network from a flat parameter vector (length must match the layout).
    pub fn from_params(config: NetConfig, params: Vec<T>) -> Result<Self> {
        let layout = Layout::new(&config)?;
        if params.len() != layout.total {
            return Err(Error::ShapeMismatch {
                what: "parameter count",
                expected: layout.total,
                got: params.len(),
            });
        }
        Ok(DiffusionNet {
            config,
            layout,
            params,
        })
    }

    /// Clamps the diffusion times at `1e-8` in place, as the reference does before every
    /// forward pass (call it before a training step so Adam updates the clamped value).
    pub fn clamp_times(&mut self) {
        let c = self.config.width;
        let lo = T::from_f64(crate::nn::diffusion::MIN_TIME);
        for b in &self.layout.blocks {
            for t in &mut self.params[b.time..b.time + c] {
                *t = t.max(lo);
            }
        }
    }

    /// Forward pass: `input` (`n × c_in`) → `out` (`n × c_out`), keeping what the backward
    /// pass needs in `tape`.
    pub fn forward(
        &self,
        s: &ShapeInput<T>,
        input: &[T],
        mode: Mode,
        tape: &mut Tape<T>,
        out: &mut [T],
    ) -> Result<()> {
        let cfg = &self.config;
        let (n, c) = (s.n, cfg.width);
        if out.len() != n * cfg.c_out {
            return Err(Error::ShapeMismatch {
                what: "network output (n × c_out)",
                expected: n * cfg.c_out,
                got: out.len(),
            });
        }
        self.forward_hidden(s, input, mode, tape)?;
        let (w, b) = self.output_layer();
        linear::forward(
            &[(&tape.x_final[..], c)],
            n,
            w,
            Some(b),
            cfg.c_out,
            c,
            out,
            &mut tape.scratch.work,
        )?;
        if !out.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteResult {
                what: "network output",
            });
        }
        Ok(())
    }

    /// The output layer `last_lin`: its weight (`c_out × C`, row-major) and bias (`c_out`).
    pub fn output_layer(&self) -> (&[T], &[T]) {
        let (c, o, l) = (self.config.width, self.config.c_out, self.layout.last);
        (
            &self.params[l..l + o * c],
            &self.params[l + o * c..l + o * c + o],
        )
    }

    /// [`forward`](Self::forward) without the output layer: the last block's output
    /// (`n × C`, see [`Tape::hidden`]) is left in `tape`. A caller that only needs a linear
    /// function of the output (`P F` for a fixed `P`, as the map layers' projections) can
    /// apply the output layer to `P X` instead, which is much smaller.
    pub fn forward_hidden(
        &self,
        s: &ShapeInput<T>,
        input: &[T],
        mode: Mode,
        tape: &mut Tape<T>,
    ) -> Result<()> {
        let cfg = &self.config;
        let (n, c) = (s.n, cfg.width);
        if input.len() != n * cfg.c_in {
            return Err(Error::ShapeMismatch {
                what: "network input (n × c_in)",
                expected: n * cfg.c_in,
                got: input.len(),
            });
        }
        let train = matches!(mode, Mode::Train { .. }) && cfg.dropout > 0.0;
        let infer = mode == Mode::Infer;
        let blocks = if infer {
            cfg.n_blocks.min(1)
        } else {
            cfg.n_blocks
        };
        tape.prepare(cfg, n, s.k, blocks, !infer);
        tape.mode = Some(mode);
        let p = &self.params;
        let lay = &self.layout;
        let (w, b) = (
            &p[lay.first..lay.first + c * cfg.c_in],
            &p[lay.first + c * cfg.c_in..lay.first + c * cfg.c_in + c],
        );
        {
            let dst = if cfg.n_blocks > 0 {
                &mut tape.blocks[0].x
            } else {
                &mut tape.x_final
            };
            linear::forward(
                &[(input, cfg.c_in)],
                n,
                w,
                Some(b),
                c,
                cfg.c_in,
                dst,
                &mut tape.scratch.work,
            )?;
        }
        let mut rng = match mode {
            Mode::Train { seed } => Some(Rng::new(seed)),
            Mode::Eval | Mode::Infer => None,
        };
        for bi in 0..cfg.n_blocks {
            if infer {
                // One block tape for all: the output goes to `x_final` and is copied back
                // as the next block's input.
                let bt = &mut tape.blocks[0];
                block::forward(
                    s,
                    p,
                    &lay.blocks[bi],
                    c,
                    bt,
                    &mut tape.scratch,
                    None,
                    &mut tape.x_final,
                )?;
                if bi + 1 < cfg.n_blocks {
                    bt.x[..n * c].copy_from_slice(&tape.x_final[..n * c]);
                }
                continue;
            }
            let (cur, rest) = tape.blocks.split_at_mut(bi + 1);
            let bt = &mut cur[bi];
            let out_buf: &mut [T] = if bi + 1 < cfg.n_blocks {
                &mut rest[0].x
            } else {
                &mut tape.x_final
            };
            let drop = match (&mut rng, train) {
                (Some(r), true) => Some((cfg.dropout, r)),
                _ => None,
            };
            block::forward(
                s,
                p,
                &lay.blocks[bi],
                c,
                bt,
                &mut tape.scratch,
                drop,
                out_buf,
            )?;
        }
        if !tape.x_final[..n * c].iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteResult {
                what: "network features",
            });
        }
        Ok(())
    }

    /// Backward pass of the last [`forward`](Self::forward) on this tape: from `dout`
    /// (`n × c_out`) accumulates parameter gradients into `grads` (length
    /// [`Layout::total`]) and, if given, writes `∂input` into `dinput`.
    pub fn backward(
        &self,
        s: &ShapeInput<T>,
        input: &[T],
        tape: &mut Tape<T>,
        dout: &[T],
        grads: &mut [T],
        dinput: Option<&mut [T]>,
    ) -> Result<()> {
        let cfg = &self.config;
        let (n, c) = (s.n, cfg.width);
        self.check_backward(s, input, tape, grads)?;
        if dout.len() != n * cfg.c_out {
            return Err(Error::ShapeMismatch {
                what: "backward operands (∂ output, n × c_out)",
                expected: n * cfg.c_out,
                got: dout.len(),
            });
        }
        let p = &self.params;
        let lay = &self.layout;
        let wl = cfg.c_out * c;
        let w = &p[lay.last..lay.last + wl];
        let (dw, db) = grads[lay.last..lay.last + wl + cfg.c_out].split_at_mut(wl);
        linear::backward(
            &[(&tape.x_final[..], c)],
            None,
            n,
            w,
            cfg.c_out,
            c,
            dout,
            dw,
            db,
            &mut [Some(&mut tape.dx[0][..])],
            false,
            &mut tape.scratch.work,
        )?;
        self.backward_hidden(s, input, tape, grads, dinput)
    }

    /// The mode of the tape's forward pass, after checking that a backward pass may run on
    /// it with these operands.
    fn check_backward(
        &self,
        s: &ShapeInput<T>,
        input: &[T],
        tape: &Tape<T>,
        grads: &[T],
    ) -> Result<Mode> {
        let mode = tape.mode.ok_or(Error::InvalidParameter {
            what: "backward called before forward",
        })?;
        if mode == Mode::Infer {
            return Err(Error::InvalidParameter {
                what: "backward after an inference-mode forward (Mode::Infer keeps no activations; use Mode::Eval)",
            });
        }
        if tape.n != s.n || input.len() != s.n * self.config.c_in {
            return Err(Error::ShapeMismatch {
                what: "backward operands (the forward pass's shape and input)",
                expected: s.n * self.config.c_in,
                got: input.len(),
            });
        }
        if grads.len() != self.layout.total {
            return Err(Error::ShapeMismatch {
                what: "gradient vector",
                expected: self.layout.total,
                got: grads.len(),
            });
        }
        Ok(mode)
    }

    /// The backward pass of [`forward_hidden`](Self::forward_hidden): from `∂X` of the
    /// last block's output, which the caller has written into
    /// [`Tape::hidden_grad_mut`], accumulates the gradients of every parameter but the
    /// output layer's into `grads` and, if given, writes `∂input` into `dinput`.
    pub fn backward_hidden(
        &self,
        s: &ShapeInput<T>,
        input: &[T],
        tape: &mut Tape<T>,
        grads: &mut [T],
        dinput: Option<&mut [T]>,
    ) -> Result<()> {
        let cfg = &self.config;
        let (n, c) = (s.n, cfg.width);
        let mode = self.check_backward(s, input, tape, grads)?;
        let train = matches!(mode, Mode::Train { .. }) && cfg.dropout > 0.0;
        let p = &self.params;
        let lay = &self.layout;
        let [dx0, dx1] = &mut tape.dx;
        let (mut cur, mut nxt) = (dx0, dx1);
        for bi in (0..cfg.n_blocks).rev() {
            block::backward(
                s,
                p,
                &lay.blocks[bi],
                c,
                &tape.blocks[bi],
                train.then_some(cfg.dropout),
                &mut tape.scratch,
                cur,
                grads,
                nxt,
            )?;
            core::mem::swap(&mut cur, &mut nxt);
        }
        let wl = c * cfg.c_in;
        let w = &p[lay.first..lay.first + wl];
        let (dw, db) = grads[lay.first..lay.first + wl + c].split_at_mut(wl);
        let mut dxs = [dinput];
        linear::backward(
            &[(input, cfg.c_in)],
            None,
            n,
            w,
            c,
            cfg.c_in,
            cur,
            dw,
            db,
            &mut dxs,
            false,
            &mut tape.scratch.work,
        )?;
        Ok(())
    }
}
