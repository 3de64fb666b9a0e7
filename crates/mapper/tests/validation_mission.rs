//! Validation (thesis sec. 2.3.4, issue 3) on the embedded Itokawa scenario steered to the
//! morning side ([`crate::fixtures`]): the mission is pre-processed into legs as `raffaello-map`
//! does (default [`PreprocessSettings`] at the fixture's δ_L = 1/3000, `Facility::raffaello()`
//! with the mock-up at that scale), every one of its 12 legs
//! (both hemispheres, so both mock-up faces, the longest leg included) is mapped at a fixed x
//! where both robots reach every sample, and the validation targets are asserted:
//!
//! - trajectory reconstruction from FK alone in {T} and, through the stored `R_S/N`, `ω_S/N`
//!   and x, in {N}: positions and attitudes ≤ 1e-12 (relative / rad), Sun direction and
//!   phase ≤ 1e-12 rad, velocities ≤ 1e-9 relative; the same against the original mission
//!   samples in real units, velocities ≤ 1e-12 (the pre-processing's `ω_S/N` enters ˢv and
//!   the reconstruction alike and cancels), and against the mission's own truth in {T} and
//!   {N} ([`validate_leg_with_mission`], and ᵀv from FK alone against the analytic spin);
//! - robotics validation: IVK rates against central (inside) and one-sided (ends) differences
//!   of the IK joints, and trapezoid-integrated IVK rates against the IK joints, within the
//!   truncation bounds of the sample spacing h (`h²/6 · max|q⃛|`, `h/2 · max|q̈|`,
//!   `T h²/12 · max|q⃛|`, plus the pre-processing's own differencing error of the attitudes
//!   carried by the commanded twist, see [`twist_truncation`]); and second-order convergence:
//!   the errors grow 4× when the mission is sampled at 2h;
//! - camera emulation ≤ 1e-6 px; invariance of the surface phase angles and distances for
//!   random x.
//!
//! x comes from a deterministic scan on the downsampled leg for the x with the largest reach
//! margin whose evaluation has no joint wrap, no damped IVK and no wrist singularity, with a
//! non-zero drift x₂ so that the transport-theorem terms are exercised (the SQP's x is
//! infeasible on several legs of this mission and costs 0.1–0.5 s a leg; one leg is also
//! validated at the SQP's own solution, `optimiser_solution_validates`). The validation API
//! counts unreachable samples ([`raffaello_mapper::validation::RoboticsErrors::unreachable_samples`])
//! but does not exclude them from the trajectory errors, so the scan requires every sample
//! reachable and the test asserts that count is 0.

use raffaello_mapper::facility::Robot;
use std::sync::OnceLock;

use raffaello_mapper::facility::Facility;
use raffaello_mapper::leg::{Hemisphere, Leg};
use raffaello_mapper::mapping::eval::LegEval;
use raffaello_mapper::mapping::{max_joint_step, MapperCore};
use raffaello_mapper::optimise::legs::{downsample_indices, initial_guess};
use raffaello_mapper::placement::X;
use raffaello_mapper::preprocess::{legs, PreprocessSettings};
use raffaello_mapper::validation::{
    invariance, validate_against_mission, validate_leg, validate_leg_with_mission, ValidationReport,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One validated leg.
struct Case {
    leg: Leg,
    x: X,
    eval: LegEval,
    report: ValidationReport,
}

/// The facility and the legs exactly as `raffaello-map map` builds them with no input
/// (crates/cli/src/config.rs: `PreprocessSettings { length_scale: facility δ_L, time_scale: default }`).
fn setup() -> &'static (Facility, Vec<Leg>) {
    static S: OnceLock<(Facility, Vec<Leg>)> = OnceLock::new();
    S.get_or_init(crate::fixtures::setup)
}

/// Largest reach margin over both robots and every sample, or `None` when the evaluation
/// is unusable for validation (damped IVK, wrist singularity, joint wrap).
fn usable(eval: &LegEval) -> Option<f64> {
    let mut worst = f64::NEG_INFINITY;
    for s in &eval.samples {
        for r in &s.robots {
            if r.damped || r.q[4].abs() < 0.1 {
                return None;
            }
            worst = worst.max(r.reach_margin);
        }
    }
    max_joint_step(eval)
        .iter()
        .all(|&d| d < 0.5)
        .then_some(worst)
}

