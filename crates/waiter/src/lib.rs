//! The waiter pipeline: payload -> stability limits -> minimum-time s-curve
//! -> Cartesian tray path -> joint velocities -> verification -> output
//! (paper section IV), and the `waiter` command line.
//!
//! ```no_run
//! use waiter::plan::{plan, PlanRequest, PlanSettings};
//! use waiter::robot::Robot;
//! # fn main() -> Result<(), waiter::error::WaiterError> {
//! let robot = Robot::panda()?;
//! // The plywood block, 0.4 m along base +y from the ready pose.
//! let plan = plan(&robot, &PlanRequest::paper_default()?, &PlanSettings::default())?;
//! println!("{} ticks, tray error {:.1e} m", plan.ticks(), plan.verification.max_position_error_m);
//! for command in plan.stream() {
//!     // send command.velocities to the robot, one per millisecond
//! #   let _ = command;
//! }
//! # Ok(()) }
//! ```
//!
//! Modules: [`plan`] (the pipeline), [`verify`] (independent checks),
//! [`stream`] ([`stream::VelocityStream`] and file formats), [`profile`],
//! [`stability`] and [`robot`] (the single-step subcommands), [`cli`]
//! (argument parsing), [`error`] (one error enum, exit statuses).
//!
//! # Limitations
//! - Straight-line horizontal tray moves with the tray held at its start
//!   orientation; no obstacle or self-collision checks.
//! - The stream is planned and verified whole before it is emitted; it is
//!   not re-planned from measured joint states.
//! - The compiled-in Panda and plywood block are read from `robots/` by a
//!   path outside the crate: publishing needs them copied in.
#![warn(missing_docs)]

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

pub mod cli;
pub mod error;
pub mod figures;
pub mod output;
pub mod paper;
pub mod plan;
pub mod profile;
pub mod reproduce;
pub mod robot;
pub mod stability;
pub mod stream;
pub mod verify;
