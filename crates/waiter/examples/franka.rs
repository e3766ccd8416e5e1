//! Drive a real Panda with a verified waiter stream through libfranka-rs's
//! `control_joint_velocities` (feature `franka`; libfranka-rs is EUPL-1.2):
//!
//! ```text
//! cargo run --release -p waiter --features franka --example franka -- 172.16.0.2
//! ```
//!
//! The plan starts from the arm's measured joint positions, is verified
//! whole before the robot moves, and is then streamed one command per 1 ms
//! callback; the callback does not allocate. The first call gets a duration
//! of 0 and the first command is zero; after the last command the motion is
//! finished (with a zero command, at rest).
use std::time::Duration;

use franka::{JointVelocities, MotionFinished, RobotState};
use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let address = std::env::args()
        .nth(1)
        .ok_or("usage: franka <robot-address>")?;
    let mut arm = franka::Robot::new(&address, None, None)?;
    let measured = arm.read_once()?;

    let robot = Robot::panda()?;
    let mut request = PlanRequest::paper_default()?;
    request.start = Some(measured.q.to_vec());
    let plan = plan(&robot, &request, &PlanSettings::default())?;
    println!(
        "verified {} commands ({:.3} s), tray error {:.1e} m; moving",
        plan.ticks(),
        plan.duration(),
        plan.verification.max_position_error_m
    );

    let mut stream = plan.stream();
    let mut command = [0.0; 7];
    arm.control_joint_velocities(
        |_state: &RobotState, _since_last: &Duration| {
            let more = stream.next_into(&mut command);
            let velocities = JointVelocities::new(command);
            if more && !stream.is_finished() {
                velocities
            } else {
                velocities.motion_finished()
            }
        },
        None,
        None,
        None,
    )?;
    Ok(())
}
