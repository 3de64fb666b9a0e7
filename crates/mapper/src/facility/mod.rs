//! The RAFFAELLO facility model (thesis sec. 2.2, Tables 2.2–2.5 and 2.7): both robots, the
//! room, the lamp, the target distance range of x₃, the constraint margins, the camera and the
//! mock-up. Embedded default [`Facility::raffaello`]; loadable from and printable to TOML.
//!
//! # Frames and units
//!
//! Everything is in the ground frame {G} (origin at the base of GP12₁, z up), metres, except
//! where a field name says otherwise (`_deg`, `_rad_s`). Orientations are roll, pitch, yaw in
//! degrees with `R = R_z(yaw) R_y(pitch) R_x(roll)`; exact multiples of 90° give exact
//! rotation matrices.
//!
//! # Documented assumptions (not in the thesis)
//!
//! GP12₂ base yaw (180°, facing GP12₁), the lamp pose and its body, the maximum target
//! distance, link capsule radii, camera intrinsics/distortion/mount and the mock-up's support
//! size and face orientations (its mounts are derived from them: [`Mockup`]).
//! [`Facility::to_toml`] marks each value with its source.
//!
//! # Where things are
//!
//! This file holds the model: the parts, their geometry, the robots' kinematic models. The
//! embedded values and their sources are in `raffaello.rs`, the checks of
//! [`Facility::validate`] in `validate.rs`, reading and printing TOML in `toml.rs`, and
//! [`FacilityError`] in `error.rs`.

mod error;
mod raffaello;
mod toml;
mod validate;

use gp12_kin::{Gp12, Limits};
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use self::toml::{exactly_two_robots, MockupToml};
use crate::leg::Hemisphere;
use crate::placement::XBounds;

pub use self::error::{FacilityError, FacilityErrorKind};
pub use crate::camera::CameraModel;

/// One of the two GP12 of the cell.
///
/// GP12₁ carries the camera, GP12₂ the asteroid mock-up. Arrays of per-robot values
/// (`[T; 2]`) are indexed by [`Robot::index`] in this order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Robot {
    /// GP12₁, the camera robot (index 0).
    Camera,
    /// GP12₂, the mock-up robot (index 1).
    Target,
}

/// Per-robot arrays are indexed by [`Robot`]: `robots[Robot::Camera]`.
impl<T> std::ops::Index<Robot> for [T; 2] {
    type Output = T;

    fn index(&self, robot: Robot) -> &T {
        &self[robot.index()]
    }
}

impl<T> std::ops::IndexMut<Robot> for [T; 2] {
    fn index_mut(&mut self, robot: Robot) -> &mut T {
        &mut self[robot.index()]
    }
}

impl Robot {
    /// Both robots in index order.
    pub const BOTH: [Robot; 2] = [Robot::Camera, Robot::Target];

    /// Position in per-robot arrays: 0 for the camera robot, 1 for the mock-up robot.
    pub const fn index(self) -> usize {
        match self {
            Robot::Camera => 0,
            Robot::Target => 1,
        }
    }

    /// The robot at `index` in per-robot arrays, `None` beyond 1.
    pub const fn from_index(index: usize) -> Option<Robot> {
        match index {
            0 => Some(Robot::Camera),
            1 => Some(Robot::Target),
            _ => None,
        }
    }

    /// The robot's number in the thesis and in plan names: 1 (GP12₁) or 2 (GP12₂).
    pub const fn number(self) -> usize {
        self.index() + 1
    }

    /// The other robot.
    pub const fn other(self) -> Robot {
        match self {
            Robot::Camera => Robot::Target,
            Robot::Target => Robot::Camera,
        }
    }
}

