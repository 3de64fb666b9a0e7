//! The embedded default mission: a physically propagated proximity scenario around
//! 25143 Itokawa, so `raffaello-map` runs with no input file.
//!
//! # Model
//! - **Frame {N}**: Itokawa-centred inertial frame with ecliptic-J2000 axes.
//! - **Target**: GM = 2.34 m³/s²; homogeneous triaxial ellipsoid 535 × 294 × 209 m, whose
//!   J2 = (a² + b² − 2c²)/(10 R²) enters the gravity (the rotating C22 term is neglected);
//!   spin period 12.132 h about body +z, pole at ecliptic longitude 128.5°, latitude −89.7°.
//!   Spinning positively about a pole pointing to the ecliptic south makes the rotation
//!   retrograde. `R_N/T(t) = R_N/E · R_z(ω t)`, where {E} is the (inertial) equatorial frame:
//!   z_E = pole, x_E = unit(z_ecliptic × pole) (ascending node of the equator), y_E = z_E × x_E.
//!   Every sample carries the exact rate ᴺω_T/N = ω · pole ([`MissionSample::w_n_t`]).
//! - **Sun**: the heliocentric Kepler orbit of Itokawa (a = 1.324 AU, e = 0.280, i = 1.62°,
//!   Ω = 69.08°, ω = 162.8°, mean anomaly 20° at `epoch0`, chosen to put Itokawa near 1 AU as
//!   at Hayabusa's arrival; this is a scenario, not an ephemeris) is propagated in closed form
//!   (Kepler's equation by Newton iteration) and the Sun direction is −r_helio/|r_helio|. It
//!   turns by about 3° over the mission.
//! - **Spacecraft**: point-mass + J2 gravity of Itokawa, fixed-step RK4 with a
//!   [`RK4_STEP`] = 30 s step (no solar radiation pressure, no solar tide), sampled every
//!   [`SAMPLE_STEP`] = 90 s over [`DURATION`] = 72 h: 2,881 samples. Attitude is not given
//!   (`q_n_c = None`; the pre-processing computes the pointing).
//! - **Scenario** (in {E}, latitude = angle from the equatorial plane): six arcs joined by five
//!   impulsive manoeuvres at [`MANOEUVRE_TIMES_H`] (14, 26, 38, 52, 62 h): a bound, 70°-inclined,
//!   near-circular arc at 2.4 km (0–14 h), a flyby at ≈ 0.1 m/s (14–26 h), another flyby
//!   (26–38 h), a second bound arc at ≈ 0.03 m/s (38–52 h, negative energy), and two faster flybys
//!   at ≈ 0.14 m/s (52–72 h). Arcs 2–6 are targeted (Newton shooting on the propagated arc) to
//!   waypoints on the other side of the equatorial plane, so every arc crosses it once, well inside
//!   the arc: 6 crossings (≈ 8.7, 19.7, 30.8, 46.6, 57.3, 66.4 h) and 12 legs of 178–348 samples
//!   after slicing with the default settings. The waypoints take the spacecraft once round the
//!   target, so the phase angle runs from about 10° to 178°, and it stays between 2.0 km and
//!   3.8 km from the centre (a test checks 1.5–6 km): 1.0–1.9 m at the default δ_L = 1/2000.
//!   Which of it a facility can host is for the hosting envelope to say
//!   ([`crate::envelope`]); the scenario is not shaped to any lamp pose.
//!
//! Deterministic (plain f64 arithmetic, no randomness); built on first use and cached.

use std::sync::OnceLock;

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};

use crate::mission::{Mission, MissionSample};

/// Gravitational parameter of Itokawa, m³/s².
pub const GM: f64 = 2.34;
/// Semi-axes of the ellipsoid, m (535 × 294 × 209 m overall).
pub const SEMI_AXES: [f64; 3] = [267.5, 147.0, 104.5];
/// Sidereal spin period, s (12.132 h).
pub const SPIN_PERIOD: f64 = 12.132 * 3600.0;
/// Pole (spin axis) ecliptic longitude, rad (128.5°).
pub const POLE_LONGITUDE: f64 = 128.5 * std::f64::consts::PI / 180.0;
/// Pole ecliptic latitude, rad (−89.7°).
pub const POLE_LATITUDE: f64 = -89.7 * std::f64::consts::PI / 180.0;
/// Epoch of t = 0.
pub const EPOCH0: &str = "2005-09-12T00:00:00.000000000 TDB";
/// Sampling interval of the mission, s.
pub const SAMPLE_STEP: f64 = 90.0;
/// RK4 integration step, s.
pub const RK4_STEP: f64 = 30.0;
/// Mission duration, s (72 h).
pub const DURATION: f64 = 72.0 * 3600.0;
/// Times of the impulsive manoeuvres, h (each is a sample time; the sample there carries the
/// post-manoeuvre velocity).
pub const MANOEUVRE_TIMES_H: [f64; 5] = [14.0, 26.0, 38.0, 52.0, 62.0];

