//! Generated mission families (`mission::generate`): their states are what they claim (Kepler
//! motion checked against an independent RK4 integration and central differences, the phase
//! angle asked for, the radius, periapsis and hover point each motion promises), and mapped
//! in the embedded facility at δ_L = 1/2000 and 1/669, on every mission every plan verifies
//! between its samples and the plan maps ≥ 95 % of the samples the hosting envelope calls
//! hostable (the samples the ramps into and out of the pieces still cost, where a piece's end
//! cannot be given the slack its ramp needs, count as not mapped; the table prints them); the
//! same for a subset with the lamp `lamp::search` chooses, and for the two
//! practice missions of `tests/data/missions/` read from their OEM/AEM files.

use std::collections::BTreeSet;
use std::path::Path;

use nalgebra::Vector3;
use raffaello_mapper::facility::Facility;
use raffaello_mapper::lamp::{self, LampSearchSettings};
use raffaello_mapper::mission::generate::{families, Motion, Spec};
use raffaello_mapper::mission::{itokawa, Mission};
use raffaello_mapper::run::{self, MapRun, MapSettings};
use raffaello_mapper::{plan, verify};

/// Point-mass gravity, written here independently of the generator.
fn accel(r: &Vector3<f64>) -> Vector3<f64> {
    -itokawa::GM / r.norm().powi(3) * r
}

