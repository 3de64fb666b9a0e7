//! Checks of a facility's values ([`Facility::validate`]): one validator per part (robot
//! mounts, room, lamp, target range, margins, camera, mock-up, bounds), then the static
//! layout checks across parts (base columns in the room and apart, the lamp in the room and
//! clear of the bases). Each refusal names the TOML key of the value at fault.

use gp12_kin::JOINT_NAMES;
use nalgebra::{Point3, Vector3};

use super::{
    robot_table, CameraModel, Facility, FacilityError, Lamp, LampRegion, Margins, Mockup, Plane,
    Robot, RobotMount, Room, TargetRange, MOUNT_TOLERANCE_M,
};
use crate::constraints::collision::segment_distance_squared;
use crate::leg::Hemisphere;
use crate::placement::XBounds;

/// Sine of the largest angle between the J6 axis and a principal axis of the body that a face
/// orientation may have.
const PRINCIPAL_AXIS_TOLERANCE: f64 = 1e-9;

/// How far a fixed part may cross a plane or another part and still count as touching, m.
const TOUCH: f64 = 1e-9;

/// The walls of [`Room::walls`] as messages name them, in the same order.
const WALLS: [&str; 4] = [
    "west wall (room.west_x)",
    "east wall (room.east_x)",
    "south wall (room.south_y)",
    "north wall (room.north_y)",
];

impl Facility {
    /// Checks every value: finite numbers, unit beam, ordered limits and walls, positive
    /// radii, speeds and sizes, lamp inside the room, sensible bounds, mock-up faces with a
    /// principal axis on the support; then the static layout: base columns clear of each
    /// other and inside the room, the lamp's body and stand inside the room and clear of the
    /// base columns (with the margins of the constraints that involve only these fixed parts);
    /// with a [`LampRegion`], its ranges finite and ordered and the same lamp checks true at
    /// every pose of the region (keys `lamp_region.…`).
    ///
    /// # Errors
    ///
    /// The first problem found, naming its key.
    pub fn validate(&self) -> Result<(), FacilityError> {
        for robot in Robot::BOTH {
            self.robots[robot].validate(robot)?;
        }
        self.room.validate()?;
        self.lamp.validate(&self.room)?;
        self.target_range.validate()?;
        self.margins.validate()?;
        self.camera.validate()?;
        self.mockup.validate()?;
        validate_bounds(&self.bounds)?;
        self.check_layout()
    }

    /// The base column of `robot`: the capsule from its base origin to J1 (fixed in {G}),
    /// as [`crate::constraints`] models it.
    fn base_column(&self, robot: Robot) -> BaseColumn {
        let mount = &self.robots[robot];
        let t = mount.t_g_b();
        BaseColumn {
            robot,
            base: Point3::from(t.translation.vector),
            j1: t * Point3::from(gp12_kin::LINKS[0]),
            radius: mount.base_radius_m,
        }
    }

    /// Static checks of the layout: the parts that never move (base columns, J1, the lamp)
    /// must fit in the room and clear one another. Where a constraint of the default capsule
    /// model involves only such parts (robot–robot between the base columns with
    /// `margins.robot_m`, lamp–robot with `margins.distance_m`, J1 against the walls and the
    /// ceiling), its margin is checked too, since it would fail at every sample.
    fn check_layout(&self) -> Result<(), FacilityError> {
        let columns = Robot::BOTH.map(|r| self.base_column(r));
        for column in &columns {
            self.check_base_in_room(column)?;
        }
        check_base_columns_apart(&columns, &self.margins)?;
        check_lamp_in_room(&self.lamp, &self.room)?;
        for column in &columns {
            check_lamp_clear_of_base(&self.lamp, &self.room, column, &self.margins)?;
        }
        if let Some(region) = &self.lamp_region {
            region.check_values()?;
            region.check_in_room(&self.lamp, &self.room)?;
            for column in &columns {
                region.check_clear_of_base(&self.lamp, &self.room, column, &self.margins)?;
            }
        }
        Ok(())
    }

