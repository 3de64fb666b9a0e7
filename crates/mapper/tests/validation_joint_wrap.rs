//! A T axis (joint 6, ±455°) that wraps by a full turn between two consecutive plan samples:
//! is it caught by the path `raffaello-map verify` runs (`raffaello_mapper::verify`:
//! `Constraints::check` with parry's distances at every sample, cubic Hermite interpolation of
//! (q, q̇) between samples at the controller rate and `Constraints::check` with the closed-form
//! distances on every interpolated state)?
//!
//! The continuous IK (`IkRequest::Continuous`) takes the 2π turn of θ6 nearest the previous
//! one *within the limits*, so when the tracked T angle would pass ±455° it jumps by a turn:
//! every sample still has the commanded pose (FK is 2π-periodic) and in-limit joints, and the
//! IVK rates stay smooth. Findings (asserted below):
//!
//! - the sample checks see nothing (rates are the IVK's, joints are in their limits);
//! - between samples, the Hermite interpolant of a jump Δq = 2π with rates q̇ ≈ 0 peaks at
//!   `1.5 Δq / h` = 6.28 rad/s for the default spacing h = 1.5 s (90 s mission step,
//!   δ_T = 1/60), below the T-axis limit 700°/s = 12.2 rad/s less the 1 rad/s margin: **not
//!   caught**; it is caught only when h < 1.5 · 2π / 11.2 rad/s = 0.84 s;
//! - the mapper core used to produce such wraps on the embedded mission at reachable x; it
//!   now keeps the R and T axes on the turn nearest the previous sample (`core::keep_turn`),
//!   so an overrun shows as a joint-limit violation instead (second test);
//! - what does catch it: the robotics validation (`integrated_vs_ik_rad` ≈ 2π,
//!   `qdot_vs_central_rad_s` ≈ π/h), `core::max_joint_step` ≈ 2π, and the trapezoid
//!   consistency of consecutive samples `|Δq − h (q̇_k + q̇_{k+1})/2|` (≈ 2π against
//!   ~1e-6 rad for a consistent plan), which `raffaello-map verify` now checks for every pair
//!   of consecutive samples (its `joint step` rows; e2e-tested in tests/cli_map.rs).

use raffaello_mapper::constraints::{
    hermite_state as hermite, CollisionModel, Constraints, DistanceBackend, Family, JointState,
};
use raffaello_mapper::facility::{Facility, Robot};
use raffaello_mapper::leg::{Hemisphere, Leg};
use raffaello_mapper::mapping::eval::LegEval;
use raffaello_mapper::mapping::{max_joint_step, MapperCore};
use raffaello_mapper::optimise::legs::downsample_indices;
use raffaello_mapper::placement::X;
use raffaello_mapper::validation::validate_leg;

const T_AXIS: usize = 5;
const TAU: f64 = core::f64::consts::TAU;

fn setup() -> (Facility, Vec<Leg>) {
    crate::fixtures::setup()
}

/// What the verifier's checks report for a joint plan.
#[derive(Debug, Default)]
struct Verified {
    /// Speed (z5/z6) violations at the samples.
    speed_at_samples: usize,
    /// Joint-limit (z1–z4) violations at the samples.
    limits_at_samples: usize,
    /// Speed violations of the interpolated states.
    speed_between: usize,
    /// Largest interpolated |q̇| of the T axis, per robot, rad/s.
    max_t_speed_between: [f64; 2],
    /// States checked.
    states: usize,
}

