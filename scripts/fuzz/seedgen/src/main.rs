//! Writes the fuzz seeds that need the kernel's writers: `seedgen OUT_DIR` creates
//! `OUT_DIR/read_safetensors/*` and `OUT_DIR/load_model/*`. Everything is generated here
//! (no data set is read).
use duofm_kernel::io::safetensors::write_safetensors;
use duofm_kernel::nn::{DiffusionNet, NetConfig};
use std::path::Path;

fn write(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join(name), bytes).unwrap();
}

fn main() {
    let out = std::env::args().nth(1).expect("usage: seedgen OUT_DIR");
    let out = Path::new(&out);
    let st = out.join("read_safetensors");
    let a = [1.0f32, -2.5, 3.0, 4.0, 5.0, 6.0];
    let bytes = write_safetensors(
        &[
            ("w.weight", &[2, 3], &a),
            ("b", &[1], &[7.0]),
            ("s", &[], &[0.5]),
        ],
        &[("format", "pt"), ("note", "\"quoted\"\n")],
    )
    .unwrap();
    write(&st, "two_tensors_metadata", &bytes);
    write(&st, "empty", &write_safetensors(&[], &[]).unwrap());
    // A hand-made header with the other dtypes (F64, I32, I64, U8), zero-size dimensions
    // and a \u escape.
    let h = r#"{"d":{"dtype":"F64","shape":[1],"data_offsets":[0,8]},"i":{"dtype":"I32","shape":[2],"data_offsets":[8,16]},"l":{"dtype":"I64","shape":[1,1],"data_offsets":[16,24]},"u":{"dtype":"U8","shape":[3,0],"data_offsets":[24,24]},"\u00e9":{"dtype":"U8","shape":[2],"data_offsets":[24,26]}}"#;
    let mut b = (h.len() as u64).to_le_bytes().to_vec();
    b.extend_from_slice(h.as_bytes());
    b.extend_from_slice(&1.5f64.to_le_bytes());
    b.extend_from_slice(&[1, 0, 0, 0, 2, 0, 0, 0]);
    b.extend_from_slice(&(-3i64).to_le_bytes());
    b.extend_from_slice(&[9, 8]);
    write(&st, "dtypes", &b);

    // load_model: the smallest DUO-FM-shaped network, and one with two blocks.
    let lm = out.join("load_model");
    for (name, blocks, hidden) in [("tiny_1block", 1, vec![4]), ("tiny_2blocks", 2, vec![3, 2])] {
        let cfg = NetConfig {
            c_in: 4,
            c_out: 4,
            width: 4,
            n_blocks: blocks,
            mlp_hidden: hidden,
            dropout: 0.5,
        };
        let net = DiffusionNet::<f32>::new(cfg, 1).unwrap();
        write(&lm, name, &net.to_safetensors(&[("format", "pt")]).unwrap());
    }
    println!("seeds written under {}", out.display());
}
