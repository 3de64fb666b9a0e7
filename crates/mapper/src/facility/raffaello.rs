//! The embedded RAFFAELLO facility ([`Facility::raffaello`]) and the source of each of its
//! values: each part's values sit beside the notes ([`Note`]) that give their thesis table or
//! mark them as assumptions. [`Facility::to_toml`] prints the notes as comments
//! ([`note`]), so a value and its source change together.

use super::{
    beam_from_deg, robot_table, CameraModel, Facility, Lamp, LampRegion, Margins, Mockup, Robot,
    RobotMount, Room, TargetRange,
};
use crate::placement::XBounds;

/// The source of a value (or of a whole table), printed as a comment above it.
pub(super) struct Note {
    /// The key within its table; empty for the table itself (printed above its header).
    key: &'static str,
    /// The comment, one or more lines without the `# `.
    text: &'static str,
}

impl Note {
    const fn table(text: &'static str) -> Note {
        Note { key: "", text }
    }

    const fn key(key: &'static str, text: &'static str) -> Note {
        Note { key, text }
    }
}

/// The note of `key` in `table` (named as in error keys: `room`, `robots[1]`; `key` empty
/// for the table itself), if the embedded facility documents it.
pub(super) fn note(table: &str, key: &str) -> Option<&'static str> {
    notes(table)
        .into_iter()
        .flatten()
        .find(|n| n.key == key)
        .map(|n| n.text)
}

/// The notes that apply to `table`: its own, then those it shares (the `[[robots]]` keys).
fn notes(table: &str) -> [&'static [Note]; 2] {
    const NONE: &[Note] = &[];
    match table {
        "room" => [ROOM_NOTES, NONE],
        "lamp" => [LAMP_NOTES, NONE],
        "lamp_region" => [LAMP_REGION_NOTES, NONE],
        "target_range" => [TARGET_RANGE_NOTES, NONE],
        "margins" => [MARGINS_NOTES, NONE],
        "camera" => [CAMERA_NOTES, NONE],
        "mockup" => [MOCKUP_NOTES, NONE],
        "bounds" => [BOUNDS_NOTES, NONE],
        _ => match Robot::BOTH.into_iter().find(|&r| robot_table(r) == table) {
            Some(Robot::Camera) => [GP12_1_NOTES, ROBOT_NOTES],
            Some(Robot::Target) => [GP12_2_NOTES, ROBOT_NOTES],
            None => [NONE, NONE],
        },
    }
}

impl Facility {
    /// The RAFFAELLO facility with the thesis values (Tables 2.2–2.5, 2.7, 1.10) and the
    /// documented assumptions listed in the module docs.
    pub fn raffaello() -> Facility {
        Facility {
            robots: [gp12_1(), gp12_2()],
            room: ROOM,
            lamp: lamp(),
            lamp_region: Some(LAMP_REGION),
            target_range: TARGET_RANGE,
            margins: MARGINS,
            camera: CameraModel::basler_sca1300_8mm(),
            mockup: mockup(),
            bounds: BOUNDS,
        }
    }
}

/// Notes of the keys both `[[robots]]` tables share.
const ROBOT_NOTES: &[Note] = &[
    Note::key(
        "speed_rad_s",
        "Table 1.10: maximum joint speeds (S L U R B T).",
    ),
    Note::key(
        "accel_rad_s2",
        "Assumption: joint acceleration limits (S L U R B T) of the ramps into and out of legs.\n\
         Yaskawa publishes none for the GP12; a conservative choice, far below what the arm\n\
         does (it reaches its Table 1.10 speeds within a fraction of a second).",
    ),
    Note::key(
        "base_radius_m",
        "Assumption: base column capsule radius (B -> J1).",
    ),
    Note::key(
        "link_radii_m",
        "Assumption: link capsule radii J1-J2, J2-J3, J3-J4, J4-J5, J5-J6, J6-EE.",
    ),
];
/// Maximum joint speeds S, L, U, R, B, T of a GP12, rad/s (Table 1.10).
const SPEEDS_RAD_S: [f64; 6] = [4.53, 4.01, 4.53, 8.20, 8.20, 12.2];
/// Maximum joint accelerations S, L, U, R, B, T of a GP12, rad/s² (assumption: Yaskawa
/// publishes no acceleration limits; a conservative choice, 1 rad/s² on the main axes and
/// 2 rad/s² on the wrist). The ramps of a plan never need more than a few hundredths of it
/// (leg rates are below 0.01 rad/s).
pub(super) const ACCEL_RAD_S2: [f64; 6] = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0];
/// Base column capsule radius, m (assumption).
const BASE_RADIUS_M: f64 = 0.18;
/// Link capsule radii J1→J2 … J6→EE, m (assumption).
const LINK_RADII_M: [f64; 6] = [0.13, 0.10, 0.10, 0.08, 0.07, 0.05];

