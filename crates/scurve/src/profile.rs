//! The n-th order asymmetric s-curve (paper eqs. 7-10 and 15-18).

use crate::error::ScurveError;
use crate::piecewise::PiecewisePolynomial;
use crate::polynomial::Polynomial;
use crate::scalar::Scalar;

/// The highest supported profile order (7 = 127 segments).
pub const MAX_ORDER: usize = 7;

/// Layers stored per state: position (layer 0) up to layer [`MAX_ORDER`].
pub const MAX_LAYERS: usize = MAX_ORDER + 1;

/// The number of segments of an order-`n` profile, `2^n - 1`.
///
/// ```
/// assert_eq!(waiter_scurve::segment_count(3), 7);
/// ```
pub const fn segment_count(order: usize) -> usize {
    (1usize << order) - 1
}

/// The number of free durations in each section of an order-`n` profile
/// (`n - 1`: one per level of the mirrored rise and fall).
pub const fn section_free_count(order: usize) -> usize {
    order - 1
}

/// The sign pattern of the top layer: `P(1) = [+]`, `P(n) = P(n-1), 0, -P(n-1)`.
/// For `n = 3` this is `+, 0, -, 0, -, 0, +` (eq. 7).
pub fn top_pattern(order: usize) -> Vec<i8> {
    let mut pattern = vec![1i8];
    for _ in 1..order {
        let mut next = pattern.clone();
        next.push(0);
        next.extend(pattern.iter().map(|s| -s));
        pattern = next;
    }
    pattern
}

/// The three sections of a profile.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Section {
    /// From rest to the cruise velocity (the payload leans back).
    SpeedUp,
    /// The constant-velocity segment in the middle (`T_{mid-1,mid}`).
    Cruise,
    /// From the cruise velocity back to rest (the payload leans forward).
    Braking,
}

impl Section {
    /// The segment range of this section in an order-`order` profile.
    pub fn segments(self, order: usize) -> std::ops::Range<usize> {
        let mid = 1usize << (order - 1);
        match self {
            Section::SpeedUp => 0..mid - 1,
            Section::Cruise => mid - 1..mid,
            Section::Braking => mid..segment_count(order),
        }
    }
}

/// The recursion of one mirrored section (paper eqs. 15-18 for holds that
/// all start at rest): with `P_0 = top` and `D_0 = 0`, level `j` (`0..`)
/// with hold `h_j` peaks at `P_{j+1} = P_j (D_j + h_j)` and lasts
/// `D_{j+1} = 2 D_j + h_j`. Level `j` is the rise of layer `n - 1 - j`, so
/// the last level of a full section gives the cruise velocity. Calls
/// `peak(j, P_{j+1})` for each level and returns the section's duration.
///
/// Generic over the arithmetic, so the same recursion gives plain peaks
/// (`f64`) and their exact derivatives ([`crate::SecondOrder`]).
///
/// ```
/// use waiter_scurve::section_recursion;
/// // n = 3, J = 9, T01 = 0.05, T12 = 0.5: A1 = J T01, v = A1 (T01 + T12)
/// let mut peaks = [0.0f64; 2];
/// let duration: f64 = section_recursion(9.0, &[0.05, 0.5], |level, p| peaks[level] = p);
/// assert!((peaks[0] - 0.45).abs() < 1e-15 && (peaks[1] - 0.45 * 0.55).abs() < 1e-15);
/// assert!((duration - 0.6).abs() < 1e-15); // 2 T01 + T12
/// ```
pub fn section_recursion<T>(top: T, holds: &[T], mut peak: impl FnMut(usize, T)) -> T
where
    T: Copy + Default + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    // `T::default()` is zero for f64 and for the dual numbers
    let (mut level_peak, mut duration) = (top, T::default());
    for (level, &hold) in holds.iter().enumerate() {
        // D_j + h_j, and D_{j+1} = D_j + (D_j + h_j): three operations
        let rise = duration + hold;
        level_peak = level_peak * rise;
        duration = duration + rise;
        peak(level, level_peak);
    }
    duration
}