/// The loop of `verify::verify_plan` for one leg on `hemisphere`, at `rate` Hz, every
/// controller instant sampled.
fn verify(f: &Facility, hemisphere: Hemisphere, eval: &LegEval, rate: f64) -> Verified {
    let c = Constraints::new(f, hemisphere, CollisionModel::default()).expect("constraints");
    let dt = 1.0 / rate;
    let mut v = Verified::default();
    let mut out = Vec::new();
    let speed = |o: &[raffaello_mapper::constraints::Violation]| {
        o.iter()
            .filter(|x| matches!(x.family, Family::Speed { .. }))
            .count()
    };
    for (k, a) in eval.samples.iter().enumerate() {
        let state = a.robots.map(|r| JointState {
            q: r.q,
            qdot: r.qdot,
        });
        c.check(&state, DistanceBackend::Parry, &mut out)
            .expect("check");
        v.states += 1;
        v.speed_at_samples += speed(&out);
        v.limits_at_samples += out
            .iter()
            .filter(|x| {
                matches!(
                    x.family,
                    Family::JointUpper { .. } | Family::JointLower { .. }
                )
            })
            .count();
        let Some(b) = eval.samples.get(k + 1) else {
            continue;
        };
        let span = b.t - a.t;
        let mut j = 1;
        while a.t + j as f64 * dt < b.t - 1e-9 {
            let frac = j as f64 * dt / span;
            let mut state = [JointState::default(); 2];
            for robot in Robot::BOTH {
                let (ar, br) = (a.robot(robot), b.robot(robot));
                let r = robot.index();
                let (q, qdot) = hermite(&ar.q, &ar.qdot, &br.q, &br.qdot, span, frac);
                state[r] = JointState { q, qdot };
                v.max_t_speed_between[r] = v.max_t_speed_between[r].max(qdot[T_AXIS].abs());
            }
            c.check(&state, DistanceBackend::ClosedForm, &mut out)
                .expect("check");
            v.speed_between += speed(&out);
            v.states += 1;
            j += 1;
        }
    }
    v
}

/// The samples `k − 4 ..= k + 5` of an evaluation (the verifier is per sample interval, so a
/// window around a wrap at interval k → k + 1 is enough and keeps the test fast).
fn window(eval: &LegEval, k: usize) -> LegEval {
    let a = k.saturating_sub(4);
    let b = (k + 6).min(eval.samples.len());
    LegEval {
        x: eval.x,
        samples: eval.samples[a..b].to_vec(),
    }
}

/// Per robot: max over consecutive samples and joints of `|Δq − h (q̇_k + q̇_{k+1})/2|`, rad.
fn trapezoid_residual(eval: &LegEval) -> [f64; 2] {
    let mut out = [0.0_f64; 2];
    for w in eval.samples.windows(2) {
        let h = w[1].t - w[0].t;
        for (r, o) in out.iter_mut().enumerate() {
            let (a, b) = (&w[0].robots[r], &w[1].robots[r]);
            for j in 0..6 {
                let res = b.q[j] - a.q[j] - 0.5 * h * (a.qdot[j] + b.qdot[j]);
                *o = o.max(res.abs());
            }
        }
    }
    out
}

/// A wrap-free evaluation of `leg` at a reachable x (deterministic scan, x₂ = 0).
fn clean_eval(f: &Facility, leg: &Leg) -> Option<LegEval> {
    let core = MapperCore::new(f, leg).ok()?;
    let idx = downsample_indices(leg.samples.len(), 50);
    let mut out = LegEval::default();
    for k in 0..24 {
        for x3 in [0.5, 0.35, 0.65, 0.8] {
            let x: X = [k as f64 * TAU / 24.0, 0.0, x3];
            core.evaluate(&x, idx.as_deref(), &mut out).ok()?;
            let ok = |e: &LegEval| {
                e.samples
                    .iter()
                    .all(|s| s.robots.iter().all(|r| r.reach_margin < -0.05 && !r.damped))
                    && max_joint_step(e).iter().all(|&d| d < 0.5)
            };
            if ok(&out) {
                core.evaluate(&x, None, &mut out).ok()?;
                if ok(&out) {
                    return Some(out);
                }
            }
        }
    }
    None
}

