//! Transfers between legs (`session::plan_transfer`): straight when free, a detour when the
//! line is blocked, rest to rest within the speed and acceleration limits, the face swap as a
//! hold, the same for any thread count, and a transfer for every gap of the default run. The
//! checks are the test's own: the limits are recomputed from the facility, and every motion is
//! re-checked with `check_motion` on constraints the test sets up itself.

use raffaello_mapper::constraints::{
    check_motion, CollisionModel, Constraints, DistanceBackend, JointState, TimedState,
};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::leg::Hemisphere;
use raffaello_mapper::mission::itokawa;
use raffaello_mapper::run::{self, MapSettings};
use raffaello_mapper::session::{
    gap_needed_s, plan_transfer, plan_transfers, Route, Transfer, TransferError, TransferSettings,
    PARK,
};

type Config = [[f64; 6]; 2];

fn deg(a: f64) -> f64 {
    a.to_radians()
}

/// GP12₂ still, reaching towards GP12₁; GP12₁ swings S from +60° to −60° with its arm out
/// (L 20°): the straight line sweeps GP12₁'s arm through GP12₂'s.
fn crossing() -> (Config, Config) {
    let target = [0.0, 0.0, 0.0, 0.0, deg(-30.0), 0.0];
    let camera = |s: f64| [deg(s), deg(20.0), 0.0, 0.0, deg(-30.0), 0.0];
    ([camera(60.0), target], [camera(-60.0), target])
}

/// The rows `q` violates at rest, on constraints set up here.
fn violations_at_rest(f: &Facility, h: Hemisphere, q: &Config) -> usize {
    let c = Constraints::new(f, h, CollisionModel::default()).unwrap();
    let mut out = Vec::new();
    c.check(
        &q.map(|q| JointState { q, qdot: [0.0; 6] }),
        DistanceBackend::Parry,
        &mut out,
    )
    .unwrap();
    out.len()
}

/// `check_motion` re-run on the transfer: before the hold with the old face, from the hold on
/// with the new one; the violations found.
fn recheck(f: &Facility, t: &Transfer) -> usize {
    let run = |h, s: &[TimedState]| {
        let c = Constraints::new(f, h, CollisionModel::default()).unwrap();
        check_motion(&c, s, 250.0).unwrap().violations.len()
    };
    match t.hold {
        None => run(t.from, &t.states),
        Some(i) => run(t.from, &t.states[..=i + 1]) + run(t.to, &t.states[i..]),
    }
}

/// Starts at rest at `a`, ends at rest at `b` (rates exactly zero), strictly increasing times
/// from 0.
fn assert_rest_to_rest(t: &Transfer, a: &Config, b: &Config) {
    let (first, last) = (t.states.first().unwrap(), t.states.last().unwrap());
    assert_eq!(first.ns, 0);
    assert_eq!((&first.q, &last.q), (a, b));
    assert_eq!(first.qdot, [[0.0; 6]; 2]);
    assert_eq!(last.qdot, [[0.0; 6]; 2]);
    assert!(t.states.windows(2).all(|w| w[1].ns > w[0].ns));
}

/// Speeds at every state within min(0.5 · speed, speed − δ_θ̇) of the facility, and the
/// acceleration between consecutive states (change of rate over the interval) within the
/// facility's limits; returns the largest fractions of both limits.
fn assert_within_limits(f: &Facility, t: &Transfer) -> (f64, f64) {
    let (mut v_max, mut a_max) = (0.0f64, 0.0f64);
    for (r, mount) in f.robots.iter().enumerate() {
        for (j, &a_lim) in mount.accel_rad_s2.iter().enumerate() {
            let v_lim =
                (0.5 * mount.speed_rad_s[j]).min(mount.speed_rad_s[j] - f.margins.theta_dot_rad_s);
            for s in &t.states {
                v_max = v_max.max(s.qdot[r][j].abs() / v_lim);
            }
            for w in t.states.windows(2) {
                let h = (w[1].ns - w[0].ns) as f64 * 1e-9;
                a_max = a_max.max((w[1].qdot[r][j] - w[0].qdot[r][j]).abs() / h / a_lim);
            }
        }
    }
    assert!(v_max <= 1.0 + 1e-12, "speed at {v_max} of the limit");
    assert!(a_max <= 1.0 + 1e-9, "acceleration at {a_max} of the limit");
    (v_max, a_max)
}

