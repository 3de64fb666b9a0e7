//! Lamp placement ([`raffaello_mapper::lamp::search`]): the pose chosen lies in the region,
//! ranks at least as high as the facility's own lamp when that lamp is a candidate, scores as
//! an independent run of the mapper says, and is the same for any thread count.

use raffaello_mapper::facility::{Facility, LampRegion};
use raffaello_mapper::lamp::{
    search, search_mapped, LampChoice, LampScore, LampSearchError, LampSearchSettings,
};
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
    let (two, mapped) = search_mapped(&m, &f, &settings(2), &small()).unwrap();
    assert_eq!(one, two, "1 and 2 threads differ");
    // The search's map of the chosen pose is the run a caller would make in its facility.
    let again = run::map(&m, &two.facility, &settings(2), None).unwrap();
    assert_eq!(mapped.facility, again.facility);
    assert_eq!(mapped.envelope, again.envelope);
    assert_eq!(mapped.plan, again.plan);
    assert_eq!(mapped.coverage(), again.coverage());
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

/// The region on a grid: 3 values of each of its 5 ranges (at 1/6, 1/2 and 5/6), 243 poses.
fn region_grid(f: &Facility) -> Vec<Facility> {
    let r: LampRegion = f.lamp_region.unwrap();
    let at =
        |range: [f64; 2], k: usize| range[0] + (range[1] - range[0]) * (2 * k + 1) as f64 / 6.0;
    let mut out = Vec::new();
    for i in 0..243 {
        let k = [i % 3, i / 3 % 3, i / 9 % 3, i / 27 % 3, i / 81];
        let mut g = f.clone();
        g.lamp = f.lamp.with_pose(
            [at(r.x_m, k[0]), at(r.y_m, k[1]), at(r.height_m, k[2])],
            at(r.azimuth_deg, k[3]),
            at(r.elevation_deg, k[4]),
        );
        out.push(g);
    }
    out
}

#[test]
fn the_choice_hosts_at_least_as_much_as_the_best_pose_of_a_grid_over_the_region() {
    // A mission the embedded lamp cannot host at all, where the region's poses host from
    // nothing to about half: the lamp pose is all that matters.
    let m = Spec {
        motion: Motion::Orbit {
            radius_m: 2400.0,
            inclination_deg: 60.0,
        },
        phase_deg: 60.0,
        duration_s: 12.0 * 3600.0,
        step_s: 600.0,
    }
    .mission();
    let f = Facility::raffaello();
    let s = settings(2);
    let choice = search(&m, &f, &s, &LampSearchSettings::default()).unwrap();
    let mut best = (0, None);
    for g in region_grid(&f) {
        let Ok(e) = run::envelope(&m, &g, &s) else {
            continue;
        };
        if e.envelope.hostable() > best.0 {
            best = (e.envelope.hostable(), Some(g.lamp));
        }
    }
    eprintln!(
        "search: {} of {} hostable (baseline {}); best of the 243-pose grid: {} at {:?}",
        choice.chosen.hostable,
        m.samples.len(),
        choice.baseline.hostable,
        best.0,
        best.1
    );
    assert!(
        best.0 > 0,
        "the grid hosts nothing: the comparison proves nothing"
    );
    assert!(
        choice.chosen.hostable >= best.0,
        "the search ({}) hosts less than a grid pose ({})",
        choice.chosen.hostable,
        best.0
    );
}
