//! Drive a real Panda with a verified waiter stream through libfranka-rs's
//! `control_joint_velocities` (feature `franka`; libfranka-rs is EUPL-1.2):
//!
//! ```text
//! cargo run --release -p waiter --features franka --example franka -- 172.16.0.2
//! ```
//!
//! The plan starts from the arm's measured joint positions and is verified
//! whole before the robot moves. Then, inside the 1 kHz callback (which
//! does not allocate):
//!
//! - a closed-loop [`Tracker`] computes each command from the measured
//!   joints (`robot_state.q`) and the time elapsed since the motion
//!   started ([`CommandClock`], the sum of the durations libfranka
//!   reports): the planned tray twist at that time plus a payload-safe
//!   correction of the tray's pose error, so lag, a dropped cycle or a bump
//!   is corrected instead of carried to the end;
//! - Ctrl-C asks for a **safe stop**: the tracker replaces the rest of the
//!   plan by the time-optimal jerk-limited stop within the payload's
//!   braking limit, follows it to rest, and the motion ends there;
//! - libfranka's rate limiter is **off** and its low-pass filter **off**
//!   (cutoff at `MAX_CUTOFF_FREQUENCY`, 1 kHz): libfranka-rs turns both on
//!   when given `None` (a 100 Hz filter), and then the robot would execute
//!   filtered commands, not the verified ones. The stream already respects
//!   the joint velocity, acceleration and jerk limits as the robot
//!   differentiates them;
//! - the motion finishes with the last command, which is at rest.
//!
//! The collision reflexes are set explicitly before the motion
//! ([`COLLISION_TORQUES`], [`COLLISION_FORCES`]) rather than left at
//! whatever the arm was configured with.
use std::time::Duration;

use std::sync::atomic::{AtomicBool, Ordering};

use franka::{ControllerMode, JointVelocities, MotionFinished, RobotState, MAX_CUTOFF_FREQUENCY};
use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter::stream::CommandClock;
use waiter::track::{Tracker, TrackerSettings};

/// Set by Ctrl-C (SIGINT): stop safely.
static STOP_REQUESTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_interrupt(_signal: libc::c_int) {
    // async-signal-safe: one atomic store
    STOP_REQUESTED.store(true, Ordering::SeqCst);
}

/// Joint torque thresholds of the collision reflex (Nm), for the
/// acceleration and the nominal phase alike: about a quarter of joints
/// 1-4's 87 Nm and most of the wrist's 12 Nm, well above what carrying a
/// tray at these accelerations needs.
const COLLISION_TORQUES: [f64; 7] = [20.0, 20.0, 20.0, 20.0, 10.0, 10.0, 10.0];

/// Cartesian force and torque thresholds of the collision reflex (N, Nm).
const COLLISION_FORCES: [f64; 6] = [20.0, 20.0, 20.0, 10.0, 10.0, 10.0];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let address = std::env::args()
        .nth(1)
        .ok_or("usage: franka <robot-address>")?;
    let mut arm = franka::Robot::new(&address, None, None)?;
    arm.set_collision_behavior(
        COLLISION_TORQUES,
        COLLISION_TORQUES,
        COLLISION_TORQUES,
        COLLISION_TORQUES,
        COLLISION_FORCES,
        COLLISION_FORCES,
        COLLISION_FORCES,
        COLLISION_FORCES,
    )?;
    let measured = arm.read_once()?;

    let robot = Robot::panda()?;
    let mut request = PlanRequest::paper_default()?;
    request.start = Some(measured.q.to_vec());
    let plan = plan(&robot, &request, &PlanSettings::default())?;
    if plan.dof() != 7 {
        return Err("the Panda has 7 joints".into());
    }
    println!(
        "verified {} commands ({:.3} s), tray error {:.1e} m, payload at {:.2} of its tipping limit; moving",
        plan.ticks(),
        plan.duration(),
        plan.verification.max_position_error_m,
        plan.verification.balance.max_tipping_usage
    );

    // SAFETY: the handler only stores to an atomic, which is
    // async-signal-safe; it is installed before the control thread starts.
    unsafe {
        libc::signal(
            libc::SIGINT,
            on_interrupt as extern "C" fn(libc::c_int) as libc::sighandler_t,
        );
    }
    let mut tracker = Tracker::new(&robot, &plan, TrackerSettings::default())?;
    let mut clock = CommandClock::new(Duration::from_secs_f64(plan.period));
    let mut command = [0.0; 7];
    let mut stopping = false;
    arm.control_joint_velocities(
        |state: &RobotState, since_last: &Duration| {
            let t = clock.advance(*since_last) as f64 * plan.period;
            if STOP_REQUESTED.load(Ordering::SeqCst) && !stopping {
                stopping = tracker.stop(t).is_ok();
            }
            let done = match tracker.step(t, &state.q, &mut command) {
                Ok(status) => status.done,
                Err(_) => {
                    // non-finite measurements: command rest, and let
                    // libfranka's own limits and reflexes take over
                    command = [0.0; 7];
                    true
                }
            };
            let velocities = JointVelocities::new(command);
            if done {
                velocities.motion_finished()
            } else {
                velocities
            }
        },
        ControllerMode::JointImpedance,
        false,
        MAX_CUTOFF_FREQUENCY,
    )?;
    if stopping {
        println!("stopped safely on Ctrl-C");
    }
    Ok(())
}