/// The scan x of a leg (see the module docs); x₂ turns the scene by ±0.5 rad over the leg.
fn scan_x(f: &Facility, leg: &Leg) -> X {
    let core = MapperCore::new(f, leg).expect("core");
    let n = leg.samples.len();
    let idx = downsample_indices(n, 50);
    let duration = leg.samples[n - 1].t;
    let mut out = LegEval::default();
    let mut best: Option<(f64, X)> = None;
    for k in 0..24 {
        for x3 in [0.35, 0.5, 0.65, 0.8] {
            for x2 in [0.5 / duration, -0.5 / duration] {
                let x = [k as f64 * core::f64::consts::TAU / 24.0, x2, x3];
                core.evaluate(&x, idx.as_deref(), &mut out)
                    .expect("evaluate");
                if let Some(w) = usable(&out) {
                    if w < -0.05 && best.is_none_or(|(b, _)| w < b) {
                        best = Some((w, x));
                    }
                }
            }
        }
    }
    best.unwrap_or_else(|| panic!("leg {}: no reachable x in the scan", leg.id))
        .1
}

fn cases() -> &'static [Case] {
    static C: OnceLock<Vec<Case>> = OnceLock::new();
    C.get_or_init(|| {
        let (f, ls) = setup();
        ls.iter()
            .map(|leg| {
                let x = scan_x(f, leg);
                let core = MapperCore::new(f, leg).expect("core");
                let mut eval = LegEval::default();
                core.evaluate(&x, None, &mut eval).expect("evaluate");
                assert!(
                    usable(&eval).is_some_and(|w| w < 0.0),
                    "leg {}: the full-resolution evaluation at the scan x is not usable",
                    leg.id
                );
                let report = validate_leg(f, leg, &eval);
                Case {
                    leg: leg.clone(),
                    x,
                    eval,
                    report,
                }
            })
            .collect()
    })
}

#[test]
fn selection_covers_both_hemispheres_faces_and_the_longest_leg() {
    let (f, ls) = setup();
    let c = cases();
    assert_eq!(ls.len(), 12, "the fixture mission gives 12 legs");
    assert_eq!(c.len(), ls.len(), "every leg is validated");
    for h in [Hemisphere::North, Hemisphere::South] {
        assert!(c.iter().any(|c| c.leg.hemisphere == h), "{h:?}");
    }
    // The hemisphere decides the mock-up face: two different GP12₂ tools.
    assert_ne!(
        f.robot(Robot::Target, Hemisphere::North).t_j6_ee,
        f.robot(Robot::Target, Hemisphere::South).t_j6_ee
    );
    let longest = ls.iter().map(|l| l.samples.len()).max().unwrap();
    assert!(c.iter().any(|c| c.leg.samples.len() == longest));
    assert!(longest > 300);
    // The drift x₂ is non-zero everywhere, so Ω and R_O/R(t) are exercised.
    assert!(c.iter().all(|c| c.x[1] != 0.0));
}

/// The trajectory-validation targets of issue 3 on one validated leg.
fn assert_trajectory(c: &Case) {
    let rep = &c.report;
    let id = c.leg.id;
    assert!(rep.error.is_none(), "leg {id}: {rep:#?}");
    assert_eq!(rep.samples, c.leg.samples.len(), "leg {id}");
    assert_eq!(rep.skipped_samples, 0, "leg {id}");
    for r in &rep.robotics {
        assert_eq!(r.unreachable_samples, 0, "leg {id}");
        assert_eq!(r.damped_samples, 0, "leg {id}");
        assert!(r.pose_position_m <= 1e-12, "leg {id}: {r:#?}");
        assert!(r.pose_rotation_rad <= 1e-12, "leg {id}: {r:#?}");
        // The IVK reproduces the commanded twist (J q̇ = ν).
        assert!(r.twist_residual <= 1e-12, "leg {id}: {r:#?}");
    }
    for (name, fe) in [("T", &rep.target_frame), ("N", &rep.inertial_frame)] {
        assert!(fe.position_rel <= 1e-12, "leg {id} {{{name}}}: {fe:#?}");
        assert!(
            fe.camera_attitude_rad <= 1e-12,
            "leg {id} {{{name}}}: {fe:#?}"
        );
        assert!(fe.sun_rad <= 1e-12, "leg {id} {{{name}}}: {fe:#?}");
        assert!(fe.phase_rad <= 1e-12, "leg {id} {{{name}}}: {fe:#?}");
        assert!(fe.velocity_rel <= 1e-9, "leg {id} {{{name}}}: {fe:#?}");
    }
    assert!(rep.target_frame.target_attitude_rad.is_none());
    let t = rep
        .inertial_frame
        .target_attitude_rad
        .expect("R_N/T measured");
    assert!(t <= 1e-12, "leg {id}: R_N/T {t:e}");
    let cam = &rep.camera;
    assert!(cam.in_image > 0 && cam.visible > 0, "leg {id}: {cam:#?}");
    assert!(cam.max_px <= 1e-6, "leg {id}: {cam:#?}");
    assert!(cam.max_camera_frame_m <= 1e-12, "leg {id}: {cam:#?}");
    let inv = &rep.invariance;
    assert!(inv.surface_phase_rad <= 1e-12, "leg {id}: {inv:#?}");
    assert!(inv.distance_rel <= 1e-12, "leg {id}: {inv:#?}");
}

