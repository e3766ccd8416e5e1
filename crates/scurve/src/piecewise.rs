//! Piecewise polynomials in local time (paper eqs. 17-18).

use crate::error::ScurveError;
use crate::polynomial::Polynomial;
use crate::scalar::Scalar;

/// A piecewise polynomial: sorted knots `t_0 <= t_1 <= ... <= t_m` and one
/// polynomial per segment, written in local time `tau = t - t_k`.
///
/// Zero-length segments are allowed (an s-curve whose peak is not held has
/// them). Lookups clamp `t` into `[t_0, t_m]`, so the first and the last
/// polynomial extend the curve outside its domain.
///
/// ```
/// use waiter_scurve::{PiecewisePolynomial, Polynomial};
/// // acceleration 1 on [0, 1), then 0 on [1, 3): velocity by eq. 17
/// let a = PiecewisePolynomial::new(
///     vec![0.0, 1.0, 3.0],
///     vec![Polynomial::constant(1.0), Polynomial::constant(0.0)],
/// )?;
/// let v = a.antiderivative(0.0);
/// assert_eq!(v.eval(0.5), 0.5);
/// assert_eq!(v.eval(2.0), 1.0);
/// assert_eq!(v.integral(0.0, 3.0)?, 0.5 + 2.0); // eq. 18
/// # Ok::<(), waiter_scurve::ScurveError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewisePolynomial<T: Scalar = f64> {
    knots: Vec<T>,
    /// Segment lengths as given (not recovered from the knots: late short
    /// segments would lose their low digits to the knots' magnitude).
    lengths: Vec<T>,
    pieces: Vec<Polynomial<T>>,
}

fn differences<T: Scalar>(knots: &[T]) -> Vec<T> {
    knots.windows(2).map(|w| w[1] - w[0]).collect()
}

/// Where a layer takes an extreme value and what the value is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extremum<T: Scalar = f64> {
    /// The time of the extreme value (seconds, real part).
    pub time: f64,
    /// The extreme value.
    pub value: T,
}

impl<T: Scalar> PiecewisePolynomial<T> {
    /// A piecewise polynomial from `pieces.len() + 1` non-decreasing finite knots.
    pub fn new(knots: Vec<T>, pieces: Vec<Polynomial<T>>) -> Result<Self, ScurveError> {
        if pieces.is_empty() || knots.len() != pieces.len() + 1 {
            return Err(ScurveError::KnotCount {
                knots: knots.len(),
                pieces: pieces.len(),
            });
        }
        let mut previous = f64::NEG_INFINITY;
        for (index, k) in knots.iter().enumerate() {
            let value = k.re();
            if !value.is_finite() || value < previous {
                return Err(ScurveError::InvalidKnot { index, value });
            }
            previous = value;
        }
        let lengths = differences(&knots);
        Ok(Self {
            knots,
            lengths,
            pieces,
        })
    }

    /// Built by trusted code that already guarantees the knot invariants.
    /// Segment `k` lasts `lengths[k]` exactly; the knots are their running
    /// sums.
    pub(crate) fn from_lengths(lengths: Vec<T>, pieces: Vec<Polynomial<T>>) -> Self {
        debug_assert_eq!(lengths.len(), pieces.len());
        let mut knots = Vec::with_capacity(lengths.len() + 1);
        let mut t = T::zero();
        knots.push(t);
        for &d in &lengths {
            t += d;
            knots.push(t);
        }
        Self {
            knots,
            lengths,
            pieces,
        }
    }

    /// The knots `t_0..=t_m`.
    pub fn knots(&self) -> &[T] {
        &self.knots
    }

    /// The segment polynomials, each in local time.
    pub fn pieces(&self) -> &[Polynomial<T>] {
        &self.pieces
    }

    /// The number of segments `m`.
    pub fn segment_count(&self) -> usize {
        self.pieces.len()
    }

    /// The start `t_0` of the domain.
    pub fn start(&self) -> T {
        self.knots[0]
    }

    /// The end `t_m` of the domain.
    pub fn end(&self) -> T {
        self.knots[self.pieces.len()]
    }

    /// The segment that contains `t`, in `O(log m)`: the last segment whose
    /// start is `<= t`, clamped to the first and the last segment. At a knot
    /// shared by several zero-length segments the non-degenerate segment to
    /// the right is chosen.
    #[inline]
    pub fn segment_index(&self, t: f64) -> usize {
        let interior = &self.knots[1..self.pieces.len()];
        interior.partition_point(|k| k.re() <= t)
    }

