//! The Sun-fixed frame, angular velocities, transport theorem, spacecraft pointing and scaling
//! of the pre-processing, each against an independent truth (analytic rotations, finite
//! differences, constructed geometry).

use std::f64::consts::PI;

use nalgebra::{Rotation3, Unit, UnitQuaternion, Vector3};
use raffaello_mapper::mission::{Mission, MissionSample};
use raffaello_mapper::preprocess::{self, AttitudeMode, PreprocessSettings, TimeScale};

/// Deterministic unit vectors.
fn dirs(n: usize) -> Vec<Unit<Vector3<f64>>> {
    (0..n)
        .map(|i| {
            let a = i as f64 * 2.399_963; // golden angle
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            Unit::new_normalize(Vector3::new(r * a.cos(), r * a.sin(), z))
        })
        .collect()
}

fn rot_err(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
    // DESIGN.md: 2·asin(‖Ra − Rb‖_F / (2√2)).
    2.0 * ((a.matrix() - b.matrix()).norm() / (2.0 * 2f64.sqrt()))
        .min(1.0)
        .asin()
}

#[test]
fn rodrigues_maps_the_sun_onto_the_reference() {
    let ds = dirs(64);
    let reference = ds[7];
    for d in &ds {
        if d.dot(&reference) < -0.999_999 {
            continue;
        }
        let r = preprocess::r_s_n(d, &reference).unwrap();
        assert!((r * d.into_inner() - reference.into_inner()).norm() < 1e-14);
        assert!(
            (r.matrix() * r.matrix().transpose() - nalgebra::Matrix3::identity()).norm() < 1e-14
        );
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-14);
        // Minimal rotation: the axis is perpendicular to both.
        let phi = preprocess::log_so3(&r);
        assert!(
            phi.dot(&d.into_inner()).abs() < 1e-12
                && phi.dot(&reference.into_inner()).abs() < 1e-12
        );
    }
    // Tiny angles (small-angle branch, eq. 2.17) and the branch boundary.
    for psi in [1e-12, 1e-9, 1e-6, 0.99e-4, 1.01e-4, 1e-3] {
        let s =
            Unit::new_normalize(Rotation3::from_axis_angle(&Vector3::z_axis(), psi) * Vector3::x());
        let r = preprocess::r_s_n(&s, &Vector3::x_axis()).unwrap();
        let truth = Rotation3::from_axis_angle(&Vector3::z_axis(), -psi);
        assert!(
            rot_err(&r, &truth) < 1e-15,
            "psi {psi}: {}",
            rot_err(&r, &truth)
        );
    }
    assert!(preprocess::r_s_n(&-Vector3::x_axis(), &Vector3::x_axis()).is_none());
}

#[test]
fn log_map_is_accurate_at_all_angles() {
    let axis = Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
    for angle in [0.0, 1e-14, 1e-10, 1e-7, 1e-3, 0.5, 2.0, 3.1, PI - 1e-9] {
        let r = Rotation3::from_axis_angle(&axis, angle);
        let phi = preprocess::log_so3(&r);
        assert!(
            (phi - axis.into_inner() * angle).norm() <= 1e-15 + 1e-12 * angle,
            "{angle}: {phi}"
        );
    }
}

#[test]
fn constant_rate_rotation_is_recovered() {
    let r0 = Rotation3::from_euler_angles(0.4, -0.2, 1.3);
    for w in [
        Vector3::new(1e-3, -2e-3, 5e-4),
        Vector3::new(0.0, 0.0, 1e-9),
        Vector3::new(0.02, 0.01, -0.03),
    ] {
        // Non-uniform steps too.
        let t: Vec<f64> = (0..30)
            .map(|k| 10.0 * k as f64 + 0.3 * (k * k) as f64)
            .collect();
        let rots: Vec<Rotation3<f64>> = t.iter().map(|&ti| Rotation3::new(w * ti) * r0).collect();
        let om = preprocess::angular_velocity(&rots, &t);
        for o in &om {
            assert!((o - w).norm() < 1e-12 * w.norm().max(1.0), "{o} vs {w}");
        }
    }
}

