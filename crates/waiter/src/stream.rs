//! Streaming a verified plan into a control loop, one command per tick,
//! without allocating; and writing it to files.

use std::io::Write;
use std::path::Path;

use serde_json::json;

use crate::error::{Result, WaiterError};
use crate::output::{write_atomically, write_error};
use crate::plan::Plan;

/// One command of the stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<'a> {
    /// Tick index.
    pub tick: usize,
    /// Time from the start (s).
    pub time: f64,
    /// Joint positions the command starts from (rad).
    pub positions: &'a [f64],
    /// Joint velocities to command (rad/s).
    pub velocities: &'a [f64],
}

/// Yields a verified plan's commands in order, one per control tick. The
/// per-tick path is two slice borrows and a multiply: no allocation.
///
/// ```
/// # fn main() -> Result<(), waiter::error::WaiterError> {
/// use waiter::plan::{plan, PlanRequest, PlanSettings};
/// use waiter::robot::Robot;
/// let robot = Robot::panda()?;
/// let plan = plan(&robot, &PlanRequest::paper_default()?, &PlanSettings::default())?;
/// let mut stream = plan.stream();
/// let mut commands = 0;
/// while let Some(command) = stream.next_command() {
///     // robot.send(command.velocities) inside the 1 kHz callback
///     assert_eq!(command.velocities.len(), 7);
///     commands += 1;
/// }
/// assert_eq!(commands, plan.ticks());
/// assert!(stream.is_finished());
/// # Ok(()) }
/// ```
#[derive(Clone, Debug)]
pub struct VelocityStream<'a> {
    plan: &'a Plan,
    next: usize,
}

impl Plan {
    /// A stream over the plan's commands.
    pub fn stream(&self) -> VelocityStream<'_> {
        VelocityStream {
            plan: self,
            next: 0,
        }
    }
}

impl<'a> VelocityStream<'a> {
    /// The next command, `None` after the last.
    #[inline]
    pub fn next_command(&mut self) -> Option<Command<'a>> {
        if self.next >= self.plan.ticks() {
            return None;
        }
        let tick = self.next;
        self.next += 1;
        Some(Command {
            tick,
            time: tick as f64 * self.plan.period,
            positions: self.plan.position(tick),
            velocities: self.plan.velocity(tick),
        })
    }

    /// Copy the next command's velocities into `out` (length dof); returns
    /// `false` after the last command (then `out` holds zeros: at rest).
    #[inline]
    pub fn next_into(&mut self, out: &mut [f64]) -> bool {
        match self.next_command() {
            Some(command) => {
                out.copy_from_slice(command.velocities);
                true
            }
            None => {
                out.fill(0.0);
                false
            }
        }
    }

    /// Whether every command has been yielded (the motion is finished).
    pub fn is_finished(&self) -> bool {
        self.next >= self.plan.ticks()
    }

    /// Commands left.
    pub fn remaining(&self) -> usize {
        self.plan.ticks() - self.next
    }
}

impl<'a> VelocityStream<'a> {
    /// The command for tick `tick` (saturating at the last command, which is
    /// at rest), and whether the motion is finished with it. For callbacks
    /// that choose the command by elapsed time ([`CommandClock`]): a dropped
    /// cycle skips commands instead of shifting the rest of the stream.
    /// Allocation-free.
    #[inline]
    pub fn command_at(&self, tick: usize) -> (Command<'a>, bool) {
        let last = self.plan.ticks().saturating_sub(1);
        let tick = tick.min(last);
        (
            Command {
                tick,
                time: tick as f64 * self.plan.period,
                positions: self.plan.position(tick),
                velocities: self.plan.velocity(tick),
            },
            tick == last,
        )
    }
}

/// Which tick a control callback is at, from the durations the robot
/// reports since the previous callback (libfranka passes the time since
/// the last call, 0 on the first, a multiple of 1 ms when cycles were
/// dropped). Integer nanoseconds, so no rounding drifts over a long motion.
///
/// ```
/// use std::time::Duration;
/// use waiter::stream::CommandClock;
/// let mut clock = CommandClock::new(Duration::from_millis(1));
/// assert_eq!(clock.advance(Duration::ZERO), 0); // the first call
/// assert_eq!(clock.advance(Duration::from_millis(1)), 1);
/// assert_eq!(clock.advance(Duration::from_millis(3)), 4); // two cycles dropped
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CommandClock {
    period_ns: u128,
    elapsed_ns: u128,
}