    /// The base origin and J1 of `column` inside the room, the column clear of the walls, and
    /// J1 far enough from the walls and the ceiling for their constraints.
    fn check_base_in_room(&self, column: &BaseColumn) -> Result<(), FacilityError> {
        let room = &self.room;
        let m = &self.margins;
        let [floor, ceiling] = room.floor_ceiling();
        let &BaseColumn {
            robot,
            base: b,
            j1,
            radius: r,
        } = column;
        let key = robot_table(robot) + ".base_xyz_m";
        let name = column.name();
        // J1 carries the largest capsule radius meeting there (constraints' point radii).
        let rho = r.max(self.robots[robot].link_radii_m[0]);
        for (w, wall) in room.walls().iter().zip(WALLS) {
            for (p, what) in [(&b, "base origin"), (&j1, "J1")] {
                let d = w.distance(p);
                if d <= 0.0 {
                    return Err(FacilityError::invalid(
                        key,
                        format!(
                            "{name}'s base is outside the room: its {what} {:?} m is {:.3} m \
                             beyond the {wall}",
                            [p.x, p.y, p.z],
                            -d
                        ),
                    ));
                }
                if d < r - TOUCH {
                    return Err(FacilityError::invalid(
                        key,
                        format!(
                            "{name}'s base column (radius {r} m, base_radius_m) goes through \
                             the {wall}: its {what} is {d:.3} m from it"
                        ),
                    ));
                }
            }
            let d = w.distance(&j1);
            if d - rho < m.distance_m {
                return Err(FacilityError::invalid(
                    key,
                    format!(
                        "{name}'s J1 is {d:.3} m from the {wall}, less than its capsule \
                         radius {rho} m plus margins.distance_m {} m: the wall constraint \
                         would fail at every sample",
                        m.distance_m
                    ),
                ));
            }
        }
        if ceiling.distance(&b) <= 0.0 || floor.distance(&j1) <= 0.0 {
            return Err(FacilityError::invalid(
                key,
                format!(
                    "{name}'s base is outside the room: base origin at z = {} m, J1 at z = \
                     {} m, the room spans z = {} (room.floor_z) to {} m (room.ceiling_z)",
                    b.z, j1.z, room.floor_z, room.ceiling_z
                ),
            ));
        }
        let d = ceiling.distance(&j1);
        if d - rho < m.ceiling_m {
            return Err(FacilityError::invalid(
                key,
                format!(
                    "{name}'s J1 is {d:.3} m below the ceiling, less than its capsule radius \
                     {rho} m plus margins.ceiling_m {} m: the ceiling constraint would fail \
                     at every sample",
                    m.ceiling_m
                ),
            ));
        }
        Ok(())
    }
}

/// A robot's base column: the capsule from its base origin to J1, in {G}.
struct BaseColumn {
    robot: Robot,
    base: Point3<f64>,
    j1: Point3<f64>,
    radius: f64,
}

impl BaseColumn {
    /// The robot's name in messages: `GP12_1` or `GP12_2`.
    fn name(&self) -> String {
        format!("GP12_{}", self.robot.number())
    }
}

/// The two base columns clear of each other by `margins.robot_m`; a refusal names the mock-up
/// robot's base.
fn check_base_columns_apart(
    columns: &[BaseColumn; 2],
    margins: &Margins,
) -> Result<(), FacilityError> {
    let [c0, c1] = columns;
    let (r0, r1) = (c0.radius, c1.radius);
    let key = robot_table(c1.robot) + ".base_xyz_m";
    let gap = segment_distance_squared(&c0.base, &c0.j1, &c1.base, &c1.j1).sqrt();
    if gap < r0 + r1 - TOUCH {
        let what = if (c1.base - c0.base).norm() < TOUCH {
            format!("is at the same place as {}'s", c0.name())
        } else {
            format!(
                "overlaps {}'s: their axes are {gap:.3} m apart, less than the radii \
                 {r0} + {r1} m (base_radius_m)",
                c0.name()
            )
        };
        return Err(FacilityError::invalid(
            key,
            format!("{}'s base column {what}", c1.name()),
        ));
    }
    if gap - r0 - r1 < margins.robot_m {
        return Err(FacilityError::invalid(
            key,
            format!(
                "the base columns are {:.3} m apart (surface to surface), less than \
                 margins.robot_m {} m: the robot–robot constraint would fail at every sample",
                gap - r0 - r1,
                margins.robot_m
            ),
        ));
    }
    Ok(())
}

