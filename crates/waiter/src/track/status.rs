//! What a [`Tracker`](super::Tracker) tick and maneuver report, and when
//! the tracker stops a motion on its own.

use super::Filtered;

/// What one tick of a [`Tracker`](super::Tracker) measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackStatus {
    /// Distance of the measured tray from the reference at this time (m).
    pub position_error: f64,
    /// Angle of the measured tray from the reference orientation (rad).
    pub orientation_error: f64,
    /// The reference has ended (the plan, a stop or a re-target) and the
    /// tray is within [`DONE_TOLERANCE`](super::DONE_TOLERANCE) of its end.
    pub done: bool,
    /// What the safety filter found for the command emitted.
    pub filter: Filtered,
    /// The tracker has stopped the motion on its own, and why (from the
    /// tick it did on): the target is then not reached. `None` while it
    /// follows the plan, a re-target or a stop it was asked for.
    pub stopped_itself: Option<&'static str>,
}

/// What [`Tracker::stop`](super::Tracker::stop) or [`Tracker::retarget`](super::Tracker::retarget) planned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Maneuver {
    /// Stream time it starts at (s).
    pub start_time: f64,
    /// Its duration (s).
    pub duration: f64,
    /// Distance from the reference's position when it started to where it
    /// comes to rest (m).
    pub distance: f64,
    /// The acceleration limits along the line of motion it used:
    /// (speed-up, braking), m/s^2.
    pub limits: (f64, f64),
}

/// Ticks in a row of [`FilterMode::JointLimited`](super::FilterMode::JointLimited) (the joints cannot give
/// the correction) after which the tracker stops a level plan's motion: 100
/// (0.1 s), and says so ([`TrackStatus::stopped_itself`]). Chasing the path
/// from there was seen to run 0.1-0.5 m off and lose the payload. At 20
/// ticks a 0.02 rad bump on the default move (joints 2, 4, 6), whose
/// reference asks the joints for a step in their rates for 40-48 ticks,
/// stopped it 57 mm short of its target: 36 of 336 bumped default moves and
/// 9 of 336 corners ended short (up to 269 mm); at 60 ticks or more, none.
/// A tilting plan's filter holds its joints on their own for
/// longer in normal tracking (stopping it so took the tilted bump matrix
/// from 2 to 175 cases out of bounds); it is stopped after as many ticks
/// with a joint's command at its speed limit's share, where a fast tilting
/// plan (at 90% of two joints' speed) chased its path after a 0.02 rad
/// joint-4 bump and ran 0.4-0.95 m off, its tilt lost.
pub const JOINT_LIMITED_TICKS: usize = 100;

/// [`TrackStatus::stopped_itself`] of a level plan stopped after
/// [`JOINT_LIMITED_TICKS`].
pub const JOINTS_CANNOT_CORRECT: &str =
    "the joints' limits held the correction back for 100 ticks: the motion was stopped";

/// [`TrackStatus::stopped_itself`] of a tilting plan stopped after
/// [`JOINT_LIMITED_TICKS`] with a joint at its speed limit's share.
pub const JOINTS_AT_SPEED: &str =
    "a joint was held at its speed limit for 100 ticks: the motion was stopped";

/// [`TrackStatus::stopped_itself`] of a tracker that answered a refused
/// measurement with its braking command ([`Tracker::brake`](super::Tracker::brake)):
/// the motion comes to rest from there.
pub const MEASUREMENT_REFUSED: &str =
    "a measurement was refused and answered with the braking command: the motion was stopped";
