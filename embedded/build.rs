//! Build script: writes the example's pair (`src/pair.rs`) as binary PLY into `OUT_DIR`
//! for the firmware to embed with `include_bytes!`, the build's settings as `config.rs`,
//! and, for the microcontroller, puts `memory.x` on the linker's search path.
//!
//! Settings (environment, read at build time):
//! - `DUOFM_EMBEDDED_VERTICES`: vertices of each mesh of the pair (default 642);
//! - `DUOFM_EMBEDDED_HEAP`: bytes of the firmware's heap, at most the board's 16 MiB of
//!   PSRAM (default: all of it).

extern crate alloc;

#[path = "src/pair.rs"]
mod pair;

use std::path::PathBuf;

/// The board's PSRAM (mps2-an500: 16 MiB at `0x6000_0000`), where the heap lives.
const PSRAM_BYTES: usize = 16 << 20;

fn setting(name: &str, default: usize) -> usize {
    println!("cargo:rerun-if-env-changed={name}");
    match std::env::var(name) {
        Ok(s) => s
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("{name}={s:?} is not a number")),
        Err(_) => default,
    }
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/pair.rs");
    println!("cargo:rerun-if-changed=memory.x");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let n = setting("DUOFM_EMBEDDED_VERTICES", pair::DEFAULT_VERTICES);
    let heap = setting("DUOFM_EMBEDDED_HEAP", PSRAM_BYTES);
    assert!(
        heap <= PSRAM_BYTES,
        "DUOFM_EMBEDDED_HEAP={heap} exceeds the board's {PSRAM_BYTES} bytes of PSRAM"
    );
    let (a, b) = pair::pair_ply(n).unwrap_or_else(|e| panic!("the {n}-vertex pair: {e}"));
    std::fs::write(out.join("a.ply"), a).expect("write a.ply");
    std::fs::write(out.join("b.ply"), b).expect("write b.ply");
    std::fs::write(
        out.join("config.rs"),
        format!(
            "/// Vertices asked for each embedded mesh (`DUOFM_EMBEDDED_VERTICES`).\n\
             pub const EMBEDDED_VERTICES: usize = {n};\n\
             /// Bytes of the firmware's heap (`DUOFM_EMBEDDED_HEAP`).\n\
             pub const HEAP_BYTES: usize = {heap};\n"
        ),
    )
    .expect("write config.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("none") {
        std::fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x");
        println!("cargo:rustc-link-search={}", out.display());
    }
}