const AU: f64 = 1.495_978_707e11;
const GM_SUN: f64 = 1.327_124_400_18e20;
const DEG: f64 = std::f64::consts::PI / 180.0;

/// Waypoints in {E} as (radius m, longitude deg, latitude deg), reached at the end of each
/// targeted arc (the next manoeuvre time, or the end of the mission).
///
/// The Sun lies near {E} longitude 127° over the mission; the waypoints walk the spacecraft
/// once round the target (longitudes 80°, 150°, 165°, 260°, 10°), so the phase angle runs over
/// the whole range its orbit gives, from about 10° (near the Sun line) to about 178° (behind the
/// target), whether or not a facility can host it.
const WAYPOINTS: [(f64, f64, f64); 5] = [
    (3600.0, 80.0, 10.0),
    (3000.0, 150.0, -18.0),
    (2800.0, 165.0, 12.0),
    (3800.0, 260.0, -8.0),
    (3200.0, 10.0, 12.0),
];

/// The embedded mission (built on first call, then cached).
pub fn mission() -> &'static Mission {
    static M: OnceLock<Mission> = OnceLock::new();
    M.get_or_init(build)
}

/// The pole (spin axis) in {N}.
pub fn pole_n() -> Unit<Vector3<f64>> {
    Unit::new_normalize(Vector3::new(
        POLE_LATITUDE.cos() * POLE_LONGITUDE.cos(),
        POLE_LATITUDE.cos() * POLE_LONGITUDE.sin(),
        POLE_LATITUDE.sin(),
    ))
}

/// `R_N/E`: the inertial equatorial frame {E} (z = pole) in {N}.
pub fn r_n_e() -> Rotation3<f64> {
    let z = pole_n().into_inner();
    let x = Vector3::z().cross(&z).normalize();
    let y = z.cross(&x);
    Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]))
}

/// Spin rate, rad/s (positive about body +z).
pub fn spin_rate() -> f64 {
    2.0 * std::f64::consts::PI / SPIN_PERIOD
}

/// `R_N/T` at mission time `t`.
pub fn r_n_t(t: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&r_n_e())
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spin_rate() * t)
}

/// Unit vector from Itokawa to the Sun in {N} at mission time `t`.
pub fn sun_n(t: f64) -> Unit<Vector3<f64>> {
    let (a, e, i, raan, argp, m0) = (
        1.324 * AU,
        0.280,
        1.62 * DEG,
        69.08 * DEG,
        162.8 * DEG,
        20.0 * DEG,
    );
    let n = (GM_SUN / (a * a * a)).sqrt();
    let m = m0 + n * t;
    let mut ea = m + e * m.sin();
    for _ in 0..30 {
        let d = (ea - e * ea.sin() - m) / (1.0 - e * ea.cos());
        ea -= d;
        if d.abs() < 1e-15 {
            break;
        }
    }
    // Perifocal position, then rotate by Ω, i, ω (3-1-3).
    let p = Vector3::new(a * (ea.cos() - e), a * (1.0 - e * e).sqrt() * ea.sin(), 0.0);
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), raan)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), i)
        * Rotation3::from_axis_angle(&Vector3::z_axis(), argp);
    Unit::new_normalize(-(rot * p))
}

/// Gravity acceleration in {E} (point mass + J2 about the E z axis), m/s².
fn accel(r: &Vector3<f64>) -> Vector3<f64> {
    let [a, b, c] = SEMI_AXES;
    let j2r2 = (a * a + b * b - 2.0 * c * c) / 10.0;
    let r2 = r.norm_squared();
    let rn = r2.sqrt();
    let r3 = r2 * rn;
    let z = r.z;
    let k = -1.5 * GM * j2r2 / (r2 * r3);
    let fz = 5.0 * z * z / r2;
    -GM / r3 * r + k * Vector3::new(r.x * (1.0 - fz), r.y * (1.0 - fz), z * (3.0 - fz))
}

fn rk4_step(r: &mut Vector3<f64>, v: &mut Vector3<f64>, h: f64) {
    let (r0, v0) = (*r, *v);
    let k1r = v0;
    let k1v = accel(&r0);
    let k2r = v0 + 0.5 * h * k1v;
    let k2v = accel(&(r0 + 0.5 * h * k1r));
    let k3r = v0 + 0.5 * h * k2v;
    let k3v = accel(&(r0 + 0.5 * h * k2r));
    let k4r = v0 + h * k3v;
    let k4v = accel(&(r0 + h * k3r));
    *r = r0 + h / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
    *v = v0 + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
}

