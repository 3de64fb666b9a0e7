//! Facility: the `[lamp_region]` table (where `--lamp auto` may put the lamp): TOML round
//! trip, refusals naming the key, and every pose of an accepted region passing the lamp's own
//! layout checks.

use raffaello_mapper::facility::{beam_from_deg, Facility, FacilityErrorKind, LampRegion};

/// The embedded facility with `region`.
fn with_region(region: LampRegion) -> Facility {
    let mut f = Facility::raffaello();
    f.lamp_region = Some(region);
    f
}

fn region() -> LampRegion {
    Facility::raffaello().lamp_region.unwrap()
}

/// Deterministic points of the unit cube (a simple LCG), for sampling poses.
fn points(n: usize) -> Vec<[f64; 5]> {
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| std::array::from_fn(|_| next())).collect()
}

/// Poses of the region: its corners, then sampled points.
fn poses(r: &LampRegion, n: usize) -> Vec<[f64; 5]> {
    let corners = (0..32).map(|i| std::array::from_fn(|k| ((i >> k) & 1) as f64));
    corners.chain(points(n)).map(|u| r.at(u)).collect()
}

/// The facility without a region, with the lamp at `pose`.
fn lamp_at(pose: [f64; 5]) -> Facility {
    let mut f = Facility::raffaello();
    f.lamp_region = None;
    f.lamp = f
        .lamp
        .with_pose([pose[0], pose[1], pose[2]], pose[3], pose[4]);
    f
}

#[test]
fn the_embedded_region_holds_the_embedded_lamp_and_round_trips() {
    let f = Facility::raffaello();
    let r = region();
    assert!(r.contains(&f.lamp));
    // The pose `--lamp auto` chose for the embedded mission (facility/raffaello.rs), read
    // back from the beam.
    assert!((f.lamp.azimuth_deg() - 91.53061224489795).abs() < 1e-9);
    assert!((f.lamp.elevation_deg() + 22.12939049586777).abs() < 1e-9);
    let text = f.to_toml();
    assert!(text.contains("\n[lamp_region]\n"), "{text}");
    let back = Facility::from_toml_str(&text, "f.toml").unwrap();
    assert_eq!(back, f);
    // Changed values survive; a file without the table has no region.
    let mut g = f.clone();
    g.lamp_region = Some(LampRegion {
        x_m: [1.0 + (0.1 + 0.2), 1.9],
        azimuth_deg: [80.0, 100.0 + 1.0 / 3.0],
        ..r
    });
    assert_eq!(Facility::from_toml_str(&g.to_toml(), "g").unwrap(), g);
    g.lamp_region = None;
    let text = g.to_toml();
    // No table (the lamp's note may still name `[lamp_region]`, where its pose came from).
    assert!(!text.contains("\n[lamp_region]\n"), "{text}");
    assert_eq!(
        Facility::from_toml_str(&text, "g").unwrap().lamp_region,
        None
    );
}

#[test]
fn poses_and_unit_coordinates() {
    let r = region();
    assert_eq!(r.at([0.0; 5]), [0.6, -1.5, 1.2, 65.0, -40.0]);
    assert_eq!(
        r.at([1.0, 2.0, 1.0, 1.0, 1.0]),
        [2.4, -1.0, 1.95, 115.0, -5.0]
    );
    let p = [1.475, -1.5, 1.775, 90.0, -25.0];
    let u = r.unit(p);
    for (a, b) in r.at(u).iter().zip(p) {
        assert!((a - b).abs() < 1e-12);
    }
    assert_eq!(beam_from_deg(90.0, 0.0), [0.0, 1.0, 0.0]);
    assert_eq!(beam_from_deg(0.0, -90.0), [0.0, 0.0, -1.0]);
    let l = Facility::raffaello()
        .lamp
        .with_pose([1.0, -1.2, 1.5], 100.0, -20.0);
    assert!((l.azimuth_deg() - 100.0).abs() < 1e-12);
    assert!((l.elevation_deg() + 20.0).abs() < 1e-12);
    // An azimuth a turn away is the same beam.
    let wrapped = LampRegion {
        azimuth_deg: [425.0, 475.0],
        ..r
    };
    assert!(wrapped.contains(&Facility::raffaello().lamp));
}