const GP12_1_NOTES: &[Note] = &[
    Note::table("GP12_1: carries the camera (the spacecraft)."),
    Note::key("base_xyz_m", "Table 2.4: GP12_1 base at the origin of {G}."),
    Note::key("base_rpy_deg", "Base axes aligned with {G}."),
    Note::key(
        "lower_deg",
        "Table 2.2: RAFFAELLO joint ranges of GP12_1 (S L U R B T).",
    ),
];

/// GP12₁, the camera robot.
fn gp12_1() -> RobotMount {
    RobotMount {
        name: "GP12_1 (camera)".to_owned(),
        base_xyz_m: [0.0, 0.0, 0.0],
        base_rpy_deg: [0.0, 0.0, 0.0],
        lower_deg: [-170.0, -90.0, -85.0, -200.0, -140.0, -455.0],
        upper_deg: [170.0, 155.0, 150.0, 200.0, 140.0, 455.0],
        speed_rad_s: SPEEDS_RAD_S,
        accel_rad_s2: ACCEL_RAD_S2,
        goal_joint_names: None,
        base_radius_m: BASE_RADIUS_M,
        link_radii_m: LINK_RADII_M,
    }
}

const GP12_2_NOTES: &[Note] = &[
    Note::table("GP12_2: carries the asteroid mock-up (the target)."),
    Note::key("base_xyz_m", "Table 2.4: GP12_2 base position."),
    Note::key(
        "base_rpy_deg",
        "Assumption: GP12_2 faces GP12_1 (yaw 180 deg), as in Fig. 2.8.",
    ),
    Note::key(
        "lower_deg",
        "Table 2.3: RAFFAELLO joint ranges of GP12_2 (B limited to +-90 deg).",
    ),
];

/// GP12₂, the mock-up robot.
fn gp12_2() -> RobotMount {
    RobotMount {
        name: "GP12_2 (mock-up)".to_owned(),
        base_xyz_m: [2.1118, -0.1710, 0.0132],
        base_rpy_deg: [0.0, 0.0, 180.0],
        lower_deg: [-170.0, -90.0, -85.0, -200.0, -90.0, -455.0],
        upper_deg: [170.0, 155.0, 150.0, 200.0, 90.0, 455.0],
        speed_rad_s: SPEEDS_RAD_S,
        accel_rad_s2: ACCEL_RAD_S2,
        goal_joint_names: None,
        base_radius_m: BASE_RADIUS_M,
        link_radii_m: LINK_RADII_M,
    }
}

const ROOM_NOTES: &[Note] = &[Note::table(
    "Table 2.5: room boundaries (usable height 2.12 m per the table).",
)];
const ROOM: Room = Room {
    floor_z: 0.10,
    ceiling_z: 2.25,
    west_x: 3.50,
    east_x: -1.40,
    south_y: 1.45,
    north_y: -1.75,
};

const LAMP_NOTES: &[Note] = &[
    Note::table(
        "Lamp pose chosen by `--lamp auto` (raffaello_mapper::lamp::search over [lamp_region])\n\
         for the embedded mission at delta_L = 1/2000: a tripod 0.40 m in front of the north\n\
         wall, 1.70 m high, beaming 1.5 deg west of south and 22.1 deg down (thesis sec. 2.3.3\n\
         names azimuth and elevation as lamp parameters). It hosts 1657 of the mission's 2881\n\
         samples; the hand-placed pose it replaces (1.475, -1.50, 1.775) m, due south, 25 deg\n\
         down, hosted 1472. Another mission or scale may want another pose: run --lamp auto.",
    ),
    Note::key(
        "beam",
        "Unit direction the light travels; the Sun seen by the target is -beam.",
    ),
    Note::key(
        "body_length_m",
        "Body cylinder extends this far behind the aperture.",
    ),
    Note::key(
        "stand_radius_m",
        "Tripod modelled as a vertical cylinder floor -> lamp.",
    ),
];
/// The lamp at the pose `--lamp auto` chose for the embedded mission at 1/2000 (see
/// [`LAMP_NOTES`]): the search's values as found, not rounded.
fn lamp() -> Lamp {
    Lamp {
        position_m: [1.359375, -1.1029128086419753, 1.70428125],
        beam: beam_from_deg(91.53061224489795, -22.12939049586777),
        body_radius_m: 0.15,
        body_length_m: 0.20,
        stand_radius_m: 0.25,
    }
}

