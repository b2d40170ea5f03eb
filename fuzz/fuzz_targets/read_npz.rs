//! The `.npz` / `.npy` readers on arbitrary bytes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = duofm_kernel::io::npz::read_npz(data);
    let _ = duofm_kernel::io::npy::NpyArray::from_bytes(data);
});