#[test]
fn central_differences_are_second_order() {
    // θ(t) = a t + b t²/2 about a fixed axis: central differences give ω(t) exactly on a uniform
    // grid, one-sided ones are off by b·Δt/2.
    let axis = Vector3::new(1.0, 2.0, -2.0).normalize();
    let (a, b, dt) = (1e-3, 2e-6, 5.0);
    let t: Vec<f64> = (0..40).map(|k| k as f64 * dt).collect();
    let rots: Vec<Rotation3<f64>> = t
        .iter()
        .map(|&ti| Rotation3::new(axis * (a * ti + 0.5 * b * ti * ti)))
        .collect();
    let om = preprocess::angular_velocity(&rots, &t);
    for k in 1..t.len() - 1 {
        assert!((om[k] - axis * (a + b * t[k])).norm() < 1e-13);
    }
    assert!(((om[0] - axis * (a + b * 0.5 * dt)).norm()) < 1e-13);
    let n = t.len() - 1;
    assert!(((om[n] - axis * (a + b * (t[n] - 0.5 * dt))).norm()) < 1e-13);
}

#[test]
fn transport_theorem_on_an_analytic_rotation() {
    // {S} turns at Ω about z relative to {N}: R_N/S = Rz(Ω t), R_S/N = Rz(−Ω t).
    let omega = 2e-3;
    let (r0, v0) = (
        Vector3::new(1000.0, -300.0, 250.0),
        Vector3::new(0.5, 0.2, -0.1),
    );
    let r_s = |t: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), -omega * t) * (r0 + v0 * t);
    // Angular velocity from the sequence: ω_{N/S} in {S} = −Ω ẑ, so ω_{S/N} = +Ω ẑ.
    let t: Vec<f64> = (0..5).map(|k| 60.0 * k as f64).collect();
    let seq: Vec<Rotation3<f64>> = t
        .iter()
        .map(|&ti| Rotation3::from_axis_angle(&Vector3::z_axis(), -omega * ti))
        .collect();
    let w_n_s = preprocess::angular_velocity(&seq, &t);
    let w_s_n = -w_n_s[2];
    assert!((w_s_n - Vector3::z() * omega).norm() < 1e-15);
    let tt = t[2];
    let v = preprocess::transport(&seq[2], &w_s_n, &(r0 + v0 * tt), &v0);
    // Analytic derivative d/dt[Rz(−Ωt)(r0 + v0 t)] = Rz(−Ωt)(v0 − Ω ẑ × r_n).
    let analytic = seq[2] * (v0 - (Vector3::z() * omega).cross(&(r0 + v0 * tt)));
    assert!((v - analytic).norm() < 1e-12);
    // And a fine central difference of ˢr.
    let h = 1e-3;
    let fd = (r_s(tt + h) - r_s(tt - h)) / (2.0 * h);
    assert!((v - fd).norm() < 1e-7, "{v} vs {fd}");
    // The thesis' literal eq. 2.22 (R ᴺv + ω × ᴺr with the eq. 2.21 ω) is not this.
    let literal = seq[2] * v0 + w_n_s[2].cross(&(r0 + v0 * tt));
    assert!((literal - fd).norm() > 1e-4);
}

