//! FK∘IK and IK∘FK round trips over 100,000+ seeded random joint vectors and poses.
//!
//! Every solution `ik_all` returns is checked with FK (position ≤ 1e-9 m, rotation ≤ 1e-9 rad,
//! rotation error measured as `2·asin(‖Ra − Rb‖_F / (2√2))`), and must lie within the limits.

mod common;

use common::*;
use gp12_kin::nalgebra::{Isometry3, Translation3};
use gp12_kin::*;

const N: usize = 100_000;
const POS_TOL: f64 = 1e-9;
const ROT_TOL: f64 = 1e-9;

fn check_all(robot: &Gp12, t: &Isometry3<f64>, sols: &IkSolutions) {
    assert!(sols.len() <= MAX_SOLUTIONS);
    for q in sols.iter() {
        assert!(robot.limits.contains(q), "{q:?} out of limits");
        let (dp, dr) = pose_err(&fk(robot, q).unwrap().t_g_ee, t);
        assert!(
            dp <= POS_TOL && dr <= ROT_TOL,
            "solution {q:?}: {dp:e} m, {dr:e} rad"
        );
    }
    // No duplicates.
    for (i, a) in sols.iter().enumerate() {
        for b in &sols.as_slice()[i + 1..] {
            assert!(joint_dist(a, b) > 1e-9, "duplicate {a:?}");
        }
    }
}

/// Random q within limits → FK → IK: every mode returns a solution with the same pose, the
/// all-solutions set contains q, and Nearest with `previous = q` returns q.
fn ik_of_fk(robot: &Gp12, seed: u64) {
    let mut rng = rng(seed);
    let mut counts = [0usize; MAX_SOLUTIONS + 1];
    for _ in 0..N {
        let q = random_joints(robot, &mut rng);
        let t = fk(robot, &q).unwrap().t_g_ee;
        let sols = ik_all(robot, &t).unwrap();
        check_all(robot, &t, &sols);
        counts[sols.len()] += 1;
        assert!(sols.reach_margin <= 1e-12, "{}", sols.reach_margin);
        // q itself must be among the solutions (joint-space comparison is meaningless at the
        // wrist singularity, where only θ4 ± θ6 is defined).
        if q[4].sin().abs() > 1e-6 {
            let best = sols
                .iter()
                .map(|s| joint_dist(s, &q))
                .fold(f64::INFINITY, f64::min);
            assert!(best < 1e-6, "{q:?} not found, nearest at {best:e}");
            let near = ik(robot, &t, &IkRequest::Nearest { previous: q }).unwrap();
            assert!(joint_dist(&near.q, &q) < 1e-6, "{:?} vs {q:?}", near.q);
        }
        for branch in [Branch::BPlusTMinus, Branch::BMinus] {
            let c = ik(
                robot,
                &t,
                &IkRequest::Continuous {
                    branch,
                    previous: Some(q),
                },
            )
            .unwrap();
            let (dp, dr) = pose_err(&fk(robot, &c.q).unwrap().t_g_ee, &t);
            assert!(
                dp <= POS_TOL && dr <= ROT_TOL,
                "{branch:?} {q:?}: {dp:e} {dr:e}"
            );
            assert!(c.reach_margin <= 1e-12);
            match branch {
                Branch::BPlusTMinus => assert!(c.q[4] >= -WRIST_SINGULAR_TOL),
                Branch::BMinus => assert!(c.q[4] <= WRIST_SINGULAR_TOL),
            }
        }
    }
    // The spread DESIGN.md reports (5–36 solutions, mean ≈ 12) for the datasheet limits.
    let total: usize = counts.iter().enumerate().map(|(n, c)| n * c).sum();
    let mean = total as f64 / N as f64;
    let max = counts.iter().rposition(|&c| c > 0).unwrap();
    let min = counts.iter().position(|&c| c > 0).unwrap();
    eprintln!("solutions per pose: min {min}, max {max}, mean {mean:.2}");
    assert!(min >= 1 && max <= 48);
}

#[test]
fn ik_of_fk_datasheet() {
    ik_of_fk(&Gp12::datasheet(), 11);
}

#[test]
fn ik_of_fk_mounted_raffaello_1() {
    ik_of_fk(&mounted(Gp12::raffaello_1()), 12);
}

