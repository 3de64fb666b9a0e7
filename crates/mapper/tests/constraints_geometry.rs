//! Constraint rows: capsule distances against parry (the oracle), the capsule model against
//! the thesis' joint-point model on simple cases, check_state on hand-built violations, row
//! names and families, and continuity / finite-difference consistency of every row along x
//! on a leg of the embedded mission.

use gp12_kin::{Gp12, Joints};
use nalgebra::Point3;
use raffaello_mapper::constraints::collision::{
    segment_distance_squared, signed_distance, signed_distance_parry, Capsule,
};
use raffaello_mapper::constraints::{
    check_state, constraint_names, family_of, rows_per_sample, CollisionModel, Constraints,
    DistanceBackend, Family, HermiteInterval, JointState, RobotState,
};
use raffaello_mapper::facility::{Facility, Robot};
use raffaello_mapper::leg::Hemisphere;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn robots(f: &Facility) -> [Gp12; 2] {
    f.kinematics(Hemisphere::North)
}

/// Both robots' joint states from their positions and rates.
fn joints(q: [Joints; 2], qdot: [Joints; 2]) -> [JointState; 2] {
    Robot::BOTH.map(|r| JointState {
        q: q[r.index()],
        qdot: qdot[r.index()],
    })
}

fn rand_point(rng: &mut ChaCha8Rng) -> Point3<f64> {
    Point3::new(
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
    )
}