    /// The length of segment `k` (`t_{k+1} - t_k`, kept exactly as given
    /// when built from durations).
    pub fn segment_length(&self, k: usize) -> T {
        self.lengths[k]
    }

    /// The value at `t`.
    #[inline]
    pub fn eval(&self, t: T) -> T {
        let k = self.segment_index(t.re());
        self.pieces[k].eval(t - self.knots[k])
    }

    /// The value at the end of segment `k`.
    pub fn end_value(&self, k: usize) -> T {
        self.pieces[k].eval(self.segment_length(k))
    }

    /// The value at the end of the domain.
    pub fn final_value(&self) -> T {
        self.end_value(self.pieces.len() - 1)
    }

    /// The derivative, segment by segment.
    pub fn derivative(&self) -> Self {
        Self {
            knots: self.knots.clone(),
            lengths: self.lengths.clone(),
            pieces: self.pieces.iter().map(Polynomial::derivative).collect(),
        }
    }

    /// The antiderivative starting at `start` whose every segment begins at
    /// the previous segment's end value (eq. 17), so it is continuous at
    /// every knot.
    pub fn antiderivative(&self, start: T) -> Self {
        self.antiderivative_resetting(start, None)
    }

    /// [`Self::antiderivative`], but segment `reset` (if any) starts from 0
    /// instead of the previous segment's end value: for a construction that
    /// knows the integral is exactly 0 there and must not carry rounding.
    pub(crate) fn antiderivative_resetting(&self, start: T, reset: Option<usize>) -> Self {
        let mut pieces = Vec::with_capacity(self.pieces.len());
        let mut constant = start;
        for (k, p) in self.pieces.iter().enumerate() {
            if Some(k) == reset {
                constant = T::zero();
            }
            let q = p.antiderivative(constant);
            constant = q.eval(self.segment_length(k));
            pieces.push(q);
        }
        Self {
            knots: self.knots.clone(),
            lengths: self.lengths.clone(),
            pieces,
        }
    }

    /// The integral over `[a, b]` as the sum of the segment integrals (eq. 18).
    /// Parts of `[a, b]` outside the domain contribute nothing.
    pub fn integral(&self, a: f64, b: f64) -> Result<T, ScurveError> {
        if !(a.is_finite() && b.is_finite()) || a > b {
            return Err(ScurveError::InvalidInterval { start: a, end: b });
        }
        let mut total = T::zero();
        for (k, p) in self.pieces.iter().enumerate() {
            let (lo, hi) = (self.knots[k].re(), self.knots[k + 1].re());
            let (from, to) = (a.max(lo), b.min(hi));
            if from < to {
                let t0 = self.knots[k];
                total += p.integral(T::from_f64(from) - t0, T::from_f64(to) - t0);
            }
        }
        Ok(total)
    }

    /// The integral over whole segments `first..last` (exclusive), exact in
    /// the scalar type (the bounds are the knots themselves).
    pub fn integral_over_segments(&self, first: usize, last: usize) -> T {
        let mut total = T::zero();
        for k in first..last.min(self.pieces.len()) {
            total += self.pieces[k].integral(T::zero(), self.segment_length(k));
        }
        total
    }

    /// The smallest and largest value over the real interval `[a, b]`
    /// (clamped to the domain).
    pub fn extrema(&self, a: f64, b: f64) -> Result<(Extremum<T>, Extremum<T>), ScurveError> {
        if !(a.is_finite() && b.is_finite()) || a > b {
            return Err(ScurveError::InvalidInterval { start: a, end: b });
        }
        let a = a.clamp(self.start().re(), self.end().re());
        let b = b.clamp(self.start().re(), self.end().re());
        let (first, last) = (self.segment_index(a), self.segment_index(b));
        let mut best: Option<(Extremum<T>, Extremum<T>)> = None;
        for k in first..=last {
            let t0 = self.knots[k];
            let lo = if k == first {
                T::from_f64(a) - t0
            } else {
                T::zero()
            };
            let hi = if k == last {
                T::from_f64(b) - t0
            } else {
                self.segment_length(k)
            };
            self.segment_candidates(k, lo, hi, &mut best);
        }
        // `first..=last` is never empty, so `best` is set.
        best.ok_or(ScurveError::InvalidInterval { start: a, end: b })
    }

