//! The URDF of the cell: both GP12 on their facility bases, the camera on GP12₁, the mock-up
//! on GP12₂ (mounted on the face of one hemisphere) and the lamp, for RViz, MoveIt and
//! `robot_state_publisher` (`raffaello-map urdf`, and `/robot_description` in the plan).
//!
//! # Kinematics
//!
//! The chain is the one of [`gp12_kin`] (thesis eq. 2.1, Table 2.1): link frame `k` of a robot
//! sits at the joint point J_k, `l_Jk` from its parent frame along the parent's axes, turned
//! about the joint axis by the joint angle in the thesis sign convention. The axes are
//! [`JOINT_AXES`]: S about +z, L about +y, U about −y, R about −x, B about −y, T about −x
//! (the negative signs make a positive thesis angle turn the way `gp12_kin` turns it). After
//! T the fixed rotation `R_J5/J6` ([`gp12_kin::Gp12::r_j5_j6`]) gives the flange frame J6, and
//! the tool `T_J6/EE` of the facility gives the EE frame: {C} on GP12₁ (link `gp12_1/camera`),
//! {T} on GP12₂ (link `gp12_2/mockup`). The root link is `world` = {G}; each robot's base
//! link `gp12_N/base` is fixed to it at the facility's base pose.
//!
//! | link | parent joint | type |
//! | --- | --- | --- |
//! | `gp12_N/base` | `gp12_N/base_joint` from `world` | fixed, `T_G/B` |
//! | `gp12_N/link_1_s` … `gp12_N/link_6_t` | `gp12_N/joint_s` … `gp12_N/joint_t` | revolute, limits and speeds of the facility |
//! | `gp12_N/flange` | `gp12_N/flange_joint` | fixed, `R_J5/J6` |
//! | `gp12_1/camera`, `gp12_2/mockup` | `gp12_N/tool_joint` | fixed, `T_J6/EE` |
//! | `lamp` | `lamp_joint` from `world` | fixed, identity (shapes in {G}) |
//!
//! The revolute joints carry the plan's joint names ([`crate::plan::joint_names`]), so the
//! plan's `joint_states` drive the model as they are.
//!
//! # Geometry
//!
//! Collision geometry is the capsule model of [`crate::constraints`] (each capsule as a
//! cylinder and a sphere at each end, since URDF has no capsule): the base column (B → J1) on
//! the base link, the capsule J_k → J_{k+1} on link k (J6 → EE on link 6), the payload ball on
//! the camera or mock-up link, the lamp's body and stand on `lamp`. Visuals are the same
//! shapes, plus the camera body box and the mock-up ellipsoid's bounding ball. Effort limits
//! are not modelled (0).

use std::fmt::Write as _;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::facility::{Facility, Robot};
use crate::leg::Hemisphere;

/// Joint axes of S, L, U, R, B, T in their link frames (the thesis sign convention).
pub const JOINT_AXES: [[f64; 3]; 6] = [
    [0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, -1.0, 0.0],
    [-1.0, 0.0, 0.0],
];

/// Name of the URDF's root link, the room frame {G} (the plan's world frame).
pub const ROOT_LINK: &str = crate::plan::WORLD_FRAME;

/// Link names of the six moving links of `robot`: `gp12_N/link_1_s` … `gp12_N/link_6_t`.
pub fn link_names(robot: Robot) -> [String; 6] {
    let n = robot.number();
    let axes = gp12_kin::JOINT_NAMES;
    std::array::from_fn(|k| format!("gp12_{n}/link_{}_{}", k + 1, axes[k].to_ascii_lowercase()))
}

/// Name of `robot`'s base link (`gp12_N/base`, the plan's base frame).
pub fn base_link(robot: Robot) -> String {
    crate::plan::base_frame(robot)
}

/// Name of `robot`'s flange link, the J6 frame (`gp12_N/flange`).
pub fn flange_link(robot: Robot) -> String {
    format!("gp12_{}/flange", robot.number())
}

/// Name of `robot`'s tool link, the EE frame: `gp12_1/camera` ({C}) or `gp12_2/mockup` ({T}).
pub fn tool_link(robot: Robot) -> String {
    match robot {
        Robot::Camera => "gp12_1/camera".into(),
        Robot::Target => "gp12_2/mockup".into(),
    }
}

/// Name of the lamp link.
pub const LAMP_LINK: &str = "lamp";

