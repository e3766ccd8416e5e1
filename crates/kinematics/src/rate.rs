//! Resolved-rate motion control for a redundant arm.

use nalgebra::{Matrix6, Matrix6xX, Vector3, Vector6};

use crate::chain::{Chain, Frame, JointKind};
use crate::error::{check_slice, KinematicsError, Result};
use crate::normal::DampedNormal;

/// Settings for [`ResolvedRate`]; plain data with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResolvedRateSettings {
    /// Manipulability `w = sqrt(det(J J^T))` below which damping starts.
    /// Default 1e-3: 976 of 1,000 random Panda configurations (5% inside
    /// the joint limits) are above it and get the exact pseudo-inverse.
    pub manipulability_threshold: f64,
    /// Damping `lambda` at `w = 0` (m or rad): `lambda^2 = lambda_max^2 (1 -
    /// w / w0)^2` for `w < w0`, 0 above. Default 0.05.
    pub max_damping: f64,
    /// Gain of the secondary task `z = gain (q_rest - q)` (1/s): pull towards
    /// a rest posture, in the null space. Default 1.
    pub posture_gain: f64,
}

impl Default for ResolvedRateSettings {
    fn default() -> Self {
        Self {
            manipulability_threshold: 1e-3,
            max_damping: 0.05,
            posture_gain: 1.0,
        }
    }
}

impl ResolvedRateSettings {
    /// Check every field.
    ///
    /// # Errors
    /// [`KinematicsError::InvalidSetting`] naming the field.
    pub fn validate(&self) -> Result<()> {
        for (field, value) in [
            ("manipulability_threshold", self.manipulability_threshold),
            ("max_damping", self.max_damping),
            ("posture_gain", self.posture_gain),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(KinematicsError::InvalidSetting {
                    field,
                    value,
                    requirement: "finite and >= 0",
                });
            }
        }
        Ok(())
    }
}

/// What one [`ResolvedRate::step`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateReport {
    /// Manipulability `sqrt(det(J J^T))` at `q`.
    pub manipulability: f64,
    /// The damping `lambda^2` used.
    pub damping: f64,
    /// The tip frame at `q`.
    pub tip: Frame,
}

/// Resolved-rate control with its workspace, allocated once for a chain's
/// number of joints: `dq = J+ twist + (I - J+ J) z`, with the damped
/// pseudo-inverse `J+ = J^T (J J^T + lambda^2 I)^-1` and the secondary task
/// `z = gain (q_rest - q)`. Computed as `dq = z + J^T (J J^T + lambda^2
/// I)^-1 (twist - J z)`: one 6 x 6 Cholesky solve, no allocation.
#[derive(Clone, Debug)]
pub struct ResolvedRate {
    settings: ResolvedRateSettings,
    jacobian: Matrix6xX<f64>,
    normal: DampedNormal,
    /// The damping `lambda^2` of the last linearisation.
    damping: f64,
    /// The diagonal of `W^-1` of a weighted resolution (`None`: the
    /// minimum-norm one, `W = I`).
    inverse_weights: Option<Vec<f64>>,
    /// Each joint's origin at the last linearisation (base frame).
    origins: Vec<Vector3<f64>>,
    /// Which joints are prismatic.
    prismatic: Vec<bool>,
    /// The tip's position at the last linearisation.
    tip: Vector3<f64>,
}

impl ResolvedRate {
    /// A controller for `chain`.
    ///
    /// # Errors
    /// [`KinematicsError::InvalidSetting`].
    pub fn new(chain: &Chain, settings: ResolvedRateSettings) -> Result<Self> {
        settings.validate()?;
        Ok(Self {
            settings,
            jacobian: Matrix6xX::zeros(chain.dof()),
            normal: DampedNormal::new(),
            damping: 0.0,
            inverse_weights: None,
            origins: vec![Vector3::zeros(); chain.dof()],
            prismatic: chain
                .joints()
                .iter()
                .map(|j| j.kind == JointKind::Prismatic)
                .collect(),
            tip: Vector3::zeros(),
        })
    }

