//! Loading a [`Chain`] from URDF (urdf-rs) and its side file of
//! acceleration and jerk limits.

use std::collections::HashMap;

use nalgebra::Vector3;
use serde::Deserialize;

use super::chain::*;
use crate::error::{KinematicsError, Result};

impl Chain {
    /// Load the chain from `base` to `tip` out of URDF text.
    ///
    /// # Errors
    /// [`KinematicsError::Urdf`] for malformed XML, [`KinematicsError::MissingLink`],
    /// [`KinematicsError::BranchingPath`], [`KinematicsError::NoPath`],
    /// [`KinematicsError::UnsupportedJoint`] for floating/planar/spherical
    /// joints on the path, [`KinematicsError::NonFinite`],
    /// [`KinematicsError::ZeroAxis`] and [`KinematicsError::InvalidLimit`].
    pub fn from_urdf_str(urdf: &str, base: &str, tip: &str) -> Result<Self> {
        let robot =
            urdf_rs::read_from_string(urdf).map_err(|source| KinematicsError::Urdf { source })?;
        for name in [base, tip] {
            if !robot.links.iter().any(|l| l.name == name) {
                return Err(KinematicsError::MissingLink {
                    name: name.to_string(),
                });
            }
        }
        let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for joint in &robot.joints {
            if let Some(previous) = parent_joint.insert(joint.child.link.as_str(), joint) {
                return Err(KinematicsError::BranchingPath {
                    link: joint.child.link.clone(),
                    first: previous.name.clone(),
                    second: joint.name.clone(),
                });
            }
        }
        // Walk up from the tip to the base.
        let mut path: Vec<&urdf_rs::Joint> = Vec::new();
        let mut link = tip;
        while link != base {
            let Some(joint) = parent_joint.get(link) else {
                return Err(KinematicsError::NoPath {
                    base: base.to_string(),
                    tip: tip.to_string(),
                });
            };
            if path.len() > robot.joints.len() {
                return Err(KinematicsError::NoPath {
                    base: base.to_string(),
                    tip: tip.to_string(),
                });
            }
            path.push(joint);
            link = joint.parent.link.as_str();
        }
        path.reverse();

        let mut joints = Vec::new();
        let mut links = Vec::new();
        let mut pending = Frame::identity();
        for j in path {
            let name = j.name.as_str();
            let mut xyz = [0.0; 3];
            let mut rpy = [0.0; 3];
            for k in 0..3 {
                xyz[k] = finite(name, XYZ[k], j.origin.xyz[k])?;
                rpy[k] = finite(name, RPY[k], j.origin.rpy[k])?;
            }
            let origin = pending.compose(&Frame::from_xyz_rpy(xyz, rpy));
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    Some(JointKind::Revolute)
                }
                urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
                ref other => {
                    return Err(KinematicsError::UnsupportedJoint {
                        joint: name.to_string(),
                        kind: format!("{other:?}").to_lowercase(),
                    })
                }
            };
            match kind {
                None => {
                    pending = origin;
                }
                Some(kind) => {
                    let mut axis = Vector3::zeros();
                    for k in 0..3 {
                        axis[k] = finite(name, AXIS[k], j.axis.xyz[k])?;
                    }
                    let norm = axis.norm();
                    if norm == 0.0 {
                        return Err(KinematicsError::ZeroAxis {
                            joint: name.to_string(),
                        });
                    }
                    axis /= norm;
                    let limits = if j.joint_type == urdf_rs::JointType::Continuous {
                        JointLimits {
                            lower: f64::NEG_INFINITY,
                            upper: f64::INFINITY,
                            velocity: velocity_limit(name, j.limit.velocity)?,
                            acceleration: f64::INFINITY,
                            jerk: f64::INFINITY,
                        }
                    } else {
                        let lower = finite(name, "limit lower", j.limit.lower)?;
                        let upper = finite(name, "limit upper", j.limit.upper)?;
                        if lower > upper {
                            return Err(KinematicsError::InvalidLimit {
                                joint: name.to_string(),
                                what: "limit lower",
                                value: lower,
                                requirement: "<= limit upper",
                            });
                        }
                        JointLimits {
                            lower,
                            upper,
                            velocity: velocity_limit(name, j.limit.velocity)?,
                            acceleration: f64::INFINITY,
                            jerk: f64::INFINITY,
                        }
                    };
                    joints.push(Joint {
                        name: name.to_string(),
                        kind,
                        origin,
                        axis,
                        limits,
                        z_axis: axis == Vector3::z(),
                        shape: RotationShape::of(&origin.rotation),
                    });
                    pending = Frame::identity();
                }
            }
            links.push(PathLink {
                name: j.child.link.clone(),
                after_joint: joints.len().checked_sub(1),
                offset: pending,
            });
        }
        Ok(Self {
            base: base.to_string(),
            tip: tip.to_string(),
            joints,
            tip_offset: pending,
            links,
        })
    }

    /// [`Chain::from_urdf_str`] on a file.
    ///
    /// # Errors
    /// [`KinematicsError::Io`], then as [`Chain::from_urdf_str`].
    pub fn from_urdf_file(path: &std::path::Path, base: &str, tip: &str) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| KinematicsError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_urdf_str(&text, base, tip)
    }

    /// A copy with acceleration and jerk limits from the side file (JSON:
    /// `{"joints": [{"name": .., "acceleration": .., "jerk": ..}]}`, an
    /// optional `comment`; unknown fields rejected; every named joint must
    /// be a moving joint of the chain, and every moving joint named).
    ///
    /// # Errors
    /// [`KinematicsError::LimitsFile`] naming the problem,
    /// [`KinematicsError::InvalidLimit`] for a non-positive limit.
    pub fn with_limits_json(&self, json: &str) -> Result<Self> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            #[serde(default)]
            #[allow(dead_code)]
            comment: Option<String>,
            joints: Vec<Entry>,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Entry {
            name: String,
            acceleration: f64,
            jerk: f64,
        }
        let file: File = serde_json::from_str(json).map_err(|e| KinematicsError::LimitsFile {
            message: e.to_string(),
        })?;
        let mut chain = self.clone();
        let mut seen = vec![false; chain.joints.len()];
        for entry in file.joints {
            let Some(index) = chain.joints.iter().position(|j| j.name == entry.name) else {
                return Err(KinematicsError::LimitsFile {
                    message: format!("joint `{}` is not a moving joint of the chain", entry.name),
                });
            };
            if seen[index] {
                return Err(KinematicsError::LimitsFile {
                    message: format!("joint `{}` has two entries", entry.name),
                });
            }
            for (what, value, largest) in [
                ("acceleration", entry.acceleration, MAX_JOINT_ACCELERATION),
                ("jerk", entry.jerk, MAX_JOINT_JERK),
            ] {
                if !(value.is_finite() && value >= MIN_JOINT_LIMIT && value <= largest) {
                    return Err(KinematicsError::InvalidLimit {
                        joint: entry.name.clone(),
                        what,
                        value,
                        requirement: if what == "jerk" {
                            "in [1e-6, 1e9]"
                        } else {
                            "in [1e-6, 1e6]"
                        },
                    });
                }
            }
            chain.joints[index].limits.acceleration = entry.acceleration;
            chain.joints[index].limits.jerk = entry.jerk;
            seen[index] = true;
        }
        if let Some(missing) = seen.iter().position(|s| !s) {
            return Err(KinematicsError::LimitsFile {
                message: format!("joint `{}` has no entry", chain.joints[missing].name),
            });
        }
        Ok(chain)
    }
}