#[test]
fn trajectory_is_reconstructed_from_fk_on_every_leg() {
    for c in cases() {
        assert_trajectory(c);
    }
}

#[test]
fn plan_matches_the_original_mission_in_real_units() {
    let (f, _) = setup();
    let m = crate::fixtures::morning_mission();
    let mut worst_v: f64 = 0.0;
    for c in cases() {
        let id = c.leg.id;
        let e = validate_against_mission(f, &c.leg, &c.eval, m).expect("validates");
        assert!(e.position_rel <= 1e-12, "leg {id}: {e:?}");
        assert!(e.target_attitude_rad.unwrap() <= 1e-12, "leg {id}: {e:?}");
        assert!(
            e.sun_rad <= 1e-12 && e.phase_rad <= 1e-12,
            "leg {id}: {e:?}"
        );
        // The mission gives no attitude (q_n_c = None): nothing to compare.
        assert_eq!(e.camera_attitude_rad, 0.0);
        // The pre-processing's ω_S/N (differences of R_S/N) enters ˢv and the reconstruction
        // alike and cancels from ᴺv.
        assert!(e.velocity_rel <= 1e-12, "leg {id}: {e:?}");
        worst_v = worst_v.max(e.velocity_rel);
    }
    eprintln!("worst ᴺv vs mission, relative: {worst_v:.2e}");
}

/// Per joint: max |k-th difference| / hᵏ over the evaluation (estimates of max |q⁽ᵏ⁾| from the
/// IK joints alone), and the uniform spacing h.
fn derivative_estimate(eval: &LegEval, robot: usize, order: usize) -> (f64, [f64; 6]) {
    let s = &eval.samples;
    let h = s[1].t - s[0].t;
    for w in s.windows(2) {
        assert!(((w[1].t - w[0].t) - h).abs() <= 1e-9 * h, "uniform grid");
    }
    let coef: &[f64] = match order {
        2 => &[1.0, -2.0, 1.0],
        3 => &[-1.0, 3.0, -3.0, 1.0],
        _ => unreachable!(),
    };
    let mut m = [0.0_f64; 6];
    for w in s.windows(coef.len()) {
        for (j, mj) in m.iter_mut().enumerate() {
            let d: f64 = coef
                .iter()
                .zip(w)
                .map(|(c, se)| c * se.robots[robot].q[j])
                .sum();
            *mj = mj.max(d.abs() / h.powi(order as i32));
        }
    }
    (h, m)
}

/// Safety factor on the leading truncation terms (they are estimates, not strict bounds).
const SAFETY: f64 = 3.0;

/// Truncation error of the pre-processing's angular velocities (eq. 2.19–2.21, central
/// differences `log(R_{k+1} R_{k−1}ᵀ)/(2h)` of the sampled attitudes), estimated by
/// Richardson: `|ω_h − ω_2h| / 3` with ω_2h over `R_{k+2} R_{k−2}ᵀ` (nalgebra's log map, not
/// the pre-processing's), max over the interior samples, rad/s, for `[R_S/C, R_S/T]`.
///
/// The commanded twists inherit it, so the IVK rates carry it through J⁻¹ while the joints
/// themselves do not. Since ˢω_T/S is composed from the exact spin rate (issue 10) only the
/// camera's rate carries a differencing error; for `R_S/T` this estimate now measures the
/// 2h difference's own Baker–Campbell–Hausdorff bias (a few 1e-12 rad/s) and only loosens the
/// bound.
fn twist_truncation(leg: &Leg) -> [f64; 2] {
    let s = &leg.samples;
    let mut out = [0.0_f64; 2];
    for k in 2..s.len().saturating_sub(2) {
        let dt = s[k + 2].t - s[k - 2].t;
        let pairs = [
            (s[k].w_s_c, s[k + 2].r_s_c * s[k - 2].r_s_c.inverse()),
            (s[k].w_s_t, s[k + 2].r_s_t * s[k - 2].r_s_t.inverse()),
        ];
        for (o, (w_h, r)) in out.iter_mut().zip(pairs) {
            let w_2h = r.scaled_axis() / dt;
            *o = o.max((w_h - w_2h).norm() / 3.0);
        }
    }
    out
}

