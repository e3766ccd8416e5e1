//! A serial chain loaded from URDF; forward kinematics and the Jacobian.

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::error::{check_slice, KinematicsError, Result};

/// A rigid transform as a rotation matrix and a translation: the form the
/// chain composes (cheaper than quaternions for long products).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Rotation (orthonormal).
    pub rotation: Matrix3<f64>,
    /// Translation (m).
    pub translation: Vector3<f64>,
}

impl Frame {
    /// The identity.
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// From URDF `xyz` and `rpy` (fixed axes: `R = Rz(yaw) Ry(pitch) Rx(roll)`).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self {
            rotation: *Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).matrix(),
            translation: Vector3::from(xyz),
        }
    }

    /// `self * other`.
    #[inline]
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// As an nalgebra isometry.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.translation),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rotation)),
        )
    }

    /// From an nalgebra isometry.
    pub fn from_isometry(pose: &Isometry3<f64>) -> Self {
        Self {
            rotation: *pose.rotation.to_rotation_matrix().matrix(),
            translation: pose.translation.vector,
        }
    }
}

/// How a joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (URDF `revolute` or `continuous`), rad.
    Revolute,
    /// Translation along the axis (URDF `prismatic`), m.
    Prismatic,
}

/// Limits of one joint, in the joint's units (rad or m, per s, s^2, s^3).
/// Unlimited values are infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit.
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Velocity limit (`|dq| <=`).
    pub velocity: f64,
    /// Acceleration limit, from the side file.
    pub acceleration: f64,
    /// Jerk limit, from the side file.
    pub jerk: f64,
}

/// A moving joint of the chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Fixed transform from the previous moving joint's frame (or the base)
    /// to this joint's frame at zero position, fixed joints in between merged.
    pub origin: Frame,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Limits.
    pub limits: JointLimits,
    pub(crate) z_axis: bool,
    pub(crate) shape: RotationShape,
}

/// Entries of a rotation this close to 0 or +-1 count as exact when
/// recognising a signed permutation (URDF writes `pi/2` as a decimal whose
/// cosine is 6e-17, below the rounding of any product it enters).
const PERMUTATION_TOLERANCE: f64 = 1e-15;

/// The structure of a joint origin's rotation, so that composing with it
/// costs no multiplications when it only permutes axes (the Panda's +-90
/// degree twists).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum RotationShape {
    /// Column `j` of the rotation is `signs[j] * e_{columns[j]}`.
    SignedPermutation {
        columns: [usize; 3],
        signs: [f64; 3],
    },
    /// Anything else.
    General,
}

impl RotationShape {
    pub(crate) fn of(r: &Matrix3<f64>) -> Self {
        let mut columns = [0usize; 3];
        let mut signs = [0.0; 3];
        for j in 0..3 {
            let mut found = None;
            for i in 0..3 {
                let v = r[(i, j)];
                if (v.abs() - 1.0).abs() <= PERMUTATION_TOLERANCE {
                    if found.is_some() {
                        return Self::General;
                    }
                    found = Some((i, v.signum()));
                } else if v.abs() > PERMUTATION_TOLERANCE {
                    return Self::General;
                }
            }
            match found {
                Some((i, sign)) => {
                    columns[j] = i;
                    signs[j] = sign;
                }
                None => return Self::General,
            }
        }
        Self::SignedPermutation { columns, signs }
    }
}

/// A link on the path from base to tip, for [`Chain::link_frames_into`].
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PathLink {
    pub(crate) name: String,
    /// Index of the last moving joint before this link, if any.
    pub(crate) after_joint: Option<usize>,
    /// Fixed transform from that joint's frame (or the base) to this link.
    pub(crate) offset: Frame,
}

/// An immutable serial chain from a base link to a tip link.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    pub(crate) base: String,
    pub(crate) tip: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) tip_offset: Frame,
    pub(crate) links: Vec<PathLink>,
}

impl Chain {
    /// Number of moving joints (the length of `q`).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The base link's name.
    pub fn base(&self) -> &str {
        &self.base
    }

    /// The tip link's name.
    pub fn tip(&self) -> &str {
        &self.tip
    }

    /// Names of the links on the path after the base, in the order
    /// [`Chain::link_frames_into`] writes them (the tip last).
    pub fn link_names(&self) -> impl Iterator<Item = &str> {
        self.links.iter().map(|l| l.name.as_str())
    }

    /// Number of links on the path after the base.
    pub fn link_count(&self) -> usize {
        self.links.len()
    }

