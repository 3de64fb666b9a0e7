//! The embedded Itokawa mission: physics (energy and velocity consistency of the propagation),
//! the scenario envelope the issue asks for, determinism, and the export → reader round trips.

use nalgebra::Vector3;
use raffaello_mapper::mission::itokawa;
use raffaello_mapper::mission::Mission;
use raffaello_mapper::preprocess::{self, CutReason, PreprocessSettings};

/// Specific energy including the J2 term of the potential the propagator uses.
fn energy(r_n: &Vector3<f64>, v_n: &Vector3<f64>) -> f64 {
    let [a, b, c] = itokawa::SEMI_AXES;
    let j2r2 = (a * a + b * b - 2.0 * c * c) / 10.0;
    let r = r_n.norm();
    let sinlat = r_n.dot(&itokawa::pole_n()) / r;
    let p2 = 0.5 * (3.0 * sinlat * sinlat - 1.0);
    0.5 * v_n.norm_squared() - itokawa::GM / r + itokawa::GM * j2r2 * p2 / (r * r * r)
}

fn manoeuvre_indices() -> Vec<usize> {
    itokawa::MANOEUVRE_TIMES_H
        .iter()
        .map(|h| (h * 3600.0 / itokawa::SAMPLE_STEP).round() as usize)
        .collect()
}

#[test]
fn sampling_and_envelope() {
    let m = itokawa::mission();
    m.validate().unwrap();
    assert_eq!(m.samples.len(), 2881);
    for w in m.samples.windows(2) {
        assert_eq!(w[1].t - w[0].t, itokawa::SAMPLE_STEP);
    }
    for s in &m.samples {
        let r = s.r_n.norm();
        assert!((1500.0..=6000.0).contains(&r), "r = {r} m at t = {}", s.t);
        assert!((s.sun_n.norm() - 1.0).abs() < 1e-12);
        assert!(s.q_n_c.is_none());
    }
    assert_eq!(m.epoch0, itokawa::EPOCH0);
    assert!(m.start_epoch().is_some());
}

#[test]
fn propagation_conserves_energy_and_is_consistent() {
    let m = itokawa::mission();
    let cuts = manoeuvre_indices();
    let mut starts = vec![0];
    starts.extend(&cuts);
    starts.push(m.samples.len());
    for w in starts.windows(2) {
        let arc = &m.samples[w[0]..w[1]];
        let e0 = energy(&arc[0].r_n, &arc[0].v_n);
        for s in arc {
            let e = energy(&s.r_n, &s.v_n);
            assert!(
                (e - e0).abs() < 1e-9 * (0.5 * s.v_n.norm_squared() + itokawa::GM / s.r_n.norm()),
                "energy drift {e} vs {e0}"
            );
        }
        // Velocities agree with central differences of positions (O(Δt²·|a'|)).
        for k in 1..arc.len() - 1 {
            let fd = (arc[k + 1].r_n - arc[k - 1].r_n) / (2.0 * itokawa::SAMPLE_STEP);
            assert!(
                (fd - arc[k].v_n).norm() < 1e-7,
                "{}",
                (fd - arc[k].v_n).norm()
            );
        }
    }
    // Two bound arcs (negative energy) and flybys.
    let bound: Vec<bool> = starts[..starts.len() - 1]
        .iter()
        .map(|&k| energy(&m.samples[k].r_n, &m.samples[k].v_n) < 0.0)
        .collect();
    assert_eq!(bound, vec![true, false, false, true, false, false]);
    // The impulsive manoeuvres change the velocity at a fixed position.
    for &k in &cuts {
        let (a, b) = (&m.samples[k - 1], &m.samples[k]);
        let predicted = a.r_n + a.v_n * itokawa::SAMPLE_STEP;
        assert!(
            (predicted - b.r_n).norm() < 0.5,
            "position continuous across the manoeuvre"
        );
        assert!((b.v_n - a.v_n).norm() > 0.01, "Δv at the manoeuvre");
    }
}

#[test]
fn attitude_and_sun_model() {
    let m = itokawa::mission();
    // Pole of the embedded attitude: body +z maps to the pole in {N}, and it is retrograde.
    let s0 = &m.samples[0];
    let pole = s0.q_n_t * Vector3::z();
    assert!((pole - itokawa::pole_n().into_inner()).norm() < 1e-12);
    assert!(pole.z < -0.99, "pole near ecliptic latitude −89.7°");
    let k = 10;
    let dq = m.samples[k].q_n_t * m.samples[0].q_n_t.inverse();
    let w = dq.scaled_axis() / (m.samples[k].t - m.samples[0].t);
    assert!((w.norm() - 2.0 * std::f64::consts::PI / (12.132 * 3600.0)).abs() < 1e-12);
    assert!(w.z < 0.0, "retrograde with respect to the ecliptic");
    // Sun direction moves a few degrees over 3 days, in the ecliptic.
    let first = m.samples[0].sun_n;
    let last = m.samples.last().unwrap().sun_n;
    let ang = first.dot(&last).clamp(-1.0, 1.0).acos().to_degrees();
    assert!((1.0..6.0).contains(&ang), "Sun turned by {ang}°");
    assert!(first.z.abs() < (2.0f64).to_radians().sin());
}