/// One robot of the facility: base pose, joint and speed limits, collision capsules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotMount {
    /// Name, e.g. `"GP12_1 (camera)"`.
    pub name: String,
    /// Base position `ᴳp_B`, m.
    pub base_xyz_m: [f64; 3],
    /// Base orientation `R_G/B` as roll, pitch, yaw, degrees.
    pub base_rpy_deg: [f64; 3],
    /// Lower joint limits S, L, U, R, B, T, degrees.
    pub lower_deg: [f64; 6],
    /// Upper joint limits, degrees.
    pub upper_deg: [f64; 6],
    /// Maximum joint speeds, rad/s.
    pub speed_rad_s: [f64; 6],
    /// Maximum joint accelerations S, L, U, R, B, T, rad/s²: the bound of the ramps into and
    /// out of each leg ([`crate::session`]). Optional in a facility file (key
    /// `accel_rad_s2`); absent, the embedded conservative values.
    #[serde(default = "default_accel_rad_s2")]
    pub accel_rad_s2: [f64; 6],
    /// Joint names S … T that this robot's goals carry, replacing the controller's defaults
    /// for every goal shape ([`crate::plan::GoalSettings::joint_names`]): six distinct
    /// non-empty names. Optional in a facility file (key `goal_joint_names`); absent, the
    /// defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_joint_names: Option<[String; 6]>,
    /// Radius of the base column capsule (B origin → J1), m.
    pub base_radius_m: f64,
    /// Capsule radii of the links between consecutive joint points J1→J2, J2→J3, J3→J4,
    /// J4→J5, J5→J6, J6→EE, m.
    pub link_radii_m: [f64; 6],
}

/// The acceleration limits a facility file that states none gets: the embedded values.
fn default_accel_rad_s2() -> [f64; 6] {
    raffaello::ACCEL_RAD_S2
}

impl RobotMount {
    /// Base pose `T_G/B`.
    pub fn t_g_b(&self) -> Isometry3<f64> {
        pose(&self.base_xyz_m, &self.base_rpy_deg)
    }

    /// Joint limits in radians (speeds unchanged).
    pub fn limits(&self) -> Limits {
        Limits {
            lower: self.lower_deg.map(f64::to_radians),
            upper: self.upper_deg.map(f64::to_radians),
            speed: self.speed_rad_s,
        }
    }
}

/// The room's bounding planes in {G} (Table 2.5), m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Room {
    /// Floor height z.
    pub floor_z: f64,
    /// Ceiling height z.
    pub ceiling_z: f64,
    /// West wall x (the +x side).
    pub west_x: f64,
    /// East wall x (the −x side).
    pub east_x: f64,
    /// South wall y (the +y side).
    pub south_y: f64,
    /// North wall y (the −y side).
    pub north_y: f64,
}

/// A plane given by a point on it and its unit normal pointing into the room.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point of the plane, in {G}.
    pub point: Point3<f64>,
    /// Unit normal, pointing into the room.
    pub normal: Unit<Vector3<f64>>,
}

impl Plane {
    /// Signed distance of `p` from the plane, positive inside the room.
    pub fn distance(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&(p - self.point))
    }
}

impl Room {
    /// The four walls (west, east, south, north), normals pointing into the room.
    pub fn walls(&self) -> [Plane; 4] {
        [
            plane([self.west_x, 0.0, 0.0], [-1.0, 0.0, 0.0]),
            plane([self.east_x, 0.0, 0.0], [1.0, 0.0, 0.0]),
            plane([0.0, self.south_y, 0.0], [0.0, -1.0, 0.0]),
            plane([0.0, self.north_y, 0.0], [0.0, 1.0, 0.0]),
        ]
    }

    /// Floor and ceiling planes, normals pointing into the room.
    pub fn floor_ceiling(&self) -> [Plane; 2] {
        [
            plane([0.0, 0.0, self.floor_z], [0.0, 0.0, 1.0]),
            plane([0.0, 0.0, self.ceiling_z], [0.0, 0.0, -1.0]),
        ]
    }

    /// True when `p` is strictly inside the room box.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        p.x < self.west_x
            && p.x > self.east_x
            && p.y < self.south_y
            && p.y > self.north_y
            && p.z > self.floor_z
            && p.z < self.ceiling_z
    }
}

fn plane(p: [f64; 3], n: [f64; 3]) -> Plane {
    Plane {
        point: Point3::from(p),
        normal: Unit::new_unchecked(Vector3::from(n)),
    }
}

/// The lamp playing the Sun: a cylinder body on a vertical tripod stand.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lamp {
    /// Centre of the emitting aperture in {G}, m.
    pub position_m: [f64; 3],
    /// Unit beam direction in {G}: the direction the light travels, from the lamp into the
    /// room. The Sun direction seen by the target is its opposite.
    pub beam: [f64; 3],
    /// Lamp body: cylinder radius, m.
    pub body_radius_m: f64,
    /// Lamp body: cylinder length behind the aperture (against the beam), m.
    pub body_length_m: f64,
    /// Tripod stand: radius of the vertical cylinder from the floor up to the lamp body, m.
    pub stand_radius_m: f64,
}

