//! Progress of long work on stderr, readable both live and in a log file.
//!
//! On a terminal one line is rewritten in place (`\r`) at every update. When stderr is a
//! file or a pipe (`duofm eval … 2> log`), rewriting would pile every update onto one
//! line of carriage returns, so a full line is written only when the work crosses a tenth
//! of its total, and at its end: ten lines for any length of work.

use std::io::IsTerminal;

/// Whether stderr is a terminal (progress rewritten in place) rather than a log.
pub fn live() -> bool {
    std::io::stderr().is_terminal()
}

/// Whether a log (stderr not a terminal) gets a line for update `done` of `total`: the
/// first update past each tenth, and the last.
pub fn logs(done: usize, total: usize) -> bool {
    done >= total || done == 0 || (done * 10 / total) > ((done - 1) * 10 / total)
}

/// Reports `done` of `total` with the line `line()` (without the `duofm: ` prefix, which is
/// added): in place on a terminal, at every tenth in a log.
pub fn update(done: usize, total: usize, line: impl FnOnce() -> String) {
    if live() {
        eprint!("\rduofm: {}", line());
    } else if logs(done, total) {
        eprintln!("duofm: {}", line());
    }
}

/// Ends a run of [`update`]s: the in-place line gets its newline (a log has it already).
pub fn end() {
    if live() {
        eprintln!();
    }
}

/// Ends a run of [`update`]s with a last line that replaces the in-place one on a terminal.
pub fn finish(line: &str) {
    if live() {
        eprintln!("\rduofm: {line}          ");
    } else {
        eprintln!("duofm: {line}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_gets_a_line_at_each_tenth_and_the_end() {
        for total in [1, 7, 10, 284, 1332] {
            let lines: Vec<usize> = (1..=total).filter(|&d| logs(d, total)).collect();
            assert_eq!(*lines.last().unwrap(), total, "total {total}");
            assert!(lines.len() <= 10, "total {total}: {lines:?}");
            assert!(lines.len() >= total.min(10), "total {total}: {lines:?}");
        }
        assert_eq!(
            (1..=284).filter(|&d| logs(d, 284)).collect::<Vec<_>>(),
            [29, 57, 86, 114, 142, 171, 199, 228, 256, 284]
        );
    }
}