    /// An upper bound on the distance from the base origin to the tip (m):
    /// the lengths of every fixed offset on the path (rotations do not
    /// change lengths) plus each prismatic joint's largest travel.
    pub fn reach(&self) -> f64 {
        self.joints
            .iter()
            .map(|j| {
                let travel = match j.kind {
                    JointKind::Prismatic => j.limits.lower.abs().max(j.limits.upper.abs()),
                    _ => 0.0,
                };
                j.origin.translation.norm() + travel
            })
            .sum::<f64>()
            + self.tip_offset.translation.norm()
    }

    /// The fixed transform from the last moving joint's frame to the tip.
    pub fn tip_offset(&self) -> &Frame {
        &self.tip_offset
    }

    /// A copy of the chain whose tip is moved by the fixed `offset` (in the
    /// old tip's frame), e.g. a tool or tray.
    pub fn with_tip_offset(&self, name: &str, offset: &Frame) -> Self {
        let mut chain = self.clone();
        chain.tip_offset = chain.tip_offset.compose(offset);
        chain.links.push(PathLink {
            name: name.to_string(),
            after_joint: chain.joints.len().checked_sub(1),
            offset: chain.tip_offset,
        });
        chain.tip = name.to_string();
        chain
    }

    /// Whether every joint position is within its limits (inclusive).
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof()
            && q.iter()
                .zip(&self.joints)
                .all(|(&v, j)| v >= j.limits.lower && v <= j.limits.upper)
    }

    /// Clamp `q` into the position limits, in place.
    pub fn clamp(&self, q: &mut [f64]) {
        for (v, j) in q.iter_mut().zip(&self.joints) {
            *v = v.clamp(j.limits.lower, j.limits.upper);
        }
    }

    /// The frame after joint `i` moved by `value`, given the frame before it.
    #[inline]
    fn advance(&self, before: &Frame, i: usize, value: f64) -> Frame {
        let joint = &self.joints[i];
        if let (RotationShape::SignedPermutation { columns, signs }, true, JointKind::Revolute) =
            (joint.shape, joint.z_axis, joint.kind)
        {
            // Fast path (every Panda joint): permute the columns, then turn
            // the first two about z; 25 multiplications in all.
            let (s, c) = value.sin_cos();
            let r = &before.rotation;
            let o = &joint.origin.translation;
            let p0 = r.column(columns[0]);
            let p1 = r.column(columns[1]);
            let (k00, k01) = (c * signs[0], s * signs[1]);
            let (k10, k11) = (-s * signs[0], c * signs[1]);
            return Frame {
                rotation: Matrix3::from_columns(&[
                    p0 * k00 + p1 * k01,
                    p0 * k10 + p1 * k11,
                    r.column(columns[2]) * signs[2],
                ]),
                translation: r * o + before.translation,
            };
        }
        let at = match joint.shape {
            RotationShape::SignedPermutation { columns, signs } => {
                let r = &before.rotation;
                Frame {
                    rotation: Matrix3::from_columns(&[
                        r.column(columns[0]) * signs[0],
                        r.column(columns[1]) * signs[1],
                        r.column(columns[2]) * signs[2],
                    ]),
                    translation: r * joint.origin.translation + before.translation,
                }
            }
            RotationShape::General => before.compose(&joint.origin),
        };
        match joint.kind {
            JointKind::Revolute => {
                let (s, c) = value.sin_cos();
                if joint.z_axis {
                    let r = &at.rotation;
                    let c0 = r.column(0).into_owned();
                    let c1 = r.column(1).into_owned();
                    let mut rotation = *r;
                    rotation.set_column(0, &(c0 * c + c1 * s));
                    rotation.set_column(1, &(c1 * c - c0 * s));
                    Frame {
                        rotation,
                        translation: at.translation,
                    }
                } else {
                    let a = joint.axis;
                    let k = a.cross_matrix();
                    let r = Matrix3::identity() + k * s + k * k * (1.0 - c);
                    Frame {
                        rotation: at.rotation * r,
                        translation: at.translation,
                    }
                }
            }
            JointKind::Prismatic => Frame {
                rotation: at.rotation,
                translation: at.translation + at.rotation * (joint.axis * value),
            },
        }
    }

    /// The tip frame at `q` without checks (for the hot loops).
    #[inline]
    pub(crate) fn tip_frame_unchecked(&self, q: &[f64]) -> Frame {
        // Columns of the rotation and the translation as plain arrays: the
        // fast path below keeps them in registers.
        let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut t = [0.0; 3];
        for (i, &value) in q.iter().enumerate() {
            let joint = &self.joints[i];
            if let (
                RotationShape::SignedPermutation { columns, signs },
                true,
                JointKind::Revolute,
            ) = (joint.shape, joint.z_axis, joint.kind)
            {
                let (s, c) = value.sin_cos();
                let o = &joint.origin.translation;
                for k in 0..3 {
                    t[k] += r[0][k] * o[0] + r[1][k] * o[1] + r[2][k] * o[2];
                }
                let p0 = r[columns[0]];
                let p1 = r[columns[1]];
                let p2 = r[columns[2]];
                let (k00, k01) = (c * signs[0], s * signs[1]);
                let (k10, k11) = (-s * signs[0], c * signs[1]);
                for k in 0..3 {
                    r[0][k] = p0[k] * k00 + p1[k] * k01;
                    r[1][k] = p0[k] * k10 + p1[k] * k11;
                    r[2][k] = p2[k] * signs[2];
                }
            } else {
                let before = frame_of(&r, t);
                let after = self.advance(&before, i, value);
                for (j, column) in r.iter_mut().enumerate() {
                    for (k, v) in column.iter_mut().enumerate() {
                        *v = after.rotation[(k, j)];
                    }
                }
                t = after.translation.into();
            }
        }
        let frame = frame_of(&r, t);
        frame.compose(&self.tip_offset)
    }

    /// The tip frame at `q` (base frame).
    ///
    /// # Errors
    /// [`KinematicsError::Dimension`] or [`KinematicsError::InvalidInput`]
    /// for a bad `q`.
    pub fn tip_frame(&self, q: &[f64]) -> Result<Frame> {
        check_slice("q", q, self.dof())?;
        Ok(self.tip_frame_unchecked(q))
    }

    /// The tip pose at `q` (base frame). Does not allocate.
    ///
    /// ```
    /// use waiter_kinematics::{panda, READY};
    /// let arm = panda::flange_chain()?;
    /// let flange = arm.tip_pose(&READY)?;
    /// assert!((flange.translation.vector - nalgebra::Vector3::new(0.307, 0.0, 0.590)).norm() < 1e-3);
    /// # Ok::<(), waiter_kinematics::KinematicsError>(())
    /// ```
    ///
    /// # Errors
    /// As [`Chain::tip_frame`].
    pub fn tip_pose(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        Ok(self.tip_frame(q)?.to_isometry())
    }

    /// Every link frame on the path at `q`, into `frames` (length
    /// [`Chain::link_count`], order of [`Chain::link_names`]). Does not
    /// allocate.
    ///
    /// # Errors
    /// As [`Chain::tip_frame`], and [`KinematicsError::Dimension`] for a
    /// wrong buffer length.
    pub fn link_frames_into(&self, q: &[f64], frames: &mut [Isometry3<f64>]) -> Result<()> {
        check_slice("q", q, self.dof())?;
        if frames.len() != self.links.len() {
            return Err(KinematicsError::Dimension {
                what: "frames",
                expected: self.links.len(),
                found: frames.len(),
            });
        }
        let mut frame = Frame::identity();
        let mut done = 0usize;
        for (link, out) in self.links.iter().zip(frames.iter_mut()) {
            if let Some(j) = link.after_joint {
                while done <= j {
                    frame = self.advance(&frame, done, q[done]);
                    done += 1;
                }
            }
            *out = frame.compose(&link.offset).to_isometry();
        }
        Ok(())
    }

    /// The geometric Jacobian at `q` into `jacobian` (6 x dof; rows: linear
    /// velocity of the tip then angular velocity, both in the base frame),
    /// and the tip frame. Does not allocate.
    ///
    /// # Errors
    /// As [`Chain::tip_frame`], and [`KinematicsError::Dimension`] for a
    /// buffer with the wrong number of columns.
    pub fn jacobian_into(&self, q: &[f64], jacobian: &mut Matrix6xX<f64>) -> Result<Frame> {
        check_slice("q", q, self.dof())?;
        if jacobian.ncols() != self.dof() {
            return Err(KinematicsError::Dimension {
                what: "jacobian columns",
                expected: self.dof(),
                found: jacobian.ncols(),
            });
        }
        Ok(self.jacobian_unchecked(q, jacobian, None))
    }

    /// The Jacobian into `jacobian` and, when given, each joint's origin
    /// (base frame) into `origins`.
    #[inline]
    pub(crate) fn jacobian_unchecked(
        &self,
        q: &[f64],
        jacobian: &mut Matrix6xX<f64>,
        mut origins: Option<&mut [Vector3<f64>]>,
    ) -> Frame {
        let mut frame = Frame::identity();
        // First pass: axes (angular rows) and joint origins (linear rows).
        for (i, &value) in q.iter().enumerate() {
            frame = self.advance(&frame, i, value);
            let axis = frame.rotation * self.joints[i].axis;
            let mut column = jacobian.column_mut(i);
            column.fixed_rows_mut::<3>(0).copy_from(&frame.translation);
            column.fixed_rows_mut::<3>(3).copy_from(&axis);
        }
        let tip = frame.compose(&self.tip_offset);
        for (i, joint) in self.joints.iter().enumerate() {
            let mut column = jacobian.column_mut(i);
            let origin: Vector3<f64> = column.fixed_rows::<3>(0).into_owned();
            if let Some(o) = origins.as_deref_mut() {
                o[i] = origin;
            }
            let axis: Vector3<f64> = column.fixed_rows::<3>(3).into_owned();
            match joint.kind {
                JointKind::Revolute => {
                    column
                        .fixed_rows_mut::<3>(0)
                        .copy_from(&axis.cross(&(tip.translation - origin)));
                }
                JointKind::Prismatic => {
                    column.fixed_rows_mut::<3>(0).copy_from(&axis);
                    column.fixed_rows_mut::<3>(3).fill(0.0);
                }
            }
        }
        tip
    }
}

