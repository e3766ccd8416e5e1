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

/// `println!` that ignores a closed stdout (`waiter plan --json | head`)
/// instead of panicking.
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `print!` that ignores a closed stdout.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

pub mod args;
pub mod figures;
pub mod flags;
pub mod live;
pub mod path_figure;
pub mod tilt_figure;
