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

/// A run of hosted stretches that one placement holds after all (the envelope's grid is
/// conservative) is tried whole and kept whole: practice_approach at δ_L = 1/669 in the
/// embedded facility has such a run, and the trial flies from the thesis' start. Without the
/// trial (or with a trial that never flies) each of its stretches is a piece of its own.
#[test]
fn a_run_one_placement_holds_is_kept_whole() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/missions/practice_approach/mission.csv");
    let mission = raffaello_mapper::mission::Mission::from_csv(&path).unwrap();
    let mut s = settings();
    s.preprocess.length_scale = 1.0 / 669.0;
    let run = run::map(&mission, &Facility::raffaello(), &s, None).unwrap();
    check_cut("practice_approach @ 1/669", &run);
    let mut whole_runs = 0;
    for (index, leg) in run.legs.iter().enumerate() {
        let stretches = run.envelope.stretches(leg, index);
        for p in run
            .pieces
            .iter()
            .filter(|p| p.in_plan() && p.outcome.leg.id == leg.id)
        {
            let at = positions(leg, &p.outcome.leg);
            let (first, last) = (at[0], at[at.len() - 1]);
            let held = stretches
                .iter()
                .filter(|st| {
                    let [a, b] = st.samples();
                    a <= last && first <= b
                })
                .count();
            if held > 1 {
                whole_runs += 1;
                // Every sample of the stretches it holds is in the piece.
                assert_eq!(at.len(), last - first + 1, "{}", p.outcome.label);
            }
        }
    }
    assert!(whole_runs >= 1, "no run of stretches was mapped whole");
}