    /// A controller whose joint velocities minimise `sum (dq_i / s_i)^2`
    /// instead of `|dq|^2`: `dq = z + W^-1 J^T (J W^-1 J^T + lambda^2
    /// I)^-1 (twist - J z)` with `W^-1 = diag(s_i^2)`. A joint with a larger
    /// `s_i` takes more of the motion; `s_i` proportional to a joint's
    /// limit spreads the limit usage evenly. The damping follows the
    /// weighted matrix's manipulability.
    ///
    /// ```
    /// use waiter_kinematics::{ResolvedRate, ResolvedRateSettings};
    /// let chain = waiter_kinematics::panda::tray_chain()?;
    /// let q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    /// let twist = nalgebra::Vector6::new(0.0, 0.1, 0.0, 0.3, 0.0, 0.0);
    /// let settings = ResolvedRateSettings { posture_gain: 0.0, ..Default::default() };
    /// let mut plain = ResolvedRate::new(&chain, settings)?;
    /// let mut weighted = ResolvedRate::with_scales(&chain, settings, &[1.0, 1.0, 1.0, 1.0, 1.0, 3.0, 3.0])?;
    /// let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
    /// plain.step(&chain, &q, &twist, &q, &mut a)?;
    /// weighted.step(&chain, &q, &twist, &q, &mut b)?;
    /// // both give the twist; the weighted one moves the wrist more
    /// let j = plain.jacobian();
    /// let (ta, tb) = (j * nalgebra::DVector::from_row_slice(&a), j * nalgebra::DVector::from_row_slice(&b));
    /// assert!((ta - tb).norm() < 1e-12);
    /// assert!(b[5].abs() + b[6].abs() > a[5].abs() + a[6].abs());
    /// # Ok::<(), waiter_kinematics::KinematicsError>(())
    /// ```
    ///
    /// # Errors
    /// [`KinematicsError::InvalidSetting`]; [`KinematicsError::Dimension`]
    /// for a scale per joint missing; [`KinematicsError::InvalidInput`] for
    /// a scale not finite and positive.
    pub fn with_scales(
        chain: &Chain,
        settings: ResolvedRateSettings,
        scales: &[f64],
    ) -> Result<Self> {
        let mut rate = Self::new(chain, settings)?;
        if scales.len() != chain.dof() {
            return Err(KinematicsError::Dimension {
                what: "joint scales",
                expected: chain.dof(),
                found: scales.len(),
            });
        }
        check_slice("joint scales", scales, chain.dof())?;
        if let Some(bad) = scales.iter().find(|s| **s <= 0.0) {
            return Err(KinematicsError::InvalidSetting {
                field: "joint scales",
                value: *bad,
                requirement: "finite and > 0",
            });
        }
        rate.inverse_weights = Some(scales.iter().map(|s| s * s).collect());
        Ok(rate)
    }

    /// The settings.
    pub fn settings(&self) -> &ResolvedRateSettings {
        &self.settings
    }

    /// The Jacobian of the last step (6 x dof).
    pub fn jacobian(&self) -> &Matrix6xX<f64> {
        &self.jacobian
    }

    /// Joint velocities `dq` (written into the caller's buffer) that move the
    /// tip with `twist` (linear m/s then angular rad/s, base frame) from
    /// `q`, pulling towards `rest` in the null space. Does not allocate.
    /// The same as [`Self::linearize`] at `q` and then [`Self::solve`].
    ///
    /// # Errors
    /// [`KinematicsError::Dimension`] / [`KinematicsError::InvalidInput`]
    /// for bad slices or a non-finite twist.
    pub fn step(
        &mut self,
        chain: &Chain,
        q: &[f64],
        twist: &Vector6<f64>,
        rest: &[f64],
        dq: &mut [f64],
    ) -> Result<RateReport> {
        let report = self.linearize(chain, q)?;
        self.solve(q, twist, rest, dq)?;
        Ok(report)
    }

    /// Linearise at `q`: the Jacobian, the damped normal matrix and its
    /// damping, and the tip frame (returned), for [`Self::solve`] at the same
    /// `q`. A controller whose twist depends on the tip's pose (feedback)
    /// computes the kinematics once this way. Does not allocate.
    ///
    /// # Errors
    /// [`KinematicsError::Dimension`] / [`KinematicsError::InvalidInput`]
    /// for a `q` of the wrong length or not finite.
    pub fn linearize(&mut self, chain: &Chain, q: &[f64]) -> Result<RateReport> {
        let n = chain.dof();
        if self.jacobian.ncols() != n {
            return Err(KinematicsError::Dimension {
                what: "chain joints",
                expected: self.jacobian.ncols(),
                found: n,
            });
        }
        check_slice("q", q, n)?;
        let tip = chain.jacobian_unchecked(q, &mut self.jacobian, Some(&mut self.origins));
        self.tip = tip.translation;
        match &self.inverse_weights {
            None => self.normal.set_gram(&self.jacobian),
            Some(w) => self.normal.set_weighted_gram(&self.jacobian, w),
        }
        let w0 = self.settings.manipulability_threshold;
        let max_damping = self.settings.max_damping;
        let (manipulability, damping) = self.normal.factor_for(|manipulability| {
            if manipulability < w0 {
                let lambda = max_damping * (1.0 - manipulability / w0);
                lambda * lambda
            } else {
                0.0
            }
        });
        self.damping = damping;
        Ok(RateReport {
            manipulability,
            damping: self.damping,
            tip,
        })
    }

