//! Inverse kinematics of a full pose by damped least squares
//! (Levenberg-Marquardt).

use nalgebra::{Isometry3, Matrix6xX, Vector3, Vector6};

use crate::chain::{orientation_error, Chain, Frame};
use crate::error::{check_slice, KinematicsError, Result};
use crate::normal::DampedNormal;

/// Settings for [`InverseKinematics`]; plain data with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSettings {
    /// Iteration cap. Default 200.
    pub max_iterations: usize,
    /// Position tolerance (m). Default 1e-10.
    pub position_tolerance: f64,
    /// Orientation tolerance (rad). Default 1e-10.
    pub orientation_tolerance: f64,
    /// First Levenberg-Marquardt damping `lambda^2` (m^2 / rad^2). Default 1e-3.
    pub initial_damping: f64,
    /// Smallest damping; near the solution the step is Gauss-Newton.
    /// Default 1e-12.
    pub min_damping: f64,
    /// Give up when the damping must exceed this. Default 1e6.
    pub max_damping: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            position_tolerance: 1e-10,
            orientation_tolerance: 1e-10,
            initial_damping: 1e-3,
            min_damping: 1e-12,
            max_damping: 1e6,
        }
    }
}

impl IkSettings {
    /// Check every field.
    ///
    /// # Errors
    /// [`KinematicsError::InvalidSetting`] naming the field.
    pub fn validate(&self) -> Result<()> {
        let positive = |field: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(KinematicsError::InvalidSetting {
                    field,
                    value,
                    requirement: "finite and > 0",
                })
            }
        };
        positive("position_tolerance", self.position_tolerance)?;
        positive("orientation_tolerance", self.orientation_tolerance)?;
        positive("initial_damping", self.initial_damping)?;
        positive("min_damping", self.min_damping)?;
        positive("max_damping", self.max_damping)?;
        if self.max_iterations == 0 {
            return Err(KinematicsError::InvalidSetting {
                field: "max_iterations",
                value: 0.0,
                requirement: ">= 1",
            });
        }
        Ok(())
    }
}

/// What [`InverseKinematics::solve`] reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkReport {
    /// Iterations used.
    pub iterations: usize,
    /// Final position error (m).
    pub position_error: f64,
    /// Final orientation error (rad).
    pub orientation_error: f64,
}

/// A Levenberg-Marquardt solver with its workspace, allocated once for a
/// chain's number of joints; the chain itself is passed in.
///
/// Each iteration solves `(J J^T + lambda^2 I) y = e` by a fixed-size Cholesky
/// factorisation and steps `dq = J^T y`, `e` the 6-vector of position error
/// and rotation-vector orientation error; the step is projected onto the
/// joint limits and accepted only if it lowers `|e|^2` (then the damping
/// shrinks tenfold, else it grows tenfold). A joint resting on a limit that
/// the step would push further out is locked for that step (its Jacobian
/// column removed), so the redundant joints take over its share.
pub struct InverseKinematics {
    settings: IkSettings,
    dof: usize,
    jacobian: Matrix6xX<f64>,
    normal: DampedNormal,
    /// The last step's `(J J^T + damping I)^{-1} e`.
    rhs: Vector6<f64>,
    trial: Vec<f64>,
}

