//! The waiter pipeline: payload -> stability limits -> minimum-time s-curve
//! -> Cartesian tray path -> joint velocities -> verification -> output
//! (paper section IV). The command line is the `waiter-cli` crate; this
//! library has no CLI, plotting or progress-bar dependency, and its errors
//! name the field of a request or setting (`velocity`, `payload_yaw`).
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
//! Modules: [`plan`] (the pipeline), [`path`] (3D tray paths through via
//! points, blended corners), [`task`] (task files), [`verify`] (independent
//! checks),
//! [`stream`] ([`stream::VelocityStream`], [`stream::CommandClock`] and file
//! formats), [`profile`], [`stability`] and [`robot`] (the single-step
//! subcommands), [`reproduce`] and [`paper`] (the paper's tables),
//! [`track`] (closed-loop [`track::Tracker`] from measured joints),
//! [`tilt`] (the tray tilted to cancel the inertial load, minimum time
//! against the robot),
//! [`output`] (atomic files), [`summary`] (the plan's JSON summary),
//! [`error`] (one error enum, exit statuses).
//!
//! # Limitations
//! - Polyline tray paths (blended at the via points) with the tray held
//!   level at its start orientation, or tilted with the acceleration
//!   ([`tilt`]); no obstacle or self-collision checks; the corner search is
//!   greedy, corner by corner.
//! - The stream is planned and verified whole before it is emitted; it is
//!   not re-planned from measured joint states.
//! - The compiled-in Panda and plywood block are read from `robots/` by a
//!   path outside the crate: publishing needs them copied in.

pub mod carried;
pub mod error;
pub mod level;
pub mod output;
pub mod paper;
pub mod path;
pub mod plan;
pub mod profile;
pub mod reproduce;
pub mod request;
pub mod robot;
pub mod simulate;
pub mod stability;
pub mod stream;
pub mod summary;
pub mod task;
pub mod tilt;
pub(crate) mod tilt_candidates;
pub(crate) mod tilt_screen;
pub mod tilt_search;
pub mod track;
pub mod tray;
pub mod verify;