    /// The joint velocities for `twist` at the configuration `q` of the last
    /// [`Self::linearize`] (pass the same `q`: it sets the null-space pull
    /// towards `rest`). Does not allocate.
    ///
    /// # Errors
    /// [`KinematicsError::Dimension`] / [`KinematicsError::InvalidInput`]
    /// for bad slices or a non-finite twist.
    pub fn solve(
        &self,
        q: &[f64],
        twist: &Vector6<f64>,
        rest: &[f64],
        dq: &mut [f64],
    ) -> Result<()> {
        let n = self.jacobian.ncols();
        check_slice("q", q, n)?;
        check_slice("rest", rest, n)?;
        check_slice("twist", twist.as_slice(), 6)?;
        if dq.len() != n {
            return Err(KinematicsError::Dimension {
                what: "dq",
                expected: n,
                found: dq.len(),
            });
        }
        let j = &self.jacobian;
        let gain = self.settings.posture_gain;
        for i in 0..dq.len() {
            dq[i] = gain * (rest[i] - q[i]);
        }
        // rhs = twist - J z
        let mut rhs = *twist;
        for (i, column) in j.column_iter().enumerate() {
            rhs -= column * dq[i];
        }
        self.add_pseudo_inverse(&rhs, dq);
        Ok(())
    }

    /// `dq += J+ twist` (the damped, weighted pseudo-inverse of the last
    /// linearisation); `dq` has a value per joint.
    fn add_pseudo_inverse(&self, twist: &Vector6<f64>, dq: &mut [f64]) {
        let y = self.normal.solve_factored(twist);
        for (i, column) in self.jacobian.column_iter().enumerate() {
            let w = self.inverse_weights.as_ref().map_or(1.0, |w| w[i]);
            dq[i] += w * column.dot(&y);
        }
    }
}

impl ResolvedRate {
    /// The joint velocities `dq = J+ twist` for `twist` at the last
    /// [`Self::linearize`] (the damped pseudo-inverse alone: no null-space
    /// motion, whatever the posture gain). Linear in `twist`. Does not
    /// allocate.
    ///
    /// # Errors
    /// [`KinematicsError::Dimension`] / [`KinematicsError::InvalidInput`]
    /// for a `dq` of the wrong length or a non-finite twist.
    pub fn pseudo_inverse(&self, twist: &Vector6<f64>, dq: &mut [f64]) -> Result<()> {
        let n = self.jacobian.ncols();
        check_slice("twist", twist.as_slice(), 6)?;
        if dq.len() != n {
            return Err(KinematicsError::Dimension {
                what: "dq",
                expected: n,
                found: dq.len(),
            });
        }
        dq.fill(0.0);
        self.add_pseudo_inverse(twist, dq);
        Ok(())
    }

    /// The damped pseudo-inverse `J+` of the last [`Self::linearize`] as a
    /// matrix, row by row into `out` (`dof x 6`): `dq = J+ twist` is
    /// [`Self::pseudo_inverse`]'s answer for every twist at once. Does not
    /// allocate.
    ///
    /// # Errors
    /// [`KinematicsError::Dimension`] for an `out` that is not `dof * 6`
    /// long.
    pub fn pseudo_inverse_matrix(&self, out: &mut [f64]) -> Result<()> {
        let n = self.jacobian.ncols();
        if out.len() != n * 6 {
            return Err(KinematicsError::Dimension {
                what: "pseudo-inverse entries",
                expected: n * 6,
                found: out.len(),
            });
        }
        let inverse = self.normal.inverse_factored();
        for (i, column) in self.jacobian.column_iter().enumerate() {
            let w = self.inverse_weights.as_ref().map_or(1.0, |w| w[i]);
            // row i of W J^T N^-1: w_i (column i of J)^T N^-1 (N symmetric)
            let row = inverse * column * w;
            out[i * 6..i * 6 + 6].copy_from_slice(row.as_slice());
        }
        Ok(())
    }

