//! Validation of a mapped leg (thesis sec. 2.3.4): everything is reconstructed from the joint
//! trajectories alone (FK of `q`, FK velocities `J(q) q̇`) and compared with the mission
//! ([`validate_leg_with_mission`]) or, when only the leg is at hand, with the leg
//! ([`validate_leg`]).
//!
//! 1. **Trajectory validation** in {T} and in {N}: ᵀr_C, ᵀv_C, R_T/C, ᵀŝ and the phase angle;
//!    ᴺr_C, ᴺv_C, R_N/C, R_N/T, ᴺŝ using the stored pre-processing rotations `R_S/N`, `ω_S/N`
//!    and x (`R_N/G = R_N/S R_S/F R_F/R R_R/O`). Against the mission, the references are its
//!    own samples, scaled to facility units: ᴺr, ᴺv, R_N/T, ᴺŝ, R_N/C where it gives one (else
//!    the pre-processing's pointing), ᴺω_T/N ([`crate::preprocess::target_angular_velocity`]:
//!    the mission's rates, or the derivative of its attitude interpolation), so that
//!    ᵀr = R_T/N ᴺr and ᵀv = R_T/N (ᴺv − ᴺω_T/N × ᴺr). Against the leg, they are the leg's
//!    ˢr, ˢv, R_S/T, R_S/C, ˢω_T/S carried back through `R_S/N`, `ω_S/N`.
//! 2. **Robotics validation**: IVK joint rates against differentiated IK joints (second-order
//!    differences on the possibly non-uniform time grid; one-sided at the ends) and
//!    trapezoid-integrated IVK rates against the IK joints, per joint.
//! 3. **Camera emulation**: points on the mock-up ellipsoid projected through the camera model
//!    from the mission geometry (the leg in {S}) and from the robots' FK; pixel errors.
//! 4. **Invariance** (the proofs of sec. 2.3.1): the phase angle of every surface point and
//!    the camera–surface-point distances are the same in the room as in the leg.
//!
//! # Error measures
//!
//! Vector errors are `‖a − b‖`; "relative" divides by the largest norm of the reference over
//! the leg (so a small vector near zero does not blow the ratio up). Rotation errors are
//! `2 asin(‖R_a − R_b‖_F / (2√2))` ([`crate::geometry::rotation_error`]), exact to machine
//! precision (the trace form is not). Angles between unit vectors use `atan2(‖a × b‖, a · b)`
//! ([`crate::geometry::angle_between`]). Positions and velocities are in
//! facility (scaled) units: divide by δ_L, δ_L/δ_T for real units (relative errors are the
//! same).

use gp12_kin::{fk, jacobian, Gp12, KinError};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Unit, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::camera::{ellipsoid_normal, ellipsoid_points};
use crate::facility::{CameraModel, Facility, Robot};
use crate::geometry::{align, angle_between, rodrigues, rotation_error};
use crate::leg::{Leg, LegSample, Scaling};
use crate::mapping::eval::{LegEval, RobotSample, SampleEval};
use crate::mapping::{MapError, MapperCore};
use crate::mission::Mission;
use crate::placement::X;
use crate::preprocess::target_angular_velocity;

/// Number of mock-up surface points used by [`validate_leg`] for the camera emulation and the
/// invariance checks.
pub const SURFACE_POINTS: usize = 64;

/// Reconstruction errors in one frame ({T} or {N}).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameErrors {
    /// max ‖Δr_C‖ / max ‖r_C‖.
    pub position_rel: f64,
    /// max ‖Δr_C‖, m (facility units).
    pub position_abs_m: f64,
    /// max ‖Δv_C‖ / max ‖v_C‖.
    pub velocity_rel: f64,
    /// max ‖Δv_C‖, m/s (facility units).
    pub velocity_abs_m_s: f64,
    /// Camera attitude error (`R_T/C` or `R_N/C`), rad.
    pub camera_attitude_rad: f64,
    /// Target attitude error `R_N/T`, rad (`None` in {T}, where it is the identity).
    pub target_attitude_rad: Option<f64>,
    /// Sun direction error, rad.
    pub sun_rad: f64,
    /// Phase angle (Sun–target–spacecraft) error, rad.
    pub phase_rad: f64,
}

