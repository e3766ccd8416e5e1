//! The scalar types the polynomial machinery is generic over.
//!
//! Every construction in this crate (polynomials, piecewise polynomials, the
//! s-curve layers of eq. 17) is written once, generic over [`Scalar`]. With
//! `f64` it builds the profile; with [`Dual`] it carries, next to every value,
//! its exact partial derivatives with respect to up to `N` chosen inputs
//! (forward-mode automatic differentiation). This is how
//! [`crate::sensitivity`] gets exact Jacobians without finite differences.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar that the polynomial types can be built from.
///
/// Comparisons (segment lookup, extremum selection) are made on the real part
/// [`Scalar::re`], so a dual number follows exactly the same branch as the
/// plain `f64` construction.
pub trait Scalar:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// A constant (all derivatives zero).
    fn from_f64(value: f64) -> Self;
    /// The real part (the value itself for `f64`).
    fn re(self) -> f64;
    /// Zero.
    #[inline]
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    /// One.
    #[inline]
    fn one() -> Self {
        Self::from_f64(1.0)
    }
    /// Multiplication by a plain number.
    #[inline]
    fn scale(self, factor: f64) -> Self {
        self * Self::from_f64(factor)
    }
}

impl Scalar for f64 {
    #[inline]
    fn from_f64(value: f64) -> Self {
        value
    }
    #[inline]
    fn re(self) -> f64 {
        self
    }
    #[inline]
    fn scale(self, factor: f64) -> Self {
        self * factor
    }
}

/// A forward-mode dual number: a value and its gradient with respect to `N`
/// independent inputs.
///
/// ```
/// use waiter_scurve::{Dual, Scalar};
/// let x = Dual::<2>::variable(3.0, 0);
/// let y = Dual::<2>::variable(2.0, 1);
/// let f = x * x * y; // f = x^2 y
/// assert_eq!(f.re(), 18.0);
/// assert_eq!(f.eps, [12.0, 9.0]); // (2xy, x^2)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub re: f64,
    /// The partial derivatives of the value with respect to each input.
    pub eps: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A constant: value `re`, zero gradient.
    #[inline]
    pub fn constant(re: f64) -> Self {
        Self { re, eps: [0.0; N] }
    }

    /// The independent input number `index` with value `re` (gradient = unit
    /// vector `index`). An `index >= N` gives a constant.
    #[inline]
    pub fn variable(re: f64, index: usize) -> Self {
        let mut eps = [0.0; N];
        if let Some(e) = eps.get_mut(index) {
            *e = 1.0;
        }
        Self { re, eps }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, rhs: Self) -> Self {
        self += rhs;
        self
    }
}

impl<const N: usize> AddAssign for Dual<N> {
    #[inline]
    fn add_assign(&mut self, rhs: Self) {
        self.re += rhs.re;
        for (a, b) in self.eps.iter_mut().zip(rhs.eps) {
            *a += b;
        }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, rhs: Self) -> Self {
        self -= rhs;
        self
    }
}

impl<const N: usize> SubAssign for Dual<N> {
    #[inline]
    fn sub_assign(&mut self, rhs: Self) {
        self.re -= rhs.re;
        for (a, b) in self.eps.iter_mut().zip(rhs.eps) {
            *a -= b;
        }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, rhs: Self) -> Self {
        let mut eps = [0.0; N];
        for (i, e) in eps.iter_mut().enumerate() {
            *e = self.eps[i] * rhs.re + self.re * rhs.eps[i];
        }
        Self {
            re: self.re * rhs.re,
            eps,
        }
    }
}

impl<const N: usize> MulAssign for Dual<N> {
    #[inline]
    fn mul_assign(&mut self, rhs: Self) {
        *self = *self * rhs;
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, rhs: Self) -> Self {
        let re = self.re / rhs.re;
        let mut eps = [0.0; N];
        for (i, e) in eps.iter_mut().enumerate() {
            *e = (self.eps[i] - re * rhs.eps[i]) / rhs.re;
        }
        Self { re, eps }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self {
            re: -self.re,
            eps: self.eps.map(|e| -e),
        }
    }
}

impl<const N: usize> Scalar for Dual<N> {
    #[inline]
    fn from_f64(value: f64) -> Self {
        Self::constant(value)
    }
    #[inline]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn scale(self, factor: f64) -> Self {
        Self {
            re: self.re * factor,
            eps: self.eps.map(|e| e * factor),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotient_rule() {
        let x = Dual::<2>::variable(2.0, 0);
        let y = Dual::<2>::variable(5.0, 1);
        let q = (x * x) / y; // d/dx = 2x/y, d/dy = -x^2/y^2
        assert!((q.re - 0.8).abs() < 1e-15);
        assert!((q.eps[0] - 0.8).abs() < 1e-15);
        assert!((q.eps[1] + 4.0 / 25.0).abs() < 1e-15);
        let n = -(q - x) + Dual::constant(1.0);
        assert!((n.eps[0] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn out_of_range_variable_is_constant() {
        let x = Dual::<1>::variable(2.0, 3);
        assert_eq!(x.eps, [0.0]);
    }
}