/// Propagates (r, v) in {E} over `duration` (a multiple of [`SAMPLE_STEP`]), calling `out` at
/// every sample time after the start (offset from the start, state).
fn propagate(
    mut r: Vector3<f64>,
    mut v: Vector3<f64>,
    duration: f64,
    mut out: impl FnMut(f64, Vector3<f64>, Vector3<f64>),
) -> (Vector3<f64>, Vector3<f64>) {
    let per_sample = (SAMPLE_STEP / RK4_STEP).round() as usize;
    let samples = (duration / SAMPLE_STEP).round() as usize;
    for k in 1..=samples {
        for _ in 0..per_sample {
            rk4_step(&mut r, &mut v, RK4_STEP);
        }
        out(k as f64 * SAMPLE_STEP, r, v);
    }
    (r, v)
}

/// Velocity at `r0` that reaches `target` after `duration` (shooting from a straight-line
/// first guess, finite-difference Jacobian, to 1 µm).
fn shoot(r0: Vector3<f64>, target: Vector3<f64>, duration: f64) -> Vector3<f64> {
    let mut v = (target - r0) / duration;
    // Chord (simplified Newton) iteration: the finite-difference Jacobian of the first iterate is
    // reused, which converges fast in this weak field and halves the propagations.
    let mut inv: Option<Matrix3<f64>> = None;
    for _ in 0..12 {
        let (r, _) = propagate(r0, v, duration, |_, _, _| {});
        let res = r - target;
        if res.norm() < 1e-6 {
            break;
        }
        if inv.is_none() {
            let dv = 1e-6;
            let mut jac = Matrix3::zeros();
            for j in 0..3 {
                let mut vp = v;
                vp[j] += dv;
                let (rp, _) = propagate(r0, vp, duration, |_, _, _| {});
                jac.set_column(j, &((rp - r) / dv));
            }
            inv = jac.try_inverse();
        }
        match inv {
            Some(m) => v -= m * res,
            None => break,
        }
    }
    v
}

fn spherical(r: f64, lon_deg: f64, lat_deg: f64) -> Vector3<f64> {
    let (lo, la) = (lon_deg * DEG, lat_deg * DEG);
    r * Vector3::new(la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin())
}

/// Builds the mission from scratch (what [`mission`] caches).
pub fn build() -> Mission {
    with_waypoints(&WAYPOINTS)
}

/// The same scenario (start arc, manoeuvre times, dynamics, Sun) steered to other
/// `waypoints` (radius m, {E} longitude deg, {E} latitude deg; one per targeted arc, reached at
/// the next manoeuvre time or the end of the mission): [`build`] is this at the embedded
/// waypoints. Variants for tests and studies of the phase angle.
pub fn with_waypoints(waypoints: &[(f64, f64, f64); 5]) -> Mission {
    let r_n_e = r_n_e();
    // Arc 0: near-circular bound arc, 70° inclined, starting at latitude +22° heading south.
    let r0 = spherical(2400.0, 0.0, 22.0);
    let up = r0.normalize();
    let east = Vector3::z().cross(&up).normalize();
    let north = up.cross(&east);
    let vc = (GM / r0.norm()).sqrt();
    let v0 = vc * (70.0 * DEG).cos() * east - vc * (70.0 * DEG).sin() * north;

    let mut e_states: Vec<(f64, Vector3<f64>, Vector3<f64>)> = vec![(0.0, r0, v0)];
    let mut bounds = vec![0.0];
    bounds.extend(MANOEUVRE_TIMES_H.iter().map(|h| h * 3600.0));
    bounds.push(DURATION);
    let (mut r, mut v) = (r0, v0);
    for arc in 0..bounds.len() - 1 {
        let (ta, tb) = (bounds[arc], bounds[arc + 1]);
        if arc > 0 {
            let (rad, lon, lat) = waypoints[arc - 1];
            v = shoot(r, spherical(rad, lon, lat), tb - ta);
            // The sample at the manoeuvre carries the post-manoeuvre state.
            if let Some(last) = e_states.last_mut() {
                *last = (ta, r, v);
            }
        }
        let (rf, vf) = propagate(r, v, tb - ta, |dt, rr, vv| e_states.push((ta + dt, rr, vv)));
        r = rf;
        v = vf;
    }
    let w_n_t = pole_n().into_inner() * spin_rate();
    let samples = e_states
        .into_iter()
        .map(|(t, r, v)| MissionSample {
            t,
            r_n: r_n_e * r,
            v_n: r_n_e * v,
            q_n_t: r_n_t(t),
            sun_n: sun_n(t),
            q_n_c: None,
            w_n_t: Some(w_n_t),
        })
        .collect();
    Mission {
        name: "Itokawa proximity scenario (raffaello-map default)".into(),
        epoch0: EPOCH0.into(),
        spin_axis_t: Vector3::z_axis(),
        samples,
    }
}