const LAMP_REGION_NOTES: &[Note] = &[
    Note::table(
        "Assumption: where the tripod may stand for --lamp auto: the floor strip in front of\n\
         the north wall between the robots (the stand touching the wall at y = -1.5 m, at\n\
         least 0.8 m short of GP12_2's base), tripod heights 1.2-1.95 m (body clear of the\n\
         ceiling), beams within 25 deg of south and 5-40 deg down, towards the robots'\n\
         workspace. Every pose in it passes the lamp's layout checks.",
    ),
    Note::key(
        "x_m",
        "Ranges are [low, high]; x_m, y_m bound the aperture and the stand's foot.",
    ),
    Note::key("height_m", "Aperture height (z in {G})."),
    Note::key(
        "azimuth_deg",
        "Beam azimuth from +x towards +y (90 = south), as the lamp's beam gives it.",
    ),
    Note::key(
        "elevation_deg",
        "Beam elevation above the horizontal (negative: shining down).",
    ),
];
/// Where the lamp may go (assumption: see [`LAMP_REGION_NOTES`]).
const LAMP_REGION: LampRegion = LampRegion {
    x_m: [0.6, 2.4],
    y_m: [-1.5, -1.0],
    height_m: [1.2, 1.95],
    azimuth_deg: [65.0, 115.0],
    elevation_deg: [-40.0, -5.0],
};

const TARGET_RANGE_NOTES: &[Note] = &[Note::table(
    "Sec. 2.3.3: target centre at lamp + beam * x3 * max_distance_m.\n\
     Assumption: 2.2 m keeps x3 in [0.2, 1] within reach of GP12_2.",
)];
const TARGET_RANGE: TargetRange = TargetRange {
    max_distance_m: 2.2,
};

const MARGINS_NOTES: &[Note] = &[Note::table(
    "Table 2.7: constraint margins; ceiling_m is an assumption.",
)];
const MARGINS: Margins = Margins {
    theta_deg: 5.0,
    theta_dot_rad_s: 1.0,
    distance_m: 0.2,
    robot_m: 0.3,
    phase_deg: 20.0,
    ceiling_m: 0.2,
};

const CAMERA_NOTES: &[Note] = &[
    Note::table(
        "Assumption: Basler scA1300-32gm (1296x966 px, 3.75 um pixels) with an 8 mm lens,\n\
         f = 8 mm / 3.75 um; distortion (OpenCV k1 k2 k3 p1 p2) assumed, not calibrated.\n\
         {C}: x = boresight; optical frame X = C.y (image right), Y = C.z (down), Z = C.x.",
    ),
    Note::key(
        "mount_xyz_m",
        "Assumption: optical centre 0.15 m out along the flange axis; C.x = flange z.",
    ),
];

impl CameraModel {
    /// Basler scA1300-32gm (1296 × 966 px, 3.75 µm square pixels) behind an 8 mm lens:
    /// f = 8 mm / 3.75 µm = 2133.33 px, principal point at the image centre, mild barrel
    /// distortion. All values except the sensor format are documented assumptions.
    pub fn basler_sca1300_8mm() -> Self {
        let pixel = 3.75e-6;
        let focal = 8.0e-3;
        let f = focal / pixel;
        Self {
            name: "Basler scA1300-32gm, 8 mm lens (assumed)".to_owned(),
            width_px: 1296,
            height_px: 966,
            fx_px: f,
            fy_px: f,
            cx_px: 647.5,
            cy_px: 482.5,
            k1: -0.12,
            k2: 0.08,
            k3: -0.01,
            p1: 4.0e-4,
            p2: -2.5e-4,
            mount_xyz_m: [0.0, 0.0, 0.15],
            mount_rpy_deg: [0.0, -90.0, 0.0],
            body_size_m: [0.15, 0.07, 0.07],
        }
    }
}

