//! The default `waiter plan` (plywood block, 0.4 m along base +y from the
//! ready pose), replayed independently of the pipeline: joint positions
//! integrated here from the commands alone, the tray pose from the `k`
//! crate's forward kinematics (another implementation), every check of the
//! verification recomputed, and the payload rocked on the realised motion.

use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;
use waiter_mintime::{minimum_time, Request};
use waiter_stability::{simulate, LimitSettings, RockingSettings, Verdict, PAPER_GRAVITY};

const PANDA_URDF_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda/panda.urdf");
const DQ_MAX: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
const DDQ_MAX: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];
const DDDQ_MAX: [f64; 7] = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0];
const Q_MIN: [f64; 7] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
const Q_MAX: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];

#[test]
fn default_plan_passes_an_independent_replay() {
    let robot = Robot::panda().unwrap();
    let request = PlanRequest::paper_default().unwrap();
    let plan = plan(&robot, &request, &PlanSettings::default()).unwrap();
    let dt = 0.001;
    let ticks = plan.ticks();

    // The profile the plan should follow, planned here from the payload's limits.
    let limits = request
        .payload
        .limits([1.0, 0.0], &LimitSettings::default())
        .unwrap()
        .limits;
    assert!(
        (limits.speed_up - 0.7 * 0.8597).abs() < 3e-4
            && (limits.braking - 0.7 * 0.5606).abs() < 3e-4
    );
    let profile = minimum_time(&Request::jerk_limited(
        0.4,
        0.3,
        limits.speed_up,
        limits.braking,
        9.0,
    ))
    .unwrap()
    .profile;
    let steps = (profile.duration() / dt).ceil() as usize;
    let stretch = profile.duration() / (steps as f64 * dt);
    assert_eq!(
        ticks,
        steps + 3,
        "the rest command, the profile's whole ticks, and the two rest commands"
    );
    assert!((plan.duration() - (ticks - 1) as f64 * dt).abs() < 1e-12);

    let k_chain = k::Chain::<f64>::from_urdf_file(PANDA_URDF_PATH).unwrap();
    let arm = k::SerialChain::from_end(k_chain.find("panda_tray_joint").unwrap());
    let mut q: Vec<f64> = waiter_kinematics::READY.to_vec();
    arm.set_joint_positions(&q).unwrap();
    let start = arm.end_transform();
    let (p0, r0) = (start.translation.vector, start.rotation);
    let (mut prev_dq, mut prev_ddq) = ([0.0; 7], [0.0; 7]);
    let (mut worst_position, mut worst_orientation) = (0.0f64, 0.0f64);
    let mut ys = Vec::with_capacity(ticks + 1);
    for tick in 0..=ticks {
        for i in 0..7 {
            assert!(
                q[i] > Q_MIN[i] && q[i] < Q_MAX[i],
                "joint {} at tick {tick}",
                i + 1
            );
        }
        arm.set_joint_positions_unchecked(&q);
        let pose = arm.end_transform();
        // The profile starts at tick 1, after the command at rest.
        let t = (tick.saturating_sub(1).min(steps) as f64 * dt * stretch).min(profile.duration());
        let s = profile.state_at(t).position();
        let p = pose.translation.vector;
        let error = ((p.x - p0.x).powi(2) + (p.y - p0.y - s).powi(2) + (p.z - p0.z).powi(2)).sqrt();
        worst_position = worst_position.max(error);
        worst_orientation = worst_orientation.max(pose.rotation.angle_to(&r0));
        ys.push(p.y);
        if tick == ticks {
            break;
        }
        let dq = plan.velocity(tick);
        if tick > 0 {
            // The stream's positions are what the commands integrate to.
            for (stored, replayed) in plan.position(tick).iter().zip(&q) {
                assert!((stored - replayed).abs() < 1e-12);
            }
        }
        for i in 0..7 {
            let ddq = (dq[i] - prev_dq[i]) / dt;
            let dddq = (ddq - prev_ddq[i]) / dt;
            assert!(dq[i].abs() <= DQ_MAX[i], "dq{} tick {tick}", i + 1);
            assert!(ddq.abs() <= DDQ_MAX[i], "ddq{} tick {tick}", i + 1);
            assert!(dddq.abs() <= DDDQ_MAX[i], "dddq{} tick {tick}", i + 1);
            if tick == 0 || tick + 1 == ticks {
                assert_eq!(dq[i], 0.0);
                assert_eq!(ddq, 0.0);
            }
            prev_dq[i] = dq[i];
            prev_ddq[i] = ddq;
            q[i] += dq[i] * dt;
        }
    }
    println!(
        "replay: {ticks} ticks, tray error {worst_position:.2e} m, {worst_orientation:.2e} rad"
    );
    assert!(worst_position <= 5e-4, "{worst_position}");
    assert!(
        worst_orientation <= 0.1f64.to_radians(),
        "{worst_orientation}"
    );
    // Far inside the tolerances in fact:
    assert!(worst_position < 1e-6 && worst_orientation < 1e-5);
    let accel: Vec<f64> = (1..ys.len() - 1)
        .map(|k| (ys[k + 1] - 2.0 * ys[k] + ys[k - 1]) / (dt * dt))
        .collect();
    let (max_a, max_d) = accel
        .iter()
        .fold((0.0f64, 0.0f64), |(a, d), &x| (a.max(x), d.max(-x)));
    assert!(
        max_a <= limits.speed_up * 1.01 && max_d <= limits.braking * 1.01,
        "{max_a} {max_d}"
    );
    assert!(
        max_a > 0.99 * limits.speed_up && max_d > 0.99 * limits.braking,
        "the caps are used"
    );
    let block = request
        .payload
        .rocking_block([1.0, 0.0], PAPER_GRAVITY)
        .unwrap();
    let outcome = simulate(
        &block,
        |t| accel[((t / dt) as usize).min(accel.len() - 1)],
        ticks as f64 * dt,
        &RockingSettings::default(),
    )
    .unwrap();
    assert_eq!(outcome.verdict, Verdict::Stable);
    assert_eq!(plan.verification.payload, Verdict::Stable);
    assert!((plan.verification.max_position_error_m - worst_position).abs() < 1e-9);
}