    /// The tip twist `J dq` (linear then angular, base frame) of the joint
    /// velocities `dq` at the last [`Self::linearize`]. Does not allocate.
    ///
    /// # Errors
    /// [`KinematicsError::Dimension`] / [`KinematicsError::InvalidInput`]
    /// for a bad `dq`.
    pub fn twist(&self, dq: &[f64]) -> Result<Vector6<f64>> {
        check_slice("dq", dq, self.jacobian.ncols())?;
        let mut twist = Vector6::zeros();
        for (column, v) in self.jacobian.column_iter().zip(dq) {
            twist += column * *v;
        }
        Ok(twist)
    }

    /// The velocity product `dJ/dt dq` at the last [`Self::linearize`]'s
    /// `q` for joint velocities `dq`: the tip's acceleration (linear then
    /// angular, base frame) when the joints move at `dq` without
    /// accelerating. The tip acceleration of joint accelerations `ddq` is
    /// `J ddq + dJ/dt dq`. Analytic, `O(n)`: each joint axis turns with the
    /// links before it (`dz_i/dt = w_{i-1} x z_i`), each joint origin moves
    /// with them. Does not allocate.
    ///
    /// ```
    /// use waiter_kinematics::{ResolvedRate, ResolvedRateSettings, READY};
    /// let chain = waiter_kinematics::panda::tray_chain()?;
    /// let mut rate = ResolvedRate::new(&chain, ResolvedRateSettings::default())?;
    /// let dq = [0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.6];
    /// rate.linearize(&chain, &READY)?;
    /// let product = rate.velocity_product(&dq)?;
    /// // against central differences of J dq along dq
    /// let h = 1e-6;
    /// let at = |sign: f64| -> nalgebra::Vector6<f64> {
    ///     let q: Vec<f64> = READY.iter().zip(&dq).map(|(q, v)| q + sign * h * v).collect();
    ///     let mut r = ResolvedRate::new(&chain, ResolvedRateSettings::default()).unwrap();
    ///     r.linearize(&chain, &q).unwrap();
    ///     r.twist(&dq).unwrap()
    /// };
    /// let numeric = (at(1.0) - at(-1.0)) / (2.0 * h);
    /// assert!((product - numeric).norm() < 1e-7);
    /// # Ok::<(), waiter_kinematics::KinematicsError>(())
    /// ```
    ///
    /// # Errors
    /// [`KinematicsError::Dimension`] / [`KinematicsError::InvalidInput`]
    /// for a bad `dq`.
    pub fn velocity_product(&self, dq: &[f64]) -> Result<Vector6<f64>> {
        Ok(self.twist_and_velocity_product(dq)?.1)
    }

    /// [`Self::twist`] and [`Self::velocity_product`] of the same `dq`, the
    /// twist computed once. Does not allocate.
    ///
    /// # Errors
    /// As [`Self::twist`].
    pub fn twist_and_velocity_product(&self, dq: &[f64]) -> Result<(Vector6<f64>, Vector6<f64>)> {
        let twist = self.twist(dq)?;
        let tip_velocity = twist.fixed_rows::<3>(0).into_owned();
        let mut omega = Vector3::zeros(); // of the link before joint i
        let mut origin_velocity = Vector3::zeros(); // of joint i's origin
        let mut previous = Vector3::zeros(); // joint i-1's origin
        let mut linear = Vector3::zeros();
        let mut angular = Vector3::zeros();
        for (i, column) in self.jacobian.column_iter().enumerate() {
            let o = self.origins[i];
            let v = dq[i];
            if self.prismatic[i] {
                // the slide's origin is where the joint has slid to
                let axis: Vector3<f64> = column.fixed_rows::<3>(0).into_owned();
                origin_velocity += omega.cross(&(o - previous)) + axis * v;
                linear += omega.cross(&axis) * v;
            } else {
                let axis: Vector3<f64> = column.fixed_rows::<3>(3).into_owned();
                origin_velocity += omega.cross(&(o - previous));
                let turning = omega.cross(&axis);
                linear += (turning.cross(&(self.tip - o))
                    + axis.cross(&(tip_velocity - origin_velocity)))
                    * v;
                angular += turning * v;
                omega += axis * v;
            }
            previous = o;
        }
        Ok((
            twist,
            Vector6::new(
                linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
            ),
        ))
    }
}

/// Manipulability `sqrt(det(J J^T))` of a 6 x n Jacobian (Yoshikawa).
pub fn manipulability(jacobian: &Matrix6xX<f64>) -> f64 {
    let normal: Matrix6<f64> = jacobian * jacobian.transpose();
    normal.determinant().max(0.0).sqrt()
}