/// The paper's free durations of a mirrored profile, in seconds.
///
/// Each section mirrors its rise and fall at every level (for `n = 3`:
/// `T01 = T23` and `T45 = T67`), so an order-`n` section is fixed by `n - 1`
/// hold durations. `speed_up[s]` is `T_{2^s - 1, 2^s}` (for `n = 3`:
/// `[T01, T12]`), `braking[s]` is `T_{mid - 1 + 2^s, mid + 2^s}`
/// (`[T45, T56]`), and `cruise` is `T_{mid-1, mid}` (`T34`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FreeDurations {
    /// The hold durations of the speed-up section, innermost level first.
    pub speed_up: Vec<f64>,
    /// The cruise duration.
    pub cruise: f64,
    /// The hold durations of the braking section, innermost level first.
    pub braking: Vec<f64>,
}

impl FreeDurations {
    /// All `2^n - 1` segment durations in time order.
    pub fn expand(&self) -> Vec<f64> {
        expand_free(&self.speed_up, self.cruise, &self.braking)
    }

    /// Checks the counts against `order` and every value for being finite and
    /// non-negative. Indices in errors count speed-up, cruise, braking in turn.
    pub fn validate(&self, order: usize) -> Result<(), ScurveError> {
        check_order(order)?;
        let free = section_free_count(order);
        let got = self.speed_up.len() + 1 + self.braking.len();
        if self.speed_up.len() != free || self.braking.len() != free {
            return Err(ScurveError::DurationCount {
                expected: 2 * free + 1,
                got,
            });
        }
        let all = self
            .speed_up
            .iter()
            .chain(std::iter::once(&self.cruise))
            .chain(&self.braking);
        check_durations(all)
    }
}

/// A mirrored section's segment durations from its hold durations:
/// `block(d) = block(d-1), holds[d-1], block(d-1)`.
pub(crate) fn expand_section<T: Copy>(holds: &[T], out: &mut Vec<T>) {
    if let Some((&last, inner)) = holds.split_last() {
        expand_section(inner, out);
        out.push(last);
        expand_section(inner, out);
    }
}

pub(crate) fn expand_free<T: Copy>(speed_up: &[T], cruise: T, braking: &[T]) -> Vec<T> {
    let mut out = Vec::with_capacity(2 << speed_up.len());
    expand_section(speed_up, &mut out);
    out.push(cruise);
    expand_section(braking, &mut out);
    out
}

fn check_order(order: usize) -> Result<(), ScurveError> {
    if (1..=MAX_ORDER).contains(&order) {
        Ok(())
    } else {
        Err(ScurveError::UnsupportedOrder {
            order,
            max: MAX_ORDER,
        })
    }
}

fn check_durations<'a>(durations: impl Iterator<Item = &'a f64>) -> Result<(), ScurveError> {
    for (index, &value) in durations.enumerate() {
        if !value.is_finite() || value < 0.0 {
            return Err(ScurveError::InvalidDuration { index, value });
        }
    }
    Ok(())
}

/// The inputs of a mirrored profile: the free durations for `order` and a
/// finite, positive top magnitude.
pub(crate) fn check_mirrored(
    order: usize,
    top: f64,
    free: &FreeDurations,
) -> Result<(), ScurveError> {
    free.validate(order)?;
    check_top(top)
}

fn check_top(top: f64) -> Result<(), ScurveError> {
    if top.is_finite() && top > 0.0 {
        Ok(())
    } else {
        Err(ScurveError::InvalidTop { value: top })
    }
}

/// Every layer of an order-`n` profile, position first: the top layer is
/// `sign_k * top` on segment `k`, and every lower layer is the antiderivative
/// of the one above that starts from rest at 0 and begins each segment at the
/// previous segment's end value (eqs. 15-17).
pub(crate) fn build_layers<T: Scalar>(
    order: usize,
    top: T,
    durations: &[T],
) -> Vec<PiecewisePolynomial<T>> {
    let pieces = top_pattern(order)
        .into_iter()
        .map(|s| Polynomial::constant(top.scale(f64::from(s))))
        .collect();
    let mut layers = vec![PiecewisePolynomial::from_lengths(
        durations.to_vec(),
        pieces,
    )];
    let cruise = cruise_segment(order);
    for built in 1..=order {
        // the layer `order - built`; layers 2..n-1 restart from exactly 0 at
        // the cruise (see `cruise_segment`)
        let reset = (order - built >= 2).then_some(cruise).flatten();
        let below = layers[layers.len() - 1].antiderivative_resetting(T::zero(), reset);
        layers.push(below);
    }
    layers.reverse();
    layers
}