impl CommandClock {
    /// A clock for commands every `period` (a zero period counts as 1 ns).
    pub fn new(period: std::time::Duration) -> Self {
        Self {
            period_ns: period.as_nanos().max(1),
            elapsed_ns: 0,
        }
    }

    /// Add the time since the previous callback; the tick of the command to
    /// send now: the elapsed time in periods, rounded to the nearest.
    #[inline]
    pub fn advance(&mut self, since_last: std::time::Duration) -> usize {
        self.elapsed_ns = self.elapsed_ns.saturating_add(since_last.as_nanos());
        let tick = (self.elapsed_ns + self.period_ns / 2) / self.period_ns;
        usize::try_from(tick).unwrap_or(usize::MAX)
    }

    /// The time since the motion started.
    pub fn elapsed(&self) -> std::time::Duration {
        std::time::Duration::from_nanos(u64::try_from(self.elapsed_ns).unwrap_or(u64::MAX))
    }
}

impl<'a> Iterator for VelocityStream<'a> {
    type Item = Command<'a>;
    fn next(&mut self) -> Option<Command<'a>> {
        self.next_command()
    }
}

/// Output formats for `--out`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Header `t,q1,...,qn,dq1,...,dqn`, one row per tick.
    Csv,
    /// One JSON object per line: `{"t":..,"q":[..],"dq":[..]}`.
    Jsonl,
    /// A `trajectory_msgs/JointTrajectory`-shaped object.
    RosJson,
}

impl std::str::FromStr for Format {
    type Err = WaiterError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "csv" => Ok(Format::Csv),
            "jsonl" => Ok(Format::Jsonl),
            "ros-json" => Ok(Format::RosJson),
            other => Err(WaiterError::InvalidArgument {
                name: "format",
                value: other.into(),
                reason: "expected csv, jsonl or ros-json".into(),
            }),
        }
    }
}

/// Write the plan's stream to `path` in `format`, atomically.
///
/// # Errors
/// [`WaiterError::Io`].
pub fn write_stream(plan: &Plan, format: Format, path: &Path) -> Result<()> {
    write_atomically(path, |w: &mut dyn Write| {
        let err = write_error(path);
        let n = plan.dof();
        match format {
            Format::Csv => {
                let mut header = String::from("t");
                for i in 1..=n {
                    header.push_str(&format!(",q{i}"));
                }
                for i in 1..=n {
                    header.push_str(&format!(",dq{i}"));
                }
                writeln!(w, "{header}").map_err(&err)?;
                for c in plan.stream() {
                    write!(w, "{}", c.time).map_err(&err)?;
                    for v in c.positions.iter().chain(c.velocities) {
                        write!(w, ",{v}").map_err(&err)?;
                    }
                    writeln!(w).map_err(&err)?;
                }
            }
            Format::Jsonl => {
                for c in plan.stream() {
                    writeln!(
                        w,
                        "{}",
                        json!({"t": c.time, "q": c.positions, "dq": c.velocities})
                    )
                    .map_err(&err)?;
                }
            }
            Format::RosJson => {
                let mut previous = vec![0.0; n];
                let points: Vec<_> = plan
                    .stream()
                    .map(|c| {
                        let accelerations: Vec<f64> = c
                            .velocities
                            .iter()
                            .zip(&previous)
                            .map(|(v, p)| (v - p) / plan.period)
                            .collect();
                        previous.copy_from_slice(c.velocities);
                        let secs = c.time.floor();
                        json!({
                            "positions": c.positions,
                            "velocities": c.velocities,
                            "accelerations": accelerations,
                            "time_from_start": {"sec": secs as i64, "nanosec": ((c.time - secs) * 1e9).round() as i64},
                        })
                    })
                    .collect();
                let message = json!({
                    "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
                    "joint_names": plan.joint_names,
                    "points": points,
                });
                writeln!(w, "{message}").map_err(&err)?;
            }
        }
        Ok(())
    })
}