/// max |ω_{k+1} − ω_k| / h of the leg's angular velocities (an estimate of max |ω̇|), rad/s²,
/// for `[ˢω_S/C, ˢω_S/T]`. At the ends, the IVK maps the one-sided (midpoint) twist through
/// J(q₀)⁻¹ rather than J(q_{h/2})⁻¹, an `h/2 · ‖J⁻¹‖ |ω̇|` term that q̈ alone does not bound.
fn twist_rate(leg: &Leg) -> [f64; 2] {
    let mut out = [0.0_f64; 2];
    for w in leg.samples.windows(2) {
        let h = w[1].t - w[0].t;
        out[0] = out[0].max((w[1].w_s_c - w[0].w_s_c).norm() / h);
        out[1] = out[1].max((w[1].w_s_t - w[0].w_s_t).norm() / h);
    }
    out
}

/// max over the samples of ‖J(q)⁻¹‖_F (≥ the operator norm), per robot.
fn max_inverse_jacobian(f: &Facility, c: &Case) -> [f64; 2] {
    let core = MapperCore::new(f, &c.leg).expect("core");
    let mut out = [0.0_f64; 2];
    for s in &c.eval.samples {
        for (r, o) in out.iter_mut().enumerate() {
            let j = gp12_kin::jacobian(&core.robots()[r], &s.robots[r].q).expect("jacobian");
            *o = o.max(j.try_inverse().expect("not singular").norm());
        }
    }
    out
}

/// Robotics validation of one leg against the truncation bounds of its sample spacing h:
/// central differences `h²/6 · max|q⃛|`, one-sided differences at the ends
/// `h/2 · (max|q̈| + ‖J⁻¹‖ max|ω̇|)` ([`twist_rate`]),
/// trapezoid integration over the leg duration T `T h²/12 · max|q⃛|`, each plus the
/// pre-processing's twist error through J⁻¹ ([`twist_truncation`]; integrated over T for
/// the trapezoid), times [`SAFETY`], plus a rounding floor. Returns the largest
/// measured/bound ratios (central, one-sided, trapezoid).
fn assert_robotics(f: &Facility, c: &Case) -> [f64; 3] {
    let id = c.leg.id;
    let duration = c.leg.samples[c.leg.samples.len() - 1].t;
    let twist = twist_truncation(&c.leg);
    let twist_dot = twist_rate(&c.leg);
    let jinv = max_inverse_jacobian(f, c);
    let mut ratio = [0.0_f64; 3];
    for (r, e) in c.report.robotics.iter().enumerate() {
        // Per robot, the largest joint derivative: a joint that barely moves still gets its
        // share of the other joints' errors through J⁻¹.
        let (h, m2) = derivative_estimate(&c.eval, r, 2);
        let (_, m3) = derivative_estimate(&c.eval, r, 3);
        let m2 = m2.iter().copied().fold(0.0, f64::max);
        let m3 = m3.iter().copied().fold(0.0, f64::max);
        let pre = jinv[r] * twist[r];
        // q is exact to ~1e-15 rad; differenced over h.
        let floor = 1e-12 / h;
        let bounds = [
            SAFETY * (h * h / 6.0 * m3 + pre) + floor,
            SAFETY * (h / 2.0 * (m2 + jinv[r] * twist_dot[r]) + pre) + floor,
            SAFETY * duration * (h * h / 12.0 * m3 + pre) + 1e-12 * duration,
        ];
        for j in 0..6 {
            let measured = [
                e.qdot_vs_central_rad_s[j],
                e.qdot_vs_one_sided_rad_s[j],
                e.integrated_vs_ik_rad[j],
            ];
            for (k, name) in ["central", "one-sided", "trapezoid"].iter().enumerate() {
                assert!(
                    measured[k] <= bounds[k],
                    "leg {id} GP12_{} joint {}: {name} {:e} > bound {:e}",
                    r + 1,
                    j + 1,
                    measured[k],
                    bounds[k]
                );
                ratio[k] = ratio[k].max(measured[k] / bounds[k]);
            }
        }
    }
    ratio
}