/// The cruise segment of an order-`order` profile (`None` for order 1).
///
/// The speed-up section returns every layer `2..n-1` to zero exactly (the
/// block recursion: `block(d)` returns every layer above `n - d` to zero),
/// so at the start of the cruise those layers are exactly 0. Integration
/// leaves a rounding residue there that the cruise's `t^k / k!` would
/// amplify (a 10 s cruise turned 1e-16 of snap into 1e-12 of the final
/// velocity at order 6); both constructions restart those layers from 0.
fn cruise_segment(order: usize) -> Option<usize> {
    (order >= 2).then(|| (1usize << (order - 1)) - 1)
}

/// The sign of the top layer on segment `k` of an order-`order` profile
/// (the pattern of [`top_pattern`], without allocating).
fn top_sign(order: usize, k: usize) -> f64 {
    let mut sign = 1.0;
    let mut k = k;
    for level in (1..order).rev() {
        let half = (1usize << level) - 1;
        if k == half {
            return 0.0;
        }
        if k > half {
            sign = -sign;
            k -= half + 1;
        }
    }
    sign
}

/// The local-time coefficient tables of every segment: the same recursion as
/// [`build_layers`] (eq. 17: each layer's coefficients are the layer above's
/// divided by their new power, its constant term the previous segment's end
/// value), on fixed-size arrays so that building a profile allocates only
/// its own storage. Bit-for-bit equal to [`build_layers`] with `f64`.
fn build_tables(order: usize, top: f64, durations: &[f64]) -> (Vec<f64>, Vec<SegmentTable>) {
    let mut knots = Vec::with_capacity(durations.len() + 1);
    let mut t = 0.0;
    knots.push(t);
    for &d in durations {
        t += d;
        knots.push(t);
    }
    // zeroed in one allocation and filled in place (no per-segment copy)
    let mut tables = vec![[[0.0; MAX_LAYERS]; MAX_LAYERS]; durations.len()];
    let mut ends = [0.0; MAX_LAYERS];
    let cruise = cruise_segment(order);
    for ((k, &length), table) in durations.iter().enumerate().zip(tables.iter_mut()) {
        if Some(k) == cruise {
            for end in ends.iter_mut().take(order).skip(2) {
                *end = 0.0;
            }
        }
        table[order][0] = top * top_sign(order, k);
        for j in (0..order).rev() {
            table[j][0] = ends[j];
            for i in 0..order - j {
                table[j][i + 1] = table[j + 1][i] * (1.0 / (i as f64 + 1.0));
            }
        }
        for j in 0..order {
            let row = &table[j];
            let mut acc = 0.0;
            for &c in row[..=order - j].iter().rev() {
                acc = acc * length + c;
            }
            ends[j] = acc;
        }
    }
    (knots, tables)
}

/// The value of every layer of a profile at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct State {
    /// The time in seconds from the start of the profile.
    pub time: f64,
    order: u8,
    values: [f64; MAX_LAYERS],
}

impl State {
    /// The values of layers `0..=order` (position, velocity, ...), SI units
    /// (m, m/s, m/s^2, m/s^3, ...).
    pub fn values(&self) -> &[f64] {
        &self.values[..=usize::from(self.order)]
    }
    /// The value of `layer` (0 = position); 0 above the profile's order.
    pub fn layer(&self, layer: usize) -> f64 {
        self.values().get(layer).copied().unwrap_or(0.0)
    }
    /// Position (m).
    pub fn position(&self) -> f64 {
        self.values[0]
    }
    /// Velocity (m/s).
    pub fn velocity(&self) -> f64 {
        self.layer(1)
    }
    /// Acceleration (m/s^2).
    pub fn acceleration(&self) -> f64 {
        self.layer(2)
    }
    /// Jerk (m/s^3).
    pub fn jerk(&self) -> f64 {
        self.layer(3)
    }

    /// The same position held at time `time`: every derivative 0.
    fn at_rest(mut self, time: f64) -> Self {
        self.time = time;
        self.values[1..].fill(0.0);
        self
    }
}