/// A mission with the Sun turning about N z at `omega_sun`, the target spinning about body z,
/// the spacecraft on a straight line.
fn turning_sun_mission(omega_sun: f64, with_c: bool) -> Mission {
    let w_t = 1.4e-4;
    let samples = (0..200)
        .map(|k| {
            let t = 90.0 * k as f64;
            let r = Vector3::new(3000.0, -1500.0 + 0.15 * t, 400.0 - 0.01 * t);
            MissionSample {
                t,
                r_n: r,
                v_n: Vector3::new(0.0, 0.15, -0.01),
                q_n_t: UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3)
                    * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), w_t * t),
                sun_n: Unit::new_normalize(Vector3::new(
                    (omega_sun * t).cos(),
                    (omega_sun * t).sin(),
                    0.0,
                )),
                q_n_c: with_c
                    .then(|| UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 1e-4 * t)),
                w_n_t: None,
            }
        })
        .collect();
    Mission {
        name: "turning sun".into(),
        epoch0: "2026-01-01T00:00:00 TDB".into(),
        spin_axis_t: Vector3::z_axis(),
        samples,
    }
}

#[test]
fn legs_in_the_sun_fixed_frame() {
    let omega_sun = 2e-7 * 50.0; // exaggerated so {S} really turns
    let m = turning_sun_mission(omega_sun, false);
    let settings = PreprocessSettings {
        time_scale: TimeScale::Factor(0.1),
        length_scale: 1e-3,
        ..PreprocessSettings::default()
    };
    let legs = preprocess::legs(&m, &settings).unwrap();
    assert_eq!(legs.len(), 1);
    let leg = &legs[0];
    assert_eq!(leg.sun_s, m.samples[0].sun_n);
    let (dl, dt) = (1e-3, 0.1);
    for (i, s) in leg.samples.iter().enumerate() {
        let ms = &m.samples[s.mission_index];
        // The Sun is fixed in {S}.
        assert!((s.r_s_n * ms.sun_n.into_inner() - leg.sun_s.into_inner()).norm() < 1e-14);
        // Rotations compose.
        assert!(rot_err(&s.r_s_t, &(s.r_s_n * ms.q_n_t.to_rotation_matrix())) < 1e-14);
        assert!((s.r_s - dl * (s.r_s_n * ms.r_n)).norm() < 1e-12);
        // {S} co-rotates with the Sun: +omega_sun about z relative to {N}.
        assert!(
            (s.w_s_n - Vector3::z() * omega_sun).norm() < 1e-12 * omega_sun.max(1.0) + 1e-15,
            "{}",
            s.w_s_n
        );
        assert!((s.t - dt * (ms.t - m.samples[0].t)).abs() < 1e-9);
        // Camera boresight (C x axis) points at the target.
        let e1 = s.r_s_c * Vector3::x();
        assert!((e1 + s.r_s.normalize()).norm() < 1e-12);
        if i > 0 && i + 1 < leg.samples.len() {
            let (a, b) = (&leg.samples[i - 1], &leg.samples[i + 1]);
            // Velocity (transport theorem + scaling) vs a central difference of the scaled positions.
            let fd = (b.r_s - a.r_s) / (b.t - a.t);
            // (central-difference truncation ≈ (3Ω²v + Ω³r)Δt²/6 ≈ 4e-7 relative here; a wrong sign
            // of the transport term would be off by 2Ωr ≈ 40 %.)
            assert!(
                (s.v_s - fd).norm() < 2e-6 * s.v_s.norm(),
                "{} vs {fd}",
                s.v_s
            );
            // Target angular velocity in {S}, scaled: ω_{T/S} = R_S/N(ω_{T/N} − ω_{S/N}).
            let w_t_n = ms.q_n_t * Vector3::z() * 1.4e-4;
            let truth = (s.r_s_n * w_t_n - s.w_s_n) / dt;
            // Composed from the exact derivatives of both uniform rotations (differencing the
            // product R_S/T itself was second order: 4e-6 relative with this Sun rate).
            assert!(
                (s.w_s_t - truth).norm() < 1e-12 * truth.norm(),
                "{} vs {truth}",
                s.w_s_t
            );
        }
    }
}

