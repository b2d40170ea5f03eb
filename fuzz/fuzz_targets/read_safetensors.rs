//! The safetensors reader on arbitrary bytes: a result or an error, never a panic; and
//! whatever parses, written again with `write_safetensors` (its `F32` tensors and the
//! metadata), parses to the same tensors and metadata.
#![no_main]
use duofm_kernel::io::safetensors::{read_safetensors, write_safetensors, Dtype};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(st) = read_safetensors(data) else {
        return;
    };
    for t in &st.tensors {
        // The reader promises: data length = Π shape · dtype size.
        let numel: usize = t.shape.iter().product();
        assert_eq!(t.data.len(), numel * t.dtype.size());
        assert_eq!(t.numel(), numel);
        match t.dtype {
            Dtype::F32 | Dtype::F64 => assert_eq!(t.to_f32().unwrap().len(), numel),
            _ => assert!(t.to_f32().is_err()),
        }
    }
    let f32s: Vec<_> = st
        .tensors
        .iter()
        .filter(|t| t.dtype == Dtype::F32)
        .collect();
    let vals: Vec<Vec<f32>> = f32s.iter().map(|t| t.to_f32().unwrap()).collect();
    let list: Vec<(&str, &[usize], &[f32])> = f32s
        .iter()
        .zip(&vals)
        .map(|(t, v)| (t.name.as_str(), t.shape.as_slice(), v.as_slice()))
        .collect();
    let meta: Vec<(&str, &str)> = st
        .metadata
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    let bytes = write_safetensors(&list, &meta).expect("re-writing a parsed file");
    let back = read_safetensors(&bytes).expect("re-reading a written file");
    assert_eq!(back.metadata, st.metadata);
    assert_eq!(back.tensors.len(), f32s.len());
    for (b, a) in back.tensors.iter().zip(&f32s) {
        assert_eq!(
            (&b.name, b.dtype, &b.shape, b.data),
            (&a.name, a.dtype, &a.shape, a.data)
        );
    }
});