#[test]
fn a_free_transfer_is_the_straight_line() {
    let f = Facility::raffaello();
    let h = Hemisphere::North;
    let a = PARK;
    let mut b = PARK;
    b[0][0] += deg(20.0);
    b[0][2] -= deg(15.0);
    b[1][1] += deg(10.0);
    b[1][5] -= deg(90.0);
    let t = plan_transfer(&f, (h, a), (h, b), &TransferSettings::default()).unwrap();
    assert_eq!(t.routes, vec![Route::Straight]);
    assert_eq!(t.waypoints, vec![a, b]);
    assert_eq!(t.hold, None);
    assert_rest_to_rest(&t, &a, &b);
    let (v, acc) = assert_within_limits(&f, &t);
    // The time scaling uses the limits: one of them is nearly reached.
    assert!(v.max(acc) > 0.8, "{v} {acc}");
    assert_eq!(recheck(&f, &t), 0);
    // Every written state lies on the segment a → b, in order: q − a = λ (b − a) with λ
    // non-decreasing in [0, 1], and the rates are along the segment too.
    let d: Vec<f64> = (0..12).map(|k| b[k / 6][k % 6] - a[k / 6][k % 6]).collect();
    let big = (0..12)
        .max_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()))
        .unwrap();
    let mut last = 0.0;
    for s in &t.states {
        let x = |k: usize| s.q[k / 6][k % 6] - a[k / 6][k % 6];
        let lambda = x(big) / d[big];
        assert!((last..=1.0).contains(&lambda), "{lambda}");
        last = lambda;
        let mu = s.qdot[big / 6][big % 6] / d[big];
        for (k, dk) in d.iter().enumerate() {
            assert!(
                (x(k) - lambda * dk).abs() < 1e-12,
                "off the line at joint {k}"
            );
            assert!((s.qdot[k / 6][k % 6] - mu * dk).abs() < 1e-12);
        }
    }
}

#[test]
fn a_line_through_the_other_robot_gets_a_detour_that_passes() {
    let f = Facility::raffaello();
    let h = Hemisphere::North;
    let (a, b) = crossing();
    assert_eq!(violations_at_rest(&f, h, &a), 0);
    assert_eq!(violations_at_rest(&f, h, &b), 0);
    // The straight line is blocked: its middle puts GP12₁'s arm into GP12₂.
    let mid: Config = std::array::from_fn(|r| std::array::from_fn(|j| 0.5 * (a[r][j] + b[r][j])));
    assert!(violations_at_rest(&f, h, &mid) > 0);
    let t = plan_transfer(&f, (h, a), (h, b), &TransferSettings::default()).unwrap();
    assert_ne!(t.routes, vec![Route::Straight]);
    assert!(t.waypoints.len() > 2, "{:?}", t.waypoints);
    assert_rest_to_rest(&t, &a, &b);
    assert_within_limits(&f, &t);
    assert_eq!(recheck(&f, &t), 0);
    // Every waypoint is a stop: the rates are zero there.
    for w in &t.waypoints {
        let s = t
            .states
            .iter()
            .find(|s| &s.q == w)
            .expect("waypoint in the states");
        assert_eq!(s.qdot, [[0.0; 6]; 2]);
    }
}

#[test]
fn a_hemisphere_change_holds_at_the_park_configuration_and_swaps_the_face_there() {
    let f = Facility::raffaello();
    let settings = TransferSettings::default();
    let (a, _) = crossing();
    let mut b = PARK;
    b[0][0] += deg(30.0);
    b[1][0] -= deg(15.0);
    let t = plan_transfer(
        &f,
        (Hemisphere::North, a),
        (Hemisphere::South, b),
        &settings,
    )
    .unwrap();
    let i = t.hold.expect("a hold");
    let (h0, h1) = (&t.states[i], &t.states[i + 1]);
    assert_eq!((h0.q, h1.q), (PARK, PARK));
    assert_eq!((h0.qdot, h1.qdot), ([[0.0; 6]; 2], [[0.0; 6]; 2]));
    assert_eq!(h1.ns - h0.ns, 120_000_000_000);
    assert_eq!(t.routes.len(), 2);
    assert_rest_to_rest(&t, &a, &b);
    assert_within_limits(&f, &t);
    assert_eq!(recheck(&f, &t), 0);
    assert!(t.duration_s() > 120.0);
    // The park configuration is where a person reaches the mock-up: its centre 0.9–1.4 m
    // above the floor with either face, and the robots at rest clear of each other and the
    // room with either face.
    for h in [Hemisphere::North, Hemisphere::South] {
        assert_eq!(violations_at_rest(&f, h, &PARK), 0, "{h:?}");
        let robot = f.robot(raffaello_mapper::facility::Robot::Target, h);
        let ee = gp12_kin::fk(&robot, &PARK[1])
            .unwrap()
            .t_g_ee
            .translation
            .vector;
        let height = ee.z - f.room.floor_z;
        assert!((0.9..1.4).contains(&height), "{h:?}: {height}");
    }
    // No change, no hold.
    let same = plan_transfer(
        &f,
        (Hemisphere::South, PARK),
        (Hemisphere::South, b),
        &settings,
    )
    .unwrap();
    assert_eq!(same.hold, None);
}

