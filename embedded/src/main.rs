//! The firmware (Cortex-M7, QEMU's mps2-an500 board) and, built for the host, the same
//! computation natively.
//!
//! Both run [`duofm_embedded::match_pair_with`] on the embedded pair and the shipped model
//! and print each stage's peak heap, [`duofm_embedded::report`]'s lines (vertex counts, the
//! functional map's CRC-32, the vertex map's length, CRC-32 and first entries) and the
//! run's peak heap; `scripts/ci/embedded.sh` checks that the two results are the same.
//!
//! - Firmware (`cargo run --release`): `cortex-m-rt`, a fixed heap of
//!   [`HEAP_BYTES`](duofm_embedded::HEAP_BYTES) in the board's PSRAM (TLSF allocator),
//!   output and exit status by semihosting; it also reports how far the heap and the stack
//!   reached. An error or a panic (an allocation the heap cannot serve is one) prints its
//!   message and exits with status 1.
//! - Host (`cargo run --release --target x86_64-unknown-linux-gnu -- [--vertices N]
//!   [--write-pair DIR] [--print-map MAP.txt]`): the embedded pair, or the pair of `N`
//!   vertices made at run time; `--write-pair` writes the pair's two PLY files (`a.ply`,
//!   `b.ply`) and stops; `--print-map` prints the lines of a map file written by
//!   `duofm match` (one index a line) and stops.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

#[cfg(target_os = "none")]
mod firmware {
    use core::fmt::Write;
    use cortex_m_rt::entry;
    use cortex_m_semihosting::{debug, hio};
    use duofm_embedded::peak::PeakAlloc;
    use duofm_embedded::{match_pair_with, report, HEAP_BYTES, MESH_A, MESH_B, MODEL};
    use embedded_alloc::TlsfHeap;

    /// The board's PSRAM, where the heap lives (see `memory.x`).
    const HEAP_START: usize = 0x6000_0000;

    #[global_allocator]
    static HEAP: PeakAlloc<TlsfHeap> = PeakAlloc::new(TlsfHeap::empty());

    /// The word painted on the free stack to find how deep it went.
    const PAINT: u32 = 0xdead_beef;

    extern "C" {
        /// End of `.bss` (cortex-m-rt's linker script): the stack may grow down to here.
        static __ebss: u32;
        /// Start of `.data`, the first static in RAM.
        static __sdata: u32;
        /// Top of the stack.
        static _stack_start: u32;
    }

    /// Paints the free stack below the current stack pointer (less a margin for this
    /// function's own frame) with [`PAINT`].
    fn paint_stack() {
        let lo = core::ptr::addr_of!(__ebss) as usize;
        let sp = cortex_m::register::msp::read() as usize - 256;
        let mut p = lo.next_multiple_of(4);
        while p < sp {
            // SAFETY: `[__ebss, sp)` is RAM that no static and no live frame uses (it is
            // below the stack pointer, above the statics), and `p` is word-aligned.
            unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
            p += 4;
        }
    }

    /// Bytes of stack used since [`paint_stack`]: from the top down to the lowest word no
    /// longer painted.
    fn stack_used() -> usize {
        let lo = (core::ptr::addr_of!(__ebss) as usize).next_multiple_of(4);
        let top = core::ptr::addr_of!(_stack_start) as usize;
        let mut p = lo;
        // SAFETY: reads of word-aligned RAM between the statics and the stack's top.
        while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
            p += 4;
        }
        top - p
    }

    /// Ends the emulation with status 0 (`ok`) or 1, through semihosting.
    fn exit(ok: bool) -> ! {
        debug::exit(if ok {
            debug::EXIT_SUCCESS
        } else {
            debug::EXIT_FAILURE
        });
        // Without a debugger or emulator to stop it, the core sleeps.
        loop {
            cortex_m::asm::wfi();
        }
    }

    #[entry]
    fn main() -> ! {
        // SAFETY: called once, before the first allocation; the PSRAM range is RAM that
        // nothing else uses (not in `memory.x`).
        unsafe { HEAP.inner().init(HEAP_START, HEAP_BYTES) };
        paint_stack();
        let mut out = match hio::hstdout() {
            Ok(o) => o,
            Err(()) => exit(false),
        };
        let _ = writeln!(
            out,
            "duofm-embedded: Cortex-M7 (mps2-an500), heap {HEAP_BYTES} bytes"
        );
        // Each stage's own peak (printed at once: a buffer would be on the heap), and the
        // run's.
        let mut peak = 0;
        let result = match_pair_with(MESH_A, MESH_B, MODEL, &mut |stage| {
            peak = peak.max(HEAP.peak());
            let _ = writeln!(
                out,
                "stage {stage}: peak {} bytes, {} bytes after",
                HEAP.peak(),
                HEAP.live()
            );
            HEAP.reset_peak();
        });
        let peak = peak.max(HEAP.peak());
        match result {
            Ok(o) => {
                let _ = report(&o, &mut out);
                let statics =
                    core::ptr::addr_of!(__ebss) as usize - core::ptr::addr_of!(__sdata) as usize;
                let _ = writeln!(
                    out,
                    "peak heap: {} bytes (allocator high-water {} bytes), stack {} bytes, statics {} bytes",
                    peak,
                    HEAP.top() - HEAP_START,
                    stack_used(),
                    statics
                );
                exit(true)
            }
            Err(e) => {
                let _ = writeln!(out, "duofm-embedded: error: {e}");
                exit(false)
            }
        }
    }

    #[panic_handler]
    fn panic(info: &core::panic::PanicInfo) -> ! {
        if let Ok(mut out) = hio::hstdout() {
            let _ = writeln!(out, "duofm-embedded: panic: {info}");
        }
        exit(false)
    }
}

