//! The hosting envelope (`run::envelope`) against the solver that does not use it: every
//! sample of a piece the unguided solver (`legs::solve`) maps feasibly is hostable; a hover
//! the solver maps whole is hostable at every sample; a mission that would put the camera
//! inside the mock-up is hostable nowhere; the envelope is the same on 1 and 2 threads.

use raffaello_mapper::facility::Facility;
use raffaello_mapper::mission::generate::{families, Motion, Spec};
use raffaello_mapper::mission::itokawa;
use raffaello_mapper::optimise::legs::{self, LegStatus};
use raffaello_mapper::run::{self, MapSettings};

fn settings(threads: usize) -> MapSettings {
    let mut s = MapSettings::for_facility(&Facility::raffaello());
    s.preprocess.length_scale = 1.0 / 2000.0;
    s.envelope.threads = Some(threads);
    s.solve.threads = Some(threads);
    s
}

/// Mission samples in pieces the unguided solver maps feasibly that the envelope calls not
/// hostable, and the mission samples in those pieces.
fn unguided_against_envelope(
    name: &str,
    mission: &raffaello_mapper::mission::Mission,
) -> (usize, usize) {
    let s = settings(2);
    let facility = Facility::raffaello();
    let hosted = run::envelope(mission, &facility, &s).expect("envelope");
    let hostable: Vec<bool> = hosted.envelope.mission.iter().map(|m| m.hostable).collect();
    let outcomes = legs::solve(&hosted.facility, &hosted.legs, &s.solve, None);
    let (mut missed, mut mapped) = (0, 0);
    for o in &outcomes {
        let feasible = matches!(o.status, LegStatus::Converged | LegStatus::Stalled)
            && o.max_constraint <= 0.0;
        if !feasible {
            continue;
        }
        for sample in &o.leg.samples {
            mapped += 1;
            if !hostable[sample.mission_index] {
                missed += 1;
                eprintln!(
                    "{name}: piece {} maps mission sample {} that the envelope does not host",
                    o.label, sample.mission_index
                );
            }
        }
    }
    (missed, mapped)
}

#[test]
fn every_sample_the_unguided_solver_maps_is_hostable() {
    // The embedded mission's first day (its first legs; the whole mission takes the unguided
    // solver minutes, bisecting what the room cannot host).
    let mut day = itokawa::mission().clone();
    day.samples.truncate(961);
    let mut missions: Vec<(String, raffaello_mapper::mission::Mission)> =
        vec![("embedded, first day".into(), day)];
    // One of each motion: the first orbit, hover, flyby and manoeuvre of the families.
    let mut kinds = Vec::new();
    for spec in families() {
        let kind = std::mem::discriminant(&spec.motion);
        if !kinds.contains(&kind) {
            kinds.push(kind);
            missions.push((spec.name(), spec.mission()));
        }
    }
    let mut total = 0;
    for (name, m) in &missions {
        let (missed, mapped) = unguided_against_envelope(name, m);
        eprintln!(
            "{name}: {mapped} mission samples mapped without the envelope, {missed} not hostable"
        );
        assert_eq!(
            missed, 0,
            "{name}: the envelope misses samples the solver maps"
        );
        total += mapped;
    }
    assert!(total > 500, "too little mapped to compare: {total}");
}

#[test]
fn a_hover_mapped_whole_is_hostable_everywhere() {
    let hover = Spec {
        motion: Motion::Hover {
            range_m: 1500.0,
            latitude_deg: 20.0,
        },
        phase_deg: 90.0,
        duration_s: 4.0 * 3600.0,
        step_s: 120.0,
    };
    let m = hover.mission();
    let r = run::map(&m, &Facility::raffaello(), &settings(2), None).expect("map");
    let mapped: usize = r
        .pieces
        .iter()
        .filter(|p| p.in_plan())
        .map(|p| p.outcome.leg.samples.len())
        .sum();
    // The hover is the kind of motion the room hosts whole: a test that maps nothing proves
    // nothing.
    assert!(
        mapped + 2 * r.legs.len() >= m.samples.len(),
        "the hover maps {mapped} of {} samples",
        m.samples.len()
    );
    for (k, h) in r.envelope.mission.iter().enumerate() {
        let in_a_leg = r
            .legs
            .iter()
            .any(|l| l.samples.iter().any(|s| s.mission_index == k));
        if in_a_leg {
            assert!(h.hostable, "hover sample {k} not hostable ({})", h.binding);
        }
    }
}

#[test]
fn a_camera_inside_the_mock_up_is_hostable_nowhere() {
    // 300 m from the centre of a target whose longest semi-axis is 267.5 m: at 1/2000 the
    // camera would sit 15 cm from the mock-up's centre, inside the ball the collision model
    // gives the mock-up (13.4 cm) widened by the camera body and the robots' margin.
    let inside = Spec {
        motion: Motion::Hover {
            range_m: 300.0,
            latitude_deg: 0.0,
        },
        phase_deg: 90.0,
        duration_s: 2.0 * 3600.0,
        step_s: 300.0,
    };
    let m = inside.mission();
    let e = run::envelope(&m, &Facility::raffaello(), &settings(2))
        .expect("envelope")
        .envelope;
    assert_eq!(e.hostable(), 0, "bindings {:?}", e.bindings());
    assert!(e.mission_samples() > 20);
    // Not a marginal refusal: every placement violates some row by centimetres at least
    // (the payload balls alone overlap by more).
    let least = e
        .mission
        .iter()
        .map(|h| h.worst)
        .fold(f64::INFINITY, f64::min);
    assert!(least > 0.02, "least violation {least} ({:?})", e.bindings());
}

#[test]
fn one_and_two_threads_give_the_same_envelope() {
    let m = itokawa::mission();
    let a = run::envelope(m, &Facility::raffaello(), &settings(1))
        .expect("envelope")
        .envelope;
    let b = run::envelope(m, &Facility::raffaello(), &settings(2))
        .expect("envelope")
        .envelope;
    assert_eq!(a.mission.len(), b.mission.len());
    for (x, y) in a.mission.iter().zip(&b.mission) {
        assert_eq!(x.hostable, y.hostable);
        assert_eq!(x.binding, y.binding);
        assert_eq!(x.worst.to_bits(), y.worst.to_bits());
    }
    for (la, lb) in a.legs.iter().zip(&b.legs) {
        for (x, y) in la.iter().zip(lb) {
            assert_eq!(x.worst.to_bits(), y.worst.to_bits());
            assert_eq!(
                x.cells.iter().collect::<Vec<_>>(),
                y.cells.iter().collect::<Vec<_>>()
            );
        }
    }
}