#[test]
fn robotics_validation_is_within_the_truncation_bound_of_the_sample_spacing() {
    let (f, _) = setup();
    let mut worst = [0.0_f64; 3];
    for c in cases() {
        for (w, r) in worst.iter_mut().zip(assert_robotics(f, c)) {
            *w = w.max(r);
        }
    }
    eprintln!(
        "worst measured/bound: central {:.3}, one-sided {:.3}, trapezoid {:.3}",
        worst[0], worst[1], worst[2]
    );
}

#[test]
fn robotics_errors_shrink_at_second_order_with_the_mission_sampling() {
    // The mission re-sampled at 2h (every 2nd sample: 180 s, 3 s facility time) through the
    // same pre-processing: IVK-vs-central and integrated-vs-IK errors of the GP12₁ grow ~4×
    // (the pre-processing's twist and the validation's differences are both second order).
    let (f, ls) = setup();
    let mut coarse = crate::fixtures::morning_mission().clone();
    coarse.samples = coarse.samples.iter().step_by(2).cloned().collect();
    let pre = PreprocessSettings {
        length_scale: f.mockup.delta_l,
        ..PreprocessSettings::default()
    };
    let cl = legs(&coarse, &pre).expect("coarse mission pre-processes");
    assert_eq!(cl.len(), ls.len());
    let worst = |a: [f64; 6]| a.iter().copied().fold(0.0, f64::max);
    let mut ratios = Vec::new();
    for (fine, coarse) in cases().iter().zip(&cl) {
        let core = MapperCore::new(f, coarse).unwrap();
        let mut eval = LegEval::default();
        core.evaluate(&fine.x, None, &mut eval).unwrap();
        if usable(&eval).is_none_or(|w| w >= 0.0) {
            continue;
        }
        let rep = validate_leg(f, coarse, &eval);
        let e0 = &fine.report.robotics[0];
        let e1 = &rep.robotics[0];
        ratios.push((
            fine.leg.id,
            worst(e1.qdot_vs_central_rad_s) / worst(e0.qdot_vs_central_rad_s),
            worst(e1.integrated_vs_ik_rad) / worst(e0.integrated_vs_ik_rad),
        ));
    }
    eprintln!("coarse/fine error ratios (leg, central, trapezoid): {ratios:.2?}");
    assert!(ratios.len() >= 6, "{ratios:?}");
    for (id, c, t) in &ratios {
        assert!((2.5..6.5).contains(c), "leg {id}: central ratio {c}");
        assert!((2.5..6.5).contains(t), "leg {id}: trapezoid ratio {t}");
    }
}

#[test]
fn illumination_and_distances_are_invariant_for_random_x() {
    let (f, ls) = setup();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for leg in ls {
        // Every 8th sample keeps this fast; the invariance is per sample.
        let mut sub = leg.clone();
        sub.samples = leg.samples.iter().step_by(8).copied().collect();
        let xs: Vec<X> = (0..8)
            .map(|_| {
                [
                    rng.gen_range(-10.0..10.0),
                    rng.gen_range(-0.05..0.05),
                    rng.gen_range(0.2..1.0),
                ]
            })
            .collect();
        let inv = invariance(f, &sub, &xs, 64).expect("invariance");
        assert!(inv.surface_phase_rad <= 1e-12, "leg {}: {inv:?}", leg.id);
        assert!(inv.distance_rel <= 1e-12, "leg {}: {inv:?}", leg.id);
    }
}