#[test]
fn transfers_are_the_same_for_any_thread_count() {
    let f = Facility::raffaello();
    let (a, b) = crossing();
    let plan = || {
        (
            plan_transfer(
                &f,
                (Hemisphere::North, a),
                (Hemisphere::North, b),
                &TransferSettings::default(),
            )
            .unwrap(),
            plan_transfer(
                &f,
                (Hemisphere::North, a),
                (Hemisphere::South, b),
                &TransferSettings::default(),
            )
            .unwrap(),
        )
    };
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(plan);
    let two = pool(2).install(plan);
    assert_eq!(one, two);
    assert!(
        matches!(one.0.routes[0], Route::Searched { .. }),
        "{:?}",
        one.0.routes
    );
}

#[test]
fn what_cannot_be_flown_is_a_typed_error() {
    let f = Facility::raffaello();
    let h = Hemisphere::North;
    let (a, b) = crossing();
    let mid: Config = std::array::from_fn(|r| std::array::from_fn(|j| 0.5 * (a[r][j] + b[r][j])));
    let s = TransferSettings::default();
    assert!(matches!(
        plan_transfer(&f, (h, a), (h, mid), &s),
        Err(TransferError::Configuration { which: "end", .. })
    ));
    assert!(matches!(
        plan_transfer(&f, (h, mid), (h, b), &s),
        Err(TransferError::Configuration { which: "start", .. })
    ));
    let bad_park = TransferSettings {
        park: mid,
        ..TransferSettings::default()
    };
    assert!(matches!(
        plan_transfer(&f, (h, a), (Hemisphere::South, b), &bad_park),
        Err(TransferError::Configuration { which: "park", .. })
    ));
    // No search: the blocked line and the fixed detours fail, so no route.
    let no_search = TransferSettings {
        max_iterations: 0,
        ..TransferSettings::default()
    };
    assert!(matches!(
        plan_transfer(&f, (h, a), (h, b), &no_search),
        Err(TransferError::NoRoute { .. })
    ));
    for bad in [
        TransferSettings {
            speed_fraction: 0.0,
            ..TransferSettings::default()
        },
        TransferSettings {
            sample_period_s: 0.0,
            ..TransferSettings::default()
        },
    ] {
        assert!(matches!(
            plan_transfer(&f, (h, a), (h, b), &bad),
            Err(TransferError::Settings(_))
        ));
    }
}

#[test]
fn every_gap_of_the_default_run_gets_a_transfer_that_passes() {
    // From the rest after each leg's ramp-out to the rest before the next leg's ramp-in.
    let f = Facility::raffaello();
    let run = run::map(itokawa::mission(), &f, &MapSettings::for_facility(&f), None).unwrap();
    let legs: Vec<_> = run
        .plan
        .legs
        .iter()
        .map(|l| (l.summary.hemisphere, l.session.clone()))
        .collect();
    assert!(legs.len() >= 2);
    let transfers = plan_transfers(&run.facility, &legs, &TransferSettings::default());
    assert_eq!(transfers.len(), legs.len() - 1);
    let (mut changes, mut detours, mut longest) = (0, 0, 0.0f64);
    for (k, t) in transfers.iter().enumerate() {
        let t = t.as_ref().unwrap_or_else(|e| panic!("gap {k}: {e}"));
        let ((ha, before), (hb, after)) = (&legs[k], &legs[k + 1]);
        assert_rest_to_rest(t, &before.rest_after(), &after.rest_before());
        assert_within_limits(&run.facility, t);
        assert_eq!(recheck(&run.facility, t), 0, "gap {k}");
        assert_eq!(t.hold.is_some(), ha != hb);
        changes += usize::from(ha != hb);
        detours += usize::from(t.routes.iter().any(|r| *r != Route::Straight));
        let need = gap_needed_s(before, t, after);
        let ramps = (before.ramp_out.duration_ns + after.ramp_in.duration_ns) as f64 * 1e-9;
        assert!((need - ramps - t.duration_s()).abs() < 1e-9);
        longest = longest.max(need);
    }
    assert!(changes > 0, "the default run changes hemisphere");
    // The face swaps hold 120 s: those gaps need more than the default 10 s.
    assert!(longest > 120.0, "{longest} {detours}");
}