#[test]
fn spacecraft_attitude_modes() {
    let m = turning_sun_mission(0.0, false);
    let pos: Vec<Vector3<f64>> = m.samples.iter().map(|s| s.r_n).collect();
    for mode in [AttitudeMode::OrbitDirection, AttitudeMode::NPlane] {
        let rs = preprocess::camera_attitude(&pos, mode).unwrap();
        for (k, r) in rs.iter().enumerate() {
            assert!(
                (r.matrix() * r.matrix().transpose() - nalgebra::Matrix3::identity()).norm()
                    < 1e-14
            );
            assert!((r.matrix().determinant() - 1.0).abs() < 1e-14);
            let (e1, e2) = (r * Vector3::x(), r * Vector3::y());
            assert!((e1 + pos[k].normalize()).norm() < 1e-14);
            match mode {
                AttitudeMode::OrbitDirection => assert!(e2.dot(&m.samples[k].v_n) > 0.0),
                _ => assert!(e2.z.abs() < 1e-15),
            }
        }
    }
    // Radial motion: OrbitDirection falls back to the N-plane rule; a zero position is an error.
    let radial: Vec<Vector3<f64>> = (1..5)
        .map(|k| Vector3::new(1.0, 2.0, 0.5) * (1000.0 * k as f64))
        .collect();
    let rs = preprocess::camera_attitude(&radial, AttitudeMode::OrbitDirection).unwrap();
    assert!((rs[1] * Vector3::y()).z.abs() < 1e-15);
    // Out and back along a radius: at the apex the neighbours coincide up to round-off, and
    // what is left of their difference must not steer ê₂ (the N-plane rule again).
    let u = Vector3::new(1.0, 2.0, 0.5).normalize();
    let hop = [
        u * 3000.0,
        u * 3000.5,
        u * 3000.0 + Vector3::new(3e-13, 0.0, 1e-13),
    ];
    let rs = preprocess::camera_attitude(&hop, AttitudeMode::OrbitDirection).unwrap();
    assert!((rs[1] * Vector3::y()).z.abs() < 1e-15);
    // On the N z axis the N-plane rule uses x̂_N.
    let polar = [
        Vector3::new(0.0, 0.0, 2000.0),
        Vector3::new(0.0, 0.0, 2100.0),
    ];
    let rs = preprocess::camera_attitude(&polar, AttitudeMode::NPlane).unwrap();
    assert!((rs[0] * Vector3::y() - Vector3::x()).norm() < 1e-15);
    assert_eq!(
        preprocess::camera_attitude(&[Vector3::zeros()], AttitudeMode::NPlane),
        Err(0)
    );
    // Auto uses the mission's attitude when present.
    let mc = turning_sun_mission(0.0, true);
    let leg = &preprocess::legs(&mc, &PreprocessSettings::default()).unwrap()[0];
    for s in &leg.samples {
        let truth = s.r_s_n
            * mc.samples[s.mission_index]
                .q_n_c
                .unwrap()
                .to_rotation_matrix();
        assert!(rot_err(&s.r_s_c, &truth) < 1e-14);
    }
}

#[test]
fn leg_duration_time_scale() {
    let m = turning_sun_mission(1e-7, false);
    let settings = PreprocessSettings {
        time_scale: TimeScale::LegDuration(300.0),
        ..PreprocessSettings::default()
    };
    let leg = &preprocess::legs(&m, &settings).unwrap()[0];
    assert!((leg.samples.last().unwrap().t - 300.0).abs() < 1e-9);
    let dt = leg.scaling.delta_t;
    assert!((dt - 300.0 / (199.0 * 90.0)).abs() < 1e-15);
    assert_eq!(leg.scaling.delta_l, 1.0 / 2000.0);
    let v = leg.samples[10].v_s;
    let raw = leg.samples[10].r_s_n * m.samples[10].v_n
        - leg.samples[10]
            .w_s_n
            .cross(&(leg.samples[10].r_s_n * m.samples[10].r_n));
    assert!((v - raw * (1.0 / 2000.0) / dt).norm() < 1e-15);
}
