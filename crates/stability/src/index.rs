//! The stability index of eq. 1.

use crate::error::{check, Result, StabilityError};

/// The largest stability index, `tanh(1)`: an object whose whole projection
/// rests on the tray.
pub const MAX_STABILITY_INDEX: f64 = 0.761_594_155_955_764_9;

/// The stability index `k = tanh(A_b / A_p)` of eq. 1, in `[0, tanh 1]`.
///
/// `contact_area` is `A_b`, the area of the object touching the tray, and
/// `projected_area` is `A_p`, the area of its top-down projection (m^2).
///
/// ```
/// use waiter_stability::stability_index;
/// let k = stability_index(0.5, 1.0)?;
/// assert!((k - 0.5f64.tanh()).abs() < 1e-15);
/// assert!(stability_index(2.0, 1.0).is_err());
/// # Ok::<(), waiter_stability::StabilityError>(())
/// ```
///
/// # Errors
/// [`StabilityError::InvalidValue`] for `A_p <= 0`, `A_b < 0` or a
/// non-finite value; [`StabilityError::ContactExceedsProjected`] for
/// `A_b > A_p`.
pub fn stability_index(contact_area: f64, projected_area: f64) -> Result<f64> {
    check(
        "projected_area",
        projected_area,
        projected_area > 0.0,
        "> 0",
    )?;
    check("contact_area", contact_area, contact_area >= 0.0, ">= 0")?;
    if contact_area > projected_area {
        return Err(StabilityError::ContactExceedsProjected {
            contact: contact_area,
            projected: projected_area,
        });
    }
    Ok((contact_area / projected_area).tanh())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_and_errors() {
        assert_eq!(stability_index(0.0, 1.0).ok(), Some(0.0));
        assert_eq!(stability_index(1.0, 1.0).ok(), Some(MAX_STABILITY_INDEX));
        assert!((MAX_STABILITY_INDEX - 1f64.tanh()).abs() < 1e-16);
        assert!(matches!(
            stability_index(0.1, 0.0),
            Err(StabilityError::InvalidValue { ref field, .. }) if field == "projected_area"
        ));
        assert!(matches!(
            stability_index(-0.1, 1.0),
            Err(StabilityError::InvalidValue { ref field, .. }) if field == "contact_area"
        ));
        assert!(stability_index(f64::NAN, 1.0).is_err());
        assert!(matches!(
            stability_index(1.5, 1.0),
            Err(StabilityError::ContactExceedsProjected { .. })
        ));
    }
}