impl Lamp {
    /// Aperture centre `ᴳp_lamp`.
    pub fn position(&self) -> Point3<f64> {
        Point3::from(self.position_m)
    }

    /// Beam direction, normalised (validated unit in [`Facility::validate`]).
    pub fn beam(&self) -> Unit<Vector3<f64>> {
        Unit::new_normalize(Vector3::from(self.beam))
    }

    /// Sun direction seen by any target on the beam, in {G}: `−beam` (towards the lamp).
    pub fn sun_g(&self) -> Unit<Vector3<f64>> {
        -self.beam()
    }

    /// The body's axis segment (aperture → back end), in {G}.
    pub fn body_segment(&self) -> (Point3<f64>, Point3<f64>) {
        let p = self.position();
        (p, p - self.beam().into_inner() * self.body_length_m)
    }
}

impl Lamp {
    /// Beam azimuth, degrees: the angle of the beam's horizontal part from +x towards +y of
    /// {G}, in (−180, 180]; 0 for a vertical beam.
    pub fn azimuth_deg(&self) -> f64 {
        let b = self.beam();
        if b.x == 0.0 && b.y == 0.0 {
            0.0
        } else {
            b.y.atan2(b.x).to_degrees()
        }
    }

    /// Beam elevation above the horizontal, degrees (negative: shining down), in [−90, 90].
    pub fn elevation_deg(&self) -> f64 {
        self.beam().z.clamp(-1.0, 1.0).asin().to_degrees()
    }

    /// The same lamp (body and stand) with its aperture at `position_m` and the beam at
    /// `azimuth_deg`, `elevation_deg` ([`beam_from_deg`]).
    pub fn with_pose(&self, position_m: [f64; 3], azimuth_deg: f64, elevation_deg: f64) -> Lamp {
        Lamp {
            position_m,
            beam: beam_from_deg(azimuth_deg, elevation_deg),
            ..*self
        }
    }
}

/// The unit beam of an azimuth (from +x towards +y of {G}) and an elevation (above the
/// horizontal), degrees: `[cos el cos az, cos el sin az, sin el]`, exact at multiples of 90°.
pub fn beam_from_deg(azimuth_deg: f64, elevation_deg: f64) -> [f64; 3] {
    let (sa, ca) = sin_cos_deg(azimuth_deg);
    let (se, ce) = sin_cos_deg(elevation_deg);
    [ce * ca, ce * sa, se]
}

/// Where the lamp may be placed: the search of [`crate::lamp::search`] picks a pose in it.
///
/// Each field is a closed range `[low, high]` (equal ends fix the value). The tripod stands
/// vertically under the aperture, so `x_m` and `y_m` bound both the aperture and the stand's
/// foot in {G}; `height_m` bounds the aperture's z; `azimuth_deg` and `elevation_deg` bound
/// the beam as [`Lamp::azimuth_deg`] and [`Lamp::elevation_deg`] measure it (azimuth from +x
/// towards +y, may run past ±180° as long as the range is ordered; elevation in [−90, 90],
/// negative shining down).
///
/// [`Facility::validate`] refuses a region any pose of which would fail the lamp's layout
/// checks: the body and stand inside the room, both clear of each robot's base column by
/// `margins.distance_m`. The facility's current lamp pose need not be inside the region: the
/// search reports it as the starting point and picks among the region's poses only.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampRegion {
    /// Aperture (and stand foot) x range in {G}, m.
    pub x_m: [f64; 2],
    /// Aperture (and stand foot) y range in {G}, m.
    pub y_m: [f64; 2],
    /// Aperture height (z in {G}) range, m.
    pub height_m: [f64; 2],
    /// Beam azimuth range, degrees.
    pub azimuth_deg: [f64; 2],
    /// Beam elevation range, degrees.
    pub elevation_deg: [f64; 2],
}

impl LampRegion {
    /// The ranges in the order of a pose vector `[x, y, z, azimuth, elevation]`.
    pub fn ranges(&self) -> [[f64; 2]; 5] {
        [
            self.x_m,
            self.y_m,
            self.height_m,
            self.azimuth_deg,
            self.elevation_deg,
        ]
    }