/// Local-time coefficients of every layer in one segment: `table[j][i]` is
/// the coefficient of `tau^i` of layer `j`.
type SegmentTable = [[f64; MAX_LAYERS]; MAX_LAYERS];

/// Every layer `0..=N` of one segment at local time `tau` (Horner per layer).
#[inline(always)]
fn horner_layers<const N: usize>(table: &SegmentTable, tau: f64) -> [f64; MAX_LAYERS] {
    let mut values = [0.0; MAX_LAYERS];
    for j in 0..=N {
        let row = &table[j];
        let mut acc = row[N - j];
        for i in (0..N - j).rev() {
            acc = acc * tau + row[i];
        }
        values[j] = acc;
    }
    values
}

/// An exact n-th order s-curve: `2^n - 1` segments, a piecewise-constant top
/// layer `+M, 0, -M` in the recursive pulse pattern, and every lower layer
/// the exact integral of the one above, from rest at position 0.
///
/// Immutable; query it with [`SCurve::state_at`], [`SCurve::peak`] and the
/// sampling methods.
///
/// ```
/// use waiter_scurve::{FreeDurations, SCurve, Section};
/// // The paper's Table IV row A = 0.4: J = 9, V = 0.3, S = 0.4.
/// let (j, a, v, s) = (9.0, 0.4, 0.3, 0.4);
/// let t01 = a / j;
/// let t12 = v / a - t01;
/// let t34 = (s - v * (2.0 * t01 + t12)) / v;
/// let free = FreeDurations { speed_up: vec![t01, t12], cruise: t34, braking: vec![t01, t12] };
/// let profile = SCurve::from_free_durations(3, j, &free)?;
/// assert!((profile.duration() - 2.12778).abs() < 5e-6);
/// let end = profile.final_state();
/// assert!((end.position() - 0.4).abs() < 1e-12 && end.velocity().abs() < 1e-12);
/// assert!((profile.peak(2, Section::SpeedUp)? - 0.4).abs() < 1e-12);
/// # Ok::<(), waiter_scurve::ScurveError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SCurve {
    order: usize,
    top: f64,
    durations: Vec<f64>,
    knots: Vec<f64>,
    tables: Vec<SegmentTable>,
}

impl SCurve {
    /// A profile from all `2^n - 1` segment durations (seconds, time order)
    /// and the top-layer magnitude `top` (e.g. the jerk for `order = 3`).
    pub fn from_durations(order: usize, top: f64, durations: &[f64]) -> Result<Self, ScurveError> {
        check_order(order)?;
        check_top(top)?;
        if durations.len() != segment_count(order) {
            return Err(ScurveError::DurationCount {
                expected: segment_count(order),
                got: durations.len(),
            });
        }
        check_durations(durations.iter())?;
        let (knots, tables) = build_tables(order, top, durations);
        Ok(Self {
            order,
            top,
            durations: durations.to_vec(),
            knots,
            tables,
        })
    }

    /// A mirrored profile from the paper's free durations (see
    /// [`FreeDurations`]).
    pub fn from_free_durations(
        order: usize,
        top: f64,
        free: &FreeDurations,
    ) -> Result<Self, ScurveError> {
        check_mirrored(order, top, free)?;
        Self::from_durations(order, top, &free.expand())
    }

    /// The order `n` (the index of the piecewise-constant top layer).
    pub fn order(&self) -> usize {
        self.order
    }

    /// The top-layer magnitude `M^n_peak`.
    pub fn top(&self) -> f64 {
        self.top
    }

    /// All segment durations in time order (seconds).
    pub fn durations(&self) -> &[f64] {
        &self.durations
    }

    /// The knots `t_0 = 0, ..., t_{2^n - 1}` (seconds).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The total duration (seconds).
    pub fn duration(&self) -> f64 {
        self.knots[self.durations.len()]
    }

    /// Layer `k` as a piecewise polynomial (0 = position, `order` = top).
    /// Built on request from the profile's coefficient tables (it allocates).
    pub fn layer(&self, k: usize) -> Result<PiecewisePolynomial, ScurveError> {
        if k > self.order {
            return Err(ScurveError::NoSuchLayer {
                layer: k,
                order: self.order,
            });
        }
        let pieces = self
            .tables
            .iter()
            .map(|table| Polynomial::new(table[k][..=self.order - k].to_vec()))
            .collect();
        Ok(PiecewisePolynomial::from_lengths(
            self.durations.clone(),
            pieces,
        ))
    }

