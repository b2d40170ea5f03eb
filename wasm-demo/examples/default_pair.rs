//! Writes the page's bundled default pair as two OFF files (the same bytes the page
//! matches on load), e.g. to run `duofm match` on them natively:
//!
//! ```text
//! cargo run -p duofm-wasm-demo --example default_pair -- OUT_DIR
//! duofm match OUT_DIR/default-source.off OUT_DIR/default-target.off --out map.txt
//! ```

fn main() {
    let dir = std::env::args().nth(1).unwrap_or_else(|| ".".into());
    for (i, name) in ["default-source.off", "default-target.off"]
        .iter()
        .enumerate()
    {
        let path = std::path::Path::new(&dir).join(name);
        if let Err(e) = std::fs::write(&path, duofm_wasm_demo::default_pair_off(i as u32)) {
            eprintln!("cannot write {}: {e}", path.display());
            std::process::exit(2);
        }
        println!("{}", path.display());
    }
}