/// Random pose (position in a box around the robot, uniform rotation) → IK → FK.
fn fk_of_ik(robot: &Gp12, seed: u64) {
    let mut rng = rng(seed);
    let (mut reachable, mut unreachable, mut with_solutions) = (0, 0, 0);
    for _ in 0..N {
        let p = robot.t_g_b
            * gp12_kin::nalgebra::Point3::new(
                rand::Rng::gen_range(&mut rng, -1.8..1.8),
                rand::Rng::gen_range(&mut rng, -1.8..1.8),
                rand::Rng::gen_range(&mut rng, -0.8..2.3),
            );
        let t = Isometry3::from_parts(Translation3::from(p.coords), random_rotation(&mut rng));
        let sols = ik_all(robot, &t).unwrap();
        check_all(robot, &t, &sols);
        if !sols.is_empty() {
            with_solutions += 1;
        }
        let c = ik(
            robot,
            &t,
            &IkRequest::Continuous {
                branch: Branch::BPlusTMinus,
                previous: None,
            },
        )
        .unwrap();
        assert!(c.q.iter().all(|x| x.is_finite()) && c.reach_margin.is_finite());
        // T−: without a previous value θ6 ∈ (−2π, 0].
        assert!(c.q[5] <= 0.0 && c.q[5] > -std::f64::consts::TAU);
        if c.reach_margin <= 0.0 {
            reachable += 1;
            let (dp, dr) = pose_err(&fk(robot, &c.q).unwrap().t_g_ee, &t);
            assert!(dp <= POS_TOL && dr <= ROT_TOL, "{:?}: {dp:e} {dr:e}", c.q);
            assert!(sols.reach_margin <= c.reach_margin);
        } else {
            unreachable += 1;
            // The orientation is still met exactly; the flange is off by at least the margin.
            let f = fk(robot, &c.q).unwrap().t_g_ee;
            let (dp, dr) = pose_err(&f, &t);
            assert!(
                dr <= ROT_TOL && dp >= c.reach_margin - 1e-9,
                "{dp} {}",
                c.reach_margin
            );
        }
        if sols.reach_margin > 0.0 {
            assert!(sols.is_empty());
        }
    }
    eprintln!("{reachable} reachable, {unreachable} unreachable, {with_solutions} with in-limit solutions");
    assert!(reachable > N / 4 && unreachable > N / 20 && with_solutions > N / 10);
}

#[test]
fn fk_of_ik_datasheet() {
    fk_of_ik(&Gp12::datasheet(), 21);
}

#[test]
fn fk_of_ik_mounted_raffaello_2() {
    fk_of_ik(&mounted(Gp12::raffaello_2()), 22);
}

#[test]
fn near_stretched_elbow_round_trip() {
    // θ3 within 1e-7 rad of the stretched value 72.646°: ill-conditioned, still exact in pose.
    let robot = Gp12::datasheet();
    let q3s = (90.0f64 - 0.2f64.atan2(0.64).to_degrees()).to_radians();
    let mut rng = rng(3);
    for k in 0..2_000 {
        let mut q = random_joints(&robot, &mut rng);
        q[2] = q3s + (k as f64 - 1000.0) * 1e-10;
        let t = fk(&robot, &q).unwrap().t_g_ee;
        let sols = ik_all(&robot, &t).unwrap();
        assert!(!sols.is_empty());
        check_all(&robot, &t, &sols);
    }
}

/// The worst FK∘IK errors of every `ik_all` solution and of Nearest (mounted robot, 100,000
/// random in-limit joint vectors, 10% of them within 1e-2 rad of θ5 = 0), printed and bounded.
#[test]
fn worst_round_trip_errors() {
    let robot = mounted(Gp12::raffaello_1());
    let mut rng = rng(77);
    let (mut wp, mut wr, mut wq) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..N {
        let mut q = random_joints(&robot, &mut rng);
        if i % 10 == 0 {
            // Close to (but off) the wrist singularity, where θ4, θ6 are ill-conditioned.
            q[4] = [1e-8, -3e-7, 1e-5, -2e-4, 3e-3, -9e-3][i / 10 % 6];
        }
        let t = fk(&robot, &q).unwrap().t_g_ee;
        for s in ik_all(&robot, &t).unwrap().iter() {
            let (dp, dr) = pose_err(&fk(&robot, s).unwrap().t_g_ee, &t);
            (wp, wr) = (wp.max(dp), wr.max(dr));
        }
        if q[4].sin().abs() > 1e-3 {
            let near = ik(&robot, &t, &IkRequest::Nearest { previous: q }).unwrap();
            wq = wq.max(joint_dist(&near.q, &q));
        }
    }
    eprintln!("worst FK∘IK: {wp:e} m, {wr:e} rad; worst |IK(FK(q)) − q|: {wq:e} rad");
    // Far inside the 1e-9 contract: the pose is reproduced to rounding even next to the
    // wrist singularity (θ4 + θ6 is solved from the well-conditioned entries there).
    assert!(
        wp <= 1e-13 && wr <= 1e-12 && wq <= 1e-9,
        "{wp:e} {wr:e} {wq:e}"
    );
}
