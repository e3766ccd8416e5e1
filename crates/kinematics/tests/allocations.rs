//! FK, Jacobian, link frames, resolved rate and IK do not allocate once
//! their buffers exist: a counting global allocator proves it.

use nalgebra::{Isometry3, Matrix6xX, Vector6};
use waiter_kinematics::{
    panda, IkSettings, InverseKinematics, ResolvedRate, ResolvedRateSettings, READY,
};
use waiter_testkit::{allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count(f: impl FnOnce()) -> usize {
    let before = allocations();
    f();
    allocations() - before
}

#[test]
fn hot_paths_do_not_allocate() {
    let tray = panda::tray_chain().unwrap();
    let mut jacobian = Matrix6xX::zeros(7);
    let mut frames = vec![Isometry3::identity(); tray.link_count()];
    let mut rate = ResolvedRate::new(&tray, ResolvedRateSettings::default()).unwrap();
    let mut ik = InverseKinematics::new(&tray, IkSettings::default()).unwrap();
    let mut dq = [0.0; 7];
    let mut q = [0.0; 7];
    let twist = Vector6::new(0.0, 0.1, 0.0, 0.0, 0.0, 0.0);
    let mut target = tray.tip_pose(&READY).unwrap();
    target.translation.vector.y += 0.05;
    // Warm up once (thread-locals, lazy statics).
    ik.solve(&tray, &target, &READY, &mut q).unwrap();
    let n = count(|| {
        for _ in 0..100 {
            std::hint::black_box(tray.tip_pose(&READY).unwrap());
            tray.jacobian_into(&READY, &mut jacobian).unwrap();
            tray.link_frames_into(&READY, &mut frames).unwrap();
            rate.step(&tray, &READY, &twist, &READY, &mut dq).unwrap();
        }
    });
    assert_eq!(
        n, 0,
        "FK / Jacobian / frames / resolved rate allocated {n} times"
    );
    let n = count(|| {
        ik.solve(&tray, &target, &READY, &mut q).unwrap();
    });
    assert_eq!(n, 0, "IK allocated {n} times");
}