    /// The pose at unit coordinates `u` (each in [0, 1], clamped: 0 is the low end of the
    /// range, 1 the high end), as `[x, y, z, azimuth_deg, elevation_deg]`.
    pub fn at(&self, u: [f64; 5]) -> [f64; 5] {
        let r = self.ranges();
        std::array::from_fn(|k| {
            let t = u[k].clamp(0.0, 1.0);
            r[k][0] + t * (r[k][1] - r[k][0])
        })
    }

    /// The unit coordinates of `pose` (`[x, y, z, azimuth_deg, elevation_deg]`), 0.5 for a
    /// range of one value; not clamped.
    pub fn unit(&self, pose: [f64; 5]) -> [f64; 5] {
        let r = self.ranges();
        std::array::from_fn(|k| {
            let w = r[k][1] - r[k][0];
            if w > 0.0 {
                (pose[k] - r[k][0]) / w
            } else {
                0.5
            }
        })
    }

    /// Whether `lamp`'s pose is inside the region (within 1e-9 of its ranges; the azimuth
    /// also when it differs by whole turns).
    pub fn contains(&self, lamp: &Lamp) -> bool {
        let p = lamp.position_m;
        let inside = |v: f64, r: [f64; 2]| v >= r[0] - 1e-9 && v <= r[1] + 1e-9;
        let az = lamp.azimuth_deg();
        inside(p[0], self.x_m)
            && inside(p[1], self.y_m)
            && inside(p[2], self.height_m)
            && inside(lamp.elevation_deg(), self.elevation_deg)
            && [-720.0, -360.0, 0.0, 360.0, 720.0]
                .iter()
                .any(|turn| inside(az + turn, self.azimuth_deg))
    }
}

/// Distances of the target centre along the beam for x₃ (sec. 2.3.3, "Bounds constraints"):
/// `d(x₃) = x₃ · max_distance_m` (0 = at the lamp, 1 = the maximum distance).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetRange {
    /// Maximum distance of the target centre from the lamp aperture, m.
    pub max_distance_m: f64,
}

/// Safety margins δ of the nonlinear constraints (Table 2.7, plus the ceiling).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Margins {
    /// δ_θ, degrees.
    pub theta_deg: f64,
    /// δ_θ̇, rad/s.
    pub theta_dot_rad_s: f64,
    /// δ_distance (reach, floor, walls, lamp), m.
    pub distance_m: f64,
    /// δ_robot (robot–robot), m.
    pub robot_m: f64,
    /// δ_phase (no-shadow condition), degrees.
    pub phase_deg: f64,
    /// Ceiling clearance, m (not in the thesis, whose constraints have no ceiling).
    pub ceiling_m: f64,
}

/// The asteroid mock-up carried by GP12₂: a scaled ellipsoid on a cylindrical support.
///
/// The target frame {T} is the ellipsoid's principal frame; its z axis (the spin axis, the
/// shortest semi-axis) is mounted along the J6 axis of GP12₂ (sec. 2.3.2). Face A (northern
/// legs) has the support at the −z pole, face B (southern legs) at the +z pole, so the
/// support is never on the hemisphere the camera sees.
///
/// # The mount follows the length scale
///
/// The support is a cylinder on the J6 axis from the flange face (z = 0 in J6) to
/// `z = support_length_m`. A face's orientation `R_J6/T` must put a principal axis of the
/// body along the J6 axis; the body is then seated on the support's end: its centre (the EE
/// point, the target centre the plan assumes) is at `z = support_length_m + a_k`, a_k the
/// mock-up's semi-axis along the support ([`Mockup::seated_centre`]). The mount is derived,
/// never stored, so changing `delta_l` (e.g. `--length-scale`) moves it. A facility file
/// prints the derived mount as `face_a_xyz_m` / `face_b_xyz_m`; reading a file, a stated
/// mount may be omitted (derived) or must agree with the derived one within
/// [`MOUNT_TOLERANCE_M`] ([`Mockup::check_stated_mount`]), else the file is refused naming
/// the keys.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "MockupToml", into = "MockupToml")]
pub struct Mockup {
    /// Name of the body.
    pub name: String,
    /// Semi-axes of the real body, m.
    pub body_semi_axes_m: [f64; 3],
    /// Length scale δ_L = mock-up size / real size.
    pub delta_l: f64,
    /// Face A mount: `R_J6/T` as roll, pitch, yaw, degrees.
    pub face_a_rpy_deg: [f64; 3],
    /// Face B mount: `R_J6/T`, degrees.
    pub face_b_rpy_deg: [f64; 3],
    /// Support cylinder radius, m.
    pub support_radius_m: f64,
    /// Support cylinder length from the flange to the mock-up surface, m.
    pub support_length_m: f64,
}
/// A stated mount (`mockup.face_a_xyz_m`, `mockup.face_b_xyz_m`) farther than this from the
/// seated one is refused, m. Within it, the exact seated mount is used.
pub const MOUNT_TOLERANCE_M: f64 = 1e-4;