#[test]
fn full_turn_of_the_t_axis_between_samples_passes_the_verifier_speed_check() {
    let (f, ls) = setup();
    let leg = &ls[0];
    let core = MapperCore::new(&f, leg).unwrap();
    let robots = *core.robots();
    let clean = clean_eval(&f, leg).expect("a reachable wrap-free x for leg 0");
    let n = clean.samples.len();
    let h = clean.samples[1].t - clean.samples[0].t;
    assert_eq!(h, 1.5, "default sample spacing: 90 s · δ_T = 1/60");

    // GP12₂'s T axis wraps by a turn at the middle sample: from there on θ6 ∓ 2π (the sign
    // that keeps every shifted value in the limits, as the continuous IK would pick).
    let r = Robot::Target.index();
    let lim = robots[r].limits;
    let k0 = n / 2;
    let tail: Vec<f64> = clean.samples[k0..]
        .iter()
        .map(|s| s.robots[r].q[T_AXIS])
        .collect();
    let (lo, hi) = tail
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &q| {
            (a.min(q), b.max(q))
        });
    let shift = if lo - TAU >= lim.lower[T_AXIS] {
        -TAU
    } else {
        assert!(hi + TAU <= lim.upper[T_AXIS]);
        TAU
    };
    let mut wrapped = clean.clone();
    for s in &mut wrapped.samples[k0..] {
        s.robots[r].q[T_AXIS] += shift;
    }

    // Every sample still reaches the commanded pose, with the T axis in its limits.
    let rep_clean = validate_leg(&f, leg, &clean);
    let rep = validate_leg(&f, leg, &wrapped);
    assert!(rep.target_frame.position_rel < 1e-12, "{rep:#?}");
    assert!(rep.robotics[r].pose_rotation_rad < 1e-12);
    for s in &wrapped.samples {
        let q = s.robots[r].q[T_AXIS];
        assert!(
            lim.lower[T_AXIS] <= q && q <= lim.upper[T_AXIS],
            "in limits"
        );
    }

    // The verifier path at the default 250 Hz.
    let v_clean = verify(&f, leg.hemisphere, &window(&clean, k0 - 1), 250.0);
    let v = verify(&f, leg.hemisphere, &window(&wrapped, k0 - 1), 250.0);
    assert_eq!(v.states, v_clean.states);
    assert_eq!(v.limits_at_samples, v_clean.limits_at_samples);
    assert_eq!(v.speed_at_samples, 0, "the IVK rates are smooth: {v:?}");
    // The interpolated T speed peaks at ≈ 1.5 · 2π / h = 2π rad/s across the wrap …
    let peak = v.max_t_speed_between[r];
    assert!((peak - 1.5 * TAU / h).abs() < 0.05, "{v:?}");
    // … below the limit less the margin: the wrap is NOT reported.
    let allowed = lim.speed[T_AXIS] - f.margins.theta_dot_rad_s;
    assert!(peak < allowed, "{peak} vs {allowed}");
    assert_eq!(
        v.speed_between, v_clean.speed_between,
        "if this fails the verifier now catches a full T-axis turn at h = 1.5 s: update this \
         test and the report ({v:?})"
    );

    // The same plan with the samples 3× closer (h = 0.5 s): then the speed check reports it.
    let mut fast = window(&wrapped, k0 - 1);
    for s in &mut fast.samples {
        s.t /= 3.0;
        for rs in &mut s.robots {
            for qd in &mut rs.qdot {
                *qd *= 3.0;
            }
        }
    }
    let mut fast_clean = window(&clean, k0 - 1);
    for s in &mut fast_clean.samples {
        s.t /= 3.0;
        for rs in &mut s.robots {
            for qd in &mut rs.qdot {
                *qd *= 3.0;
            }
        }
    }
    let vf = verify(&f, leg.hemisphere, &fast, 250.0);
    let vf_clean = verify(&f, leg.hemisphere, &fast_clean, 250.0);
    assert!(vf.speed_between > vf_clean.speed_between, "{vf:?}");
    assert!(vf.max_t_speed_between[r] > allowed);

    // What does catch it at h = 1.5 s.
    let e = &rep.robotics[r];
    let e_clean = &rep_clean.robotics[r];
    assert!(e.integrated_vs_ik_rad[T_AXIS] > 6.0, "{e:#?}");
    assert!(e_clean.integrated_vs_ik_rad[T_AXIS] < 1e-3, "{e_clean:#?}");
    assert!(e.qdot_vs_central_rad_s[T_AXIS] > 0.9 * core::f64::consts::PI / h);
    assert!(max_joint_step(&wrapped)[r] > 6.0);
    assert!(max_joint_step(&clean)[r] < 0.5);
    let res = trapezoid_residual(&wrapped);
    let res_clean = trapezoid_residual(&clean);
    assert!(res[r] > 6.0 && res_clean[r] < 1e-4, "{res:?} {res_clean:?}");
    eprintln!(
        "h = {h} s: T-axis wrap of GP12_2, interpolated peak {peak:.3} rad/s < allowed \
         {allowed:.3}; speed violations {} (clean {}); at h = 0.5 s {} (clean {}), peak {:.3}; \
         integrated IVK vs IK {:.3} rad (clean {:.1e}); trapezoid residual {:.3} (clean {:.1e})",
        v.speed_between,
        v_clean.speed_between,
        vf.speed_between,
        vf_clean.speed_between,
        vf.max_t_speed_between[r],
        e.integrated_vs_ik_rad[T_AXIS],
        e_clean.integrated_vs_ik_rad[T_AXIS],
        res[r],
        res_clean[r]
    );
}