/// Robotics validation of one robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RoboticsErrors {
    /// Per joint: max |q̇_IVK − dq/dt| over interior samples (central differences), rad/s.
    pub qdot_vs_central_rad_s: [f64; 6],
    /// Per joint: max |q̇_IVK − dq/dt| at the two end samples (one-sided differences), rad/s.
    pub qdot_vs_one_sided_rad_s: [f64; 6],
    /// Per joint: max |q_0 + ∫ q̇_IVK dt (trapezoid) − q_IK|, rad.
    pub integrated_vs_ik_rad: [f64; 6],
    /// max ‖J(q) q̇ − commanded twist‖ (the IVK residual), mixed units (rad/s and m/s).
    pub twist_residual: f64,
    /// max ‖FK(q) − commanded pose‖: position part, m.
    pub pose_position_m: f64,
    /// max ‖FK(q) − commanded pose‖: rotation part, rad.
    pub pose_rotation_rad: f64,
    /// Samples with a positive reach margin (IK returned the limit configuration).
    pub unreachable_samples: usize,
    /// Samples where IVK used its damped fallback.
    pub damped_samples: usize,
}

/// Camera emulation errors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraErrors {
    /// Surface points per sample.
    pub points_per_sample: usize,
    /// Point–sample pairs inside the image (of the mission-geometry projection).
    pub in_image: usize,
    /// Of those, pairs on the side of the ellipsoid facing the camera.
    pub visible: usize,
    /// max pixel distance between the two projections over the in-image pairs, px.
    pub max_px: f64,
    /// RMS of that distance, px.
    pub rms_px: f64,
    /// max ‖Δ ᶜp‖ over all point–sample pairs (points in {C}), m.
    pub max_camera_frame_m: f64,
}

/// Invariance of the illumination and of the relative geometry (sec. 2.3.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InvarianceErrors {
    /// max |φ_room − φ_leg| of the Sun phase angle at every surface point, rad
    /// (φ = angle between the point's position from the target centre and the Sun).
    pub surface_phase_rad: f64,
    /// max |d_room − d_leg| / max d_leg of the camera–surface-point distances.
    pub distance_rel: f64,
}

/// Everything [`validate_leg`] measures, as numbers (serde-serialisable).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ValidationReport {
    /// Leg id.
    pub leg_id: usize,
    /// The x of the evaluation.
    pub x: X,
    /// Samples validated.
    pub samples: usize,
    /// Samples of the evaluation that could not be validated (index outside the leg, or a
    /// kinematics error on them).
    pub skipped_samples: usize,
    /// Why validation could not run at all, if so (then all numbers are zero).
    pub error: Option<String>,
    /// Trajectory validation in the target frame {T}.
    pub target_frame: FrameErrors,
    /// Trajectory validation in the inertial frame {N}.
    pub inertial_frame: FrameErrors,
    /// Robotics validation `[GP12₁, GP12₂]`.
    pub robotics: [RoboticsErrors; 2],
    /// Camera emulation.
    pub camera: CameraErrors,
    /// Invariance of illumination and relative geometry.
    pub invariance: InvarianceErrors,
}

/// What FK of both robots says at one sample.
struct Reconstructed {
    t_g_c: Isometry3<f64>,
    t_g_t: Isometry3<f64>,
    twist_c: Vector6<f64>,
    twist_t: Vector6<f64>,
}

/// FK poses and twists `J(q) q̇` of both robots at one sample of `eval`; the robot whose
/// kinematics refused its state otherwise.
fn reconstruct(
    robots: &[Gp12; 2],
    sample: &SampleEval,
) -> Result<Reconstructed, (Robot, KinError)> {
    let mut poses = [Isometry3::identity(); 2];
    let mut twists = [Vector6::zeros(); 2];
    for robot in Robot::BOTH {
        let (r, s) = (robot.index(), sample.robot(robot));
        let f = fk(&robots[r], &s.q).map_err(|e| (robot, e))?;
        let j = jacobian(&robots[r], &s.q).map_err(|e| (robot, e))?;
        poses[r] = f.t_g_ee;
        twists[r] = j * Vector6::from_column_slice(&s.qdot);
    }
    let (c, t) = (Robot::Camera.index(), Robot::Target.index());
    Ok(Reconstructed {
        t_g_c: poses[c],
        t_g_t: poses[t],
        twist_c: twists[c],
        twist_t: twists[t],
    })
}