#[test]
fn capsule_distance_matches_parry_contact() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut checked = 0;
    for k in 0..4000 {
        let mut a = Capsule::new(
            rand_point(&mut rng),
            rand_point(&mut rng),
            rng.gen_range(0.0..0.3),
        );
        let b = Capsule::new(
            rand_point(&mut rng),
            rand_point(&mut rng),
            rng.gen_range(0.0..0.3),
        );
        if k % 10 == 0 {
            a.b = a.a; // balls too
        }
        if k % 13 == 0 {
            // parallel segments
            a.b = a.a + (b.b - b.a);
        }
        let seg = segment_distance_squared(&a.a, &a.b, &b.a, &b.b).sqrt();
        let ours = signed_distance(&a, &b);
        let theirs = signed_distance_parry(&a, &b, 10.0).expect("parry answers");
        // Where the axes nearly touch, EPA's penetration depth is a different quantity.
        if seg > 1e-3 {
            assert!(
                // parry's GJK (separated) stops at a relative tolerance ~1e-5; its EPA
                // (penetrating) is coarser.
                (ours - theirs).abs() < if ours > 0.0 { 2e-5 } else { 2e-3 },
                "case {k}: {ours} vs parry {theirs} ({a:?}, {b:?})"
            );
            checked += 1;
        }
        // Brute force: the segment distance is the minimum over dense pairs of points.
        if k < 200 {
            let mut best = f64::INFINITY;
            for i in 0..=60 {
                for j in 0..=60 {
                    let p = a.a + (a.b - a.a) * (i as f64 / 60.0);
                    let q = b.a + (b.b - b.a) * (j as f64 / 60.0);
                    best = best.min((p - q).norm());
                }
            }
            assert!(
                seg <= best + 1e-12 && best - seg < 0.05,
                "case {k}: {seg} vs grid {best}"
            );
            // Exact independent oracle: the distance from a(s) to segment b is convex in s;
            // golden-section search on s with the point-segment distance in closed form.
            let pseg = |p: Point3<f64>| {
                let d = b.b - b.a;
                let t = if d.norm_squared() > 0.0 {
                    ((p - b.a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (p - (b.a + d * t)).norm()
            };
            let g = |s: f64| pseg(a.a + (a.b - a.a) * s);
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for _ in 0..200 {
                let m1 = lo + (hi - lo) * 0.381_966_011_250_105;
                let m2 = lo + (hi - lo) * 0.618_033_988_749_895;
                if g(m1) <= g(m2) {
                    hi = m2;
                } else {
                    lo = m1;
                }
            }
            let exact = g(0.5 * (lo + hi)).min(g(0.0)).min(g(1.0));
            assert!(
                (seg - exact).abs() < 1e-9,
                "case {k}: {seg} vs golden {exact}"
            );
        }
    }
    assert!(checked > 3000);
}

fn zero_radius_facility() -> Facility {
    let mut f = Facility::raffaello();
    for r in &mut f.robots {
        r.base_radius_m = 0.0;
        r.link_radii_m = [0.0; 6];
    }
    f.camera.body_size_m = [0.0; 3];
    f.mockup.body_semi_axes_m = [0.0; 3];
    f
}

/// Two "robots" whose joint points lie on two parallel vertical lines at the same heights:
/// the closest capsule features are the points themselves.
fn parallel_points(dx: f64) -> [[Point3<f64>; 7]; 2] {
    let a = std::array::from_fn(|k| Point3::new(0.5, 0.0, 0.3 + 0.2 * k as f64));
    let b = std::array::from_fn(|k| Point3::new(0.5 + dx, 0.0, 0.3 + 0.2 * k as f64));
    [a, b]
}

fn rr_rows(model: CollisionModel) -> std::ops::Range<usize> {
    let start = (0..rows_per_sample(model))
        .find(|&r| family_of(model, r).map(|f| f.0) == Some(Family::RobotRobot))
        .unwrap();
    let n = if model == CollisionModel::Capsules {
        64
    } else {
        49
    };
    start..start + n
}

#[test]
fn capsule_model_matches_joint_points_on_parallel_arms() {
    let f = zero_radius_facility();
    let q = [0.0; 6];
    for dx in [0.1, 0.25, 0.6] {
        let pts = parallel_points(dx);
        let st = |i: usize| RobotState {
            q: &q,
            qdot: &q,
            reach_margin: -1.0,
            points: &pts[i],
        };
        let mut worst = [0.0; 2];
        for (m, model) in [CollisionModel::JointPoints, CollisionModel::Capsules]
            .into_iter()
            .enumerate()
        {
            let c = Constraints::new(&f, Hemisphere::North, model).unwrap();
            let mut v = vec![0.0; c.rows_per_sample()];
            c.sample_values([st(0), st(1)], DistanceBackend::ClosedForm, &mut v)
                .unwrap();
            let rr = rr_rows(model);
            worst[m] = v[rr].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        }
        // δ_robot − min distance, the min distance being dx in both models.
        assert!(
            (worst[0] - (f.margins.robot_m - dx)).abs() < 1e-12,
            "{worst:?}"
        );
        assert!((worst[1] - worst[0]).abs() < 1e-12, "{worst:?}");
    }
}

#[test]
fn capsule_model_is_never_less_conservative() {
    // With real radii, every capsule row bound is at least as tight as the point rows.
    let f = Facility::raffaello();
    let jp = Constraints::new(&f, Hemisphere::North, CollisionModel::JointPoints).unwrap();
    let cp = Constraints::new(&f, Hemisphere::North, CollisionModel::Capsules).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let q = [0.0; 6];
    for _ in 0..200 {
        let pts: [[Point3<f64>; 7]; 2] = std::array::from_fn(|_| {
            std::array::from_fn(|_| {
                Point3::new(
                    rng.gen_range(0.0..2.0),
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(0.3..2.0),
                )
            })
        });
        let st = |i: usize| RobotState {
            q: &q,
            qdot: &q,
            reach_margin: -1.0,
            points: &pts[i],
        };
        let mut a = vec![0.0; jp.rows_per_sample()];
        let mut b = vec![0.0; cp.rows_per_sample()];
        jp.sample_values([st(0), st(1)], DistanceBackend::ClosedForm, &mut a)
            .unwrap();
        cp.sample_values([st(0), st(1)], DistanceBackend::ClosedForm, &mut b)
            .unwrap();
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (ra, rb2) = (
            rr_rows(CollisionModel::JointPoints),
            rr_rows(CollisionModel::Capsules),
        );
        assert!(max(&b[rb2]) >= max(&a[ra]) - 1e-12);
        // Same per-point rows (walls, ceiling) are tighter by the point radii.
        let names_a = constraint_names(CollisionModel::JointPoints);
        let names_b = constraint_names(CollisionModel::Capsules);
        for (i, n) in names_a.iter().enumerate() {
            if n.contains("wall") || n.starts_with("ceiling") || n.contains("floor") {
                let j = names_b.iter().position(|m| m == n).unwrap();
                assert!(b[j] >= a[i] - 1e-12, "{n}");
            }
        }
    }
}

#[test]
fn names_and_families_are_consistent() {
    for (model, n) in [
        (CollisionModel::JointPoints, 183),
        (CollisionModel::Capsules, 223),
    ] {
        assert_eq!(rows_per_sample(model), n);
        let names = constraint_names(model);
        assert_eq!(names.len(), n);
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), n, "names are unique");
        for (row, name) in names.iter().enumerate() {
            let (fam, _) = family_of(model, row).unwrap();
            assert!(name.starts_with(&fam.label()), "{name} vs {fam}");
        }
        assert!(family_of(model, n).is_none());
    }
    // The thesis' 161 rows + 14 ceiling rows + 8 floor rows (J2-J4, J6 of both robots).
    assert_eq!(rows_per_sample(CollisionModel::JointPoints) - 14 - 8, 161);
}

