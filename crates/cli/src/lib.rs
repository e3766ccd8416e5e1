//! The `waiter` command line over the [`waiter`] library: argument parsing
//! ([`args`]), the mapping from the library's field names to the command
//! line's flags ([`flags`]), and the SVG figures ([`figures`], plotters and
//! rayon; [`path_figure`] for paths), and the live commands `simulate` and
//! `track` ([`live`]). Everything a terminal needs (clap, indicatif, plotters, rayon)
//! lives here, so that `waiter` used as a library pulls none of it.
//!
//! The binary is `waiter` (`cargo run --release -p waiter-cli -- plan`);
//! its subcommands are documented in `docs/cli.md`.
//!
//! # Limitations
//! - Lists are comma-separated numbers in one argument; a leading minus is
//!   accepted (`--q -0.3,...`), an empty item is not.
//! - Progress bars are drawn only when standard error is a terminal.

/// Set when an output file is standard output (`--out -`): the summary
/// lines then go to standard error, so that the stream stays clean.
static SUMMARY_TO_STDERR: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Send the summary ([`outln!`], [`out!`]) to standard error from now on
/// when `path` is standard output (`-`).
pub fn summary_to_stderr_if_stdout(path: Option<&std::path::Path>) {
    if path.is_some_and(waiter::output::is_stdout) {
        SUMMARY_TO_STDERR.store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

/// Whether the summary goes to standard error.
pub fn summary_to_stderr() -> bool {
    SUMMARY_TO_STDERR.load(std::sync::atomic::Ordering::Relaxed)
}

/// `println!` that ignores a closed stdout (`waiter plan --json | head`)
/// instead of panicking; on standard error after `--out -`.
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if $crate::summary_to_stderr() {
            let _ = writeln!(std::io::stderr(), $($t)*);
        } else {
            let _ = writeln!(std::io::stdout(), $($t)*);
        }
    }};
}

/// `print!` that ignores a closed stdout; on standard error after `--out -`.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if $crate::summary_to_stderr() {
            let _ = write!(std::io::stderr(), $($t)*);
        } else {
            let _ = write!(std::io::stdout(), $($t)*);
        }
    }};
}

pub mod args;
pub mod figures;
pub mod flags;
pub mod live;
pub mod path_figure;
pub mod tilt_figure;
