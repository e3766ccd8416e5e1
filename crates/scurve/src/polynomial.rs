//! Dense univariate polynomials with ascending coefficients.

use std::ops::{Add, Sub};

use crate::scalar::Scalar;

/// Iterations allowed to the bracketing root refinement; it stops earlier
/// as soon as the bracket stops shrinking in floating point.
const ROOT_MAX_ITERATIONS: usize = 200;

/// A dense polynomial `c[0] + c[1] x + c[2] x^2 + ...` (ascending coefficients).
///
/// Generic over the [`Scalar`]: `Polynomial<f64>` for values,
/// `Polynomial<Dual<N>>` to carry exact derivatives with respect to the inputs
/// the coefficients were built from.
///
/// ```
/// use waiter_scurve::Polynomial;
/// let p = Polynomial::new(vec![1.0, -3.0, 2.0]); // 1 - 3x + 2x^2 = (1 - x)(1 - 2x)
/// assert_eq!(p.eval(2.0), 3.0);
/// assert_eq!(p.derivative().coeffs(), &[-3.0, 4.0]);
/// assert!((p.integral(0.0, 1.0) - (1.0 - 1.5 + 2.0 / 3.0)).abs() < 1e-15);
/// let roots = p.real_roots_in(0.0, 2.0);
/// assert_eq!(roots.len(), 2);
/// assert!((roots[0] - 0.5).abs() < 1e-15 && (roots[1] - 1.0).abs() < 1e-15);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Polynomial<T: Scalar = f64> {
    coeffs: Vec<T>,
}

impl<T: Scalar> Polynomial<T> {
    /// A polynomial from ascending coefficients. An empty vector is the zero
    /// polynomial.
    pub fn new(coeffs: Vec<T>) -> Self {
        if coeffs.is_empty() {
            return Self::zero();
        }
        Self { coeffs }
    }

    /// The constant polynomial `c`.
    pub fn constant(c: T) -> Self {
        Self { coeffs: vec![c] }
    }

    /// The zero polynomial.
    pub fn zero() -> Self {
        Self::constant(T::zero())
    }

    /// The ascending coefficients (never empty).
    pub fn coeffs(&self) -> &[T] {
        &self.coeffs
    }

    /// The degree as stored: the number of coefficients minus one (trailing
    /// zero coefficients are not removed).
    pub fn degree(&self) -> usize {
        self.coeffs.len() - 1
    }

    /// The value at `x` (Horner's scheme).
    #[inline]
    pub fn eval(&self, x: T) -> T {
        let mut acc = T::zero();
        for &c in self.coeffs.iter().rev() {
            acc = acc * x + c;
        }
        acc
    }

    /// The derivative.
    pub fn derivative(&self) -> Self {
        if self.coeffs.len() <= 1 {
            return Self::zero();
        }
        Self {
            coeffs: self
                .coeffs
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, &c)| c.scale(i as f64))
                .collect(),
        }
    }

    /// The antiderivative whose value at `x = 0` is `constant`.
    pub fn antiderivative(&self, constant: T) -> Self {
        let mut coeffs = Vec::with_capacity(self.coeffs.len() + 1);
        coeffs.push(constant);
        coeffs.extend(
            self.coeffs
                .iter()
                .enumerate()
                .map(|(i, &c)| c.scale(1.0 / (i as f64 + 1.0))),
        );
        Self { coeffs }
    }

    /// The definite integral over `[a, b]`.
    pub fn integral(&self, a: T, b: T) -> T {
        let anti = self.antiderivative(T::zero());
        anti.eval(b) - anti.eval(a)
    }

    /// The polynomial multiplied by `factor`.
    pub fn scaled(&self, factor: T) -> Self {
        Self {
            coeffs: self.coeffs.iter().map(|&c| c * factor).collect(),
        }
    }

    /// The real parts of the coefficients as an `f64` polynomial.
    pub fn to_real(&self) -> Polynomial<f64> {
        Polynomial {
            coeffs: self.coeffs.iter().map(|c| c.re()).collect(),
        }
    }

    fn zip_with(&self, other: &Self, f: impl Fn(T, T) -> T) -> Self {
        let len = self.coeffs.len().max(other.coeffs.len());
        let at = |p: &Self, i: usize| p.coeffs.get(i).copied().unwrap_or_else(T::zero);
        Self {
            coeffs: (0..len).map(|i| f(at(self, i), at(other, i))).collect(),
        }
    }
}

impl<T: Scalar> Add for &Polynomial<T> {
    type Output = Polynomial<T>;
    fn add(self, rhs: Self) -> Polynomial<T> {
        self.zip_with(rhs, |a, b| a + b)
    }
}

impl<T: Scalar> Sub for &Polynomial<T> {
    type Output = Polynomial<T>;
    fn sub(self, rhs: Self) -> Polynomial<T> {
        self.zip_with(rhs, |a, b| a - b)
    }
}

