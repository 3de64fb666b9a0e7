//! Missions generated in closed form around the embedded Itokawa model, for testing a facility
//! and a scale on kinds of motion the embedded mission does not have: circular orbits at any
//! inclination, hovers, straight flybys, and an orbit with an impulsive manoeuvre, each at a
//! chosen phase angle and sampling step.
//!
//! Every state is exact (no propagation error): circular orbits are Kepler's solution for
//! Itokawa's GM, a hover is a fixed point in {N} with zero velocity (the thrust that holds it is
//! not part of the mission), a flyby moves at constant velocity. The target spins as the
//! embedded model does ([`super::itokawa::r_n_t`], its rate given exactly), and the Sun is fixed
//! in {N} so that the phase angle at the first sample is the one asked for.

use nalgebra::{Rotation3, Unit, Vector3};

use super::itokawa;
use super::{Mission, MissionSample};

/// How the spacecraft moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// A circular orbit of `radius_m`, inclined by `inclination_deg` to the target's equator.
    Orbit {
        /// Orbit radius, m.
        radius_m: f64,
        /// Inclination to the equator, degrees.
        inclination_deg: f64,
    },
    /// A fixed point at `range_m` and `latitude_deg` above the equator.
    Hover {
        /// Distance from the target centre, m.
        range_m: f64,
        /// Latitude, degrees.
        latitude_deg: f64,
    },
    /// A straight pass at constant velocity: closest approach `closest_m` at mid-mission,
    /// `speed_m_s` along the equatorial plane tilted by `latitude_deg`.
    Flyby {
        /// Distance at closest approach, m.
        closest_m: f64,
        /// Speed, m/s.
        speed_m_s: f64,
        /// Tilt of the pass to the equator, degrees.
        latitude_deg: f64,
    },
    /// A circular orbit of `radius_m` (inclination `inclination_deg`) whose plane is turned by
    /// `plane_change_deg` about the radius at mid-mission (one impulsive manoeuvre).
    Manoeuvre {
        /// Orbit radius, m.
        radius_m: f64,
        /// Inclination of the first orbit, degrees.
        inclination_deg: f64,
        /// Plane change at mid-mission, degrees.
        plane_change_deg: f64,
    },
}

/// One generated mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spec {
    /// The spacecraft's motion.
    pub motion: Motion,
    /// Sun–target–spacecraft angle at the first sample, degrees (0: the Sun behind the
    /// spacecraft).
    pub phase_deg: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Sampling step, s.
    pub step_s: f64,
}

impl Spec {
    /// A short name, e.g. `orbit r=1500 m i=60° phase 90° step 300 s`.
    pub fn name(&self) -> String {
        let what = match self.motion {
            Motion::Orbit {
                radius_m,
                inclination_deg,
            } => format!("orbit r={radius_m} m i={inclination_deg}°"),
            Motion::Hover {
                range_m,
                latitude_deg,
            } => format!("hover {range_m} m lat={latitude_deg}°"),
            Motion::Flyby {
                closest_m,
                speed_m_s,
                latitude_deg,
            } => format!("flyby {closest_m} m at {speed_m_s} m/s lat={latitude_deg}°"),
            Motion::Manoeuvre {
                radius_m,
                inclination_deg,
                plane_change_deg,
            } => format!("manoeuvre r={radius_m} m i={inclination_deg}° Δi={plane_change_deg}°"),
        };
        format!("{what} phase {}° step {} s", self.phase_deg, self.step_s)
    }

    /// The mission: samples every `step_s` from 0 to `duration_s` (both included when the
    /// step divides the duration).
    pub fn mission(&self) -> Mission {
        let n = (self.duration_s / self.step_s).floor() as usize + 1;
        let (r0, _) = self.state(0.0);
        let sun_n = sun_at_phase(&r0, self.phase_deg.to_radians());
        let w_n_t = itokawa::pole_n().into_inner() * itokawa::spin_rate();
        let samples = (0..n)
            .map(|k| {
                let t = k as f64 * self.step_s;
                let (r_n, v_n) = self.state(t);
                MissionSample {
                    t,
                    r_n,
                    v_n,
                    q_n_t: itokawa::r_n_t(t),
                    sun_n,
                    q_n_c: None,
                    w_n_t: Some(w_n_t),
                }
            })
            .collect();
        Mission {
            name: self.name(),
            epoch0: itokawa::EPOCH0.into(),
            spin_axis_t: Vector3::z_axis(),
            samples,
        }
    }

    /// Position and velocity in {N} at `t`.
    fn state(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let r_n_e = itokawa::r_n_e();
        let (r, v) = match self.motion {
            Motion::Orbit {
                radius_m,
                inclination_deg,
            } => circular(radius_m, inclination_deg, t),
            Motion::Hover {
                range_m,
                latitude_deg,
            } => {
                let lat = latitude_deg.to_radians();
                (
                    range_m * Vector3::new(lat.cos(), 0.0, lat.sin()),
                    Vector3::zeros(),
                )
            }
            Motion::Flyby {
                closest_m,
                speed_m_s,
                latitude_deg,
            } => {
                let tilt =
                    Rotation3::from_axis_angle(&Vector3::x_axis(), latitude_deg.to_radians());
                let closest = tilt * Vector3::new(closest_m, 0.0, 0.0);
                let v = tilt * Vector3::new(0.0, speed_m_s, 0.0);
                (closest + v * (t - 0.5 * self.duration_s), v)
            }
            Motion::Manoeuvre {
                radius_m,
                inclination_deg,
                plane_change_deg,
            } => {
                let tm = 0.5 * self.duration_s;
                if t < tm {
                    circular(radius_m, inclination_deg, t)
                } else {
                    // At tm the plane turns about the radius: position continuous, velocity
                    // rotated.
                    let (rm, _) = circular(radius_m, inclination_deg, tm);
                    let turn = Rotation3::from_axis_angle(
                        &Unit::new_normalize(rm),
                        plane_change_deg.to_radians(),
                    );
                    let (r, v) = circular(radius_m, inclination_deg, t);
                    // Rotating the whole orbit about the radius at tm keeps rm on it.
                    (turn * r, turn * v)
                }
            }
        };
        (r_n_e * r, r_n_e * v)
    }
}

