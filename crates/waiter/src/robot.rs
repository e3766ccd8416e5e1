//! `waiter fk` / `waiter ik`: the Panda (compiled in) or any URDF chain.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde_json::{json, Value};
use waiter_kinematics::{panda, Chain, IkReport, IkSettings, InverseKinematics, READY};

use crate::error::{Result, WaiterError};

/// The tray frame's name on a robot mounted by a tray file
/// ([`Robot::with_mount`]).
pub const MOUNTED_TRAY: &str = "mounted tray";

/// Which arm: the compiled-in Panda (flange and tray) or a custom chain.
#[derive(Clone, Debug)]
pub enum Robot {
    /// The Panda: flange and tray chains.
    Panda {
        /// Base to flange.
        flange: Chain,
        /// Base to tray surface.
        tray: Chain,
    },
    /// A URDF chain from `--urdf --base --tip`.
    Custom(Chain),
}

impl Robot {
    /// The Panda.
    ///
    /// # Errors
    /// Only if the compiled-in files were broken.
    pub fn panda() -> Result<Self> {
        Ok(Robot::Panda {
            flange: panda::flange_chain()?,
            tray: panda::tray_chain()?,
        })
    }

    /// A custom chain from a URDF file, with an optional side file of the
    /// joints' acceleration and jerk limits (the format of
    /// `robots/panda/limits.json`), which URDF cannot hold. Without it the
    /// chain's acceleration and jerk limits are unknown (infinite): fine for
    /// FK and IK, refused by [`crate::plan::plan`] ([`Robot::unknown_limit`]).
    ///
    /// # Errors
    /// [`WaiterError::Kinematics`]; [`WaiterError::Io`] for an unreadable
    /// limits file.
    pub fn custom(
        urdf: &std::path::Path,
        base: &str,
        tip: &str,
        limits: Option<&std::path::Path>,
    ) -> Result<Self> {
        let chain = Chain::from_urdf_file(urdf, base, tip)?;
        Ok(Robot::Custom(match limits {
            Some(path) => chain.with_limits_json(&crate::output::read_text(path)?)?,
            None => chain,
        }))
    }

    /// The robot with its tray frame on `mount`: on the link `mount.tip`
    /// offset by `mount.xyz` and `mount.rpy`. For the Panda a link of its
    /// URDF after the seventh joint (`panda_link7`, the flange
    /// `panda_link8`); for a URDF chain, its own tip (`--tip`).
    ///
    /// # Errors
    /// [`WaiterError::InvalidArgument`] naming `tray` for a link that is not
    /// the chain's tip or not in the Panda's URDF.
    pub fn with_mount(&self, mount: &crate::tray::Mount) -> Result<Self> {
        let offset = waiter_kinematics::Frame::from_xyz_rpy(mount.xyz, mount.rpy);
        let refuse = |reason: String| WaiterError::InvalidArgument {
            name: "tray",
            value: format!("mount.tip `{}`", mount.tip),
            reason,
        };
        match self {
            Robot::Panda { flange, .. } => {
                // all seven joints carry the tray: a link after the last one
                let chain = Chain::from_urdf_str(panda::URDF, panda::BASE, &mount.tip)
                    .ok()
                    .filter(|c| c.dof() == flange.dof())
                    .map(|c| c.with_limits_json(panda::LIMITS_JSON));
                let chain = match chain {
                    Some(Ok(chain)) => chain,
                    _ => {
                        return Err(refuse(format!(
                            "must be a link of the Panda's URDF after its seventh joint \
                             (`panda_link7`, the flange `{}`, or one fixed to them)",
                            panda::FLANGE
                        )))
                    }
                };
                Ok(Robot::Panda {
                    flange: flange.clone(),
                    tray: chain.with_tip_offset(MOUNTED_TRAY, &offset),
                })
            }
            Robot::Custom(chain) => {
                if chain.tip() != mount.tip {
                    return Err(refuse(format!(
                        "must be the chain's tip `{}` (--tip)",
                        chain.tip()
                    )));
                }
                Ok(Robot::Custom(chain.with_tip_offset(MOUNTED_TRAY, &offset)))
            }
        }
    }

    /// Is the tray frame where `mount` puts it ([`Robot::with_mount`])?
    pub fn is_mounted(&self, mount: &crate::tray::Mount) -> bool {
        let chain = self.working_chain();
        let offset = waiter_kinematics::Frame::from_xyz_rpy(mount.xyz, mount.rpy);
        let expected = match self {
            Robot::Panda { .. } => Chain::from_urdf_str(panda::URDF, panda::BASE, &mount.tip)
                .and_then(|c| c.with_limits_json(panda::LIMITS_JSON))
                .map(|c| c.with_tip_offset(MOUNTED_TRAY, &offset)),
            Robot::Custom(_) => return chain.tip() == MOUNTED_TRAY,
        };
        expected.is_ok_and(|e| &e == chain)
    }