#[cfg(not(target_os = "none"))]
mod host {
    use duofm_embedded::pair::pair_ply;
    use duofm_embedded::peak::PeakAlloc;
    use duofm_embedded::{match_pair_with, report, report_map, MESH_A, MESH_B, MODEL};
    use std::alloc::System;
    use std::process::ExitCode;

    #[global_allocator]
    static HEAP: PeakAlloc<System> = PeakAlloc::new(System);

    /// The host run (see the crate docs); errors are one line on stderr and status 2.
    pub fn main() -> ExitCode {
        match run() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("duofm-embedded: {e}");
                ExitCode::from(2)
            }
        }
    }

    fn run() -> Result<(), String> {
        let mut args = std::env::args().skip(1);
        let (mut vertices, mut write_to, mut print_map) = (None, None, None);
        while let Some(a) = args.next() {
            let mut value = || args.next().ok_or(format!("{a} needs a value"));
            match a.as_str() {
                "--vertices" => {
                    let v = value()?;
                    vertices = Some(v.parse::<usize>().map_err(|_| format!("--vertices {v}"))?);
                }
                "--write-pair" => write_to = Some(std::path::PathBuf::from(value()?)),
                "--print-map" => print_map = Some(value()?),
                _ => {
                    return Err(format!(
                        "unknown argument {a} (--vertices N, --write-pair DIR, --print-map FILE)"
                    ))
                }
            }
        }
        if let Some(path) = print_map {
            let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
            let map = text
                .split_whitespace()
                .map(|t| {
                    t.parse::<usize>()
                        .map_err(|_| format!("{path}: bad index {t:?}"))
                })
                .collect::<Result<Vec<_>, _>>()?;
            let mut s = String::new();
            report_map(&map, &mut s).map_err(|e| e.to_string())?;
            print!("{s}");
            return Ok(());
        }
        let (a, b) = match vertices {
            Some(n) => pair_ply(n).map_err(|e| format!("the {n}-vertex pair: {e}"))?,
            None => (MESH_A.to_vec(), MESH_B.to_vec()),
        };
        if let Some(dir) = write_to {
            std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            for (name, bytes) in [("a.ply", &a), ("b.ply", &b)] {
                let p = dir.join(name);
                std::fs::write(&p, bytes).map_err(|e| format!("{}: {e}", p.display()))?;
            }
            return Ok(());
        }
        // Printed first, so that stdout's buffer exists before the counting starts.
        println!("duofm-embedded: host (native)");
        // As on the board, where the pair lies in flash: count the run's own heap only.
        let base = HEAP.live();
        HEAP.reset_peak();
        let t = std::time::Instant::now();
        let mut peak = 0;
        let o = match_pair_with(&a, &b, MODEL, &mut |stage| {
            peak = peak.max(HEAP.peak());
            println!(
                "stage {stage}: peak {} bytes, {} bytes after",
                HEAP.peak() - base,
                HEAP.live() - base
            );
            HEAP.reset_peak();
        })
        .map_err(|e| e.to_string())?;
        let seconds = t.elapsed().as_secs_f64();
        let peak = peak.max(HEAP.peak()) - base;
        let mut s = String::new();
        report(&o, &mut s).map_err(|e| e.to_string())?;
        print!("{s}");
        println!(
            "peak heap: {peak} bytes (host, {}-bit), {seconds:.3} s",
            usize::BITS
        );
        Ok(())
    }
}

#[cfg(not(target_os = "none"))]
fn main() -> std::process::ExitCode {
    host::main()
}