    /// The smallest and largest value over whole segments `first..last`
    /// (exclusive), exact in the scalar type; `None` for an empty range.
    ///
    /// With dual numbers the returned values carry the exact derivative of
    /// the extreme value: at an interior extremum the layer's slope is zero,
    /// so the location's own sensitivity drops out (envelope theorem); at a
    /// knot the knot's sensitivity is carried.
    pub fn extrema_in_segments(
        &self,
        first: usize,
        last: usize,
    ) -> Option<(Extremum<T>, Extremum<T>)> {
        let mut best = None;
        for k in first..last.min(self.pieces.len()) {
            self.segment_candidates(k, T::zero(), self.segment_length(k), &mut best);
        }
        best
    }

    fn segment_candidates(
        &self,
        k: usize,
        lo: T,
        hi: T,
        best: &mut Option<(Extremum<T>, Extremum<T>)>,
    ) {
        let p = &self.pieces[k];
        let t0 = self.knots[k].re();
        let mut consider = |tau: T| {
            let candidate = Extremum {
                time: t0 + tau.re(),
                value: p.eval(tau),
            };
            match best {
                None => *best = Some((candidate, candidate)),
                Some((min, max)) => {
                    if candidate.value.re() < min.value.re() {
                        *min = candidate;
                    }
                    if candidate.value.re() > max.value.re() {
                        *max = candidate;
                    }
                }
            }
        };
        consider(lo);
        consider(hi);
        if hi.re() > lo.re() {
            for root in p.to_real().derivative().real_roots_in(lo.re(), hi.re()) {
                if root > lo.re() && root < hi.re() {
                    consider(T::from_f64(root));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine_like() -> PiecewisePolynomial {
        // 1 - (tau - 1)^2 = 2 tau - tau^2 on [0, 2), then -tau on [2, 3)
        PiecewisePolynomial::new(
            vec![0.0, 2.0, 3.0],
            vec![
                Polynomial::new(vec![0.0, 2.0, -1.0]),
                Polynomial::new(vec![0.0, -1.0]),
            ],
        )
        .unwrap()
    }

    #[test]
    fn lookup_clamps_and_picks_right_segment() {
        let p = sine_like();
        assert_eq!(p.segment_index(-1.0), 0);
        assert_eq!(p.segment_index(1.999), 0);
        assert_eq!(p.segment_index(2.0), 1);
        assert_eq!(p.segment_index(9.0), 1);
        assert_eq!(p.eval(2.5), -0.5);
    }

    #[test]
    fn extrema_find_interior_maximum_and_end_minimum() {
        let p = sine_like();
        let (min, max) = p.extrema(0.0, 3.0).unwrap();
        assert!((max.time - 1.0).abs() < 1e-15 && (max.value - 1.0).abs() < 1e-15);
        assert_eq!((min.time, min.value), (3.0, -1.0));
        let (min, max) = p.extrema(0.5, 1.5).unwrap();
        assert_eq!(max.value, 1.0);
        assert_eq!(min.value, 0.75);
        assert!(p.extrema(2.0, 1.0).is_err());
    }

    #[test]
    fn integral_matches_closed_form() {
        let p = sine_like();
        // int_0^2 (2t - t^2) = 4 - 8/3; int_2^3 -(t - 2) = -0.5
        let want = 4.0 - 8.0 / 3.0 - 0.5;
        assert!((p.integral(0.0, 3.0).unwrap() - want).abs() < 1e-15);
        assert!((p.integral_over_segments(0, 2) - want).abs() < 1e-15);
        assert!((p.integral(-5.0, 1.0).unwrap() - (1.0 - 1.0 / 3.0)).abs() < 1e-15);
        assert!(p.integral(f64::NAN, 1.0).is_err());
    }

    #[test]
    fn antiderivative_is_continuous() {
        let v = sine_like().antiderivative(1.0);
        let left = v.pieces()[0].eval(2.0);
        let right = v.pieces()[1].eval(0.0);
        assert_eq!(left, right);
        assert_eq!(v.eval(0.0), 1.0);
    }

    #[test]
    fn malformed_knots_are_rejected() {
        let one = || vec![Polynomial::constant(1.0)];
        assert!(matches!(
            PiecewisePolynomial::new(vec![1.0, 0.0], one()),
            Err(ScurveError::InvalidKnot { index: 1, .. })
        ));
        assert!(matches!(
            PiecewisePolynomial::new(vec![0.0, f64::INFINITY], one()),
            Err(ScurveError::InvalidKnot { index: 1, .. })
        ));
        assert!(matches!(
            PiecewisePolynomial::new(vec![0.0], one()),
            Err(ScurveError::KnotCount { .. })
        ));
    }
}