#[test]
fn slicing_of_the_embedded_mission() {
    let m = itokawa::mission();
    let sl = preprocess::slice(m, &PreprocessSettings::default());
    let legs = preprocess::legs(m, &PreprocessSettings::default()).unwrap();
    assert!((6..=15).contains(&legs.len()), "{} legs", legs.len());
    for l in &legs {
        assert!(
            l.samples.len() >= 100,
            "leg {} has {} samples",
            l.id,
            l.samples.len()
        );
    }
    let cuts: Vec<usize> = sl
        .iter()
        .filter(|s| s.start_reason == CutReason::Manoeuvre)
        .map(|s| s.range.0)
        .collect();
    assert_eq!(cuts, manoeuvre_indices());
    let crossings = sl
        .iter()
        .filter(|s| s.start_reason == CutReason::Hemisphere)
        .count();
    assert!(crossings >= 4, "{crossings} equator crossings");
}

#[test]
fn deterministic() {
    assert_eq!(&itokawa::build(), itokawa::mission());
}

fn assert_same(a: &Mission, b: &Mission, pos_rel: f64) {
    assert_eq!(a.samples.len(), b.samples.len());
    assert_eq!(a.name, b.name);
    assert_eq!(a.epoch0, b.epoch0);
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert!((x.t - y.t).abs() < 1e-9);
        assert!(
            (x.r_n - y.r_n).norm() <= pos_rel * x.r_n.norm(),
            "{} vs {}",
            x.r_n,
            y.r_n
        );
        assert!((x.v_n - y.v_n).norm() <= pos_rel * x.v_n.norm().max(1e-3));
        assert!(x.q_n_t.angle_to(&y.q_n_t) < 1e-9);
        assert!((x.sun_n.into_inner() - y.sun_n.into_inner()).norm() < 1e-12);
    }
}

#[test]
fn csv_round_trip_is_exact() {
    let m = itokawa::mission();
    let text = raffaello_mapper::mission::export::csv(m);
    let back = Mission::from_csv_str(&text, "itokawa.csv").unwrap();
    assert_eq!(
        (&back.name, &back.epoch0, back.spin_axis_t),
        (&m.name, &m.epoch0, m.spin_axis_t)
    );
    assert_eq!(back.samples.len(), m.samples.len());
    for (a, b) in m.samples.iter().zip(&back.samples) {
        // Shortest round-trip printing: times and states are bit-exact; unit quantities are
        // renormalised on reading, which may move them by an ulp.
        assert!(a.t == b.t && a.r_n == b.r_n && a.v_n == b.v_n);
        assert!((a.q_n_t.coords - b.q_n_t.coords).norm() < 1e-15);
        assert!((a.sun_n.into_inner() - b.sun_n.into_inner()).norm() < 1e-15);
    }
}

#[test]
fn ccsds_round_trip() {
    let m = itokawa::mission();
    let (oem, aem, sun) = (
        raffaello_mapper::mission::export::oem(m),
        raffaello_mapper::mission::export::aem(m),
        raffaello_mapper::mission::export::sun_oem(m),
    );
    let back = Mission::from_ccsds_str(&oem, "sc.oem", &aem, "t.aem", &sun, "sun.oem").unwrap();
    assert_same(m, &back, 1e-12);
    // Through files as well.
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    std::fs::write(p("sc.oem"), &oem).unwrap();
    std::fs::write(p("t.aem"), &aem).unwrap();
    std::fs::write(p("sun.oem"), &sun).unwrap();
    let back = Mission::from_ccsds(&p("sc.oem"), &p("t.aem"), &p("sun.oem")).unwrap();
    assert_same(m, &back, 1e-12);
}

#[test]
fn sun_oem_interpolates_between_samples() {
    // Thin the Sun OEM to every 20th record: Lagrange interpolation must still give the Sun
    // direction at the spacecraft epochs to ~1e-10 rad.
    let m = itokawa::mission();
    let sun = raffaello_mapper::mission::export::sun_oem(m);
    let mut kept = String::new();
    let mut k = 0usize;
    let n = m.samples.len();
    for line in sun.lines() {
        if line.starts_with("20") {
            if k % 20 == 0 || k == n - 1 {
                kept.push_str(line);
                kept.push('\n');
            }
            k += 1;
        } else {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    let back = Mission::from_ccsds_str(
        &raffaello_mapper::mission::export::oem(m),
        "sc",
        &raffaello_mapper::mission::export::aem(m),
        "t",
        &kept,
        "sun",
    )
    .unwrap();
    for (a, b) in m.samples.iter().zip(&back.samples) {
        assert!((a.sun_n.into_inner() - b.sun_n.into_inner()).norm() < 1e-10);
    }
}

/// The scenario is not shaped for any facility: the spacecraft goes once round the target, so
/// the phase angle runs from near the Sun line to behind the target.
#[test]
fn phase_angle_spans_the_orbit() {
    let m = itokawa::mission();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &m.samples {
        let phase = s
            .r_n
            .normalize()
            .dot(&s.sun_n)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        lo = lo.min(phase);
        hi = hi.max(phase);
    }
    assert!(
        lo < 20.0 && hi > 160.0,
        "phase angle spans {lo:.1}°..{hi:.1}°"
    );
}
