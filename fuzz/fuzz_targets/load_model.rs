//! `DiffusionNet::<f32>::from_safetensors` on arbitrary bytes: a network or an error, never a
//! panic, an abort or an allocation larger than the input justifies; a network that loads
//! has finite weights and survives a save/load round trip bit for bit.
#![no_main]
use duofm_kernel::nn::DiffusionNet;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok((net, meta)) = DiffusionNet::<f32>::from_safetensors(data, 0.5) else {
        return;
    };
    assert!(net.params.iter().all(|p| p.is_finite()));
    // Every parameter came from the file: 4 bytes each.
    assert!(net.params.len() * 4 <= data.len());
    let meta: Vec<(&str, &str)> = meta.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
    let bytes = net.to_safetensors(&meta).expect("saving a loaded network");
    let (back, _) = DiffusionNet::<f32>::from_safetensors(&bytes, 0.5).expect("re-loading");
    assert_eq!(back.config, net.config);
    assert_eq!(
        back.params.iter().map(|p| p.to_bits()).collect::<Vec<_>>(),
        net.params.iter().map(|p| p.to_bits()).collect::<Vec<_>>()
    );
});