/// The smallest acceleration or jerk limit a limits file may give (SI
/// units): 1e-6.
pub const MIN_JOINT_LIMIT: f64 = 1e-6;

/// The largest joint acceleration limit a limits file may give (rad/s^2 or
/// m/s^2): 1e6, a thousand times any arm's (the Panda's are 7.5-20); a
/// larger one would turn the check off in all but name.
pub const MAX_JOINT_ACCELERATION: f64 = 1e6;

/// The largest joint jerk limit a limits file may give (rad/s^3 or
/// m/s^3): 1e9 (the Panda's are 3,750-10,000).
pub const MAX_JOINT_JERK: f64 = 1e9;

fn finite(joint: &str, field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(KinematicsError::NonFinite {
            joint: joint.to_string(),
            field,
            value,
        })
    }
}

const XYZ: [&str; 3] = ["origin xyz[0]", "origin xyz[1]", "origin xyz[2]"];
const RPY: [&str; 3] = ["origin rpy[0]", "origin rpy[1]", "origin rpy[2]"];
const AXIS: [&str; 3] = ["axis[0]", "axis[1]", "axis[2]"];

fn velocity_limit(joint: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else if value == 0.0 || value.is_infinite() && value > 0.0 {
        // URDF omits or zeroes the velocity of unlimited joints.
        Ok(f64::INFINITY)
    } else {
        Err(KinematicsError::InvalidLimit {
            joint: joint.to_string(),
            what: "limit velocity",
            value,
            requirement: "> 0",
        })
    }
}