#[test]
fn check_state_names_the_violations() {
    let f = Facility::raffaello();
    let north = Hemisphere::North;
    // A comfortable pose for each robot: arms folded up, away from each other.
    let q1 = [0.0, -0.3, 0.2, 0.0, -0.8, 0.0];
    let q2 = [0.0, -0.3, 0.2, 0.0, -0.8, 0.0];
    let z = [0.0; 6];
    for model in [CollisionModel::JointPoints, CollisionModel::Capsules] {
        let mut out = Vec::new();
        check_state(&f, north, &joints([q1, q2], [z, z]), model, &mut out).unwrap();
        // Speed: 4.53 − 1 rad/s margin → 3.6 rad/s on S of GP12₂ violates z6[0].
        let mut fast = z;
        fast[0] = 3.6;
        let mut out2 = Vec::new();
        check_state(&f, north, &joints([q1, q2], [z, fast]), model, &mut out2).unwrap();
        let extra: Vec<_> = out2.iter().filter(|v| !out.contains(v)).collect();
        assert_eq!(extra.len(), 1, "{extra:?}");
        assert_eq!(
            extra[0].family,
            Family::Speed {
                robot: Robot::Target
            }
        );
        assert_eq!(extra[0].index, 0);
        assert!((extra[0].value - (3.6 - 4.53 + 1.0)).abs() < 1e-12);
        // S of GP12₁ at 168° > 170° − 5°.
        let mut q = q1;
        q[0] = 168f64.to_radians();
        check_state(&f, north, &joints([q, q2], [z, z]), model, &mut out2).unwrap();
        assert!(out2.iter().any(|v| v.family
            == Family::JointUpper {
                robot: Robot::Camera
            }
            && v.index == 0));
        // A non-finite state is an error, not a panic.
        let bad = [f64::NAN; 6];
        let state = joints([bad, q2], [z, z]);
        assert!(check_state(&f, north, &state, model, &mut out2).is_err());
    }
}