impl Polynomial<f64> {
    /// The real roots in the closed interval `[a, b]`, ascending.
    ///
    /// Roots are isolated between the critical points (the roots of the
    /// derivative, found recursively) and refined by a bracketing method to
    /// full floating-point precision. Roots of even multiplicity are found
    /// only where the value is exactly zero. The zero polynomial, or an empty
    /// or non-finite interval, has no roots reported.
    pub fn real_roots_in(&self, a: f64, b: f64) -> Vec<f64> {
        if !(a.is_finite() && b.is_finite()) || a > b {
            return Vec::new();
        }
        let trimmed = self.trimmed();
        match trimmed.coeffs.len() {
            0 | 1 => Vec::new(),
            2 => {
                let r = -trimmed.coeffs[0] / trimmed.coeffs[1];
                if (a..=b).contains(&r) {
                    vec![r]
                } else {
                    Vec::new()
                }
            }
            _ => {
                let mut points = vec![a];
                points.extend(trimmed.derivative().real_roots_in(a, b));
                points.push(b);
                let mut roots: Vec<f64> = Vec::new();
                let push = |r: f64, roots: &mut Vec<f64>| {
                    if roots.last().is_none_or(|&last| r > last) {
                        roots.push(r);
                    }
                };
                for w in points.windows(2) {
                    let (lo, hi) = (w[0], w[1]);
                    let (flo, fhi) = (trimmed.eval(lo), trimmed.eval(hi));
                    if flo == 0.0 {
                        push(lo, &mut roots);
                    }
                    if flo * fhi < 0.0 {
                        push(trimmed.refine_root(lo, hi, flo), &mut roots);
                    }
                }
                if trimmed.eval(b) == 0.0 {
                    push(b, &mut roots);
                }
                roots
            }
        }
    }

    /// The polynomial without trailing zero coefficients (may be empty).
    fn trimmed(&self) -> Self {
        let mut coeffs = self.coeffs.clone();
        while coeffs.last() == Some(&0.0) {
            coeffs.pop();
        }
        Self { coeffs }
    }

    /// A root in `(lo, hi)` where the value changes sign (`flo = p(lo)`).
    fn refine_root(&self, lo: f64, hi: f64, flo: f64) -> f64 {
        bracketed_root(|x| self.eval(x), lo, hi, flo, self.eval(hi))
    }
}

/// A root of `f` in `[lo, hi]`, given `flo = f(lo)` and `fhi = f(hi)` of
/// opposite signs, by Illinois-modified regula falsi with bisection as a
/// safeguard, refined until the bracket cannot shrink in floating point.
///
/// ```
/// let r = waiter_scurve::bracketed_root(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0);
/// assert!((r - 2f64.sqrt()).abs() <= 4.0 * f64::EPSILON);
/// ```
pub fn bracketed_root(
    mut f: impl FnMut(f64) -> f64,
    mut lo: f64,
    mut hi: f64,
    mut flo: f64,
    mut fhi: f64,
) -> f64 {
    let mut side = 0i8;
    for _ in 0..ROOT_MAX_ITERATIONS {
        let mut x = (lo * fhi - hi * flo) / (fhi - flo);
        if !(x > lo && x < hi) {
            x = 0.5 * (lo + hi);
        }
        if x <= lo || x >= hi {
            break;
        }
        let fx = f(x);
        if fx == 0.0 {
            return x;
        }
        if (fx < 0.0) == (flo < 0.0) {
            lo = x;
            flo = fx;
            if side == -1 {
                fhi *= 0.5;
            }
            side = -1;
        } else {
            hi = x;
            fhi = fx;
            if side == 1 {
                flo *= 0.5;
            }
            side = 1;
        }
    }
    if flo.abs() <= fhi.abs() {
        lo
    } else {
        hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn antiderivative_then_derivative_is_identity() {
        let p = Polynomial::new(vec![2.0, -1.0, 0.5, 3.0]);
        let q = p.antiderivative(7.0);
        assert_eq!(q.eval(0.0), 7.0);
        assert_eq!(q.derivative(), p);
    }

    #[test]
    fn add_sub_scale() {
        let p = Polynomial::new(vec![1.0, 2.0]);
        let q = Polynomial::new(vec![0.0, 0.0, 3.0]);
        assert_eq!((&p + &q).coeffs(), &[1.0, 2.0, 3.0]);
        assert_eq!((&p - &q).coeffs(), &[1.0, 2.0, -3.0]);
        assert_eq!(q.scaled(2.0).coeffs(), &[0.0, 0.0, 6.0]);
    }

    #[test]
    fn roots_of_a_quintic_with_known_roots() {
        // (x + 1)(x - 0.25)(x - 0.5)(x - 2)(x - 3)
        let mut p = Polynomial::constant(1.0);
        for r in [-1.0, 0.25, 0.5, 2.0, 3.0] {
            let mut c = vec![0.0; p.coeffs.len() + 1];
            for (i, &a) in p.coeffs().iter().enumerate() {
                c[i] -= r * a;
                c[i + 1] += a;
            }
            p = Polynomial::new(c);
        }
        let roots = p.real_roots_in(-0.5, 2.5);
        assert_eq!(roots.len(), 3);
        for (got, want) in roots.iter().zip([0.25, 0.5, 2.0]) {
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
        assert!(p.real_roots_in(3.5, 10.0).is_empty());
        assert_eq!(p.real_roots_in(3.0, 3.0), vec![3.0]);
    }

    #[test]
    fn degenerate_inputs_have_no_roots() {
        assert!(Polynomial::<f64>::zero().real_roots_in(0.0, 1.0).is_empty());
        let p = Polynomial::new(vec![-1.0, 1.0]);
        assert!(p.real_roots_in(f64::NAN, 1.0).is_empty());
        assert!(p.real_roots_in(2.0, 1.0).is_empty());
    }
}