fn ang(t: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(t[0], t[1], t[2])
}

fn lin(t: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(t[3], t[4], t[5])
}

fn rot(iso: &Isometry3<f64>) -> Matrix3<f64> {
    iso.rotation.to_rotation_matrix().into_inner()
}

/// Running maxima for one frame.
#[derive(Default)]
struct FrameAcc {
    dr: f64,
    r_ref: f64,
    dv: f64,
    v_ref: f64,
    att_c: f64,
    att_t: Option<f64>,
    sun: f64,
    phase: f64,
}

impl FrameAcc {
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        r: (&Vector3<f64>, &Vector3<f64>),
        v: (&Vector3<f64>, &Vector3<f64>),
        att_c: (&Matrix3<f64>, &Matrix3<f64>),
        att_t: Option<(&Matrix3<f64>, &Matrix3<f64>)>,
        sun: (&Vector3<f64>, &Vector3<f64>),
    ) {
        self.dr = self.dr.max((r.0 - r.1).norm());
        self.r_ref = self.r_ref.max(r.1.norm());
        self.dv = self.dv.max((v.0 - v.1).norm());
        self.v_ref = self.v_ref.max(v.1.norm());
        self.att_c = self.att_c.max(rotation_error(att_c.0, att_c.1));
        if let Some((a, b)) = att_t {
            self.att_t = Some(self.att_t.unwrap_or(0.0).max(rotation_error(a, b)));
        }
        self.sun = self.sun.max(angle_between(sun.0, sun.1));
        let phase_a = angle_between(sun.0, r.0);
        let phase_b = angle_between(sun.1, r.1);
        self.phase = self.phase.max((phase_a - phase_b).abs());
    }

    fn finish(&self) -> FrameErrors {
        let rel = |d: f64, r: f64| if r > 0.0 { d / r } else { d };
        FrameErrors {
            position_rel: rel(self.dr, self.r_ref),
            position_abs_m: self.dr,
            velocity_rel: rel(self.dv, self.v_ref),
            velocity_abs_m_s: self.dv,
            camera_attitude_rad: self.att_c,
            target_attitude_rad: self.att_t,
            sun_rad: self.sun,
            phase_rad: self.phase,
        }
    }
}

/// The frame chain of a leg at one x, rebuilt the way sec. 2.3.4 does (independently of
/// [`MapperCore`]'s own composition): `R_F/S` from the leg's and the lamp's Sun directions,
/// Ω = x₂ ᴳŝ, and δ_T to bring `ω_S/N` to facility time.
struct Chain {
    r_f_s: Matrix3<f64>,
    sun_g: Unit<Vector3<f64>>,
    omega: Vector3<f64>,
    x: X,
    delta_t: f64,
}

impl Chain {
    fn new(facility: &Facility, leg: &Leg, x: X) -> Self {
        let sun_g = facility.lamp.sun_g();
        Chain {
            r_f_s: align(&leg.sun_s, &sun_g),
            sun_g,
            omega: sun_g.into_inner() * x[1],
            x,
            delta_t: leg.scaling.delta_t,
        }
    }

    /// `R_G/S(t) = R_O/R(t) R_R/F R_F/S`.
    fn r_g_s(&self, t: f64) -> Matrix3<f64> {
        rodrigues(&self.sun_g, self.x[1] * t) * rodrigues(&self.sun_g, self.x[0]) * self.r_f_s
    }
}

/// Validates a leg evaluation `eval` (from [`MapperCore::evaluate`] on `leg` in `facility`)
/// from its joint trajectories against the leg itself; see the module docs for what is
/// measured. Prefer [`validate_leg_with_mission`] when the mission is at hand.
///
/// Never fails: problems that stop the validation (an invalid facility, an empty leg) are
/// reported in [`ValidationReport::error`]; samples that cannot be reconstructed are counted
/// in [`ValidationReport::skipped_samples`].
pub fn validate_leg(facility: &Facility, leg: &Leg, eval: &LegEval) -> ValidationReport {
    validate(facility, leg, eval, None)
}