/// `T_parent/child` of revolute joint `k` (0 = S … 5 = T) at angle `theta` (rad, thesis
/// convention): the offset `l_J(k+1)` of Table 2.1, then the turn about [`JOINT_AXES`]`[k]`.
/// `k` is taken modulo 6.
pub fn joint_transform(k: usize, theta: f64) -> Isometry3<f64> {
    let k = k % 6;
    let axis = nalgebra::Unit::new_unchecked(Vector3::from(JOINT_AXES[k]));
    Isometry3::from_parts(
        Translation3::from(Vector3::from(gp12_kin::LINKS[k])),
        UnitQuaternion::from_axis_angle(&axis, theta),
    )
}

/// `T_J6/flange`-side fixed rotation: link 6 → flange, `R_J5/J6`.
pub fn flange_transform() -> Isometry3<f64> {
    let r = nalgebra::Rotation3::from_matrix_unchecked(gp12_kin::Gp12::r_j5_j6());
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The URDF of the cell for legs on `hemisphere` (which decides the mock-up's face).
pub fn cell_urdf(facility: &Facility, hemisphere: Hemisphere) -> String {
    let radii = crate::constraints::capsule_radii(facility).unwrap_or([[0.0; 8]; 2]);
    let mut x = String::with_capacity(24 * 1024);
    x.push_str("<?xml version=\"1.0\"?>\n");
    let _ = writeln!(
        x,
        "<!-- The RAFFAELLO cell for {} legs, written by raffaello-map: two Yaskawa GP12 in \
         the thesis sign convention; collision geometry = the capsule model of the mapper. -->",
        match hemisphere {
            Hemisphere::North => "northern (mock-up face A)",
            Hemisphere::South => "southern (mock-up face B)",
        }
    );
    x.push_str("<robot name=\"raffaello_cell\">\n");
    let _ = writeln!(x, "  <link name=\"{ROOT_LINK}\"/>");
    for robot in Robot::BOTH {
        let model = facility.robot(robot, hemisphere);
        let mount = &facility.robots[robot];
        let r = &radii[robot.index()];
        let color = match robot {
            Robot::Camera => "0.95 0.55 0.1 1",
            Robot::Target => "0.2 0.5 0.9 1",
        };
        let base = base_link(robot);
        link_open(&mut x, &base);
        capsule(
            &mut x,
            &Point3::origin(),
            &Point3::from(Vector3::from(gp12_kin::LINKS[0])),
            r[0],
            color,
        );
        x.push_str("  </link>\n");
        fixed_joint(
            &mut x,
            &format!("gp12_{}/base_joint", robot.number()),
            ROOT_LINK,
            &base,
            &model.t_g_b,
        );
        let names = link_names(robot);
        let joints = crate::plan::joint_names(robot);
        let limits = mount.limits();
        // The EE point in the link-6 frame: R_J5/J6 · (T_J6/EE translation).
        let ee_in_6 = flange_transform() * Point3::from(model.t_j6_ee.translation.vector);
        for k in 0..6 {
            link_open(&mut x, &names[k]);
            let end = if k < 5 {
                Point3::from(Vector3::from(gp12_kin::LINKS[k + 1]))
            } else {
                ee_in_6
            };
            capsule(&mut x, &Point3::origin(), &end, r[k + 1], color);
            x.push_str("  </link>\n");
            let parent = if k == 0 { &base } else { &names[k - 1] };
            let a = JOINT_AXES[k];
            let _ = writeln!(
                x,
                "  <joint name=\"{}\" type=\"revolute\">\n    <parent link=\"{parent}\"/>\n    \
                 <child link=\"{}\"/>\n{}    <axis xyz=\"{} {} {}\"/>\n    \
                 <limit lower=\"{}\" upper=\"{}\" velocity=\"{}\" effort=\"0\"/>\n  </joint>",
                joints[k],
                names[k],
                origin(&joint_transform(k, 0.0)),
                a[0],
                a[1],
                a[2],
                limits.lower[k],
                limits.upper[k],
                limits.speed[k],
            );
        }
        let flange = flange_link(robot);
        let _ = writeln!(x, "  <link name=\"{flange}\"/>");
        fixed_joint(
            &mut x,
            &format!("gp12_{}/flange_joint", robot.number()),
            &names[5],
            &flange,
            &flange_transform(),
        );
        let tool = tool_link(robot);
        link_open(&mut x, &tool);
        match robot {
            Robot::Camera => {
                // The camera body behind the optical centre along ê₁ (visual only).
                let [l, w, h] = facility.camera.body_size_m;
                let _ = writeln!(
                    x,
                    "    <visual>\n      <origin xyz=\"{} 0 0\" rpy=\"0 0 0\"/>\n      \
                     <geometry><box size=\"{l} {w} {h}\"/></geometry>\n      \
                     <material name=\"camera\"><color rgba=\"0.1 0.1 0.1 1\"/></material>\n    \
                     </visual>",
                    -l / 2.0
                );
            }
            Robot::Target => {}
        }
        ball(&mut x, &Point3::origin(), r[7], "0.9 0.9 0.9 0.3");
        x.push_str("  </link>\n");
        fixed_joint(
            &mut x,
            &format!("gp12_{}/tool_joint", robot.number()),
            &flange,
            &tool,
            &model.t_j6_ee,
        );
    }
    // The lamp: body along the beam and stand from the floor to the aperture, in {G}.
    link_open(&mut x, LAMP_LINK);
    let lamp = &facility.lamp;
    let (a, b) = lamp.body_segment();
    capsule(&mut x, &a, &b, lamp.body_radius_m, "1 0.9 0.3 1");
    let p = lamp.position();
    let foot = Point3::new(p.x, p.y, facility.room.floor_z);
    capsule(&mut x, &foot, &p, lamp.stand_radius_m, "0.4 0.4 0.4 1");
    x.push_str("  </link>\n");
    fixed_joint(
        &mut x,
        "lamp_joint",
        ROOT_LINK,
        LAMP_LINK,
        &Isometry3::identity(),
    );
    x.push_str("</robot>\n");
    x
}

fn link_open(x: &mut String, name: &str) {
    let _ = writeln!(x, "  <link name=\"{name}\">");
}

/// `<origin xyz rpy/>` of a pose (URDF rpy: `R = R_z(yaw) R_y(pitch) R_x(roll)`).
fn origin(t: &Isometry3<f64>) -> String {
    let p = t.translation.vector;
    let (roll, pitch, yaw) = t.rotation.euler_angles();
    // `+ 0.0` writes −0 as 0.
    format!(
        "    <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>\n",
        p.x + 0.0,
        p.y + 0.0,
        p.z + 0.0,
        roll + 0.0,
        pitch + 0.0,
        yaw + 0.0
    )
}

fn fixed_joint(x: &mut String, name: &str, parent: &str, child: &str, t: &Isometry3<f64>) {
    let _ = writeln!(
        x,
        "  <joint name=\"{name}\" type=\"fixed\">\n    <parent link=\"{parent}\"/>\n    \
         <child link=\"{child}\"/>\n{}  </joint>",
        origin(t)
    );
}

/// A visual and a collision element of the same geometry at `t`.
fn element(x: &mut String, t: &Isometry3<f64>, geometry: &str, rgba: &str) {
    let o = origin(t);
    let _ = writeln!(
        x,
        "    <visual>\n  {o}      <geometry>{geometry}</geometry>\n      \
         <material name=\"rgba {rgba}\"><color rgba=\"{rgba}\"/></material>\n    </visual>\n    \
         <collision>\n  {o}      <geometry>{geometry}</geometry>\n    </collision>"
    );
}

fn ball(x: &mut String, c: &Point3<f64>, radius: f64, rgba: &str) {
    element(
        x,
        &Isometry3::translation(c.x, c.y, c.z),
        &format!("<sphere radius=\"{radius}\"/>"),
        rgba,
    );
}

/// A capsule `a`–`b` of `radius` (in the link frame): a cylinder between the ends (URDF
/// cylinders run along their local z, centred on the origin) and a ball at each end.
fn capsule(x: &mut String, a: &Point3<f64>, b: &Point3<f64>, radius: f64, rgba: &str) {
    let d = b - a;
    let len = d.norm();
    if len > 0.0 {
        let rot = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        let mid = a + d * 0.5;
        element(
            x,
            &Isometry3::from_parts(Translation3::from(mid.coords), rot),
            &format!("<cylinder radius=\"{radius}\" length=\"{len}\"/>"),
            rgba,
        );
    }
    ball(x, a, radius, rgba);
    if len > 0.0 {
        ball(x, b, radius, rgba);
    }
}