impl Mockup {
    /// Semi-axes of the mock-up, m (`body_semi_axes_m · delta_l`).
    pub fn semi_axes(&self) -> Vector3<f64> {
        Vector3::from(self.body_semi_axes_m) * self.delta_l
    }

    /// `R_J6/T` of the face used on `hemisphere`.
    pub fn r_j6_t(&self, hemisphere: Hemisphere) -> Rotation3<f64> {
        match hemisphere {
            Hemisphere::North => rotation_rpy_deg(&self.face_a_rpy_deg),
            Hemisphere::South => rotation_rpy_deg(&self.face_b_rpy_deg),
        }
    }

    /// The principal axis k of {T} nearest the J6 axis (the support axis) for the face, and
    /// the sine of the angle between them (0 for a face that puts an axis exactly on it).
    pub fn support_axis(&self, hemisphere: Hemisphere) -> (usize, f64) {
        // The J6 z axis in {T}: R_T/J6 ẑ = R_J6/Tᵀ ẑ.
        let w = self.r_j6_t(hemisphere).inverse() * Vector3::z();
        let k = w.iamax();
        let off = w[(k + 1) % 3].hypot(w[(k + 2) % 3]);
        (k, off)
    }

    /// The mock-up's semi-axis along the support, m: `body_semi_axes_m[k] · delta_l`.
    pub fn semi_axis_along_support(&self, hemisphere: Hemisphere) -> f64 {
        let (k, _) = self.support_axis(hemisphere);
        self.body_semi_axes_m[k] * self.delta_l
    }

    /// The seated body's centre in the flange frame J6: on the J6 axis at
    /// `support_length_m + a_k`, so that the body's pole on the support axis touches the
    /// support's end. This is the translation of [`Mockup::t_j6_t`].
    pub fn seated_centre(&self, hemisphere: Hemisphere) -> Point3<f64> {
        Point3::new(
            0.0,
            0.0,
            self.support_length_m + self.semi_axis_along_support(hemisphere),
        )
    }

    /// Tool `T_J6/EE` (EE = {T}, at the mock-up centre) for the leg's hemisphere: the face's
    /// orientation at the seated centre.
    pub fn t_j6_t(&self, hemisphere: Hemisphere) -> Isometry3<f64> {
        let c = self.seated_centre(hemisphere);
        Isometry3::from_parts(
            Translation3::from(c.coords),
            UnitQuaternion::from_rotation_matrix(&self.r_j6_t(hemisphere)),
        )
    }
}

/// The whole facility.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Facility {
    /// `[GP12₁ (camera), GP12₂ (mock-up)]`: exactly two `[[robots]]` tables in a file.
    #[serde(deserialize_with = "exactly_two_robots")]
    pub robots: [RobotMount; 2],
    /// Room planes.
    pub room: Room,
    /// The lamp.
    pub lamp: Lamp,
    /// Where the lamp may be placed, if the facility says ([`LampRegion`]); a file may omit
    /// the `[lamp_region]` table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lamp_region: Option<LampRegion>,
    /// Target distance range along the beam.
    pub target_range: TargetRange,
    /// Constraint margins.
    pub margins: Margins,
    /// The camera on GP12₁.
    pub camera: CameraModel,
    /// The mock-up on GP12₂.
    pub mockup: Mockup,
    /// XBounds of x.
    pub bounds: XBounds,
}

/// The table of `robot` in a facility file, as keys name it: `robots[0]` or `robots[1]`.
fn robot_table(robot: Robot) -> String {
    format!("robots[{}]", robot.index())
}