/// [`validate_leg`] with the trajectory references taken from `mission` (the one `leg` was
/// pre-processed from), not from the leg: see the module docs. Samples whose mission index is
/// not in `mission` are counted in [`ValidationReport::skipped_samples`].
pub fn validate_leg_with_mission(
    facility: &Facility,
    leg: &Leg,
    eval: &LegEval,
    mission: &Mission,
) -> ValidationReport {
    let rates = target_angular_velocity(mission);
    validate(facility, leg, eval, Some((mission, &rates)))
}

/// [`validate_leg_with_mission`] with the mission's target rates given (`rates`, from
/// [`target_angular_velocity`] of `mission`), for a caller that validates several legs of one
/// mission.
pub(crate) fn validate_leg_with_mission_rates(
    facility: &Facility,
    leg: &Leg,
    eval: &LegEval,
    mission: &Mission,
    rates: &[Vector3<f64>],
) -> ValidationReport {
    validate(facility, leg, eval, Some((mission, rates)))
}

/// The mission and its ᴺω_T/N per sample.
type Truth<'m> = Option<(&'m Mission, &'m [Vector3<f64>])>;

fn validate(facility: &Facility, leg: &Leg, eval: &LegEval, truth: Truth<'_>) -> ValidationReport {
    let mut report = ValidationReport {
        leg_id: leg.id,
        x: eval.x,
        ..ValidationReport::default()
    };
    let core = match MapperCore::new(facility, leg) {
        Ok(c) => c,
        Err(e) => {
            report.error = Some(e.to_string());
            return report;
        }
    };
    let robots = core.robots();
    let chain = Chain::new(facility, leg, eval.x);
    let surface = ellipsoid_points(&facility.mockup.semi_axes(), SURFACE_POINTS);
    let mut emulation = Emulation::new(facility, &surface, chain.sun_g);

    let mut acc_t = FrameAcc::default();
    let mut acc_n = FrameAcc::default();
    let mut rob = [RoboticsErrors::default(); 2];
    let mut series: Vec<(f64, [gp12_kin::Joints; 2], [gp12_kin::Joints; 2])> =
        Vec::with_capacity(eval.samples.len());

    for se in &eval.samples {
        let Some(s) = leg.samples.get(se.index) else {
            report.skipped_samples += 1;
            continue;
        };
        let refs = match truth {
            None => Some(References::from_leg(s, leg)),
            Some((m, rates)) => References::from_mission(s, leg, m, rates),
        };
        let Some(refs) = refs else {
            report.skipped_samples += 1;
            continue;
        };
        let Ok(rec) = reconstruct(robots, se) else {
            report.skipped_samples += 1;
            continue;
        };
        report.samples += 1;
        series.push((se.t, se.robots.map(|r| r.q), se.robots.map(|r| r.qdot)));
        for robot in Robot::BOTH {
            let (pose, tw) = match robot {
                Robot::Camera => (&rec.t_g_c, &rec.twist_c),
                Robot::Target => (&rec.t_g_t, &rec.twist_t),
            };
            rob[robot].add_sample(se.robot(robot), pose, tw);
        }
        validate_sample(s, &refs, &rec, &chain, &mut acc_t, &mut acc_n);
        emulation.add(s, leg, &rec);
    }
    (report.camera, report.invariance) = emulation.finish();
    report.target_frame = acc_t.finish();
    report.inertial_frame = acc_n.finish();
    for robot in Robot::BOTH {
        robotics_series(&series, robot, &mut rob[robot]);
    }
    report.robotics = rob;
    report
}

impl RoboticsErrors {
    /// The per-sample measures of one robot: the IVK residual and the FK pose error against
    /// the commanded ones (`pose`, `twist` from FK of the sample's joints), and the sample's
    /// reach and damping flags.
    fn add_sample(&mut self, rs: &RobotSample, pose: &Isometry3<f64>, twist: &Vector6<f64>) {
        self.twist_residual = self.twist_residual.max((twist - rs.twist).norm());
        self.pose_position_m = self
            .pose_position_m
            .max((pose.translation.vector - rs.t_g_ee.translation.vector).norm());
        self.pose_rotation_rad = self
            .pose_rotation_rad
            .max(rotation_error(&rot(pose), &rot(&rs.t_g_ee)));
        if rs.reach_margin > 0.0 {
            self.unreachable_samples += 1;
        }
        if rs.damped {
            self.damped_samples += 1;
        }
    }
}

