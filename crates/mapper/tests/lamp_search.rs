//! Lamp placement ([`raffaello_mapper::lamp::search`]): the pose chosen lies in the region,
//! ranks at least as high as the facility's own lamp when that lamp is a candidate, scores as
//! an independent run of the mapper says, and is the same for any thread count.

use raffaello_mapper::facility::{Facility, LampRegion};
use raffaello_mapper::lamp::{search, LampChoice, LampScore, LampSearchError, LampSearchSettings};
use raffaello_mapper::mission::generate::{Motion, Spec};
use raffaello_mapper::mission::Mission;
use raffaello_mapper::run::{self, MapSettings};

/// A short orbit (12 h every 10 min, 73 samples) at the range the facility hosts at the
/// default length scale.
fn mission() -> Mission {
    Spec {
        motion: Motion::Orbit {
            radius_m: 2500.0,
            inclination_deg: 20.0,
        },
        phase_deg: 90.0,
        duration_s: 12.0 * 3600.0,
        step_s: 600.0,
    }
    .mission()
}

/// A small search, so the tests stay quick.
fn small() -> LampSearchSettings {
    LampSearchSettings {
        subsample: 200,
        starts: 8,
        seeds: 1,
        shortlist: 3,
        finalists: 2,
        ..LampSearchSettings::default()
    }
}

fn settings(threads: usize) -> MapSettings {
    let mut s = MapSettings::default();
    s.solve.threads = Some(threads);
    s
}

/// `(hostable, mapped)` first, then lower cost: whether `a` ranks at least as high as `b`.
fn at_least(a: &LampScore, b: &LampScore) -> bool {
    (a.hostable, a.mapped) > (b.hostable, b.mapped)
        || ((a.hostable, a.mapped) == (b.hostable, b.mapped) && a.cost <= b.cost)
}

/// The chosen facility re-mapped from scratch scores as the choice says, and carries the
/// chosen pose and nothing else changed; its TOML reads back to it.
fn check_independently(choice: &LampChoice, given: &Facility, mission: &Mission, s: &MapSettings) {
    let f = &choice.facility;
    let p = &choice.chosen.pose;
    assert_eq!(f.lamp.position_m, p.position_m);
    assert_eq!(f.lamp.beam, p.beam);
    let mut same = f.clone();
    same.lamp = given.lamp;
    assert_eq!(&same, given, "only the lamp pose may change");
    let run = run::map(mission, f, s, None).unwrap();
    let c = run.coverage();
    assert_eq!(c.hostable, choice.chosen.hostable);
    assert_eq!(c.mapped, choice.chosen.mapped);
    assert_eq!(c.mission_samples, mission.samples.len());
    let back = Facility::from_toml_str(&f.to_toml(), "chosen.toml").unwrap();
    assert_eq!(&back, f);
}

#[test]
fn the_choice_is_in_the_region_ranks_first_and_is_the_same_on_any_thread_count() {
    let m = mission();
    let f = Facility::raffaello();
    let region = f.lamp_region.unwrap();
    assert!(region.contains(&f.lamp));
    let one = search(&m, &f, &settings(1), &small()).unwrap();
    let two = search(&m, &f, &settings(2), &small()).unwrap();
    assert_eq!(one, two, "1 and 2 threads differ");
    assert!(one.baseline_in_region);
    assert!(region.contains(&one.facility.lamp));
    assert!(at_least(&one.chosen, &one.baseline), "{one:?}");
    // The baseline is the facility's lamp, scored as an independent run scores it.
    let run = run::map(&m, &f, &settings(2), None).unwrap();
    assert_eq!(one.baseline.hostable, run.coverage().hostable);
    assert_eq!(one.baseline.mapped, run.coverage().mapped);
    assert!(
        one.baseline.hostable > 0,
        "the test mission must be partly hostable"
    );
    check_independently(&one, &f, &m, &settings(2));
    assert!(
        one.evaluations.coarse > 8 && one.evaluations.maps <= 3,
        "{:?}",
        one.evaluations
    );
}

#[test]
fn a_lamp_outside_the_region_is_reported_never_chosen() {
    let m = mission();
    let mut f = Facility::raffaello();
    // A region that leaves the lamp out (x of the lamp is 1.475 m).
    let region = LampRegion {
        x_m: [1.8, 2.4],
        ..f.lamp_region.unwrap()
    };
    f.lamp_region = Some(region);
    assert!(!region.contains(&f.lamp));
    let choice = search(&m, &f, &settings(2), &small()).unwrap();
    assert!(!choice.baseline_in_region);
    assert!(
        region.contains(&choice.facility.lamp),
        "{:?}",
        choice.chosen.pose
    );
    assert_ne!(choice.chosen.pose, choice.baseline.pose);
    check_independently(&choice, &f, &m, &settings(2));
}

#[test]
fn a_region_of_one_pose_chooses_it() {
    let m = mission();
    let mut f = Facility::raffaello();
    let pose = [1.9, -1.2, 1.6, 100.0, -20.0];
    f.lamp_region = Some(LampRegion {
        x_m: [pose[0]; 2],
        y_m: [pose[1]; 2],
        height_m: [pose[2]; 2],
        azimuth_deg: [pose[3]; 2],
        elevation_deg: [pose[4]; 2],
    });
    f.validate().unwrap();
    let choice = search(&m, &f, &settings(2), &small()).unwrap();
    let p = choice.chosen.pose;
    assert_eq!(p.position_m, [pose[0], pose[1], pose[2]]);
    assert!((p.azimuth_deg - pose[3]).abs() < 1e-9 && (p.elevation_deg - pose[4]).abs() < 1e-9);
    check_independently(&choice, &f, &m, &settings(2));
}

#[test]
fn no_region_and_bad_settings_are_errors() {
    let m = mission();
    let mut f = Facility::raffaello();
    f.lamp_region = None;
    let e = search(&m, &f, &settings(1), &small()).unwrap_err();
    assert!(matches!(e, LampSearchError::NoRegion), "{e}");
    assert!(e.to_string().contains("[lamp_region]"), "{e}");
    let bad = LampSearchSettings {
        finalists: 0,
        ..small()
    };
    let e = search(&m, &Facility::raffaello(), &settings(1), &bad).unwrap_err();
    assert!(matches!(e, LampSearchError::Settings(_)), "{e}");
}