#[test]
fn every_pose_of_an_accepted_region_passes_the_lamp_checks() {
    // The embedded region, and regions pushed against the walls, the ceiling and the bases
    // that the validation still accepts: every pose sampled from them is a valid lamp.
    let r = region();
    let variants = [
        r,
        LampRegion {
            azimuth_deg: [-180.0, 180.0],
            elevation_deg: [-90.0, 90.0],
            x_m: [0.0, 1.0],
            y_m: [-1.4, 0.9],
            height_m: [1.0, 1.85],
        },
        LampRegion {
            height_m: [1.9, 1.9],
            elevation_deg: [-10.0, 30.0],
            ..r
        },
        LampRegion {
            x_m: [2.8, 3.25],
            y_m: [-1.5, 1.2],
            azimuth_deg: [150.0, 250.0],
            ..r
        },
    ];
    let mut accepted = 0;
    for v in variants {
        if with_region(v).validate().is_err() {
            continue;
        }
        accepted += 1;
        for pose in poses(&v, 400) {
            if let Err(e) = lamp_at(pose).validate() {
                panic!("region {v:?} accepted, pose {pose:?} is not: {e}");
            }
        }
    }
    assert!(accepted >= 2, "only {accepted} regions accepted");
}

#[test]
fn a_region_with_an_invalid_pose_is_refused() {
    // Each region has a corner or sampled pose that fails the lamp's layout checks.
    let r = region();
    let variants = [
        LampRegion {
            y_m: [-1.51, -1.0],
            ..r
        },
        LampRegion {
            height_m: [1.2, 2.1],
            ..r
        },
        LampRegion {
            x_m: [1.6, 2.6],
            y_m: [-1.5, -0.5],
            ..r
        },
        // Through the ceiling at the steepest beams only (the body's back end rises).
        LampRegion {
            height_m: [1.2, 2.05],
            elevation_deg: [-60.0, -5.0],
            ..r
        },
    ];
    for v in variants {
        let bad = poses(&v, 2000)
            .into_iter()
            .find(|p| lamp_at(*p).validate().is_err());
        assert!(bad.is_some(), "{v:?}: no invalid pose found");
        let e = with_region(v).validate().unwrap_err();
        assert!(e.key().starts_with("lamp_region."), "{v:?}: {e}");
    }
}

#[test]
fn impossible_regions_are_refused_naming_the_key_and_line() {
    let text = Facility::raffaello().to_toml();
    let cases = [
        // Outside the room: past the west wall.
        (
            "x_m = [0.6, 2.4]",
            "x_m = [3.0, 3.6]",
            "lamp_region.x_m",
            "west wall",
        ),
        // Over GP12_2's base.
        (
            "y_m = [-1.5, -1.0]",
            "y_m = [-0.6, -0.2]",
            "lamp_region.y_m",
            "GP12_2's base column",
        ),
        (
            "height_m = [1.2, 1.95]",
            "height_m = [1.95, 1.2]",
            "lamp_region.height_m",
            "[low, high]",
        ),
        (
            "height_m = [1.2, 1.95]",
            "height_m = [1.2, 2.4]",
            "lamp_region.height_m",
            "ceiling",
        ),
        (
            "elevation_deg = [-40.0, -5.0]",
            "elevation_deg = [-100.0, -5.0]",
            "lamp_region.elevation_deg",
            "[-90, 90]",
        ),
        (
            "azimuth_deg = [65.0, 115.0]",
            "azimuth_deg = [0.0, 400.0]",
            "lamp_region.azimuth_deg",
            "360",
        ),
        (
            "x_m = [0.6, 2.4]",
            "x_m = [nan, 2.4]",
            "lamp_region.x_m[0]",
            "not finite",
        ),
    ];
    for (from, to, key, words) in cases {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let e = Facility::from_toml_str(&bad, "f.toml").unwrap_err();
        assert_eq!(e.kind(), FacilityErrorKind::Invalid, "{to}: {e}");
        assert_eq!(e.key(), key, "{to}: {e}");
        assert!(e.message().contains(words), "{to}: {e}");
        let field = to.split(' ').next().unwrap();
        let line = bad
            .lines()
            .position(|l| l.starts_with(&format!("{field} = ")) && l.contains(to))
            .map(|n| n + 1);
        assert_eq!(e.line(), line, "{to}: {e}");
    }
    // An unknown key of the table is named too.
    let bad = text.replacen("height_m = [1.2, 1.95]", "hieght_m = [1.2, 1.95]", 1);
    let e = Facility::from_toml_str(&bad, "f.toml").unwrap_err();
    assert_eq!(e.key(), "lamp_region.hieght_m");
}