    /// The first joint limit a stream is checked against that the robot
    /// does not know (not finite): `(joint name, "velocity" |
    /// "acceleration" | "jerk")`. `None` for the Panda and for a URDF with
    /// a limits file and a velocity limit on every joint.
    pub fn unknown_limit(&self) -> Option<(&str, &'static str)> {
        self.working_chain().joints().iter().find_map(|j| {
            let l = j.limits;
            [
                ("velocity", l.velocity),
                ("acceleration", l.acceleration),
                ("jerk", l.jerk),
            ]
            .into_iter()
            .find(|(_, v)| !v.is_finite())
            .map(|(what, _)| (j.name.as_str(), what))
        })
    }

    /// Is this the compiled-in Panda (its default start is the ready pose;
    /// a custom chain's is the middle of its joint ranges)?
    pub fn is_panda(&self) -> bool {
        matches!(self, Robot::Panda { .. })
    }

    /// The chain IK and planning work on: the tray for the Panda, the tip
    /// otherwise.
    pub fn working_chain(&self) -> &Chain {
        match self {
            Robot::Panda { tray, .. } => tray,
            Robot::Custom(chain) => chain,
        }
    }

    /// The default seed / start: the ready pose for the Panda, the middle
    /// of the limits (0 where unlimited) otherwise.
    pub fn default_configuration(&self) -> Vec<f64> {
        match self {
            Robot::Panda { .. } => READY.to_vec(),
            Robot::Custom(chain) => chain
                .joints()
                .iter()
                .map(|j| {
                    if j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                        0.5 * (j.limits.lower + j.limits.upper)
                    } else {
                        0.0
                    }
                })
                .collect(),
        }
    }
}

fn pose_json(pose: &Isometry3<f64>) -> Value {
    let t = pose.translation.vector;
    let r = pose.rotation;
    json!({"position": [t.x, t.y, t.z], "quaternion": [r.w, r.i, r.j, r.k]})
}

/// The `waiter fk --json` object.
///
/// # Errors
/// [`WaiterError::Kinematics`] for a bad `q`.
pub fn fk_json(robot: &Robot, q: &[f64]) -> Result<Value> {
    Ok(match robot {
        Robot::Panda { flange, tray } => json!({
            "flange": pose_json(&flange.tip_pose(q)?),
            "tray": pose_json(&tray.tip_pose(q)?),
        }),
        Robot::Custom(chain) => json!({"tip": pose_json(&chain.tip_pose(q)?)}),
    })
}

/// A pose from a position and URDF roll-pitch-yaw (`R = Rz(yaw) Ry(pitch)
/// Rx(roll)`).
pub fn pose_from_rpy(position: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// Solve IK for the working chain's tip at `position` with orientation
/// `rpy` (default: the orientation at the seed), from `seed` (default: the
/// robot's default configuration).
///
/// # Errors
/// [`WaiterError::Kinematics`]: bad input (exit 2) or no solution (exit 3).
pub fn solve_ik(
    robot: &Robot,
    position: [f64; 3],
    rpy: Option<[f64; 3]>,
    seed: Option<&[f64]>,
) -> Result<(Vec<f64>, IkReport)> {
    let chain = robot.working_chain();
    let default_seed = robot.default_configuration();
    let seed = seed.unwrap_or(&default_seed);
    for (i, v) in position.iter().chain(rpy.iter().flatten()).enumerate() {
        if !v.is_finite() {
            return Err(WaiterError::InvalidArgument {
                name: if i < 3 { "position" } else { "rpy" },
                value: crate::error::short(*v),
                reason: "must be finite".into(),
            });
        }
    }
    for (i, v) in rpy.iter().flatten().enumerate() {
        if v.abs() > std::f64::consts::TAU {
            return Err(WaiterError::InvalidArgument {
                name: "rpy",
                value: crate::error::short(*v),
                reason: format!("rpy[{i}] must be in [-2 pi, 2 pi] rad"),
            });
        }
    }
    if seed.len() != chain.dof() {
        return Err(WaiterError::InvalidArgument {
            name: "seed",
            value: format!("{} numbers", seed.len()),
            reason: format!("the chain has {} joints", chain.dof()),
        });
    }
    for (i, (q, joint)) in seed.iter().zip(chain.joints()).enumerate() {
        let l = joint.limits;
        if !(l.lower..=l.upper).contains(q) {
            return Err(WaiterError::InvalidArgument {
                name: "seed",
                value: format!("q{} = {}", i + 1, crate::error::short(*q)),
                reason: format!(
                    "must be within joint {} `{}`'s limits [{}, {}] rad",
                    i + 1,
                    joint.name,
                    crate::error::short(l.lower),
                    crate::error::short(l.upper)
                ),
            });
        }
    }
    let target = match rpy {
        Some(rpy) => pose_from_rpy(position, rpy),
        None => {
            let mut pose = chain.tip_pose(seed)?;
            pose.translation = Translation3::new(position[0], position[1], position[2]);
            pose
        }
    };
    let mut ik = InverseKinematics::new(chain, IkSettings::default())?;
    let mut q = vec![0.0; chain.dof()];
    let report = ik.solve(chain, &target, seed, &mut q)?;
    Ok((q, report))
}

/// The `waiter ik --json` object.
pub fn ik_json(q: &[f64], report: &IkReport) -> Value {
    json!({
        "q": q,
        "residual": {"position_m": report.position_error, "orientation_rad": report.orientation_error},
        "iterations": report.iterations,
    })
}