#[test]
fn optimiser_solution_validates() {
    use raffaello_mapper::constraints::Constraints;
    use raffaello_mapper::optimise::legs::{LegProblem, SolveSettings};
    let (f, ls) = setup();
    // The SQP as `legs::solve` runs it (default settings, downsampled to ≥ 50 samples, thesis
    // initial guess), on the shortest legs first to stay cheap; the first solution where both
    // robots reach every sample (whatever the SQP status: the validation needs reachability,
    // not the facility margins) is validated at full resolution.
    let settings = SolveSettings::default();
    let mut order: Vec<&Leg> = ls.iter().collect();
    order.sort_by_key(|l| l.samples.len());
    let mut tried = Vec::new();
    for leg in order.into_iter().take(4) {
        let core = MapperCore::new(f, leg).unwrap();
        let cons = Constraints::new(f, core.leg().hemisphere, settings.collision).unwrap();
        let idx = downsample_indices(leg.samples.len(), 50);
        let tol = settings.sqp.feasibility_tolerance;
        let mut p = LegProblem::new(&core, &cons, idx.as_deref(), settings.cost).with_backoff(tol);
        let x0 = initial_guess(&core, 0.5);
        let rep = raffaello_mapper::optimise::sqp::solve(&mut p, &x0, &settings.sqp).expect("sqp");
        let mut eval = LegEval::default();
        core.evaluate(&rep.x, None, &mut eval).unwrap();
        if !usable(&eval).is_some_and(|w| w < 0.0) {
            tried.push((leg.id, rep.status, rep.x));
            continue;
        }
        let report = validate_leg(f, leg, &eval);
        let c = Case {
            leg: leg.clone(),
            x: rep.x,
            eval,
            report,
        };
        assert_trajectory(&c);
        let ratio = assert_robotics(f, &c);
        eprintln!(
            "leg {} optimiser x {:?} ({:?}): measured/bound {ratio:.3?}",
            leg.id, c.x, rep.status
        );
        return;
    }
    panic!("no optimiser solution reaches every sample: {tried:?}");
}

#[test]
#[ignore = "prints the worst errors over the legs"]
fn summary_of_the_worst_errors() {
    let c = cases();
    let max = |g: &dyn Fn(&Case) -> f64| c.iter().map(g).fold(0.0, f64::max);
    let rows: [(&str, f64); 14] = [
        (
            "{T} position rel",
            max(&|c| c.report.target_frame.position_rel),
        ),
        (
            "{T} velocity rel",
            max(&|c| c.report.target_frame.velocity_rel),
        ),
        (
            "{T} R_T/C rad",
            max(&|c| c.report.target_frame.camera_attitude_rad),
        ),
        ("{T} Sun rad", max(&|c| c.report.target_frame.sun_rad)),
        ("{T} phase rad", max(&|c| c.report.target_frame.phase_rad)),
        (
            "{N} position rel",
            max(&|c| c.report.inertial_frame.position_rel),
        ),
        (
            "{N} velocity rel",
            max(&|c| c.report.inertial_frame.velocity_rel),
        ),
        (
            "{N} R_N/C rad",
            max(&|c| c.report.inertial_frame.camera_attitude_rad),
        ),
        (
            "{N} R_N/T rad",
            max(&|c| c.report.inertial_frame.target_attitude_rad.unwrap_or(0.0)),
        ),
        ("{N} Sun rad", max(&|c| c.report.inertial_frame.sun_rad)),
        ("{N} phase rad", max(&|c| c.report.inertial_frame.phase_rad)),
        ("camera px", max(&|c| c.report.camera.max_px)),
        (
            "surface phase rad",
            max(&|c| c.report.invariance.surface_phase_rad),
        ),
        ("distance rel", max(&|c| c.report.invariance.distance_rel)),
    ];
    for (k, v) in rows {
        eprintln!("{k:>20}: {v:.2e}");
    }
    let worst6 = |a: [f64; 6]| a.iter().copied().fold(0.0, f64::max);
    for r in 0..2 {
        eprintln!(
            "GP12_{} IVK vs central {:.2e} rad/s, one-sided {:.2e}, integrated vs IK {:.2e} rad",
            r + 1,
            max(&|c| worst6(c.report.robotics[r].qdot_vs_central_rad_s)),
            max(&|c| worst6(c.report.robotics[r].qdot_vs_one_sided_rad_s)),
            max(&|c| worst6(c.report.robotics[r].integrated_vs_ik_rad)),
        );
    }
    for c in c {
        eprintln!(
            "leg {} {:?} n {} x {:?}",
            c.leg.id,
            c.leg.hemisphere,
            c.leg.samples.len(),
            c.x
        );
    }
}

