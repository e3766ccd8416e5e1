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
//! - the command is chosen by the time elapsed since the motion started
//!   ([`CommandClock`], the sum of the durations libfranka reports), so a
//!   dropped cycle skips a command instead of shifting the rest of the
//!   stream later than it was verified;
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

use franka::{ControllerMode, JointVelocities, MotionFinished, RobotState, MAX_CUTOFF_FREQUENCY};
use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter::stream::CommandClock;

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

    let stream = plan.stream();
    let mut clock = CommandClock::new(Duration::from_secs_f64(plan.period));
    let mut command = [0.0; 7];
    arm.control_joint_velocities(
        |_state: &RobotState, since_last: &Duration| {
            let (next, last) = stream.command_at(clock.advance(*since_last));
            command.copy_from_slice(next.velocities);
            let velocities = JointVelocities::new(command);
            if last {
                velocities.motion_finished()
            } else {
                velocities
            }
        },
        ControllerMode::JointImpedance,
        false,
        MAX_CUTOFF_FREQUENCY,
    )?;
    Ok(())
}
