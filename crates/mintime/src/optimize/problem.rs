//! The optimization problem: scaled variables and bounds, and the
//! objective, constraints and their derivatives at a point.

// Dense small-matrix code reads best with explicit row/column indices.
#![allow(clippy::needless_range_loop)]

use waiter_scurve::{quantities_with_hessians, Section, MAX_FREE_DURATIONS};

use super::*;
use crate::error::MintimeError;

impl<'a> Problem<'a> {
    pub(super) fn new(request: &'a Request, objective: Objective) -> Self {
        let layout = Layout::new(request.order);
        // The time scale: the longest of the times each cap alone implies,
        // `(S / cap_k)^(1/k)` for layer k (S / V for the velocity), so that
        // short moves that reach no cap are scaled by the top layer.
        let mut time = request.distance / request.velocity;
        for (i, caps) in request.layers.iter().enumerate() {
            let k = (i + 2) as f64;
            time = time.max((request.distance / caps.speed_up.min(caps.braking)).powf(1.0 / k));
        }
        if request.order >= 2 {
            time = time
                .max((request.distance / request.top_magnitude()).powf(1.0 / request.order as f64));
        }
        let mut scale = vec![time; layout.len()];
        if request.order >= 2 {
            // each hold by the time its layer takes to reach its cap at the
            // cap of the layer above, h_s ~ cap_{n-1-s} / cap_{n-s}: the
            // innermost rise of a high order is orders of magnitude shorter
            // than the move, and one time scale for all would leave the QP
            // badly conditioned
            let n = request.order;
            let cap = |k: usize, up: bool| -> f64 {
                if k == n {
                    request.top_magnitude()
                } else if k == 1 {
                    request.velocity
                } else {
                    let c = request.layers[k - 2];
                    if up {
                        c.speed_up
                    } else {
                        c.braking
                    }
                }
            };
            for s in 0..layout.holds {
                let k = n - 1 - s;
                scale[s] = cap(k, true) / cap(k + 1, true);
                scale[layout.holds + 1 + s] = cap(k, false) / cap(k + 1, false);
            }
        }
        let mut upper = vec![f64::INFINITY; layout.len()];
        for i in 0..layout.peaks {
            scale[layout.peak_up(i)] = request.layers[i].speed_up;
            scale[layout.peak_down(i)] = request.layers[i].braking;
            upper[layout.peak_up(i)] = 1.0;
            upper[layout.peak_down(i)] = 1.0;
        }
        scale[layout.velocity()] = request.velocity;
        upper[layout.velocity()] = 1.0;
        let objective_scale = match objective {
            Objective::TimeEffort { .. } => time * time,
            _ => time,
        };
        Self {
            request,
            time,
            lower: vec![0.0; layout.len()],
            upper,
            layout,
            objective,
            scale,
            objective_scale,
        }
    }

    pub(super) fn evaluate(&self, y: &[f64]) -> Result<Evaluation, MintimeError> {
        let l = &self.layout;
        let z: Vec<f64> = y.iter().zip(&self.scale).map(|(a, b)| a * b).collect();
        let free = l.free(&z);
        let q = quantities_with_hessians(l.order, self.request.top_magnitude(), &free)?;
        let n = l.len();
        let d = l.durations();
        let mut constraints = Vec::with_capacity(l.constraints());
        let mut jacobian = Mat::<f64>::zeros(l.constraints(), n);
        let mut curvature = Vec::with_capacity(l.constraints());
        // One constraint `(quantity - z[var]) / norm`, its gradient and
        // Hessian with respect to the scaled variables (the quantities
        // depend on the durations only; every duration has the time scale).
        let mut push = |quantity: &SecondOrder, var: Option<usize>, norm: f64| {
            let mut value = quantity.value;
            let k = constraints.len();
            for i in 0..d {
                jacobian[(k, i)] = quantity.gradient[i] * self.scale[i] / norm;
            }
            if let Some(v) = var {
                value -= z[v];
                jacobian[(k, v)] -= self.scale[v] / norm;
            }
            let mut h = [[0.0; MAX_FREE_DURATIONS]; MAX_FREE_DURATIONS];
            for i in 0..d {
                for j in 0..d {
                    h[i][j] = quantity.hessian[i][j] * self.scale[i] * self.scale[j] / norm;
                }
            }
            constraints.push(value / norm);
            curvature.push(h);
        };
        // layers 1..order-1 (index layer - 1) exist for every order >= 2
        let (up, down) = (q.peaks(Section::SpeedUp), q.peaks(Section::Braking));
        let peak = |layer: usize, section: Section| match section {
            Section::Braking => &down[layer - 1],
            _ => &up[layer - 1],
        };
        for i in 0..l.peaks {
            let layer = i + 2;
            push(
                peak(layer, Section::SpeedUp),
                Some(l.peak_up(i)),
                self.scale[l.peak_up(i)],
            );
            push(
                peak(layer, Section::Braking),
                Some(l.peak_down(i)),
                self.scale[l.peak_down(i)],
            );
        }
        let v = self.request.velocity;
        push(peak(1, Section::SpeedUp), Some(l.velocity()), v);
        push(&q.final_velocity, None, v);
        let mut position = q.final_position;
        position.value -= self.request.distance;
        push(&position, None, self.request.distance);
        // (a row of the Jacobian per constraint: the layout counts them)
        debug_assert_eq!(constraints.len(), jacobian.nrows());

        let (objective, gradient) = match self.objective {
            Objective::TotalDuration => {
                let mut g = vec![0.0; n];
                for i in 0..d {
                    g[i] = q.duration.gradient[i] * self.scale[i];
                }
                (q.duration.value, g)
            }
            Objective::DistinctIntervals => {
                let mut g = vec![0.0; n];
                for (i, gi) in g.iter_mut().enumerate().take(d) {
                    *gi = self.scale[i];
                }
                (z[..d].iter().sum(), g)
            }
            Objective::TimeEffort { weight } => {
                let mut g = vec![0.0; n];
                let mut f = 0.0;
                for i in 0..d {
                    f += z[i] * z[i];
                    g[i] = 2.0 * z[i] * self.scale[i];
                }
                if l.peaks > 0 {
                    for var in [l.peak_up(0), l.peak_down(0)] {
                        f += weight * z[var] * z[var];
                        g[var] = 2.0 * weight * z[var] * self.scale[var];
                    }
                }
                (f, g)
            }
        };
        Ok(Evaluation {
            objective: objective / self.objective_scale,
            gradient: gradient
                .into_iter()
                .map(|g| g / self.objective_scale)
                .collect(),
            constraints,
            jacobian,
            curvature,
        })
    }
}