/// Velocities rebuilt from the joint states alone — gp12-kin FK and `J(q) q̇` of both robots,
/// none of the validation module — against the fixture mission's own truth: its ᴺr, ᴺv
/// samples and the analytic uniform spin of Itokawa (ᴺω_T/N = spin rate × pole), so
/// ᵀv = R_T/N (ᴺv − ᴺω_T/N × ᴺr). Target (issue 10): ≤ 1e-12 relative.
#[test]
fn plan_velocity_in_t_matches_the_analytic_spin_truth() {
    use gp12_kin::{fk, jacobian};
    use nalgebra::{Vector3, Vector6};
    let (f, _) = setup();
    let m = crate::fixtures::morning_mission();
    let w_n_t = raffaello_mapper::mission::itokawa::pole_n().into_inner()
        * raffaello_mapper::mission::itokawa::spin_rate();
    let mut worst: f64 = 0.0;
    for c in cases() {
        let core = MapperCore::new(f, &c.leg).expect("core");
        let robots = core.robots();
        let sc = c.leg.scaling;
        let (mut dv_max, mut v_max) = (0.0_f64, 0.0_f64);
        for se in &c.eval.samples {
            let ms = &m.samples[c.leg.samples[se.index].mission_index];
            let mut pose = [nalgebra::Isometry3::identity(); 2];
            let mut tw = [Vector6::zeros(); 2];
            for r in 0..2 {
                pose[r] = fk(&robots[r], &se.robots[r].q).expect("fk").t_g_ee;
                tw[r] = jacobian(&robots[r], &se.robots[r].q).expect("jacobian")
                    * Vector6::from_column_slice(&se.robots[r].qdot);
            }
            let lin = |t: &Vector6<f64>| Vector3::new(t[3], t[4], t[5]);
            let ang = |t: &Vector6<f64>| Vector3::new(t[0], t[1], t[2]);
            let dp = pose[0].translation.vector - pose[1].translation.vector;
            let dv = lin(&tw[0]) - lin(&tw[1]);
            let r_g_t = pose[1].rotation.to_rotation_matrix();
            // The relative velocity seen from the (rotating) mock-up, in real units.
            let v_t = r_g_t.inverse() * (dv - ang(&tw[1]).cross(&dp)) * (sc.delta_t / sc.delta_l);
            let truth = raffaello_mapper::mission::itokawa::r_n_t(ms.t).inverse()
                * (ms.v_n - w_n_t.cross(&ms.r_n));
            dv_max = dv_max.max((v_t - truth).norm());
            v_max = v_max.max(truth.norm());
        }
        let e = dv_max / v_max;
        eprintln!(
            "leg {}: ᵀv vs the analytic spin truth {e:.2e} relative",
            c.leg.id
        );
        worst = worst.max(e);
    }
    eprintln!("worst ᵀv vs the analytic spin truth, relative: {worst:.2e}");
    assert!(worst <= 1e-12, "ᵀv {worst:e}");
}

/// The validation report against the mission's own truth ([`validate_leg_with_mission`]: its
/// ᴺr, ᴺv, R_N/T, ᴺŝ and exact spin rate, not the leg) meets 1e-12 everywhere, velocities
/// included, in {T} and {N}.
#[test]
fn validation_against_the_mission_truth_is_exact() {
    let (f, _) = setup();
    let m = crate::fixtures::morning_mission();
    let mut worst: [f64; 2] = [0.0; 2];
    for c in cases() {
        let id = c.leg.id;
        let rep = validate_leg_with_mission(f, &c.leg, &c.eval, m);
        assert!(rep.error.is_none(), "leg {id}: {rep:#?}");
        assert_eq!(rep.samples, c.leg.samples.len(), "leg {id}");
        assert_eq!(rep.skipped_samples, 0, "leg {id}");
        for (k, fe) in [&rep.target_frame, &rep.inertial_frame]
            .into_iter()
            .enumerate()
        {
            assert!(fe.position_rel <= 1e-12, "leg {id}: {fe:#?}");
            assert!(fe.velocity_rel <= 1e-12, "leg {id}: {fe:#?}");
            assert!(fe.camera_attitude_rad <= 1e-12, "leg {id}: {fe:#?}");
            assert!(
                fe.sun_rad <= 1e-12 && fe.phase_rad <= 1e-12,
                "leg {id}: {fe:#?}"
            );
            worst[k] = worst[k].max(fe.velocity_rel);
        }
        let t = rep
            .inertial_frame
            .target_attitude_rad
            .expect("R_N/T measured");
        assert!(t <= 1e-12, "leg {id}: R_N/T {t:e}");
    }
    eprintln!(
        "worst velocity vs the mission truth, relative: {{T}} {:.2e}, {{N}} {:.2e}",
        worst[0], worst[1]
    );
}