#[test]
fn check_state_agrees_with_the_optimiser_rows() {
    // Same rows from parry (check path) and from the closed form (optimiser path) on random
    // in-limit states.
    let f = Facility::raffaello();
    let rb = robots(&f);
    let c = Constraints::new(&f, Hemisphere::North, CollisionModel::Capsules).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let z = [0.0; 6];
    for _ in 0..100 {
        let q: [[f64; 6]; 2] = std::array::from_fn(|i| {
            std::array::from_fn(|j| rng.gen_range(rb[i].limits.lower[j]..rb[i].limits.upper[j]))
        });
        let p: [[Point3<f64>; 7]; 2] =
            std::array::from_fn(|i| gp12_kin::fk(&rb[i], &q[i]).unwrap().points);
        let st = |i: usize| RobotState {
            q: &q[i],
            qdot: &z,
            reach_margin: -1.0,
            points: &p[i],
        };
        let mut a = vec![0.0; c.rows_per_sample()];
        let mut b = vec![0.0; c.rows_per_sample()];
        c.sample_values([st(0), st(1)], DistanceBackend::ClosedForm, &mut a)
            .unwrap();
        c.sample_values([st(0), st(1)], DistanceBackend::Parry, &mut b)
            .unwrap();
        for (r, (x, y)) in a.iter().zip(&b).enumerate() {
            // Deep overlaps (robots through each other) are where EPA depth differs.
            if *x < 0.2 {
                assert!((x - y).abs() < 2e-5, "row {r}: {x} vs {y}");
            }
        }
    }
}

/// (row, value) of the reported violations, reach rows left out (the checks compute the reach
/// margin from the joint points, the row sets here are given -1).
fn violated_rows(out: &[raffaello_mapper::constraints::Violation]) -> Vec<(usize, f64)> {
    out.iter()
        .filter(|v| !matches!(v.family, Family::Reach { .. }))
        .map(|v| (v.row, v.value))
        .collect()
}

/// (row, value) of the positive rows of a full row vector, reach rows left out.
fn positive_rows(c: &Constraints, rows: &[f64]) -> Vec<(usize, f64)> {
    rows.iter()
        .enumerate()
        .filter(|(r, v)| {
            **v > 0.0 && !matches!(family_of(c.model(), *r), Some((Family::Reach { .. }, _)))
        })
        .map(|(r, v)| (r, *v))
        .collect()
}

#[test]
fn screened_checks_find_exactly_the_unscreened_violations() {
    // The verifier's broad phase must never hide a violation nor change a violated value:
    // on random states (many with the robots, lamp or walls in contact) the violations of
    // the closed-form `check` are the positive rows of the closed-form `sample_values`, values
    // equal; the same for parry's distances.
    let f = Facility::raffaello();
    let rb = robots(&f);
    let c = Constraints::new(&f, Hemisphere::North, CollisionModel::Capsules).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut compared = 0;
    for _ in 0..2000 {
        let q: [[f64; 6]; 2] = std::array::from_fn(|i| {
            std::array::from_fn(|j| rng.gen_range(rb[i].limits.lower[j]..rb[i].limits.upper[j]))
        });
        let qd: [[f64; 6]; 2] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.gen_range(-4.0..4.0)));
        let p: [[Point3<f64>; 7]; 2] =
            std::array::from_fn(|i| gp12_kin::fk(&rb[i], &q[i]).unwrap().points);
        let st = |i: usize| RobotState {
            q: &q[i],
            qdot: &qd[i],
            reach_margin: -1.0,
            points: &p[i],
        };
        let mut full = vec![0.0; c.rows_per_sample()];
        c.sample_values([st(0), st(1)], DistanceBackend::ClosedForm, &mut full)
            .unwrap();
        let mut out = Vec::new();
        c.check(&joints(q, qd), DistanceBackend::ClosedForm, &mut out)
            .unwrap();
        let want = positive_rows(&c, &full);
        assert_eq!(violated_rows(&out), want);
        compared += want.len();
        // The per-sample check (parry behind the same broad phase) against parry on every row.
        let mut parry = vec![0.0; c.rows_per_sample()];
        c.sample_values([st(0), st(1)], DistanceBackend::Parry, &mut parry)
            .unwrap();
        c.check(&joints(q, qd), DistanceBackend::Parry, &mut out)
            .unwrap();
        assert_eq!(violated_rows(&out), positive_rows(&c, &parry));
    }
    // The states do exercise the collision rows.
    assert!(compared > 2000, "{compared}");
}

/// (q, q̇) of both robots at one sample.
type State = [JointState; 2];