    /// Every layer at time `t` (seconds). Before the start and from the
    /// end on the profile is at rest: the position is the start's (0) or
    /// the end's ([`SCurve::final_state`]) and every derivative is 0, the
    /// top one included (as Ruckig reports a finished trajectory); inside,
    /// each layer is continuous from the right. A NaN `t` gives NaN values.
    #[inline]
    pub fn state_at(&self, t: f64) -> State {
        let duration = self.duration();
        if t >= duration {
            return self.final_state().at_rest(t);
        }
        if t < 0.0 {
            return self.state_in_segment(0, 0.0, 0.0).at_rest(t);
        }
        let interior = &self.knots[1..self.durations.len()];
        let k = interior.partition_point(|&knot| knot <= t);
        self.state_in_segment(k, t - self.knots[k], t)
    }

    /// The state at the end of the profile: the last segment evaluated at its
    /// exact duration (not at `duration - t_last`, which rounds to the
    /// magnitude of the total), so a rest-to-rest profile ends at rest to the
    /// rounding of its own segments.
    pub fn final_state(&self) -> State {
        let last = self.durations.len() - 1;
        self.state_in_segment(last, self.durations[last], self.duration())
    }

    #[inline]
    fn state_in_segment(&self, k: usize, tau: f64, t: f64) -> State {
        let table = &self.tables[k];
        let values = match self.order {
            1 => horner_layers::<1>(table, tau),
            2 => horner_layers::<2>(table, tau),
            3 => horner_layers::<3>(table, tau),
            4 => horner_layers::<4>(table, tau),
            5 => horner_layers::<5>(table, tau),
            6 => horner_layers::<6>(table, tau),
            _ => horner_layers::<MAX_ORDER>(table, tau),
        };
        State {
            time: t,
            order: self.order as u8,
            values,
        }
    }

    /// The sampling loop, monomorphised per order so the layer loops unroll.
    fn sample_fixed<const N: usize>(&self, rate_hz: f64, out: &mut [State]) {
        let knots = self.knots();
        let last_segment = self.durations.len() - 1;
        let mut k = 0;
        let mut next_knot = knots[1];
        for (i, slot) in out.iter_mut().enumerate() {
            let t = i as f64 / rate_hz;
            while k < last_segment && next_knot <= t {
                k += 1;
                next_knot = knots[k + 1];
            }
            *slot = State {
                time: t,
                order: N as u8,
                values: horner_layers::<N>(&self.tables[k], t - knots[k]),
            };
        }
    }

    /// The largest magnitude layer `layer` reaches inside `section`
    /// (0 for an empty section). For layers `2..order` of the speed-up and
    /// braking sections this is the paper's reached peak (`A1`, `A2` for
    /// `n = 3`); for the velocity it is the cruise velocity.
    pub fn peak(&self, layer: usize, section: Section) -> Result<f64, ScurveError> {
        let range = section.segments(self.order);
        Ok(self
            .layer(layer)?
            .extrema_in_segments(range.start, range.end)
            .map_or(0.0, |(min, max)| min.value.abs().max(max.value.abs())))
    }

    /// The peaks of layers `0..=order` inside `section` (see [`SCurve::peak`]).
    pub fn peaks(&self, section: Section) -> Vec<f64> {
        (0..=self.order)
            .map(|k| self.peak(k, section).unwrap_or(0.0))
            .collect()
    }