/// Camera emulation and invariance (module docs, 3 and 4) over the validated samples.
struct Emulation<'a> {
    surface: &'a [Point3<f64>],
    semi: Vector3<f64>,
    cam: &'a CameraModel,
    sun_g: Unit<Vector3<f64>>,
    camera: CameraErrors,
    px_sq_sum: f64,
    invariance: InvarianceAcc,
}

impl<'a> Emulation<'a> {
    fn new(facility: &'a Facility, surface: &'a [Point3<f64>], sun_g: Unit<Vector3<f64>>) -> Self {
        Emulation {
            surface,
            semi: facility.mockup.semi_axes(),
            cam: &facility.camera,
            sun_g,
            camera: CameraErrors {
                points_per_sample: surface.len(),
                ..CameraErrors::default()
            },
            px_sq_sum: 0.0,
            invariance: InvarianceAcc::default(),
        }
    }

    /// Every surface point at leg sample `s` of `leg`, in the mission geometry (the leg in
    /// {S}) and in the room (FK, `rec`).
    fn add(&mut self, s: &LegSample, leg: &Leg, rec: &Reconstructed) {
        let (cam, camera) = (self.cam, &mut self.camera);
        let r_s_t = s.r_s_t.matrix();
        let r_s_c = s.r_s_c.matrix();
        let r_g_t = rot(&rec.t_g_t);
        let r_g_c = rot(&rec.t_g_c);
        let p_t = rec.t_g_t.translation.vector;
        let p_c = rec.t_g_c.translation.vector;
        let r_t_c_leg = r_s_t.transpose() * s.r_s; // ᵀr_C from the leg
        for p in self.surface {
            // Mission geometry (in {S}, target centre at the origin).
            let p_s = r_s_t * p.coords;
            let c_leg = r_s_c.transpose() * (p_s - s.r_s);
            // Room geometry from FK.
            let p_g_rel = r_g_t * p.coords;
            let p_g = p_t + p_g_rel;
            let c_room = r_g_c.transpose() * (p_g - p_c);
            camera.max_camera_frame_m = camera.max_camera_frame_m.max((c_leg - c_room).norm());
            if let (Some(a), Some(b)) = (cam.project(&c_leg), cam.project(&c_room)) {
                if cam.in_image(&a) {
                    camera.in_image += 1;
                    let n = ellipsoid_normal(&self.semi, p);
                    if n.dot(&(r_t_c_leg - p.coords)) > 0.0 {
                        camera.visible += 1;
                    }
                    let d2 = (a.u - b.u).powi(2) + (a.v - b.v).powi(2);
                    self.px_sq_sum += d2;
                    camera.max_px = camera.max_px.max(d2.sqrt());
                }
            }
            self.invariance.add(
                (&p_s, &leg.sun_s),
                (&p_g_rel, &self.sun_g),
                (s.r_s - p_s).norm(),
                (p_c - p_g).norm(),
            );
        }
    }

    fn finish(mut self) -> (CameraErrors, InvarianceErrors) {
        if self.camera.in_image > 0 {
            self.camera.rms_px = (self.px_sq_sum / self.camera.in_image as f64).sqrt();
        }
        (self.camera, self.invariance.finish())
    }
}

/// Running maxima of the invariance measures (sec. 2.3.1) over surface points.
#[derive(Default)]
struct InvarianceAcc {
    phase: f64,
    d_ref: f64,
    d_err: f64,
}

impl InvarianceAcc {
    /// One surface point: its position from the target centre and the Sun direction in the
    /// leg (`leg`) and in the room (`room`), and the camera–point distance in both.
    fn add(
        &mut self,
        leg: (&Vector3<f64>, &Vector3<f64>),
        room: (&Vector3<f64>, &Vector3<f64>),
        d_leg: f64,
        d_room: f64,
    ) {
        let phase_leg = angle_between(leg.0, leg.1);
        let phase_room = angle_between(room.0, room.1);
        self.phase = self.phase.max((phase_leg - phase_room).abs());
        self.d_ref = self.d_ref.max(d_leg);
        self.d_err = self.d_err.max((d_leg - d_room).abs());
    }

    fn finish(&self) -> InvarianceErrors {
        InvarianceErrors {
            surface_phase_rad: self.phase,
            distance_rel: if self.d_ref > 0.0 {
                self.d_err / self.d_ref
            } else {
                self.d_err
            },
        }
    }
}

