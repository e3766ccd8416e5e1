//! The tray's motion as a payload on it sees it.

/// The tray's motion as the payload sees it: every vector in the payload
/// frame `P` (SI units, radians).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrayMotion {
    /// Gravity in `P`: `R^T (0, 0, -g)` for the payload frame's
    /// orientation `R` in the world (m/s^2).
    pub gravity: [f64; 3],
    /// Acceleration of the payload frame's origin (m/s^2).
    pub acceleration: [f64; 3],
    /// Angular velocity of the tray (rad/s).
    pub angular_velocity: [f64; 3],
    /// Angular acceleration of the tray (rad/s^2).
    pub angular_acceleration: [f64; 3],
}

impl TrayMotion {
    /// A level, non-rotating tray accelerating at `acceleration` (payload
    /// frame, m/s^2) under gravity `gravity` (m/s^2, positive).
    pub fn level(acceleration: [f64; 3], gravity: f64) -> Self {
        Self {
            gravity: [0.0, 0.0, -gravity],
            acceleration,
            ..Self::default()
        }
    }

    /// The motion in the payload frame from world-frame quantities:
    /// `rotation` is the payload frame's orientation in the world
    /// (row-major, columns the frame's axes), `gravity` the magnitude
    /// along world `-z`. Allocation-free.
    pub fn from_world(
        rotation: &[[f64; 3]; 3],
        acceleration: [f64; 3],
        angular_velocity: [f64; 3],
        angular_acceleration: [f64; 3],
        gravity: f64,
    ) -> Self {
        let to_payload = |v: [f64; 3]| -> [f64; 3] {
            // R^T v: the frame's axes are R's columns.
            let mut out = [0.0; 3];
            for (i, o) in out.iter_mut().enumerate() {
                *o = rotation[0][i] * v[0] + rotation[1][i] * v[1] + rotation[2][i] * v[2];
            }
            out
        };
        Self {
            gravity: to_payload([0.0, 0.0, -gravity]),
            acceleration: to_payload(acceleration),
            angular_velocity: to_payload(angular_velocity),
            angular_acceleration: to_payload(angular_acceleration),
        }
    }

    pub(crate) fn rotates(&self) -> bool {
        self.angular_velocity
            .iter()
            .chain(&self.angular_acceleration)
            .any(|&x| x != 0.0)
    }
}