/// The lamp's body inside the six planes of the room and its stand inside the walls.
fn check_lamp_in_room(lamp: &Lamp, room: &Room) -> Result<(), FacilityError> {
    let p = lamp.position();
    let (a0, a1) = lamp.body_segment();
    let beam = lamp.beam();
    let walls = room.walls();
    let [floor, ceiling] = room.floor_ceiling();
    let planes: [(Plane, &str); 6] = [
        (walls[0], WALLS[0]),
        (walls[1], WALLS[1]),
        (walls[2], WALLS[2]),
        (walls[3], WALLS[3]),
        (floor, "floor (room.floor_z)"),
        (ceiling, "ceiling (room.ceiling_z)"),
    ];
    for (plane, name) in planes {
        // A cylinder's nearest point to a plane is on the rim of an end disc.
        let n_b = plane.normal.dot(&beam);
        let rim = lamp.body_radius_m * (1.0 - n_b * n_b).max(0.0).sqrt();
        let d = plane.distance(&a0).min(plane.distance(&a1)) - rim;
        if d < -TOUCH {
            return Err(FacilityError::invalid(
                "lamp.position_m",
                format!(
                    "the lamp body (a cylinder of radius lamp.body_radius_m {} m reaching \
                     lamp.body_length_m {} m behind the aperture) goes {:.1} mm through the \
                     {name}",
                    lamp.body_radius_m,
                    lamp.body_length_m,
                    -d * 1e3
                ),
            ));
        }
    }
    for (w, wall) in walls.iter().zip(WALLS) {
        let d = w.distance(&p) - lamp.stand_radius_m;
        if d < -TOUCH {
            return Err(FacilityError::invalid(
                "lamp.position_m",
                format!(
                    "the lamp stand (a vertical cylinder of radius lamp.stand_radius_m {} m \
                     from the floor up to the lamp) goes {:.1} mm through the {wall}",
                    lamp.stand_radius_m,
                    -d * 1e3
                ),
            ));
        }
    }
    Ok(())
}

/// The lamp's body and stand clear of a base column by `margins.distance_m`.
fn check_lamp_clear_of_base(
    lamp: &Lamp,
    room: &Room,
    column: &BaseColumn,
    margins: &Margins,
) -> Result<(), FacilityError> {
    let p = lamp.position();
    let (a0, a1) = lamp.body_segment();
    let foot = Point3::new(p.x, p.y, room.floor_z);
    let parts = [
        (a0, a1, lamp.body_radius_m, "body (lamp.body_radius_m)"),
        (foot, p, lamp.stand_radius_m, "stand (lamp.stand_radius_m)"),
    ];
    let (name, table, r) = (column.name(), robot_table(column.robot), column.radius);
    for (l0, l1, rl, part) in parts {
        let d = segment_distance_squared(&l0, &l1, &column.base, &column.j1).sqrt() - rl - r;
        if d < -TOUCH {
            return Err(FacilityError::invalid(
                "lamp.position_m",
                format!(
                    "the lamp {part} reaches {:.1} mm into {name}'s base column \
                     ({table}.base_xyz_m, radius {r} m)",
                    -d * 1e3,
                ),
            ));
        }
        if d < margins.distance_m {
            return Err(FacilityError::invalid(
                "lamp.position_m",
                format!(
                    "the lamp {part} is {d:.3} m from {name}'s base column \
                     ({table}.base_xyz_m), less than margins.distance_m {} m: the \
                     lamp–robot constraint would fail at every sample",
                    margins.distance_m
                ),
            ));
        }
    }
    Ok(())
}

/// The region's keys in the order of [`LampRegion::ranges`].
const REGION_KEYS: [&str; 5] = [
    "lamp_region.x_m",
    "lamp_region.y_m",
    "lamp_region.height_m",
    "lamp_region.azimuth_deg",
    "lamp_region.elevation_deg",
];

impl LampRegion {
    /// Each range finite and ordered, the azimuth range at most a turn, the elevation range
    /// within [−90°, 90°].
    fn check_values(&self) -> Result<(), FacilityError> {
        for (r, key) in self.ranges().into_iter().zip(REGION_KEYS) {
            for (j, v) in r.iter().enumerate() {
                finite(*v, &format!("{key}[{j}]"))?;
            }
            if r[0] > r[1] {
                return Err(FacilityError::invalid(
                    key,
                    format!("the range must be [low, high], got {r:?}"),
                ));
            }
        }
        let az = self.azimuth_deg;
        if az[1] - az[0] > 360.0 {
            return Err(FacilityError::invalid(
                REGION_KEYS[3],
                format!("an azimuth range spans at most 360°, got {az:?}"),
            ));
        }
        let el = self.elevation_deg;
        if el[0] < -90.0 || el[1] > 90.0 {
            return Err(FacilityError::invalid(
                REGION_KEYS[4],
                format!("elevations are within [-90, 90]°, got {el:?}"),
            ));
        }
        Ok(())
    }