/// The references of one sample in one frame, facility units: r_C, v_C, camera attitude, ŝ.
struct FrameRef {
    r: Vector3<f64>,
    v: Vector3<f64>,
    c: Matrix3<f64>,
    sun: Vector3<f64>,
}

/// The references of one sample: {T}, {N} and `R_N/T`.
struct References {
    t: FrameRef,
    n: FrameRef,
    r_n_t: Matrix3<f64>,
}

impl References {
    /// From the leg: ᵀr = R_S/Tᵀ ˢr, ᵀv = R_S/Tᵀ (ˢv − ˢω_T/S × ˢr), ᴺr = R_N/S ˢr,
    /// ᴺv = R_N/S (ˢv + ω_S/N × ˢr).
    fn from_leg(s: &LegSample, leg: &Leg) -> References {
        let r_s_t = s.r_s_t.matrix();
        let r_n_s = s.r_s_n.matrix().transpose();
        let w_sn = s.w_s_n / leg.scaling.delta_t;
        References {
            t: FrameRef {
                r: r_s_t.transpose() * s.r_s,
                v: r_s_t.transpose() * (s.v_s - s.w_s_t.cross(&s.r_s)),
                c: r_s_t.transpose() * s.r_s_c.matrix(),
                sun: r_s_t.transpose() * leg.sun_s.into_inner(),
            },
            n: FrameRef {
                r: r_n_s * s.r_s,
                v: r_n_s * (s.v_s + w_sn.cross(&s.r_s)),
                c: r_n_s * s.r_s_c.matrix(),
                sun: r_n_s * leg.sun_s.into_inner(),
            },
            r_n_t: r_n_s * s.r_s_t.matrix(),
        }
    }

    /// From the mission sample of `s`, scaled (module docs); `None` if it is not in `m`.
    fn from_mission(
        s: &LegSample,
        leg: &Leg,
        m: &Mission,
        rates: &[Vector3<f64>],
    ) -> Option<References> {
        let ms = m.samples.get(s.mission_index)?;
        let w = rates.get(s.mission_index)?;
        let Scaling { delta_l, delta_t } = leg.scaling;
        let r_n_t = ms.q_n_t.to_rotation_matrix().into_inner();
        let r_t_n = r_n_t.transpose();
        let r_n_c = match ms.q_n_c {
            Some(q) => q.to_rotation_matrix().into_inner(),
            None => s.r_s_n.matrix().transpose() * s.r_s_c.matrix(),
        };
        let (r, v) = (ms.r_n * delta_l, ms.v_n * (delta_l / delta_t));
        let sun = ms.sun_n.into_inner();
        Some(References {
            t: FrameRef {
                r: r_t_n * r,
                v: r_t_n * (v - (w / delta_t).cross(&r)),
                c: r_t_n * r_n_c,
                sun: r_t_n * sun,
            },
            n: FrameRef {
                r,
                v,
                c: r_n_c,
                sun,
            },
            r_n_t,
        })
    }
}

fn validate_sample(
    s: &LegSample,
    refs: &References,
    rec: &Reconstructed,
    chain: &Chain,
    acc_t: &mut FrameAcc,
    acc_n: &mut FrameAcc,
) {
    let r_g_c = rot(&rec.t_g_c);
    let r_g_t = rot(&rec.t_g_t);
    let dp = rec.t_g_c.translation.vector - rec.t_g_t.translation.vector;
    let dv = lin(&rec.twist_c) - lin(&rec.twist_t);
    let w_t = ang(&rec.twist_t);
    let sun = chain.sun_g.into_inner();

    // {T}: from FK only.
    let r_t_g = r_g_t.transpose();
    let t_r = r_t_g * dp;
    let t_v = r_t_g * dv - (r_t_g * w_t).cross(&t_r);
    let t_r_t_c = r_t_g * r_g_c;
    let t_sun = r_t_g * sun;
    let rt = &refs.t;
    acc_t.add(
        (&t_r, &rt.r),
        (&t_v, &rt.v),
        (&t_r_t_c, &rt.c),
        None,
        (&t_sun, &rt.sun),
    );

    // {N}: R_N/G = R_N/S R_S/G(t), R_S/G = (R_O/R R_R/F R_F/S)ᵀ.
    let n = reconstruct_n(s, rec, chain);
    let (n_r, n_v, n_r_n_c, n_r_n_t, n_sun) = (n.r, n.v, n.r_n_c, n.r_n_t, n.sun);
    let rn = &refs.n;
    acc_n.add(
        (&n_r, &rn.r),
        (&n_v, &rn.v),
        (&n_r_n_c, &rn.c),
        Some((&n_r_n_t, &refs.r_n_t)),
        (&n_sun, &rn.sun),
    );
}

