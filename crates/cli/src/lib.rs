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

/// The first failure to write the summary other than a closed pipe (a
/// full disk, `> /dev/full`): the command then exits 1.
static OUTPUT_ERROR: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Note a failed summary write (a closed pipe is not a failure: `waiter
/// plan --json | head` is fine).
pub fn note_output(result: std::io::Result<()>) {
    if let Err(e) = result {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            if let Ok(mut first) = OUTPUT_ERROR.lock() {
                first.get_or_insert_with(|| e.to_string());
            }
        }
    }
}

/// The summary's write failure, if any: standard output is flushed first.
pub fn output_error() -> Option<String> {
    use std::io::Write as _;
    note_output(std::io::stdout().flush());
    note_output(std::io::stderr().flush());
    OUTPUT_ERROR.lock().ok().and_then(|e| e.clone())
}

/// `println!` that ignores a closed stdout (`waiter plan --json | head`)
/// instead of panicking, and notes any other failure ([`output_error`]);
/// on standard error after `--out -`.
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        $crate::note_output(if $crate::summary_to_stderr() {
            writeln!(std::io::stderr(), $($t)*)
        } else {
            writeln!(std::io::stdout(), $($t)*)
        });
    }};
}

/// `print!` that ignores a closed stdout; on standard error after `--out -`.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        $crate::note_output(if $crate::summary_to_stderr() {
            write!(std::io::stderr(), $($t)*)
        } else {
            write!(std::io::stdout(), $($t)*)
        });
    }};
}

pub mod args;
pub mod figures;
pub mod flags;
pub mod live;
pub mod path_figure;
pub mod tilt_figure;
pub mod tray_figure;