    /// How many samples [`SCurve::sample_into`] writes at `rate_hz`: one at
    /// `t = k / rate` for every `k` with `k / rate < duration`, then one at
    /// `t = duration`.
    pub fn sample_count(&self, rate_hz: f64) -> Result<usize, ScurveError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(ScurveError::InvalidRate { value: rate_hz });
        }
        let end = self.duration();
        let mut k = (end * rate_hz).ceil().max(0.0) as usize;
        while k > 0 && (k - 1) as f64 / rate_hz >= end {
            k -= 1;
        }
        while (k as f64) / rate_hz < end {
            k += 1;
        }
        Ok(k + 1)
    }

    /// Samples every layer at `rate_hz` into `out` (see
    /// [`SCurve::sample_count`] for the times) and returns the number
    /// written. Walks the segments forward instead of searching, and does
    /// not allocate.
    pub fn sample_into(&self, rate_hz: f64, out: &mut [State]) -> Result<usize, ScurveError> {
        let needed = self.sample_count(rate_hz)?;
        if out.len() < needed {
            return Err(ScurveError::BufferTooSmall {
                needed,
                got: out.len(),
            });
        }
        let body = &mut out[..needed - 1];
        match self.order {
            1 => self.sample_fixed::<1>(rate_hz, body),
            2 => self.sample_fixed::<2>(rate_hz, body),
            3 => self.sample_fixed::<3>(rate_hz, body),
            4 => self.sample_fixed::<4>(rate_hz, body),
            5 => self.sample_fixed::<5>(rate_hz, body),
            6 => self.sample_fixed::<6>(rate_hz, body),
            _ => self.sample_fixed::<MAX_ORDER>(rate_hz, body),
        }
        // the last sample is at the end, at rest (the top layer too)
        out[needed - 1] = self.state_at(self.duration());
        Ok(needed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_matches_eq7() {
        assert_eq!(top_pattern(1), vec![1]);
        assert_eq!(top_pattern(2), vec![1, 0, -1]);
        assert_eq!(top_pattern(3), vec![1, 0, -1, 0, -1, 0, 1]);
        assert_eq!(top_pattern(4).len(), 15);
    }

    #[test]
    fn tables_are_the_generic_construction_bit_for_bit() {
        for order in 1..=MAX_ORDER {
            let pattern = top_pattern(order);
            for (k, &sign) in pattern.iter().enumerate() {
                assert_eq!(top_sign(order, k), f64::from(sign), "order {order} k {k}");
            }
            let durations: Vec<f64> = (0..segment_count(order))
                .map(|k| 0.01 + 0.37 * ((k * 7919) % 13) as f64 / 13.0)
                .collect();
            let p = SCurve::from_durations(order, 3.7, &durations).unwrap();
            let generic = build_layers(order, 3.7, &durations);
            for (k, layer) in generic.iter().enumerate() {
                assert_eq!(&p.layer(k).unwrap(), layer, "order {order} layer {k}");
            }
        }
    }

    /// Layers 2..n-1 are exactly 0 through the cruise, so a long cruise does
    /// not amplify the speed-up section's rounding into the final state.
    #[test]
    fn long_cruise_keeps_the_higher_layers_at_zero() {
        for order in 3..=MAX_ORDER {
            let m = section_free_count(order);
            let free = FreeDurations {
                speed_up: (0..m).map(|s| 0.043 + 0.011 * s as f64).collect(),
                cruise: 27.08,
                braking: (0..m).map(|s| 0.031 + 0.007 * s as f64).collect(),
            };
            let mut braking = free.braking.clone();
            // the braking section removes exactly the cruise velocity when
            // it mirrors the speed-up section
            braking.copy_from_slice(&free.speed_up);
            let free = FreeDurations { braking, ..free };
            let p = SCurve::from_free_durations(order, 3873.3, &free).unwrap();
            let cruise = Section::Cruise.segments(order).start;
            let mid = 0.5 * (p.knots()[cruise] + p.knots()[cruise + 1]);
            let state = p.state_at(mid);
            for k in 2..order {
                assert_eq!(state.layer(k), 0.0, "order {order} layer {k}");
            }
            let v = p.peak(1, Section::SpeedUp).unwrap();
            let end = p.final_state();
            for k in 1..order {
                let scale = p.peak(k, Section::SpeedUp).unwrap();
                assert!(
                    end.layer(k).abs() <= 1e-13 * scale,
                    "order {order} layer {k} ends at {} (peak {scale}, v {v})",
                    end.layer(k)
                );
            }
        }
    }

    #[test]
    fn expansion_mirrors_each_level() {
        let free = FreeDurations {
            speed_up: vec![1.0, 2.0, 3.0],
            cruise: 9.0,
            braking: vec![4.0, 5.0, 6.0],
        };
        assert_eq!(
            free.expand(),
            vec![1.0, 2.0, 1.0, 3.0, 1.0, 2.0, 1.0, 9.0, 4.0, 5.0, 4.0, 6.0, 4.0, 5.0, 4.0]
        );
        assert_eq!(Section::Cruise.segments(4), 7..8);
        assert_eq!(Section::Braking.segments(4), 8..15);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let d = [0.1; 7];
        assert!(matches!(
            SCurve::from_durations(0, 1.0, &[]),
            Err(ScurveError::UnsupportedOrder { order: 0, .. })
        ));
        assert!(matches!(
            SCurve::from_durations(8, 1.0, &d),
            Err(ScurveError::UnsupportedOrder { order: 8, .. })
        ));
        assert!(matches!(
            SCurve::from_durations(3, 0.0, &d),
            Err(ScurveError::InvalidTop { .. })
        ));
        assert!(matches!(
            SCurve::from_durations(3, f64::NAN, &d),
            Err(ScurveError::InvalidTop { .. })
        ));
        let mut bad = d;
        bad[4] = -1e-3;
        assert_eq!(
            SCurve::from_durations(3, 1.0, &bad),
            Err(ScurveError::InvalidDuration {
                index: 4,
                value: -1e-3
            })
        );
        bad[4] = f64::INFINITY;
        assert!(SCurve::from_durations(3, 1.0, &bad).is_err());
        assert!(matches!(
            SCurve::from_durations(3, 1.0, &d[..6]),
            Err(ScurveError::DurationCount {
                expected: 7,
                got: 6
            })
        ));
        let free = FreeDurations {
            speed_up: vec![0.1],
            cruise: 0.1,
            braking: vec![0.1, 0.1],
        };
        assert!(matches!(
            SCurve::from_free_durations(3, 1.0, &free),
            Err(ScurveError::DurationCount { .. })
        ));
    }

    #[test]
    fn state_matches_layer_polynomials_and_clamps() {
        let p = SCurve::from_durations(3, 9.0, &[0.05, 0.7, 0.05, 0.5, 0.04, 0.6, 0.04]).unwrap();
        // inside [0, T); at T the profile is at rest (checked below)
        for i in 0..200 {
            let t = p.duration() * f64::from(i) / 200.0;
            let s = p.state_at(t);
            for k in 0..=3 {
                let want = p.layer(k).unwrap().eval(t);
                assert!((s.layer(k) - want).abs() <= 1e-15 * want.abs().max(1.0));
            }
        }
        // at rest before the start and after the end: every derivative
        // 0, the top one too (it steps to 9 at t = 0, from the right)
        assert_eq!(p.state_at(-1.0).values(), &[0.0, 0.0, 0.0, 0.0]);
        assert_eq!(p.state_at(0.0).values(), &[0.0, 0.0, 0.0, 9.0]);
        let end = p.state_at(p.duration() + 1.0);
        assert_eq!(&end.values()[1..], &[0.0, 0.0, 0.0]);
        assert_eq!(end.position(), p.final_state().position());
        assert!(p.final_state().jerk() != 0.0);
        assert_eq!(
            p.state_at(1e9).position(),
            p.state_at(p.duration()).position()
        );
        assert!(p.state_at(f64::NAN).position().is_nan());
        assert!(p.layer(4).is_err());
    }

    #[test]
    fn sampling_times_and_buffer_checks() {
        let p = SCurve::from_durations(2, 1.0, &[0.5, 0.5, 0.5]).unwrap();
        // 1.5 s at 10 Hz: k = 0..=14 below 1.5, plus the end sample.
        assert_eq!(p.sample_count(10.0).unwrap(), 16);
        let mut buf = vec![State::default(); 16];
        assert_eq!(p.sample_into(10.0, &mut buf).unwrap(), 16);
        assert_eq!(buf[14].time, 1.4);
        assert_eq!(buf[15].time, 1.5);
        for s in &buf {
            let want = p.state_at(s.time);
            assert_eq!(s.values(), want.values());
        }
        assert!(matches!(
            p.sample_into(10.0, &mut buf[..15]),
            Err(ScurveError::BufferTooSmall {
                needed: 16,
                got: 15
            })
        ));
        assert!(p.sample_count(0.0).is_err());
        assert!(p.sample_count(f64::NAN).is_err());
    }
}