/// The mission state in {N} (facility units) reconstructed from FK.
struct NState {
    r: Vector3<f64>,
    v: Vector3<f64>,
    r_n_c: Matrix3<f64>,
    r_n_t: Matrix3<f64>,
    sun: Vector3<f64>,
}

/// ᴺr_C = R_N/G Δp, ᴺv_C = R_N/S (ω_S/N × ˢΔp + R_S/G (Δv − Ω × Δp)), R_N/C, R_N/T, ᴺŝ,
/// with Δp = p_C − p_T, Δv = v_C − v_T from FK, Ω = x₂ ᴳŝ and ω_S/N = `w_s_n`/δ_T.
fn reconstruct_n(s: &LegSample, rec: &Reconstructed, chain: &Chain) -> NState {
    let dp = rec.t_g_c.translation.vector - rec.t_g_t.translation.vector;
    let dv = lin(&rec.twist_c) - lin(&rec.twist_t);
    let r_s_g = chain.r_g_s(s.t).transpose();
    let r_n_s = s.r_s_n.matrix().transpose();
    let r_n_g = r_n_s * r_s_g;
    let w_sn = s.w_s_n / chain.delta_t; // ω_S/N in {S}, per facility second
    let s_dp = r_s_g * dp;
    NState {
        r: r_n_s * s_dp,
        v: r_n_s * (w_sn.cross(&s_dp) + r_s_g * (dv - chain.omega.cross(&dp))),
        r_n_c: r_n_g * rot(&rec.t_g_c),
        r_n_t: r_n_g * rot(&rec.t_g_t),
        sun: r_n_g * chain.sun_g.into_inner(),
    }
}

/// Compares the plan with the original mission in {N}, in real units (sec. 2.3.4:
/// ᴺr = ᴺr′/δ_L, ᴺv = ᴺv′ δ_T/δ_L): every evaluated sample's reconstruction (FK of the joint
/// plan, the leg's `R_S/N`, `ω_S/N` and x) against `mission.samples[mission_index]`.
///
/// Unlike [`validate_leg`], this also measures the pre-processing (the thesis' Fig. 3.22);
/// the finite-difference `ω_S/N` of eq. 2.19–2.21 enters both ˢv and the reconstruction and
/// cancels from ᴺv. The camera attitude is compared only when the mission gives `R_N/C`
/// (`camera_attitude_rad` is 0 otherwise).
///
/// # Errors
///
/// As [`MapperCore::new`]; [`MapError::BadIndices`] when a sample's mission index is not in
/// `mission`.
pub fn validate_against_mission(
    facility: &Facility,
    leg: &Leg,
    eval: &LegEval,
    mission: &Mission,
) -> Result<FrameErrors, MapError> {
    let core = MapperCore::new(facility, leg)?;
    let robots = core.robots();
    let chain = Chain::new(facility, leg, eval.x);
    let Scaling { delta_l, delta_t } = leg.scaling;
    let mut acc = FrameAcc::default();
    for (pos, se) in eval.samples.iter().enumerate() {
        let s = leg
            .samples
            .get(se.index)
            .ok_or(MapError::BadIndices { position: pos })?;
        let m = mission
            .samples
            .get(s.mission_index)
            .ok_or(MapError::BadIndices { position: pos })?;
        let rec = reconstruct(robots, se).map_err(|(robot, error)| MapError::Kinematics {
            sample: se.index,
            robot,
            error,
        })?;
        let n = reconstruct_n(s, &rec, &chain);
        let r = n.r / delta_l;
        let v = n.v * (delta_t / delta_l);
        let r_n_t_ref = m.q_n_t.to_rotation_matrix().into_inner();
        let (c_a, c_b) = match m.q_n_c {
            Some(q) => (n.r_n_c, q.to_rotation_matrix().into_inner()),
            None => (n.r_n_c, n.r_n_c),
        };
        acc.add(
            (&r, &m.r_n),
            (&v, &m.v_n),
            (&c_a, &c_b),
            Some((&n.r_n_t, &r_n_t_ref)),
            (&n.sun, &m.sun_n.into_inner()),
        );
    }
    Ok(acc.finish())
}

