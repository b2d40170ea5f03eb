//! DiffusionNet weights as safetensors, under PyTorch's `state_dict` names and shapes
//! (`first_lin.weight` `(C, C_in)`, `block_{i}.gradient_features.A_re.weight`, …), so a
//! file written by `safetensors.torch.save_file(net.state_dict(), …)` loads here and the
//! other way round. The configuration is read back from the tensor shapes.

use alloc::string::String;
use alloc::vec::Vec;

use crate::error::{Error, Result};
use crate::io::safetensors::{read_safetensors, write_safetensors};
use crate::nn::network::{DiffusionNet, Layout, NetConfig};

impl DiffusionNet<f32> {
    /// Every parameter tensor as (PyTorch name, shape, values), in storage order — what
    /// [`write_safetensors`] takes (a checkpoint appends its optimiser state to it).
    pub fn named_tensors(&self) -> Vec<(&str, &[usize], &[f32])> {
        self.layout
            .tensors
            .iter()
            .map(|t| {
                (
                    t.name.as_str(),
                    t.shape.as_slice(),
                    &self.params[t.offset..t.offset + t.len()],
                )
            })
            .collect()
    }

    /// Serialises the parameters (and `metadata`) as safetensors.
    pub fn to_safetensors(&self, metadata: &[(&str, &str)]) -> Result<Vec<u8>> {
        write_safetensors(&self.named_tensors(), metadata)
    }

    /// Loads a network from safetensors; the configuration comes from the shapes
    /// (`dropout` as given). Every tensor of the layout must be present with its shape;
    /// extra tensors are an error (they would mean a different architecture).
    pub fn from_safetensors(bytes: &[u8], dropout: f64) -> Result<(Self, Vec<(String, String)>)> {
        let st = read_safetensors(bytes)?;
        let shape = |name: &str| st.get(name).map(|t| t.shape.clone());
        let missing = Error::InvalidParameter {
            what: "safetensors file lacks a DiffusionNet tensor (first_lin.weight, last_lin.weight or block_0 MLP)",
        };
        let first = shape("first_lin.weight").ok_or(missing)?;
        let last = shape("last_lin.weight").ok_or(missing)?;
        if first.len() != 2 || last.len() != 2 {
            return Err(missing);
        }
        let (width, c_in, c_out) = (first[0], first[1], last[0]);
        let mut n_blocks = 0;
        while st
            .get(&alloc::format!("block_{n_blocks}.diffusion.diffusion_time"))
            .is_some()
        {
            n_blocks += 1;
        }
        let mut mlp_hidden = Vec::new();
        let mut l = 0;
        while let Some(s) = shape(&alloc::format!(
            "block_0.mlp.miniMLP_mlp_layer_{l:03}.weight"
        )) {
            if s.len() != 2 {
                return Err(missing);
            }
            mlp_hidden.push(s[0]);
            l += 1;
        }
        if mlp_hidden.pop().is_none() {
            return Err(missing);
        }
        let config = NetConfig {
            c_in,
            c_out,
            width,
            n_blocks,
            mlp_hidden,
            dropout,
        };
        // Check every tensor against the file before allocating anything: the sizes come
        // from the file, and a header may declare widths its data does not hold.
        let layout = Layout::new(&config)?;
        if st.tensors.len() != layout.tensors.len() {
            return Err(Error::ShapeMismatch {
                what: "number of tensors in the weights file",
                expected: layout.tensors.len(),
                got: st.tensors.len(),
            });
        }
        for t in &layout.tensors {
            let v = st.get(&t.name).ok_or(Error::InvalidParameter {
                what: "safetensors file lacks a tensor of this architecture",
            })?;
            if v.shape != t.shape {
                return Err(Error::ShapeMismatch {
                    what: "tensor shape in the weights file",
                    expected: t.len(),
                    got: v.numel(),
                });
            }
        }
        // Now every parameter is backed by bytes of the file.
        let mut net = DiffusionNet::new(config, 0)?;
        for t in &net.layout.tensors {
            let v = st.get(&t.name).ok_or(Error::InvalidParameter {
                what: "safetensors file lacks a tensor of this architecture",
            })?;
            let vals = v.to_f32()?;
            if !vals.iter().all(|x| x.is_finite()) {
                return Err(Error::NonFiniteResult {
                    what: "weights in the safetensors file",
                });
            }
            net.params[t.offset..t.offset + t.len()].copy_from_slice(&vals);
        }
        Ok((net, st.metadata))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    /// A safetensors file with F32 tensors of the given shapes, all zero (the data is as
    /// long as the shapes say).
    fn file(tensors: &[(&str, &[usize])]) -> Vec<u8> {
        let data: Vec<Vec<f32>> = tensors
            .iter()
            .map(|(_, s)| vec![0.0; s.iter().product()])
            .collect();
        let list: Vec<(&str, &[usize], &[f32])> = tensors
            .iter()
            .zip(&data)
            .map(|((n, s), d)| (*n, *s, d.as_slice()))
            .collect();
        write_safetensors(&list, &[]).unwrap()
    }

    /// Found by the `load_model` fuzz target: widths declared by zero-size tensors
    /// (`[2^40, 0]`) drove the allocation of the parameters (terabytes: an abort), or
    /// overflowed the parameter count (a panic with overflow checks on).
    #[test]
    fn declared_widths_do_not_drive_allocation() {
        let mlp = "block_0.mlp.miniMLP_mlp_layer_000.weight";
        for huge in [1usize << 40, 1 << 62, usize::MAX] {
            let f = file(&[
                ("first_lin.weight", &[1, 1]),
                ("last_lin.weight", &[huge, 0]),
                (mlp, &[1, 3]),
            ]);
            assert!(DiffusionNet::<f32>::from_safetensors(&f, 0.5).is_err());
            let f = file(&[
                ("first_lin.weight", &[1, 1]),
                ("last_lin.weight", &[1, 1]),
                ("block_0.diffusion.diffusion_time", &[1]),
                (mlp, &[huge, 0]),
                ("block_0.mlp.miniMLP_mlp_layer_001.weight", &[1, 3]),
            ]);
            assert!(DiffusionNet::<f32>::from_safetensors(&f, 0.5).is_err());
        }
        let cfg = |w: usize| NetConfig {
            c_in: 1,
            c_out: 1,
            width: w,
            n_blocks: 1,
            mlp_hidden: vec![1],
            dropout: 0.0,
        };
        assert!(Layout::new(&cfg(usize::MAX / 2)).is_err());
        assert!(Layout::new(&cfg(1 << 33)).is_err());
        // A genuine network still round-trips.
        let net = DiffusionNet::<f32>::new(cfg(4), 3).unwrap();
        let (back, _) =
            DiffusionNet::<f32>::from_safetensors(&net.to_safetensors(&[]).unwrap(), 0.5).unwrap();
        assert_eq!(back.params, net.params);
    }
}
