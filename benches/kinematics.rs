//! Criterion benchmarks of `waiter-kinematics` against the `k` crate in the
//! same run, on the Panda's tray chain (issue 5 targets: FK and FK +
//! Jacobian at least 3x faster than `k`; one resolved-rate step <= 2 us).
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix6xX, Vector6};
use waiter_kinematics::{panda, ResolvedRate, ResolvedRateSettings, READY};

const PANDA_URDF_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda/panda.urdf");

/// 256 fixed configurations around the ready pose.
fn configurations() -> Vec<[f64; 7]> {
    let mut rng = waiter_testkit::Rng::new(waiter_testkit::DEFAULT_SEED);
    (0..256)
        .map(|_| {
            let mut q = READY;
            for v in &mut q {
                *v += rng.uniform(-0.2, 0.2);
            }
            q
        })
        .collect()
}

fn per_call(rounds: usize, mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    for _ in 0..rounds {
        f();
    }
    start.elapsed().as_secs_f64() / rounds as f64
}

/// Prints the time per call of ours and of the peer (each `(rounds, f)`)
/// and the peer's time over ours.
fn compare(what: &str, ours: (usize, impl FnMut()), peer: (usize, impl FnMut())) {
    let (a, b) = (per_call(ours.0, ours.1), per_call(peer.0, peer.1));
    println!(
        "{what}: waiter {:.1} ns, k {:.1} ns, k / waiter = {:.1}x",
        a * 1e9,
        b * 1e9,
        b / a
    );
}

fn bench_kinematics(c: &mut Criterion) {
    let tray = panda::tray_chain().expect("compiled-in Panda");
    let k_chain = k::Chain::<f64>::from_urdf_file(PANDA_URDF_PATH).expect("k loads the URDF");
    let k_arm = k::SerialChain::from_end(k_chain.find("panda_tray_joint").expect("tray joint"));
    let qs = configurations();
    let mut jacobian = Matrix6xX::zeros(7);
    let mut rate = ResolvedRate::new(&tray, ResolvedRateSettings::default()).expect("settings");
    let twist = Vector6::new(0.0, 0.3, 0.0, 0.0, 0.0, 0.0);
    let mut dq = [0.0; 7];

    let mut i = 0usize;
    let mut ours_fk = || {
        i = (i + 1) % qs.len();
        black_box(tray.tip_pose(black_box(&qs[i])).ok());
    };
    let mut j = 0usize;
    let mut k_fk = || {
        j = (j + 1) % qs.len();
        k_arm.set_joint_positions_unchecked(black_box(&qs[j]));
        black_box(k_arm.end_transform());
    };
    let mut m = 0usize;
    let mut ours_jac = || {
        m = (m + 1) % qs.len();
        black_box(tray.jacobian_into(black_box(&qs[m]), &mut jacobian).ok());
    };
    let mut n = 0usize;
    let mut k_jac = || {
        n = (n + 1) % qs.len();
        k_arm.set_joint_positions_unchecked(black_box(&qs[n]));
        k_arm.update_transforms();
        black_box(k::jacobian(&k_arm));
    };
    let mut r = 0usize;
    let mut ours_rate = || {
        r = (r + 1) % qs.len();
        black_box(
            rate.step(&tray, black_box(&qs[r]), &twist, &READY, &mut dq)
                .ok(),
        );
    };
    // k has no resolved rate: its Jacobian plus nalgebra's SVD pseudo-inverse.
    let k_twist = k::nalgebra::DVector::from_column_slice(&[0.0, 0.3, 0.0, 0.0, 0.0, 0.0]);
    let mut s = 0usize;
    let mut k_rate = || {
        s = (s + 1) % qs.len();
        k_arm.set_joint_positions_unchecked(black_box(&qs[s]));
        k_arm.update_transforms();
        let jac = k::jacobian(&k_arm);
        let pinv = jac.pseudo_inverse(1e-12).expect("pseudo-inverse");
        black_box(pinv * &k_twist);
    };

    let mut group = c.benchmark_group("kinematics/panda tray");
    group.bench_function("waiter FK", |b| b.iter(&mut ours_fk));
    group.bench_function("k FK", |b| b.iter(&mut k_fk));
    group.bench_function("waiter FK + Jacobian", |b| b.iter(&mut ours_jac));
    group.bench_function("k FK + Jacobian", |b| b.iter(&mut k_jac));
    group.bench_function("waiter resolved-rate step", |b| b.iter(&mut ours_rate));
    group.bench_function("k Jacobian + SVD pseudo-inverse", |b| b.iter(&mut k_rate));
    group.finish();

    let rounds = 200_000;
    compare(
        "FK (target >= 3x)",
        (rounds, &mut ours_fk),
        (rounds, &mut k_fk),
    );
    compare(
        "FK + Jacobian (target >= 3x)",
        (rounds, &mut ours_jac),
        (rounds, &mut k_jac),
    );
    compare(
        "resolved-rate step against k's Jacobian + SVD (target <= 2000 ns)",
        (rounds, &mut ours_rate),
        (rounds / 10, &mut k_rate),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench_kinematics
}
criterion_main!(benches);
