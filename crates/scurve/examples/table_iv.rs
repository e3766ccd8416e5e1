//! Prints the paper's Table IV profile at A = 0.4 m/s^2 (J = 9 m/s^3,
//! V = 0.3 m/s, S = 0.4 m), built from its closed-form durations, and a few
//! samples of it at 1 kHz.
//!
//! Run with `cargo run --release -p waiter-scurve --example table_iv`.
use waiter_scurve::{FreeDurations, SCurve, ScurveError, Section, State};

fn main() -> Result<(), ScurveError> {
    let (jerk, accel, velocity, distance) = (9.0, 0.4, 0.3, 0.4);
    let t01 = accel / jerk;
    let t12 = velocity / accel - t01;
    let t34 = (distance - velocity * (2.0 * t01 + t12)) / velocity;
    let free = FreeDurations {
        speed_up: vec![t01, t12],
        cruise: t34,
        braking: vec![t01, t12],
    };
    let profile = SCurve::from_free_durations(3, jerk, &free)?;
    println!(
        "Table IV, A1 = A2 = {accel} m/s^2, J = {jerk} m/s^3, V = {velocity} m/s, S = {distance} m"
    );
    println!("T01 = {t01:.3} s  T12 = {t12:.3} s  T34 = {t34:.3} s  (paper: 0.044, 0.706, 0.539)");
    println!(
        "total time = {:.5} s  (paper: 2.12778 s)",
        profile.duration()
    );
    println!(
        "reached: V = {:.4} m/s, A1 = {:.4} m/s^2, A2 = {:.4} m/s^2",
        profile.peak(1, Section::SpeedUp)?,
        profile.peak(2, Section::SpeedUp)?,
        profile.peak(2, Section::Braking)?
    );
    let mut samples = vec![State::default(); profile.sample_count(1000.0)?];
    let n = profile.sample_into(1000.0, &mut samples)?;
    println!("{n} samples at 1 kHz; every 250th:");
    println!(
        "{:>8} {:>10} {:>10} {:>10} {:>8}",
        "t [s]", "p [m]", "v [m/s]", "a [m/s2]", "j"
    );
    for s in samples[..n].iter().step_by(250).chain(samples.get(n - 1)) {
        println!(
            "{:8.3} {:10.6} {:10.6} {:10.6} {:8.3}",
            s.time,
            s.position(),
            s.velocity(),
            s.acceleration(),
            s.jerk()
        );
    }
    Ok(())
}
