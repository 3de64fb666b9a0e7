//! The envelope-guided leg solver (`legs::solve_hosted`, as `run::map` calls it): samples no
//! placement hosts are left out unsolved as `not_hostable` pieces, no solved piece spans one,
//! every mapped sample is hostable, a leg the envelope holds whole is solved exactly as the
//! unguided solver solves it, and the plan maps at least 95 % of what the envelope hosts.

use raffaello_mapper::facility::Facility;
use raffaello_mapper::leg::Leg;
use raffaello_mapper::mission::generate::{families, Motion, Spec};
use raffaello_mapper::mission::itokawa;
use raffaello_mapper::optimise::legs::{self, LegStatus};
use raffaello_mapper::run::{self, MapRun, MapSettings};

fn settings() -> MapSettings {
    let mut s = MapSettings::for_facility(&Facility::raffaello());
    s.preprocess.length_scale = 1.0 / 2000.0;
    s
}

/// Positions in `whole` of the samples of `piece` (a piece of that leg).
fn positions(whole: &Leg, piece: &Leg) -> Vec<usize> {
    piece
        .samples
        .iter()
        .map(|s| {
            whole
                .samples
                .iter()
                .position(|w| w.mission_index == s.mission_index)
                .expect("a piece's samples are samples of its leg")
        })
        .collect()
}

/// Checks the invariants of the envelope's cut on `run` and returns the share of the hostable
/// mission samples it maps.
fn check_cut(name: &str, run: &MapRun) -> f64 {
    for (index, whole) in run.legs.iter().enumerate() {
        let hosting = &run.envelope.legs[index];
        let mut unhostable_in_pieces = vec![0usize; hosting.len()];
        for p in run.pieces.iter().filter(|p| p.outcome.leg.id == whole.id) {
            let at = positions(whole, &p.outcome.leg);
            let hostable = at.iter().filter(|&&k| hosting[k].hostable()).count();
            if let LegStatus::NotHostable(_) = p.outcome.status {
                assert_eq!(
                    hostable, 0,
                    "{name}: piece {} not hostable",
                    p.outcome.label
                );
                assert!(!p.in_plan());
                for &k in &at {
                    unhostable_in_pieces[k] += 1;
                }
            } else {
                assert_eq!(
                    hostable,
                    at.len(),
                    "{name}: piece {} ({}) spans an unhostable sample",
                    p.outcome.label,
                    p.outcome.status
                );
            }
        }
        for (k, h) in hosting.iter().enumerate() {
            if !h.hostable() {
                assert_eq!(
                    unhostable_in_pieces[k], 1,
                    "{name}: leg {} sample {k} is unhostable but in {} not_hostable pieces",
                    whole.id, unhostable_in_pieces[k]
                );
            }
        }
    }
    let mut mapped = std::collections::BTreeSet::new();
    for p in run.pieces.iter().filter(|p| p.in_plan()) {
        mapped.extend(p.outcome.leg.samples.iter().map(|s| s.mission_index));
    }
    for &m in &mapped {
        assert!(
            run.envelope.mission[m].hostable,
            "{name}: mission sample {m} is mapped but not hostable"
        );
    }
    let hostable = run.envelope.hostable();
    if hostable == 0 {
        1.0
    } else {
        mapped.len() as f64 / hostable as f64
    }
}

fn family(pick: impl Fn(&Spec) -> bool) -> Spec {
    families()
        .into_iter()
        .find(pick)
        .expect("the families hold such a mission")
}

#[test]
fn the_embedded_mission_maps_what_its_envelope_hosts() {
    let run = run::map(
        itokawa::mission(),
        &Facility::raffaello(),
        &settings(),
        None,
    )
    .unwrap();
    let share = check_cut("embedded", &run);
    assert!(share >= 0.95, "embedded: {share}");
}

#[test]
fn families_map_what_their_envelope_hosts_and_leave_the_rest_unsolved() {
    let specs = [
        family(|s| matches!(s.motion, Motion::Orbit { .. }) && s.phase_deg == 45.0),
        family(|s| matches!(s.motion, Motion::Hover { latitude_deg, .. } if latitude_deg == 45.0)),
        family(|s| matches!(s.motion, Motion::Flyby { .. })),
        family(|s| matches!(s.motion, Motion::Manoeuvre { .. })),
    ];
    let facility = Facility::raffaello();
    let mut cut_somewhere = false;
    for spec in specs {
        let run = run::map(&spec.mission(), &facility, &settings(), None).unwrap();
        let share = check_cut(&spec.name(), &run);
        assert!(share >= 0.95, "{}: {share}", spec.name());
        cut_somewhere |= run
            .pieces
            .iter()
            .any(|p| matches!(p.outcome.status, LegStatus::NotHostable(_)));
    }
    // The test must see the cut at work somewhere, or it proves nothing about it.
    assert!(cut_somewhere, "no mission had an unhostable sample");
}

#[test]
fn a_hover_the_envelope_holds_whole_is_solved_as_before() {
    let spec =
        family(|s| matches!(s.motion, Motion::Hover { latitude_deg, .. } if latitude_deg == 30.0));
    let facility = Facility::raffaello();
    let s = settings();
    let run = run::map(&spec.mission(), &facility, &s, None).unwrap();
    assert!(run.envelope.share() == 1.0, "{}", run.envelope.share());
    let before = legs::solve(&run.facility, &run.legs, &s.solve, None);
    let key = |o: &legs::LegOutcome| (o.label.clone(), o.leg.mission_range, o.status.clone(), o.x);
    let after: Vec<_> = run.pieces.iter().map(|p| key(&p.outcome)).collect();
    let before: Vec<_> = before.iter().map(key).collect();
    assert_eq!(after, before);
    assert!(run
        .pieces
        .iter()
        .all(|p| p.in_plan() && p.outcome.depth == 0));
}