/// A circular Kepler orbit about Itokawa in the equatorial frame, ascending node on +x.
fn circular(radius_m: f64, inclination_deg: f64, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let n = (itokawa::GM / radius_m.powi(3)).sqrt();
    let (s, c) = (n * t).sin_cos();
    let i = Rotation3::from_axis_angle(&Vector3::x_axis(), inclination_deg.to_radians());
    (
        i * Vector3::new(radius_m * c, radius_m * s, 0.0),
        i * Vector3::new(-radius_m * n * s, radius_m * n * c, 0.0),
    )
}

/// The unit vector to the Sun at `phase` (rad) from the spacecraft direction `r`, turned
/// towards the target's pole where it can be (so phase 0 and 180° are exact too).
fn sun_at_phase(r: &Vector3<f64>, phase: f64) -> Unit<Vector3<f64>> {
    let u = r.normalize();
    let pole = itokawa::pole_n().into_inner();
    let side = {
        let p = pole - u * u.dot(&pole);
        if p.norm() > 1e-6 {
            p.normalize()
        } else {
            u.cross(&Vector3::x()).normalize()
        }
    };
    Unit::new_normalize(u * phase.cos() + side * phase.sin())
}

/// The families: orbits, hovers, flybys and manoeuvres over ranges of 1–2.5 km, phase angles
/// 30–150°, latitudes on both sides of the equator, sampled every 60, 300 or 600 s — 24
/// missions of 6 to 12 hours.
pub fn families() -> Vec<Spec> {
    let h = 3600.0;
    let orbit = |r, i| Motion::Orbit {
        radius_m: r,
        inclination_deg: i,
    };
    let hover = |r, lat| Motion::Hover {
        range_m: r,
        latitude_deg: lat,
    };
    let flyby = |c, s, lat| Motion::Flyby {
        closest_m: c,
        speed_m_s: s,
        latitude_deg: lat,
    };
    let manoeuvre = |r, i, d| Motion::Manoeuvre {
        radius_m: r,
        inclination_deg: i,
        plane_change_deg: d,
    };
    let spec = |motion, phase_deg, hours: f64, step_s| Spec {
        motion,
        phase_deg,
        duration_s: hours * h,
        step_s,
    };
    vec![
        spec(orbit(1500.0, 60.0), 90.0, 12.0, 300.0),
        spec(orbit(1500.0, 60.0), 45.0, 12.0, 300.0),
        spec(orbit(1500.0, 60.0), 135.0, 12.0, 300.0),
        spec(orbit(2500.0, 20.0), 90.0, 12.0, 600.0),
        spec(orbit(1000.0, 80.0), 90.0, 8.0, 60.0),
        spec(orbit(2000.0, 100.0), 60.0, 12.0, 600.0),
        spec(orbit(2000.0, 0.0), 120.0, 12.0, 300.0),
        spec(hover(1500.0, 30.0), 90.0, 6.0, 300.0),
        spec(hover(1500.0, -30.0), 90.0, 6.0, 300.0),
        spec(hover(1000.0, 10.0), 60.0, 6.0, 60.0),
        spec(hover(2500.0, 45.0), 120.0, 6.0, 600.0),
        spec(hover(2000.0, -60.0), 30.0, 6.0, 300.0),
        spec(hover(1200.0, 5.0), 150.0, 6.0, 300.0),
        spec(flyby(1500.0, 0.1, 20.0), 90.0, 8.0, 300.0),
        spec(flyby(1000.0, 0.05, -20.0), 60.0, 8.0, 60.0),
        spec(flyby(2000.0, 0.1, 40.0), 120.0, 8.0, 600.0),
        spec(flyby(1200.0, 0.08, 0.0), 45.0, 8.0, 300.0),
        spec(flyby(2500.0, 0.12, -45.0), 135.0, 8.0, 300.0),
        spec(manoeuvre(1500.0, 60.0, 40.0), 90.0, 12.0, 300.0),
        spec(manoeuvre(2000.0, 30.0, -50.0), 60.0, 12.0, 600.0),
        spec(manoeuvre(1200.0, 80.0, 30.0), 120.0, 10.0, 60.0),
        spec(manoeuvre(2500.0, 45.0, 60.0), 45.0, 12.0, 300.0),
        spec(orbit(1800.0, 45.0), 150.0, 12.0, 300.0),
        spec(orbit(1800.0, 135.0), 30.0, 12.0, 300.0),
    ]
}

/// A long mission for run-time measurements: 70 days of a circular orbit of 1.75 km inclined
/// by 60°, phase 90° at the start, sampled every 300 s — 20,161 samples.
pub fn seventy_days() -> Spec {
    Spec {
        motion: Motion::Orbit {
            radius_m: 1750.0,
            inclination_deg: 60.0,
        },
        phase_deg: 90.0,
        duration_s: 70.0 * 86_400.0,
        step_s: 300.0,
    }
}