impl InverseKinematics {
    /// A solver for `chain` (sizes its workspace).
    ///
    /// # Errors
    /// [`KinematicsError::InvalidSetting`].
    pub fn new(chain: &Chain, settings: IkSettings) -> Result<Self> {
        settings.validate()?;
        let dof = chain.dof();
        Ok(Self {
            settings,
            dof,
            jacobian: Matrix6xX::zeros(dof),
            normal: DampedNormal::new(),
            rhs: Vector6::zeros(),
            trial: vec![0.0; dof],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &IkSettings {
        &self.settings
    }

    /// Solve for joint positions that put the tip at `target`, starting from
    /// `seed` (clamped into the limits); the result is written to `q`
    /// (inside the limits) even on failure (the best point found).
    ///
    /// # Errors
    /// [`KinematicsError::Dimension`] / [`KinematicsError::InvalidInput`]
    /// for bad slices or a non-finite target, [`KinematicsError::OutOfReach`]
    /// for a target beyond [`Chain::reach`],
    /// [`KinematicsError::NotConverged`] with the residual when the
    /// tolerance is not reached.
    pub fn solve(
        &mut self,
        chain: &Chain,
        target: &Isometry3<f64>,
        seed: &[f64],
        q: &mut [f64],
    ) -> Result<IkReport> {
        if chain.dof() != self.dof {
            return Err(KinematicsError::Dimension {
                what: "chain joints",
                expected: self.dof,
                found: chain.dof(),
            });
        }
        check_slice("seed", seed, self.dof)?;
        if q.len() != self.dof {
            return Err(KinematicsError::Dimension {
                what: "q",
                expected: self.dof,
                found: q.len(),
            });
        }
        let t = target.translation.vector;
        let quat = target.rotation.coords;
        for (index, value) in t.iter().chain(quat.iter()).enumerate() {
            if !value.is_finite() {
                return Err(KinematicsError::InvalidInput {
                    what: "target",
                    index,
                    value: *value,
                });
            }
        }
        // Scaled so that 1e300 does not overflow to infinity.
        let scale = t.amax();
        let distance = if scale > 0.0 {
            scale * (t / scale).norm()
        } else {
            0.0
        };
        let reach = chain.reach();
        if distance > reach {
            return Err(KinematicsError::OutOfReach {
                base: chain.base().to_string(),
                distance,
                reach,
            });
        }
        let goal = Frame::from_isometry(target);
        q.copy_from_slice(seed);
        chain.clamp(q);
        let s = self.settings;
        let mut damping = s.initial_damping;
        let (mut ep, mut eo) = errors(&goal, &chain.tip_frame_unchecked(q));
        let mut cost = ep.norm_squared() + eo.norm_squared();
        for iteration in 0..s.max_iterations {
            if ep.norm() <= s.position_tolerance && eo.norm() <= s.orientation_tolerance {
                return Ok(IkReport {
                    iterations: iteration,
                    position_error: ep.norm(),
                    orientation_error: eo.norm(),
                });
            }
            chain.jacobian_unchecked(q, &mut self.jacobian, None);
            let improved = loop {
                // Active set: a joint at a limit that the step pushes further
                // out is locked (its column removed) and the step recomputed,
                // so the other joints do its share.
                for _ in 0..=self.dof {
                    self.step(&ep, &eo, damping);
                    let mut locked_any = false;
                    for (i, joint) in chain.joints().iter().enumerate() {
                        let mut dq = 0.0;
                        for r in 0..6 {
                            dq += self.jacobian[(r, i)] * self.rhs[r];
                        }
                        let at_lower = q[i] <= joint.limits.lower && dq < 0.0;
                        let at_upper = q[i] >= joint.limits.upper && dq > 0.0;
                        if (at_lower || at_upper) && dq != 0.0 {
                            self.jacobian.column_mut(i).fill(0.0);
                            locked_any = true;
                        }
                        self.trial[i] = q[i] + dq;
                    }
                    if !locked_any {
                        break;
                    }
                }
                chain.clamp(&mut self.trial);
                let (tp, to) = errors(&goal, &chain.tip_frame_unchecked(&self.trial));
                let trial_cost = tp.norm_squared() + to.norm_squared();
                if trial_cost < cost {
                    q.copy_from_slice(&self.trial);
                    ep = tp;
                    eo = to;
                    cost = trial_cost;
                    damping = (damping * 0.1).max(s.min_damping);
                    break true;
                }
                damping *= 10.0;
                if damping > s.max_damping {
                    break false;
                }
            };
            if !improved {
                return Err(KinematicsError::NotConverged {
                    iterations: iteration + 1,
                    position_error: ep.norm(),
                    orientation_error: eo.norm(),
                });
            }
        }
        if ep.norm() <= s.position_tolerance && eo.norm() <= s.orientation_tolerance {
            return Ok(IkReport {
                iterations: s.max_iterations,
                position_error: ep.norm(),
                orientation_error: eo.norm(),
            });
        }
        Err(KinematicsError::NotConverged {
            iterations: s.max_iterations,
            position_error: ep.norm(),
            orientation_error: eo.norm(),
        })
    }

    /// `rhs <- (J J^T + damping I)^{-1} e` ([`DampedNormal`]).
    fn step(&mut self, ep: &Vector3<f64>, eo: &Vector3<f64>, damping: f64) {
        self.normal.set_gram(&self.jacobian);
        let e = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
        self.rhs = self.normal.solve(damping, &e);
    }
}

impl std::fmt::Debug for InverseKinematics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InverseKinematics")
            .field("settings", &self.settings)
            .field("dof", &self.dof)
            .finish_non_exhaustive()
    }
}

fn errors(goal: &Frame, current: &Frame) -> (Vector3<f64>, Vector3<f64>) {
    (
        goal.translation - current.translation,
        orientation_error(&goal.rotation, &current.rotation),
    )
}