/// The orientation error `log(target * current^T)` as a rotation vector in
/// the base frame (rad): the angular velocity that turns `current` into
/// `target` in one unit of time.
pub fn orientation_error(target: &Matrix3<f64>, current: &Matrix3<f64>) -> Vector3<f64> {
    rotation_log(&(target * current.transpose()))
}

/// The rotation vector `theta * axis` of a rotation matrix, accurate to
/// rounding for every angle: `theta = atan2(|v| / 2, (tr R - 1) / 2)` with
/// `v` the skew part (not `acos`, which loses half the digits near 0), and
/// the symmetric part for the axis near `pi`.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let sin = 0.5 * v.norm();
    let cos = 0.5 * (r.trace() - 1.0);
    let theta = sin.atan2(cos);
    if cos > -0.9 {
        // theta / sin(theta) -> 1 + theta^2 / 6 as theta -> 0.
        let factor = if sin > 1e-8 {
            theta / sin
        } else {
            1.0 + theta * theta / 6.0
        };
        return v * (0.5 * factor);
    }
    // Near pi: (R + R^T) / 2 = cos I + (1 - cos) a a^T.
    let symmetric = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos;
    let k = (0..3)
        .max_by(|&i, &j| symmetric[(i, i)].total_cmp(&symmetric[(j, j)]))
        .unwrap_or(0);
    let mut axis: Vector3<f64> =
        symmetric.column(k).into_owned() / symmetric[(k, k)].max(0.0).sqrt();
    axis /= axis.norm();
    if axis.dot(&v) < 0.0 {
        axis = -axis;
    }
    axis * theta
}

