//! Each carried object's balance state over a replayed tray motion: its
//! point `p + R offset` and its axes `R in_tray` (the tray tests' own replay,
//! beside the one inside the library).

use nalgebra::{Matrix3, Vector3};
use waiter::carried::Carried;
use waiter_stability::BalanceState;

/// Visit `c`'s balance state at every tray pose of `poses[from..to]` (at
/// `dt` s), but the side's first and last (no neighbour there), with its
/// tick in the slice.
pub fn for_each_object_state(
    c: &Carried,
    poses: &[(Vector3<f64>, Matrix3<f64>)],
    dt: f64,
    (from, to): (usize, usize),
    mut visit: impl FnMut(usize, &BalanceState),
) {
    let points: Vec<Vector3<f64>> = poses[from..to]
        .iter()
        .map(|(p, r)| p + r * c.offset)
        .collect();
    let rotations: Vec<Matrix3<f64>> = poses[from..to].iter().map(|(_, r)| *r).collect();
    let last = points.len().saturating_sub(1);
    waiter::verify::for_each_balance_state(
        &points,
        &rotations,
        dt,
        &c.balance,
        &c.in_tray,
        c.balance.region().gravity(),
        |k, state| {
            if k > 0 && k < last {
                visit(k, state);
            }
            Ok(())
        },
    )
    .unwrap();
}