/// Rigid pose from a position (m) and roll, pitch, yaw (degrees).
pub fn pose(xyz_m: &[f64; 3], rpy_deg: &[f64; 3]) -> Isometry3<f64> {
    let r = rotation_rpy_deg(rpy_deg);
    Isometry3::from_parts(
        Translation3::new(xyz_m[0], xyz_m[1], xyz_m[2]),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// `R_z(yaw) R_y(pitch) R_x(roll)` from degrees, exact for multiples of 90°.
pub fn rotation_rpy_deg(rpy_deg: &[f64; 3]) -> Rotation3<f64> {
    let (sr, cr) = sin_cos_deg(rpy_deg[0]);
    let (sp, cp) = sin_cos_deg(rpy_deg[1]);
    let (sy, cy) = sin_cos_deg(rpy_deg[2]);
    let rx = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = nalgebra::Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = nalgebra::Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    Rotation3::from_matrix_unchecked(rz * ry * rx)
}

/// `(sin, cos)` of an angle in degrees, exact at multiples of 90°.
fn sin_cos_deg(deg: f64) -> (f64, f64) {
    let q = deg / 90.0;
    if q.fract() == 0.0 && q.abs() < 1e15 {
        match (q as i64).rem_euclid(4) {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        deg.to_radians().sin_cos()
    }
}

impl Facility {
    /// The kinematic model of `robot` (GP12₁ with the camera as tool; GP12₂ with the mock-up
    /// mounted on face A for northern or face B for southern legs): Table 2.1 geometry, this
    /// facility's limits, base pose and tool. The EE frame is {C} for the camera robot and {T}
    /// for the mock-up robot.
    pub fn robot(&self, robot: Robot, hemisphere: Hemisphere) -> Gp12 {
        let mount = &self.robots[robot];
        let tool = match robot {
            Robot::Camera => pose(&self.camera.mount_xyz_m, &self.camera.mount_rpy_deg),
            Robot::Target => self.mockup.t_j6_t(hemisphere),
        };
        let mut model = Gp12::datasheet().with_base(mount.t_g_b()).with_tool(tool);
        model.limits = mount.limits();
        model
    }

    /// Both robots' kinematic models for a leg on `hemisphere`, in [`Robot::index`] order.
    pub fn kinematics(&self, hemisphere: Hemisphere) -> [Gp12; 2] {
        Robot::BOTH.map(|r| self.robot(r, hemisphere))
    }

    /// Target (mock-up) centre in {G} for x₃: `p_lamp + beam · x₃ · max_distance`.
    pub fn target_centre(&self, x3: f64) -> Point3<f64> {
        self.lamp.position()
            + self.lamp.beam().into_inner() * (x3 * self.target_range.max_distance_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_robot_arrays_are_indexed_by_robot() {
        let mut a = ["camera", "target"];
        assert_eq!(a[Robot::Camera], "camera");
        assert_eq!(a[Robot::Target], "target");
        a[Robot::Target] = "mock-up";
        assert_eq!(a, ["camera", "mock-up"]);
        for r in Robot::BOTH {
            assert_eq!(Robot::from_index(r.index()), Some(r));
            assert_eq!(r.other().other(), r);
            assert_eq!(r.number(), r.index() + 1);
        }
        assert_eq!(Robot::from_index(2), None);
    }

    #[test]
    fn rpy_exact_for_right_angles() {
        let r = rotation_rpy_deg(&[0.0, 0.0, 180.0]);
        assert_eq!(r.matrix()[(0, 0)], -1.0);
        assert_eq!(r.matrix()[(0, 1)], 0.0);
        let r = rotation_rpy_deg(&[0.0, -90.0, 0.0]);
        assert_eq!(r * Vector3::x(), Vector3::z());
    }

    #[test]
    fn default_is_valid_and_round_trips() {
        let f = Facility::raffaello();
        f.validate().unwrap();
        let text = f.to_toml();
        let back = Facility::from_toml_str(&text, "<test>").unwrap();
        assert_eq!(back, f);
    }

    #[test]
    fn wrap_x1() {
        let b = Facility::raffaello().bounds;
        assert_eq!(b.wrap_x1(0.5), 0.5);
        assert!((b.wrap_x1(0.5 + core::f64::consts::TAU) - 0.5).abs() < 1e-15);
        assert!((b.wrap_x1(-0.5) - (core::f64::consts::TAU - 0.5)).abs() < 1e-15);
    }
}