/// A converged leg piece of the fixture mission (reachable whole, [`crate::fixtures`]):
/// robots, constraints, sample spacing, states.
fn solved_piece() -> ([Gp12; 2], Constraints, f64, Vec<State>) {
    let (f, legs) = crate::fixtures::setup();
    let mut leg = legs[1].clone();
    leg.samples.truncate(80);
    let s = raffaello_mapper::optimise::legs::SolveSettings::default();
    let o = raffaello_mapper::optimise::legs::solve_one(&f, &leg, &s, "1".into(), None, 0);
    assert_eq!(
        o.status,
        raffaello_mapper::optimise::legs::LegStatus::Converged
    );
    let c = Constraints::new(&f, leg.hemisphere, CollisionModel::Capsules).unwrap();
    let rb = *c.robots();
    let h = leg.samples[1].t - leg.samples[0].t;
    let states = o
        .eval
        .samples
        .iter()
        .map(|s| {
            s.robots.map(|r| JointState {
                q: r.q,
                qdot: r.qdot,
            })
        })
        .collect();
    (rb, c, h, states)
}

/// Whether any of 600 states sampled along the interval violates a row.
fn dense_violation(c: &Constraints, a: &State, b: &State, h: f64) -> bool {
    let mut out = Vec::new();
    let interval = HermiteInterval::new(*a, *b, h);
    (0..=600).any(|k| {
        let s = k as f64 / 600.0;
        c.check(&interval.at(s), DistanceBackend::ClosedForm, &mut out)
            .unwrap();
        !out.is_empty()
    })
}

#[test]
fn certified_intervals_have_no_violation_at_any_sampled_instant() {
    // The intervals of a converged plan piece, and the same intervals with their end rates
    // perturbed (so that joints overshoot, speed up or swing towards the limits): whenever
    // `certify_interval` proves one, 600 states sampled along it have no violation; it
    // proves most intervals of the plan itself; and it refuses every perturbed interval the
    // sampling finds violated.
    let (_, c, h, states) = solved_piece();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut proved_plan, mut proved, mut violated) = (0, 0, 0);
    let cert = |a: &State, b: &State| {
        c.certify_interval(&HermiteInterval::new(*a, *b, h))
            .unwrap()
    };
    for w in states.windows(2) {
        if cert(&w[0], &w[1]) {
            proved_plan += 1;
            assert!(!dense_violation(&c, &w[0], &w[1], h));
        }
        for scale in [0.005, 0.05, 0.3, 2.0] {
            let mut a = w[0];
            let mut b = w[1];
            for r in 0..2 {
                for j in 0..6 {
                    a[r].qdot[j] += rng.gen_range(-scale..scale);
                    b[r].qdot[j] += rng.gen_range(-scale..scale);
                }
            }
            let ok = cert(&a, &b);
            let bad = dense_violation(&c, &a, &b, h);
            assert!(!(ok && bad), "a certified interval violates");
            proved += usize::from(ok);
            violated += usize::from(bad);
        }
    }
    let n = states.len() - 1;
    eprintln!("plan: {proved_plan} of {n} proved; perturbed: {proved} proved, {violated} violated");
    assert!(proved_plan * 2 > n, "{proved_plan} of {n}");
    assert!(proved > 0 && violated > 0, "{proved} {violated}");
}

#[test]
fn certification_sees_a_joint_overshoot_between_samples() {
    // A proved interval of the plan, with GP12₂'s B-axis rates changed so that the cubic
    // swings past the upper limit and back between two in-limit ends: refused, and the
    // sampled states confirm the violation.
    let (rb, c, h, states) = solved_piece();
    let (mut a, mut b) = (states[10], states[11]);
    let r = Robot::Target.index();
    let room = rb[r].limits.upper[4] - a[r].q[4];
    // Peak of the cubic with rates +v, −v and equal ends ≈ q + h v / 4.
    let v = 4.0 * (room + 0.05) / h;
    b[r].q[4] = a[r].q[4];
    a[r].qdot[4] = v;
    b[r].qdot[4] = -v;
    assert!(!c.certify_interval(&HermiteInterval::new(a, b, h)).unwrap());
    assert!(dense_violation(&c, &a, &b, h));
}