/// The frame whose rotation has columns `r` and whose translation is `t`.
#[inline]
fn frame_of(r: &[[f64; 3]; 3], t: [f64; 3]) -> Frame {
    Frame {
        rotation: Matrix3::from_columns(&[
            Vector3::from(r[0]),
            Vector3::from(r[1]),
            Vector3::from(r[2]),
        ]),
        translation: Vector3::from(t),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_log_is_accurate_at_every_angle() {
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        for theta in [
            0.0,
            1e-12,
            1e-9,
            1e-6,
            0.1,
            1.0,
            2.5,
            3.0,
            std::f64::consts::PI - 1.6e-3,
            std::f64::consts::PI - 1e-9,
        ] {
            let r =
                *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), theta).matrix();
            let w = rotation_log(&r);
            assert!(
                (w - axis * theta).norm() <= 1e-15 + 1e-14 * theta,
                "{theta}: {w}"
            );
        }
    }
}

#[cfg(test)]
mod shape_tests {
    use super::*;

    #[test]
    fn panda_origins_are_signed_permutations() {
        let chain = crate::panda::tray_chain().unwrap();
        for joint in chain.joints() {
            assert!(
                matches!(joint.shape, RotationShape::SignedPermutation { .. }),
                "{}",
                joint.name
            );
            assert!(joint.z_axis);
        }
        let general = *Rotation3::from_euler_angles(0.1, 0.2, 0.3).matrix();
        assert_eq!(RotationShape::of(&general), RotationShape::General);
    }
}