/// RK4 from (r, v) over `dt` in steps of at most 5 s.
fn rk4(mut r: Vector3<f64>, mut v: Vector3<f64>, dt: f64) -> (Vector3<f64>, Vector3<f64>) {
    let n = (dt / 5.0).ceil().max(1.0) as usize;
    let h = dt / n as f64;
    for _ in 0..n {
        let (k1r, k1v) = (v, accel(&r));
        let (k2r, k2v) = (v + 0.5 * h * k1v, accel(&(r + 0.5 * h * k1r)));
        let (k3r, k3v) = (v + 0.5 * h * k2v, accel(&(r + 0.5 * h * k2r)));
        let (k4r, k4v) = (v + h * k3v, accel(&(r + h * k3r)));
        r += h / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    (r, v)
}

#[test]
fn generated_states_are_exact() {
    let specs = families();
    assert!(specs.len() >= 20);
    let (mut phases, mut radii) = (Vec::new(), Vec::new());
    for spec in &specs {
        let name = spec.name();
        let m = spec.mission();
        m.validate().unwrap();
        let s = &m.samples;
        assert!(s.len() >= 30, "{name}: {} samples", s.len());
        assert!([60.0, 300.0, 600.0].contains(&spec.step_s), "{name}");
        // Phase angle at the first sample.
        let phase = s[0].r_n.normalize().dot(&s[0].sun_n).acos().to_degrees();
        assert!((phase - spec.phase_deg).abs() < 1e-6, "{name}: {phase}");
        phases.push(spec.phase_deg);
        radii.extend(s.iter().map(|x| x.r_n.norm()));
        let impulses = spec.impulse_times();
        // An impulse in (a, b]: the velocity jumps there.
        let jump_in = |a: f64, b: f64| impulses.iter().any(|&t| t > a && t <= b);
        let held = matches!(spec.motion, Motion::Hover { .. });
        for k in 0..s.len() - 1 {
            let (a, b) = (&s[k], &s[k + 1]);
            // Coasting arcs are Kepler motion: an independent RK4 lands on the next sample.
            if !held && !impulses.iter().any(|&t| t > a.t && t < b.t) {
                let (r, v) = rk4(a.r_n, a.v_n, b.t - a.t);
                assert!(
                    (r - b.r_n).norm() < 1e-6,
                    "{name} sample {k}: RK4 lands {:e} m away",
                    (r - b.r_n).norm()
                );
                if !jump_in(a.t, b.t) {
                    assert!(
                        (v - b.v_n).norm() < 1e-9,
                        "{name} sample {k}: velocity {:e} m/s off",
                        (v - b.v_n).norm()
                    );
                }
            }
            // Velocity against the central difference of the positions.
            if k > 0 && !jump_in(s[k - 1].t, b.t) {
                let fd = (b.r_n - s[k - 1].r_n) / (b.t - s[k - 1].t);
                let tol = 1e-9 + 1e-2 * a.v_n.norm();
                assert!((fd - a.v_n).norm() < tol, "{name} sample {k}");
            }
        }
        match spec.motion {
            Motion::Orbit { radius_m, .. } => {
                assert!(s.iter().all(|x| (x.r_n.norm() - radius_m).abs() < 1e-6));
            }
            Motion::Ellipse {
                periapsis_m,
                apoapsis_m,
                ..
            } => {
                let (lo, hi) = s.iter().fold((f64::MAX, 0.0f64), |(lo, hi), x| {
                    (lo.min(x.r_n.norm()), hi.max(x.r_n.norm()))
                });
                assert!((lo - periapsis_m).abs() < 1e-6, "{name}: {lo}");
                assert!(hi <= apoapsis_m + 1e-6, "{name}: {hi}");
            }
            Motion::Flyby {
                closest_m,
                speed_m_s,
                ..
            } => {
                let mid = &s[s.len() / 2];
                assert!((mid.t - 0.5 * spec.duration_s).abs() < 1e-9, "{name}");
                assert!((mid.r_n.norm() - closest_m).abs() < 1e-6, "{name}");
                // Hyperbolic: the energy is v∞²/2 on every sample, and the pass bends.
                for x in s {
                    let e = 0.5 * x.v_n.norm_squared() - itokawa::GM / x.r_n.norm();
                    assert!((e - 0.5 * speed_m_s * speed_m_s).abs() < 1e-12, "{name}");
                }
                let (u0, u1) = (s[0].v_n.normalize(), s[s.len() - 1].v_n.normalize());
                assert!(u0.dot(&u1) < 0.999, "{name}: a straight line");
            }
            Motion::StationKeeping { range_m, .. } => {
                assert!(impulses.len() >= 3, "{name}");
                let h = s[0].r_n;
                assert!((h.norm() - range_m).abs() < 1e-9);
                for x in s.iter().filter(|x| impulses.contains(&x.t)) {
                    assert!((x.r_n - h).norm() < 1e-6, "{name} at {}", x.t);
                    assert!(x.v_n.dot(&h) > 0.0, "{name}: rises after the impulse");
                }
                assert!(s.iter().any(|x| x.r_n.norm() > range_m + 0.1), "{name}");
            }
            Motion::Hover { .. } | Motion::Manoeuvre { .. } => {}
        }
    }
    // The set spans what issue 12 asks for.
    let (lo, hi) = radii
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    assert!(lo <= 820.0 && hi >= 4000.0, "{lo}-{hi} m");
    assert!(phases.iter().any(|&p| p <= 5.0) && phases.iter().any(|&p| p >= 175.0));
    for want in 0..6 {
        assert!(specs.iter().any(|s| std::mem::discriminant(&s.motion)
            == std::mem::discriminant(&families_kinds()[want])));
    }
}

/// One motion of each kind.
fn families_kinds() -> [Motion; 6] {
    [
        Motion::Orbit {
            radius_m: 1.0,
            inclination_deg: 0.0,
        },
        Motion::Ellipse {
            periapsis_m: 1.0,
            apoapsis_m: 1.0,
            inclination_deg: 0.0,
        },
        Motion::Hover {
            range_m: 1.0,
            latitude_deg: 0.0,
        },
        Motion::Flyby {
            closest_m: 1.0,
            speed_m_s: 1.0,
            latitude_deg: 0.0,
        },
        Motion::Manoeuvre {
            radius_m: 1.0,
            inclination_deg: 0.0,
            plane_change_deg: 0.0,
        },
        Motion::StationKeeping {
            range_m: 1.0,
            latitude_deg: 0.0,
            period_s: 1.0,
        },
    ]
}

#[test]
fn specs_that_give_no_mission_are_errors() {
    let good = families()[0];
    let bad = [
        Spec {
            step_s: 0.0,
            ..good
        },
        Spec {
            phase_deg: 190.0,
            ..good
        },
        Spec {
            duration_s: f64::NAN,
            ..good
        },
        Spec {
            motion: Motion::Orbit {
                radius_m: 100.0,
                inclination_deg: 0.0,
            },
            ..good
        },
        Spec {
            motion: Motion::Ellipse {
                periapsis_m: 2000.0,
                apoapsis_m: 1000.0,
                inclination_deg: 0.0,
            },
            ..good
        },
        Spec {
            motion: Motion::StationKeeping {
                range_m: 1000.0,
                latitude_deg: 0.0,
                period_s: -1.0,
            },
            ..good
        },
    ];
    for spec in bad {
        assert!(spec.try_mission().is_err(), "{spec:?}");
    }
}

/// One mapped mission: its figures, or what failed.
struct Row {
    name: String,
    samples: usize,
    hostable: usize,
    mapped: usize,
    /// Samples of flyable pieces the ramps cost (`Piece::ramp_dropped`).
    ramp_dropped: usize,
    problem: Option<String>,
}

/// Maps `mission` in `facility` at `scale`, verifies the plan between samples and counts the
/// hostable samples the plan maps.
fn map_and_check(name: &str, mission: &Mission, facility: &Facility, scale: f64) -> Row {
    let mut settings = MapSettings::default();
    settings.preprocess.length_scale = scale;
    let run = match run::map(mission, facility, &settings, None) {
        Ok(r) => r,
        Err(e) => {
            return Row {
                name: name.into(),
                samples: mission.samples.len(),
                hostable: 0,
                mapped: 0,
                ramp_dropped: 0,
                problem: Some(format!("map: {e}")),
            }
        }
    };
    let mut row = counts(name, &run);
    if !run.plan.legs.is_empty() {
        let (bytes, _) = plan::encode(&run.plan).unwrap();
        let report =
            verify::verify_plan(&plan::read(&bytes).unwrap(), &run.facility, 250.0).unwrap();
        if let Some(v) = report.violations.first() {
            row.problem = Some(format!(
                "{} violations, first {v:?}",
                report.violations.len()
            ));
        }
    }
    if row.problem.is_none() && 100 * row.mapped < 95 * row.hostable {
        row.problem = Some(format!(
            "maps {} of {} hostable samples; left out: {}",
            row.mapped,
            row.hostable,
            run.left_out()
                .map(|p| format!(
                    "{} ({}-{}): {}",
                    p.outcome.label,
                    p.outcome.leg.mission_range.0,
                    p.outcome.leg.mission_range.1,
                    p.left_out.as_deref().unwrap_or("")
                ))
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    row
}

/// Samples, hostable samples and the hostable samples inside pieces in the plan.
fn counts(name: &str, run: &MapRun) -> Row {
    let hostable: BTreeSet<usize> = run
        .envelope
        .mission
        .iter()
        .enumerate()
        .filter(|(_, m)| m.hostable)
        .map(|(k, _)| k)
        .collect();
    let mut mapped = BTreeSet::new();
    for p in run.pieces.iter().filter(|p| p.in_plan()) {
        mapped.extend(p.outcome.leg.samples.iter().map(|s| s.mission_index));
    }
    Row {
        name: name.into(),
        samples: run.coverage().mission_samples,
        hostable: hostable.len(),
        mapped: mapped.intersection(&hostable).count(),
        ramp_dropped: run.coverage().ramp_dropped,
        problem: None,
    }
}

/// Prints the table and fails on every row with a problem.
fn report(title: &str, rows: &[Row]) {
    eprintln!("{title}");
    eprintln!(
        "{:<58} {:>7} {:>8} {:>7} {:>7} {:>5}",
        "mission", "samples", "hostable", "mapped", "share", "ramps"
    );
    for r in rows {
        let share = if r.hostable == 0 {
            "-".to_string()
        } else {
            format!("{:.1}%", 100.0 * r.mapped as f64 / r.hostable as f64)
        };
        eprintln!(
            "{:<58} {:>7} {:>8} {:>7} {:>7} {:>5}{}",
            r.name,
            r.samples,
            r.hostable,
            r.mapped,
            share,
            r.ramp_dropped,
            if r.problem.is_some() { "  FAIL" } else { "" }
        );
    }
    let failed: Vec<String> = rows
        .iter()
        .filter_map(|r| r.problem.as_ref().map(|p| format!("{}: {p}", r.name)))
        .collect();
    assert!(failed.is_empty(), "{title}:\n{}", failed.join("\n"));
}

fn families_at(scale: f64) {
    let facility = Facility::raffaello();
    let rows: Vec<Row> = families()
        .iter()
        .map(|s| map_and_check(&s.name(), &s.mission(), &facility, scale))
        .collect();
    // The check must see hostable samples on several missions, or it proves little.
    let with = rows.iter().filter(|r| r.hostable > 0).count();
    assert!(
        with >= 5,
        "{with} missions with hostable samples at 1/{:.0}",
        1.0 / scale
    );
    report(&format!("families at 1/{:.0}", 1.0 / scale), &rows);
}

#[test]
fn families_map_what_the_envelope_hosts_at_1_2000() {
    families_at(1.0 / 2000.0);
}

#[test]
fn families_map_what_the_envelope_hosts_at_1_669() {
    families_at(1.0 / 669.0);
}

/// One mission of each kind, with the lamp the search chooses for it at each scale.
#[test]
fn families_map_what_the_envelope_hosts_with_the_lamp_searched() {
    let specs = families();
    let picks: Vec<&Spec> = families_kinds()
        .iter()
        .filter_map(|k| {
            specs
                .iter()
                .find(|s| std::mem::discriminant(&s.motion) == std::mem::discriminant(k))
        })
        .collect();
    let facility = Facility::raffaello();
    let mut rows = Vec::new();
    for scale in [1.0 / 2000.0, 1.0 / 669.0] {
        let mut settings = MapSettings::default();
        settings.preprocess.length_scale = scale;
        for spec in &picks {
            let mission = spec.mission();
            let choice = lamp::search(
                &mission,
                &facility,
                &settings,
                &LampSearchSettings::default(),
            )
            .unwrap_or_else(|e| panic!("{}: {e}", spec.name()));
            assert!(
                choice.chosen.hostable >= choice.baseline.hostable || !choice.baseline_in_region
            );
            let name = format!("{} @ 1/{:.0}", spec.name(), 1.0 / scale);
            rows.push(map_and_check(&name, &mission, &choice.facility, scale));
        }
    }
    report("one of each kind, lamp searched", &rows);
}

fn practice(name: &str) -> Mission {
    let d = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/missions")
        .join(name);
    Mission::from_ccsds(
        &d.join("spacecraft.oem"),
        &d.join("target.aem"),
        &d.join("sun.oem"),
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn practice_missions_map_what_the_envelope_hosts() {
    let facility = Facility::raffaello();
    let mut rows = Vec::new();
    for name in ["practice_inclined", "practice_approach"] {
        let m = practice(name);
        for scale in [1.0 / 2000.0, 1.0 / 669.0] {
            rows.push(map_and_check(
                &format!("{name} @ 1/{:.0}", 1.0 / scale),
                &m,
                &facility,
                scale,
            ));
        }
    }
    report("practice missions (OEM/AEM)", &rows);
}