    /// The range of each beam component over the region's angles, `[[min, max]; 3]`. Each
    /// component is a product of a function of the azimuth and one of the elevation, whose
    /// extremes lie at the ends of the ranges or at multiples of 90° inside them, so the
    /// extremes over those angles are exact.
    fn beam_ranges(&self) -> [[f64; 2]; 3] {
        let critical = |r: [f64; 2]| -> Vec<f64> {
            let mut v = vec![r[0], r[1]];
            let mut k = (r[0] / 90.0).ceil();
            while k * 90.0 < r[1] {
                v.push(k * 90.0);
                k += 1.0;
            }
            v
        };
        let mut out = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
        for az in critical(self.azimuth_deg) {
            for el in critical(self.elevation_deg) {
                let b = super::beam_from_deg(az, el);
                for k in 0..3 {
                    out[k][0] = out[k][0].min(b[k]);
                    out[k][1] = out[k][1].max(b[k]);
                }
            }
        }
        out
    }

    /// The aperture box `[[min, max]; 3]` in {G}.
    fn aperture_box(&self) -> [[f64; 2]; 3] {
        [self.x_m, self.y_m, self.height_m]
    }

    /// The lamp body and stand inside the room at every pose of the region. The body's
    /// nearest point to a plane of normal n lies `h(s) = min(0, −L s) − r √(1 − s²)` beyond
    /// the aperture's distance, s = n · beam: h falls to its minimum at s = L / √(L² + r²)
    /// and rises after, so over the region's range of s it is least at the clamp of that
    /// point; the aperture's distance is least at a corner of the box.
    fn check_in_room(&self, lamp: &Lamp, room: &Room) -> Result<(), FacilityError> {
        let walls = room.walls();
        let [floor, ceiling] = room.floor_ceiling();
        let planes: [(Plane, &str, bool); 6] = [
            (walls[0], WALLS[0], true),
            (walls[1], WALLS[1], true),
            (walls[2], WALLS[2], true),
            (walls[3], WALLS[3], true),
            (floor, "floor (room.floor_z)", false),
            (ceiling, "ceiling (room.ceiling_z)", false),
        ];
        let beam = self.beam_ranges();
        let boxed = self.aperture_box();
        let (l, r) = (lamp.body_length_m, lamp.body_radius_m);
        for (plane, name, wall) in planes {
            let n = plane.normal.into_inner();
            // n is a coordinate axis: its component k and sign.
            let k = n.iamax();
            let sign = n[k];
            let aperture = box_corners(&boxed)
                .iter()
                .map(|p| plane.distance(p))
                .fold(f64::INFINITY, f64::min);
            let [lo, hi] = if sign > 0.0 {
                beam[k]
            } else {
                [-beam[k][1], -beam[k][0]]
            };
            let s = (l / l.hypot(r)).clamp(lo, hi);
            let body = aperture + (-l * s).min(0.0) - r * (1.0 - s * s).max(0.0).sqrt();
            if body < -TOUCH {
                return Err(FacilityError::invalid(
                    region_key_of(k),
                    format!(
                        "the region lets the lamp body (lamp.body_radius_m {r} m, \
                         lamp.body_length_m {l} m) go {:.1} mm through the {name}",
                        -body * 1e3
                    ),
                ));
            }
            let stand = aperture - lamp.stand_radius_m;
            if wall && stand < -TOUCH {
                return Err(FacilityError::invalid(
                    region_key_of(k),
                    format!(
                        "the region lets the lamp stand (lamp.stand_radius_m {} m) go {:.1} mm \
                         through the {name}",
                        lamp.stand_radius_m,
                        -stand * 1e3
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The lamp body and stand clear of `column` by `margins.distance_m` at every pose of the
    /// region: the body's axis lies in the box spanned by the aperture box and the back ends
    /// the beam ranges allow, the stand's axis in the aperture box stretched down to the
    /// floor; a box clear of the column with the part's radius and the margin clears every
    /// pose (a sufficient test).
    fn check_clear_of_base(
        &self,
        lamp: &Lamp,
        room: &Room,
        column: &BaseColumn,
        margins: &Margins,
    ) -> Result<(), FacilityError> {
        let beam = self.beam_ranges();
        let aperture = self.aperture_box();
        let l = lamp.body_length_m;
        let body: [[f64; 2]; 3] = std::array::from_fn(|k| {
            [
                aperture[k][0] + (-l * beam[k][1]).min(0.0),
                aperture[k][1] + (-l * beam[k][0]).max(0.0),
            ]
        });
        let mut stand = aperture;
        stand[2][0] = room.floor_z.min(stand[2][0]);
        let parts = [
            (body, lamp.body_radius_m, "body (lamp.body_radius_m)"),
            (stand, lamp.stand_radius_m, "stand (lamp.stand_radius_m)"),
        ];
        let (name, table, rc) = (column.name(), robot_table(column.robot), column.radius);
        // The key of the horizontal axis that separates the column from the box best (its
        // largest gap to the range; x when the column stands inside both): the range to pull
        // back.
        let gap = |k: usize| {
            let c = column.base[k];
            (aperture[k][0] - c).max(c - aperture[k][1]).max(0.0)
        };
        let key = if gap(0) >= gap(1) {
            REGION_KEYS[0]
        } else {
            REGION_KEYS[1]
        };
        for (b, rl, part) in parts {
            let d = segment_box_distance(&column.base, &column.j1, &b) - rl - rc;
            if d < margins.distance_m {
                return Err(FacilityError::invalid(
                    key,
                    format!(
                        "the region lets the lamp {part} come within {d:.3} m of {name}'s base \
                         column ({table}.base_xyz_m, radius {rc} m), less than \
                         margins.distance_m {} m: move lamp_region.x_m / lamp_region.y_m away \
                         from the base",
                        margins.distance_m
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The region key of {G} axis `k`: `lamp_region.x_m`, `lamp_region.y_m` or
/// `lamp_region.height_m`.
fn region_key_of(k: usize) -> &'static str {
    REGION_KEYS[k.min(2)]
}

/// The eight corners of an axis-aligned box.
fn box_corners(b: &[[f64; 2]; 3]) -> [Point3<f64>; 8] {
    std::array::from_fn(|i| Point3::new(b[0][i & 1], b[1][(i >> 1) & 1], b[2][(i >> 2) & 1]))
}

/// Distance between the segment `a`–`b` and an axis-aligned box (0 when they meet). The
/// distance of a point moving along the segment to a convex set is convex in its parameter:
/// a ternary search finds its minimum.
fn segment_box_distance(a: &Point3<f64>, b: &Point3<f64>, boxed: &[[f64; 2]; 3]) -> f64 {
    let dist = |t: f64| {
        let p = a + (b - a) * t;
        let d: Vector3<f64> = Vector3::from_fn(|k, _| p[k] - p[k].clamp(boxed[k][0], boxed[k][1]));
        d.norm()
    };
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..100 {
        let m1 = lo + (hi - lo) / 3.0;
        let m2 = hi - (hi - lo) / 3.0;
        if dist(m1) <= dist(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    dist(0.5 * (lo + hi)).min(dist(0.0)).min(dist(1.0))
}

impl RobotMount {
    /// Checks the mount of `robot` on its own: finite base pose, each joint's limits finite
    /// and ordered, positive speeds, accelerations and capsule radii. Keys are `robots[i].…`.
    ///
    /// # Errors
    ///
    /// The first problem found, naming its key.
    pub fn validate(&self, robot: Robot) -> Result<(), FacilityError> {
        let table = robot_table(robot);
        let k = |f: &str| format!("{table}.{f}");
        finite3(&self.base_xyz_m, &k("base_xyz_m"))?;
        finite3(&self.base_rpy_deg, &k("base_rpy_deg"))?;
        for (j, joint) in JOINT_NAMES.iter().enumerate() {
            let lo = self.lower_deg[j];
            let hi = self.upper_deg[j];
            if !lo.is_finite() {
                return Err(FacilityError::invalid(
                    k(&format!("lower_deg[{j}]")),
                    format!("{joint} lower limit is not finite"),
                ));
            }
            if !hi.is_finite() {
                return Err(FacilityError::invalid(
                    k(&format!("upper_deg[{j}]")),
                    format!("{joint} upper limit is not finite"),
                ));
            }
            if lo > hi {
                return Err(FacilityError::invalid(
                    k(&format!("lower_deg[{j}]")),
                    format!("{joint}-axis lower limit {lo}° is above the upper limit {hi}°"),
                ));
            }
            positive(self.speed_rad_s[j], &k(&format!("speed_rad_s[{j}]")))?;
            positive(self.accel_rad_s2[j], &k(&format!("accel_rad_s2[{j}]")))?;
            positive(self.link_radii_m[j], &k(&format!("link_radii_m[{j}]")))?;
        }
        positive(self.base_radius_m, &k("base_radius_m"))?;
        if let Some(names) = &self.goal_joint_names {
            for (j, name) in names.iter().enumerate() {
                let key = k(&format!("goal_joint_names[{j}]"));
                if name.trim().is_empty() {
                    return Err(FacilityError::invalid(
                        key,
                        format!("the {} joint's goal name is empty", JOINT_NAMES[j]),
                    ));
                }
                if let Some(i) = names[..j].iter().position(|n| n == name) {
                    return Err(FacilityError::invalid(
                        key,
                        format!("goal name `{name}` is also joint {i}'s: six distinct names"),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl Room {
    /// Checks the planes: finite, the ceiling above the floor, west of east, south of north.
    ///
    /// # Errors
    ///
    /// The first problem found, naming its key (`room.…`).
    pub fn validate(&self) -> Result<(), FacilityError> {
        for (v, key) in [
            (self.floor_z, "room.floor_z"),
            (self.ceiling_z, "room.ceiling_z"),
            (self.west_x, "room.west_x"),
            (self.east_x, "room.east_x"),
            (self.south_y, "room.south_y"),
            (self.north_y, "room.north_y"),
        ] {
            finite(v, key)?;
        }
        if self.ceiling_z <= self.floor_z {
            return Err(FacilityError::invalid(
                "room.ceiling_z",
                format!(
                    "ceiling {} is not above the floor {}",
                    self.ceiling_z, self.floor_z
                ),
            ));
        }
        if self.west_x <= self.east_x {
            return Err(FacilityError::invalid(
                "room.west_x",
                format!(
                    "west wall x {} must exceed east wall x {}",
                    self.west_x, self.east_x
                ),
            ));
        }
        if self.south_y <= self.north_y {
            return Err(FacilityError::invalid(
                "room.south_y",
                format!(
                    "south wall y {} must exceed north wall y {}",
                    self.south_y, self.north_y
                ),
            ));
        }
        Ok(())
    }
}

impl Lamp {
    /// Checks the lamp: finite aperture position and unit beam, the aperture inside `room`,
    /// positive body and stand sizes. Whether the body and stand fit in the room is a layout
    /// check of [`Facility::validate`].
    ///
    /// # Errors
    ///
    /// The first problem found, naming its key (`lamp.…`).
    pub fn validate(&self, room: &Room) -> Result<(), FacilityError> {
        finite3(&self.position_m, "lamp.position_m")?;
        finite3(&self.beam, "lamp.beam")?;
        let norm = Vector3::from(self.beam).norm();
        if (norm - 1.0).abs() > 1e-9 {
            return Err(FacilityError::invalid(
                "lamp.beam",
                format!("beam direction must be a unit vector, its norm is {norm}"),
            ));
        }
        if !room.contains(&self.position()) {
            return Err(FacilityError::invalid(
                "lamp.position_m",
                "the lamp is outside the room",
            ));
        }
        positive(self.body_radius_m, "lamp.body_radius_m")?;
        positive(self.body_length_m, "lamp.body_length_m")?;
        positive(self.stand_radius_m, "lamp.stand_radius_m")
    }
}

impl TargetRange {
    /// Checks the maximum distance is finite and positive.
    ///
    /// # Errors
    ///
    /// [`FacilityErrorKind::Invalid`](super::FacilityErrorKind::Invalid) at
    /// `target_range.max_distance_m`.
    pub fn validate(&self) -> Result<(), FacilityError> {
        positive(self.max_distance_m, "target_range.max_distance_m")
    }
}

impl Margins {
    /// Checks every margin is finite and ≥ 0.
    ///
    /// # Errors
    ///
    /// The first margin that is not, naming its key (`margins.…`).
    pub fn validate(&self) -> Result<(), FacilityError> {
        for (v, key) in [
            (self.theta_deg, "margins.theta_deg"),
            (self.theta_dot_rad_s, "margins.theta_dot_rad_s"),
            (self.distance_m, "margins.distance_m"),
            (self.robot_m, "margins.robot_m"),
            (self.phase_deg, "margins.phase_deg"),
            (self.ceiling_m, "margins.ceiling_m"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FacilityError::invalid(
                    key,
                    format!("margin must be finite and ≥ 0, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

impl CameraModel {
    /// Checks the camera: a non-empty image, positive focal lengths, finite principal point,
    /// distortion and mount, a body of positive size.
    ///
    /// # Errors
    ///
    /// The first problem found, naming its key (`camera.…`).
    pub fn validate(&self) -> Result<(), FacilityError> {
        if self.width_px == 0 {
            return Err(FacilityError::invalid("camera.width_px", "must be > 0"));
        }
        if self.height_px == 0 {
            return Err(FacilityError::invalid("camera.height_px", "must be > 0"));
        }
        positive(self.fx_px, "camera.fx_px")?;
        positive(self.fy_px, "camera.fy_px")?;
        for (v, key) in [
            (self.cx_px, "camera.cx_px"),
            (self.cy_px, "camera.cy_px"),
            (self.k1, "camera.k1"),
            (self.k2, "camera.k2"),
            (self.k3, "camera.k3"),
            (self.p1, "camera.p1"),
            (self.p2, "camera.p2"),
        ] {
            finite(v, key)?;
        }
        finite3(&self.mount_xyz_m, "camera.mount_xyz_m")?;
        finite3(&self.mount_rpy_deg, "camera.mount_rpy_deg")?;
        for (j, v) in self.body_size_m.iter().enumerate() {
            positive(*v, &format!("camera.body_size_m[{j}]"))?;
        }
        Ok(())
    }
}

/// The TOML keys of a face: `(xyz, rpy)`.
fn face_keys(hemisphere: Hemisphere) -> (&'static str, &'static str) {
    match hemisphere {
        Hemisphere::North => ("mockup.face_a_xyz_m", "mockup.face_a_rpy_deg"),
        Hemisphere::South => ("mockup.face_b_xyz_m", "mockup.face_b_rpy_deg"),
    }
}

impl Mockup {
    /// Checks the mock-up: positive semi-axes, scale and support size, finite face
    /// orientations that each put a principal axis of the body on the support (the J6 axis).
    ///
    /// # Errors
    ///
    /// The first problem found, naming its key (`mockup.…`).
    pub fn validate(&self) -> Result<(), FacilityError> {
        for (j, v) in self.body_semi_axes_m.iter().enumerate() {
            positive(*v, &format!("mockup.body_semi_axes_m[{j}]"))?;
        }
        positive(self.delta_l, "mockup.delta_l")?;
        finite3(&self.face_a_rpy_deg, "mockup.face_a_rpy_deg")?;
        finite3(&self.face_b_rpy_deg, "mockup.face_b_rpy_deg")?;
        positive(self.support_radius_m, "mockup.support_radius_m")?;
        positive(self.support_length_m, "mockup.support_length_m")?;
        for hemisphere in [Hemisphere::North, Hemisphere::South] {
            let (k, off) = self.support_axis(hemisphere);
            if off > PRINCIPAL_AXIS_TOLERANCE {
                let (_, key) = face_keys(hemisphere);
                return Err(FacilityError::invalid(
                    key,
                    format!(
                        "the support (the J6 axis) must lie along a principal axis of the \
                         mock-up so that the body sits on its pole; this orientation puts it \
                         {:.6}° off the nearest one ({})",
                        off.asin().to_degrees(),
                        ["x", "y", "z"][k]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks a mount stated in J6 (a facility file's `face_a_xyz_m` / `face_b_xyz_m`)
    /// against the seated one.
    ///
    /// # Errors
    ///
    /// [`FacilityErrorKind::Invalid`](super::FacilityErrorKind::Invalid) naming the face's
    /// key when the stated centre is off the support axis, puts the body through the flange
    /// or into the support, or leaves it short of the support's end, by more than
    /// [`MOUNT_TOLERANCE_M`].
    pub fn check_stated_mount(
        &self,
        hemisphere: Hemisphere,
        xyz_m: &[f64; 3],
    ) -> Result<(), FacilityError> {
        let (key, _) = face_keys(hemisphere);
        finite3(xyz_m, key)?;
        let seat = self.seated_centre(hemisphere);
        let a = self.semi_axis_along_support(hemisphere);
        let lateral = xyz_m[0].hypot(xyz_m[1]);
        let mm = |v: f64| v * 1e3;
        if lateral > MOUNT_TOLERANCE_M {
            return Err(FacilityError::invalid(
                key,
                format!(
                    "the mock-up centre is {:.3} mm off the support axis (the J6 axis): the \
                     support holds the body at its pole on that axis, seated centre {:?} m; \
                     omit the key to use the derived mount",
                    mm(lateral),
                    [seat.x, seat.y, seat.z]
                ),
            ));
        }
        let z = xyz_m[2];
        let near_pole = z - a;
        let seated = format!(
            "mockup.support_length_m = {} m plus the semi-axis along the support {} m \
             (body_semi_axes_m · delta_l) seat the centre at z = {} m; omit the key to use the \
             derived mount",
            self.support_length_m, a, seat.z
        );
        if near_pole < 0.0 {
            return Err(FacilityError::invalid(
                key,
                format!(
                    "z = {z} m puts the mock-up {:.3} mm through the flange (its pole on the \
                     support axis at z = {near_pole} m in J6): {seated}",
                    mm(-near_pole)
                ),
            ));
        }
        if z < seat.z - MOUNT_TOLERANCE_M {
            return Err(FacilityError::invalid(
                key,
                format!(
                    "z = {z} m puts the mock-up {:.3} mm inside its support: {seated}",
                    mm(seat.z - z)
                ),
            ));
        }
        if z > seat.z + MOUNT_TOLERANCE_M {
            return Err(FacilityError::invalid(
                key,
                format!(
                    "z = {z} m leaves a {:.3} mm gap between the support's end and the \
                     mock-up, which would not be seated: {seated}",
                    mm(z - seat.z)
                ),
            ));
        }
        Ok(())
    }
}

/// Checks each range of x is finite and ordered, and x₃ does not start behind the lamp.
fn validate_bounds(b: &XBounds) -> Result<(), FacilityError> {
    for (pair, key) in [
        (b.x1_rad, "bounds.x1_rad"),
        (b.x2_rad_s, "bounds.x2_rad_s"),
        (b.x3, "bounds.x3"),
    ] {
        if !(pair[0].is_finite() && pair[1].is_finite() && pair[0] < pair[1]) {
            return Err(FacilityError::invalid(
                key,
                format!("bounds must be finite with lower < upper, got {pair:?}"),
            ));
        }
    }
    if b.x3[0] < 0.0 {
        return Err(FacilityError::invalid(
            "bounds.x3",
            "x₃ below 0 would put the target behind the lamp",
        ));
    }
    Ok(())
}

/// `v` is finite, else [`FacilityErrorKind::Invalid`](super::FacilityErrorKind::Invalid) at
/// `key`.
fn finite(v: f64, key: &str) -> Result<(), FacilityError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(FacilityError::invalid(
            key,
            format!("value {v} is not finite"),
        ))
    }
}

/// Each component of `v` is finite; a refusal names `key[j]`.
fn finite3(v: &[f64; 3], key: &str) -> Result<(), FacilityError> {
    for (j, x) in v.iter().enumerate() {
        finite(*x, &format!("{key}[{j}]"))?;
    }
    Ok(())
}

/// `v` is finite and > 0.
fn positive(v: f64, key: &str) -> Result<(), FacilityError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(FacilityError::invalid(
            key,
            format!("must be finite and > 0, got {v}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_part_of_the_embedded_facility_passes() {
        let f = Facility::raffaello();
        for robot in Robot::BOTH {
            f.robots[robot].validate(robot).unwrap();
        }
        f.room.validate().unwrap();
        f.lamp.validate(&f.room).unwrap();
        f.target_range.validate().unwrap();
        f.margins.validate().unwrap();
        f.camera.validate().unwrap();
        f.mockup.validate().unwrap();
        validate_bounds(&f.bounds).unwrap();
    }

    #[test]
    fn part_validators_name_full_keys() {
        let f = Facility::raffaello();
        let mut r = f.robots[Robot::Target].clone();
        r.upper_deg[2] = f64::INFINITY;
        let e = r.validate(Robot::Target).unwrap_err();
        assert_eq!(e.key(), "robots[1].upper_deg[2]");
        assert_eq!(e.message(), "U upper limit is not finite");
        r.upper_deg[2] = -100.0;
        let e = r.validate(Robot::Camera).unwrap_err();
        assert_eq!(e.key(), "robots[0].lower_deg[2]");
        assert_eq!(
            e.message(),
            "U-axis lower limit -85° is above the upper limit -100°"
        );
        let mut room = f.room;
        room.south_y = room.north_y;
        assert_eq!(room.validate().unwrap_err().key(), "room.south_y");
        let mut small = f.room;
        small.west_x = 1.0;
        assert_eq!(
            f.lamp.validate(&small).unwrap_err().message(),
            "the lamp is outside the room"
        );
        let mut m = f.margins;
        m.phase_deg = -1.0;
        assert_eq!(m.validate().unwrap_err().key(), "margins.phase_deg");
        let mut c = f.camera.clone();
        c.height_px = 0;
        assert_eq!(c.validate().unwrap_err().key(), "camera.height_px");
        let mut mk = f.mockup.clone();
        mk.face_b_rpy_deg = [0.0, 30.0, 0.0];
        assert_eq!(mk.validate().unwrap_err().key(), "mockup.face_b_rpy_deg");
        let t = TargetRange {
            max_distance_m: f64::NAN,
        };
        assert_eq!(
            t.validate().unwrap_err().message(),
            "must be finite and > 0, got NaN"
        );
    }

    #[test]
    fn the_first_problem_in_part_order_is_reported() {
        // A bad camera and a bad room: the room is checked first.
        let mut f = Facility::raffaello();
        f.camera.fx_px = 0.0;
        f.room.ceiling_z = f.room.floor_z;
        assert_eq!(f.validate().unwrap_err().key(), "room.ceiling_z");
        // Values pass, the layout does not: the lamp stand over GP12_2's base.
        let mut f = Facility::raffaello();
        f.lamp.position_m = [2.1118, -0.171, 1.775];
        let e = f.validate().unwrap_err();
        assert_eq!(e.key(), "lamp.position_m");
        assert!(e
            .message()
            .contains("GP12_2's base column (robots[1].base_xyz_m"));
    }
}