const MOCKUP_NOTES: &[Note] = &[
    Note::table(
        "Itokawa semi-axes (535 x 294 x 209 m); delta_l = 1/2000 (the thesis' simulation\n\
         scale; its hardware mock-up is 1/669). {T} z = spin axis\n\
         along the J6 axis of GP12_2 (sec. 2.3.2). Face A (northern legs): support at the\n\
         -z pole; face B (southern legs): support at the +z pole. Support size and face\n\
         orientations are assumptions.",
    ),
    Note::key(
        "face_a_xyz_m",
        "Derived, not free: the body is seated on the support's end, its centre at\n\
         z = support_length_m + (semi-axis along the support) * delta_l in the flange frame J6,\n\
         so it follows delta_l. May be omitted; a stated value more than 0.1 mm from the\n\
         seated centre is refused.",
    ),
    Note::key(
        "face_a_rpy_deg",
        "R_J6/T of face A; must put a principal axis of the body on the J6 (support) axis.",
    ),
    Note::key(
        "face_b_xyz_m",
        "Derived like face_a_xyz_m (face B: R_J6/T = roll 180 deg).",
    ),
    Note::key(
        "support_length_m",
        "Support length from the flange face to the body.",
    ),
];

/// The Itokawa mock-up at δ_L = 1/2000 (the thesis' simulation scale) on a 0.12 m support.
fn mockup() -> Mockup {
    Mockup {
        name: "25143 Itokawa".to_owned(),
        body_semi_axes_m: [267.5, 147.0, 104.5],
        delta_l: 1.0 / 2000.0,
        face_a_rpy_deg: [0.0, 0.0, 0.0],
        face_b_rpy_deg: [180.0, 0.0, 0.0],
        support_radius_m: 0.02,
        support_length_m: 0.12,
    }
}

const BOUNDS_NOTES: &[Note] = &[Note::table(
    "Sec. 2.3.3: x1 in [0, 2 pi) periodic, x2 in [-0.1, 0.1] rad/s, x3 in [0.2, 1].",
)];
const BOUNDS: XBounds = XBounds {
    x1_rad: [0.0, core::f64::consts::TAU],
    x1_periodic: true,
    x2_rad_s: [-0.1, 0.1],
    x3: [0.2, 1.0],
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notes_are_found_by_table_and_key() {
        assert_eq!(
            note("robots[1]", ""),
            Some("GP12_2: carries the asteroid mock-up (the target).")
        );
        // Shared robot keys apply to both robots, nowhere else.
        for table in ["robots[0]", "robots[1]"] {
            assert!(note(table, "speed_rad_s")
                .unwrap()
                .starts_with("Table 1.10"));
        }
        assert_eq!(note("room", "speed_rad_s"), None);
        assert_eq!(note("robots[2]", ""), None);
        assert_eq!(note("room", "floor_z"), None);
        assert!(note("mockup", "face_a_xyz_m")
            .unwrap()
            .starts_with("Derived"));
    }

    #[test]
    fn every_note_names_a_printed_key() {
        let text = Facility::raffaello().to_toml();
        let all = [
            ("robots[0]", GP12_1_NOTES),
            ("robots[0]", ROBOT_NOTES),
            ("robots[1]", GP12_2_NOTES),
            ("room", ROOM_NOTES),
            ("lamp", LAMP_NOTES),
            ("lamp_region", LAMP_REGION_NOTES),
            ("target_range", TARGET_RANGE_NOTES),
            ("margins", MARGINS_NOTES),
            ("camera", CAMERA_NOTES),
            ("mockup", MOCKUP_NOTES),
            ("bounds", BOUNDS_NOTES),
        ];
        for (table, notes) in all {
            for n in notes {
                let first = n.text.lines().next().unwrap();
                assert!(text.contains(&format!("# {first}\n")), "{table}.{}", n.key);
                if !n.key.is_empty() {
                    assert!(
                        text.contains(&format!("\n{} = ", n.key)),
                        "{table}.{}",
                        n.key
                    );
                }
            }
        }
    }
}