type Series = [(f64, [gp12_kin::Joints; 2], [gp12_kin::Joints; 2])];

/// The robotics validation of `robot` (IVK rates against differences of the IK joints, and
/// their trapezoid integral against the joints) over the validated samples.
fn robotics_series(series: &Series, robot: Robot, e: &mut RoboticsErrors) {
    let n = series.len();
    if n < 2 {
        return;
    }
    let r = robot.index();
    let q = |k: usize| series[k].1[r];
    let qd = |k: usize| series[k].2[r];
    let t = |k: usize| series[k].0;
    // Central differences (second order on a non-uniform grid) at interior samples.
    for k in 1..n - 1 {
        let h1 = t(k) - t(k - 1);
        let h2 = t(k + 1) - t(k);
        if !(h1 > 0.0 && h2 > 0.0) {
            continue;
        }
        for j in 0..6 {
            let d = (h1 * h1 * q(k + 1)[j] - h2 * h2 * q(k - 1)[j] - (h1 * h1 - h2 * h2) * q(k)[j])
                / (h1 * h2 * (h1 + h2));
            e.qdot_vs_central_rad_s[j] = e.qdot_vs_central_rad_s[j].max((qd(k)[j] - d).abs());
        }
    }
    // One-sided at the ends.
    for (k, a, b) in [(0, 0, 1), (n - 1, n - 2, n - 1)] {
        let h = t(b) - t(a);
        if h > 0.0 {
            for j in 0..6 {
                let d = (q(b)[j] - q(a)[j]) / h;
                e.qdot_vs_one_sided_rad_s[j] =
                    e.qdot_vs_one_sided_rad_s[j].max((qd(k)[j] - d).abs());
            }
        }
    }
    // Trapezoid integration of the IVK rates.
    let mut qi = q(0);
    for k in 1..n {
        let h = t(k) - t(k - 1);
        let (qa, qb, qk) = (qd(k - 1), qd(k), q(k));
        for (j, (acc, err)) in qi
            .iter_mut()
            .zip(e.integrated_vs_ik_rad.iter_mut())
            .enumerate()
        {
            *acc += 0.5 * h * (qa[j] + qb[j]);
            *err = err.max((*acc - qk[j]).abs());
        }
    }
}

/// Task-space invariance for several x (sec. 2.3.1): for every leg sample and every surface
/// point of the mock-up, the Sun phase angle at the point and the camera–point distance from
/// the commanded poses ([`MapperCore::commanded`]) equal those of the leg in {S}.
///
/// # Errors
///
/// As [`MapperCore::new`] and [`MapperCore::commanded`].
pub fn invariance(
    facility: &Facility,
    leg: &Leg,
    xs: &[X],
    points: usize,
) -> Result<InvarianceErrors, MapError> {
    let core = MapperCore::new(facility, leg)?;
    let semi = facility.mockup.semi_axes();
    let surface: Vec<Point3<f64>> = ellipsoid_points(&semi, points);
    let sun_g = facility.lamp.sun_g();
    let mut acc = InvarianceAcc::default();
    for x in xs {
        for (i, s) in leg.samples.iter().enumerate() {
            let c = core.commanded(x, i)?;
            let r_g_t = rot(&c.t_g_t);
            for p in &surface {
                let p_s = s.r_s_t * p.coords;
                let p_g_rel = r_g_t * p.coords;
                let p_g = c.t_g_t.translation.vector + p_g_rel;
                acc.add(
                    (&p_s, &leg.sun_s),
                    (&p_g_rel, &sun_g),
                    (s.r_s - p_s).norm(),
                    (c.t_g_c.translation.vector - p_g).norm(),
                );
            }
        }
    }
    Ok(acc.finish())
}

/// `R_T/C` of a commanded or reconstructed pair of poses (convenience for plots).
pub fn r_t_c(t_g_c: &Isometry3<f64>, t_g_t: &Isometry3<f64>) -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(rot(t_g_t).transpose() * rot(t_g_c))
}