#[test]
fn the_mapper_core_keeps_the_wrist_axes_on_their_turn() {
    // The deterministic scan (x₂ = 0) over the legs that, before `core::keep_turn`, found a
    // reachable x of leg 3 where the continuous IK wrapped GP12₂'s T axis by a turn. Now no
    // evaluated trajectory jumps by a turn on the R or T axis: where the tracked angle runs
    // past its limit the joint-limit row says so instead (checked on every leg at every x).
    let (f, ls) = setup();
    let mut beyond_limits = 0;
    let mut scanned = 0;
    for leg in &ls {
        let core = MapperCore::new(&f, leg).unwrap();
        let c = Constraints::new(&f, core.leg().hemisphere, CollisionModel::default()).unwrap();
        let mut eval = LegEval::default();
        for k in 0..24 {
            for x3 in [0.35, 0.5, 0.65, 0.8] {
                let x: X = [k as f64 * TAU / 24.0, 0.0, x3];
                core.evaluate(&x, None, &mut eval).unwrap();
                scanned += 1;
                for w in eval.samples.windows(2) {
                    for r in 0..2 {
                        for j in [3, T_AXIS] {
                            let d = w[1].robots[r].q[j] - w[0].robots[r].q[j];
                            assert!(
                                d.abs() < 1.0,
                                "leg {} x {x:?}: GP12_{} joint {j} jumps {d} rad after sample {}",
                                leg.id,
                                r + 1,
                                w[0].index
                            );
                        }
                    }
                }
                let mut vals = vec![0.0; c.rows_per_sample() * eval.samples.len()];
                c.leg_values(&eval, &mut vals).unwrap();
                let over = eval.samples.iter().enumerate().any(|(i, s)| {
                    (0..2).any(|r| {
                        let lim = core.robots()[r].limits;
                        let q = s.robots[r].q[T_AXIS];
                        let beyond = q > lim.upper[T_AXIS] || q < lim.lower[T_AXIS];
                        if beyond {
                            // The joint-limit rows of that sample are positive.
                            let rows = &vals[i * c.rows_per_sample()..][..24];
                            assert!(rows.iter().any(|v| *v > 0.0));
                        }
                        beyond
                    })
                });
                if over {
                    beyond_limits += 1;
                }
            }
        }
    }
    eprintln!("{scanned} trajectories scanned, {beyond_limits} run a T axis past its limit");
}
