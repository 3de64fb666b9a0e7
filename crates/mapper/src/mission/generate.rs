//! Missions generated around the embedded Itokawa model, for testing a facility and a scale on
//! kinds of motion the embedded mission does not have: circular and eccentric orbits at any
//! inclination, hovers, hyperbolic flybys, an orbit with a plane change and hovers kept by
//! periodic impulses, each at a chosen phase angle and sampling step.
//!
//! # Dynamics
//!
//! The spacecraft moves under the point-mass gravity of Itokawa ([`itokawa::GM`]; the
//! embedded mission adds J2, left out here so that every state is exact): between impulses
//! every state is Kepler's solution, in closed form for circular orbits and by the universal
//! variable (elliptic, parabolic and hyperbolic alike, Stumpff functions, Newton iteration
//! safeguarded by bisection, to ~1e-13 relative) otherwise. A hover is a fixed point in {N}
//! with zero velocity (the thrust that holds it is not part of the mission);
//! [`Motion::StationKeeping`] is a hover held by impulses instead: the spacecraft coasts on a
//! radial Kepler arc that leaves the hover point outwards and falls back to it after one
//! period, where an impulse reverses its velocity. At an impulse time the sample carries the
//! post-impulse velocity (as the embedded mission does); [`Spec::impulse_times`] lists them.
//!
//! The target spins as the embedded model does ([`itokawa::r_n_t`], its rate given exactly),
//! and the Sun is fixed in {N} so that the phase angle at the first sample is the one asked
//! for (0° and 180° included).
//!
//! # Use
//!
//! [`families`] is the fixed set the tests and the coverage bench run on; [`seventy_days`] is
//! the long mission of the run-time measurements. A [`Spec::mission`] is a
//! [`Mission`] like any other: write it with [`super::export`] (CSV, OEM, AEM, Sun OEM) and
//! `raffaello-map` reads it back (`cargo run --example generate_mission`).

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
    /// A Kepler ellipse from `periapsis_m` to `apoapsis_m`, inclined by `inclination_deg`;
    /// the spacecraft is at periapsis at the first sample.
    Ellipse {
        /// Periapsis radius, m.
        periapsis_m: f64,
        /// Apoapsis radius, m (≥ the periapsis).
        apoapsis_m: f64,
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
    /// A hyperbolic pass: periapsis `closest_m` at mid-mission, hyperbolic excess speed
    /// `speed_m_s`, in the equatorial plane tilted by `latitude_deg` about the periapsis line.
    Flyby {
        /// Distance at closest approach, m.
        closest_m: f64,
        /// Speed far from the target (hyperbolic excess), m/s.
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
    /// A hover at `range_m` and `latitude_deg` kept by an impulse every `period_s`: between
    /// impulses the spacecraft rises radially and falls back to the hover point.
    StationKeeping {
        /// Distance of the hover point from the target centre, m.
        range_m: f64,
        /// Latitude of the hover point, degrees.
        latitude_deg: f64,
        /// Time between impulses, s.
        period_s: f64,
    },
}

/// One generated mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spec {
    /// The spacecraft's motion.
    pub motion: Motion,
    /// Sun–target–spacecraft angle at the first sample, degrees (0: the Sun behind the
    /// spacecraft), 0 to 180.
    pub phase_deg: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Sampling step, s.
    pub step_s: f64,
}

/// A [`Spec`] that gives no mission, with the value at fault.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("generated mission: {0}")]
pub struct SpecError(String);

/// Most samples a spec may ask for.
const MAX_SAMPLES: f64 = 10_000_000.0;

impl Spec {
    /// A short name, e.g. `orbit r=1500 m i=60° phase 90° step 300 s`.
    pub fn name(&self) -> String {
        let what = match self.motion {
            Motion::Orbit {
                radius_m,
                inclination_deg,
            } => format!("orbit r={radius_m} m i={inclination_deg}°"),
            Motion::Ellipse {
                periapsis_m,
                apoapsis_m,
                inclination_deg,
            } => format!("ellipse {periapsis_m}-{apoapsis_m} m i={inclination_deg}°"),
            Motion::Hover {
                range_m,
                latitude_deg,
            } => format!("hover {range_m} m lat={latitude_deg}°"),
            Motion::Flyby {
                closest_m,
                speed_m_s,
                latitude_deg,
            } => format!("flyby {closest_m} m v∞={speed_m_s} m/s lat={latitude_deg}°"),
            Motion::Manoeuvre {
                radius_m,
                inclination_deg,
                plane_change_deg,
            } => format!("manoeuvre r={radius_m} m i={inclination_deg}° Δi={plane_change_deg}°"),
            Motion::StationKeeping {
                range_m,
                latitude_deg,
                period_s,
            } => format!("keep {range_m} m lat={latitude_deg}° every {period_s} s"),
        };
        format!("{what} phase {}° step {} s", self.phase_deg, self.step_s)
    }

    /// Checks the values: distances finite and outside the target's ellipsoid, speeds and
    /// periods finite and positive, a phase angle of 0–180°, a positive step and at most ten
    /// million samples.
    ///
    /// # Errors
    ///
    /// [`SpecError`] naming the value.
    pub fn validate(&self) -> Result<(), SpecError> {
        let outside = itokawa::SEMI_AXES[0];
        let distance = |what: &str, d: f64| {
            if d.is_finite() && d > outside {
                Ok(())
            } else {
                Err(SpecError(format!(
                    "{what} must be a distance beyond the target's {outside} m, is {d}"
                )))
            }
        };
        let finite = |what: &str, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(SpecError(format!("{what} must be finite, is {x}")))
            }
        };
        match self.motion {
            Motion::Orbit {
                radius_m,
                inclination_deg,
            } => {
                distance("orbit radius", radius_m)?;
                finite("inclination", inclination_deg)?;
            }
            Motion::Ellipse {
                periapsis_m,
                apoapsis_m,
                inclination_deg,
            } => {
                distance("periapsis", periapsis_m)?;
                distance("apoapsis", apoapsis_m)?;
                if apoapsis_m < periapsis_m {
                    return Err(SpecError(format!(
                        "apoapsis {apoapsis_m} m is below the periapsis {periapsis_m} m"
                    )));
                }
                finite("inclination", inclination_deg)?;
            }
            Motion::Hover {
                range_m,
                latitude_deg,
            } => {
                distance("hover range", range_m)?;
                finite("latitude", latitude_deg)?;
            }
            Motion::Flyby {
                closest_m,
                speed_m_s,
                latitude_deg,
            } => {
                distance("closest approach", closest_m)?;
                if !(speed_m_s.is_finite() && speed_m_s > 0.0) {
                    return Err(SpecError(format!(
                        "flyby speed must be > 0 m/s, is {speed_m_s}"
                    )));
                }
                finite("latitude", latitude_deg)?;
            }
            Motion::Manoeuvre {
                radius_m,
                inclination_deg,
                plane_change_deg,
            } => {
                distance("orbit radius", radius_m)?;
                finite("inclination", inclination_deg)?;
                finite("plane change", plane_change_deg)?;
            }
            Motion::StationKeeping {
                range_m,
                latitude_deg,
                period_s,
            } => {
                distance("hover range", range_m)?;
                finite("latitude", latitude_deg)?;
                if !(period_s.is_finite() && period_s > 0.0) {
                    return Err(SpecError(format!(
                        "station-keeping period must be > 0 s, is {period_s}"
                    )));
                }
            }
        }
        if !(self.phase_deg.is_finite() && (0.0..=180.0).contains(&self.phase_deg)) {
            return Err(SpecError(format!(
                "phase angle must be 0–180°, is {}",
                self.phase_deg
            )));
        }
        if !(self.step_s.is_finite() && self.step_s > 0.0) {
            return Err(SpecError(format!("step must be > 0 s, is {}", self.step_s)));
        }
        if !(self.duration_s.is_finite()
            && self.duration_s >= 0.0
            && self.duration_s / self.step_s < MAX_SAMPLES)
        {
            return Err(SpecError(format!(
                "duration must be ≥ 0 s and give at most {MAX_SAMPLES} samples, is {} s",
                self.duration_s
            )));
        }
        Ok(())
    }

    /// The mission: samples every `step_s` from 0 to `duration_s` (both included when the
    /// step divides the duration).
    ///
    /// # Errors
    ///
    /// [`SpecError`] when [`Spec::validate`] refuses the spec.
    pub fn try_mission(&self) -> Result<Mission, SpecError> {
        self.validate()?;
        let n = (self.duration_s / self.step_s).floor() as usize + 1;
        let hop = self.hop_speed();
        let (r0, _) = self.state(0.0, hop);
        let sun_n = sun_at_phase(&r0, self.phase_deg.to_radians());
        let w_n_t = itokawa::pole_n().into_inner() * itokawa::spin_rate();
        let samples = (0..n)
            .map(|k| {
                let t = k as f64 * self.step_s;
                let (r_n, v_n) = self.state(t, hop);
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
        Ok(Mission {
            name: self.name(),
            epoch0: itokawa::EPOCH0.into(),
            spin_axis_t: Vector3::z_axis(),
            samples,
        })
    }

    /// [`Spec::try_mission`] for a spec known to be valid, such as those of [`families`].
    ///
    /// # Panics
    ///
    /// When [`Spec::validate`] refuses the spec.
    pub fn mission(&self) -> Mission {
        match self.try_mission() {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        }
    }

    /// Times of the impulsive manoeuvres inside the mission, s (the velocity jumps there; the
    /// sample at such a time carries the post-impulse velocity); empty for a spec
    /// [`Spec::validate`] refuses.
    pub fn impulse_times(&self) -> Vec<f64> {
        if self.validate().is_err() {
            return Vec::new();
        }
        match self.motion {
            Motion::Manoeuvre { .. } => vec![0.5 * self.duration_s],
            Motion::StationKeeping { period_s, .. } => (1..)
                .map(|k| k as f64 * period_s)
                .take(MAX_SAMPLES as usize)
                .take_while(|&t| t <= self.duration_s)
                .collect(),
            _ => Vec::new(),
        }
    }

    /// The outward speed of a [`Motion::StationKeeping`] hop (0 for every other motion).
    fn hop_speed(&self) -> f64 {
        match self.motion {
            Motion::StationKeeping {
                range_m, period_s, ..
            } => radial_hop_speed(range_m, period_s),
            _ => 0.0,
        }
    }

    /// Position and velocity in {N} at `t`; `hop` is [`Spec::hop_speed`].
    fn state(&self, t: f64, hop: f64) -> (Vector3<f64>, Vector3<f64>) {
        let r_n_e = itokawa::r_n_e();
        let (r, v) = match self.motion {
            Motion::Orbit {
                radius_m,
                inclination_deg,
            } => circular(radius_m, inclination_deg, t),
            Motion::Ellipse {
                periapsis_m,
                apoapsis_m,
                inclination_deg,
            } => {
                let a = 0.5 * (periapsis_m + apoapsis_m);
                let vp = (itokawa::GM * (2.0 / periapsis_m - 1.0 / a)).sqrt();
                let i =
                    Rotation3::from_axis_angle(&Vector3::x_axis(), inclination_deg.to_radians());
                kepler(
                    &(i * Vector3::new(periapsis_m, 0.0, 0.0)),
                    &(i * Vector3::new(0.0, vp, 0.0)),
                    t,
                )
            }
            Motion::Hover {
                range_m,
                latitude_deg,
            } => (hover_point(range_m, latitude_deg), Vector3::zeros()),
            Motion::Flyby {
                closest_m,
                speed_m_s,
                latitude_deg,
            } => {
                let tilt =
                    Rotation3::from_axis_angle(&Vector3::x_axis(), latitude_deg.to_radians());
                let vp = (speed_m_s * speed_m_s + 2.0 * itokawa::GM / closest_m).sqrt();
                kepler(
                    &(tilt * Vector3::new(closest_m, 0.0, 0.0)),
                    &(tilt * Vector3::new(0.0, vp, 0.0)),
                    t - 0.5 * self.duration_s,
                )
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
            Motion::StationKeeping {
                range_m,
                latitude_deg,
                period_s,
            } => {
                let h = hover_point(range_m, latitude_deg);
                let since = t - (t / period_s).floor() * period_s;
                kepler(&h, &(hop * h / range_m), since)
            }
        };
        (r_n_e * r, r_n_e * v)
    }
}

/// The point at `range_m` and `latitude_deg` on the {E} x–z meridian.
fn hover_point(range_m: f64, latitude_deg: f64) -> Vector3<f64> {
    let lat = latitude_deg.to_radians();
    range_m * Vector3::new(lat.cos(), 0.0, lat.sin())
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

/// Stumpff functions C(z) and S(z).
fn stumpff(z: f64) -> (f64, f64) {
    if z.abs() < 1e-3 {
        let c = 0.5 - z / 24.0 + z * z / 720.0 - z * z * z / 40_320.0;
        let s = 1.0 / 6.0 - z / 120.0 + z * z / 5040.0 - z * z * z / 362_880.0;
        (c, s)
    } else if z > 0.0 {
        let q = z.sqrt();
        ((1.0 - q.cos()) / z, (q - q.sin()) / (q * z))
    } else {
        let q = (-z).sqrt();
        ((q.cosh() - 1.0) / -z, (q.sinh() - q) / (q * -z))
    }
}

/// The Kepler (point-mass [`itokawa::GM`]) state `dt` after (r0, v0), by the universal
/// variable: any conic, either direction in time.
fn kepler(r0: &Vector3<f64>, v0: &Vector3<f64>, dt: f64) -> (Vector3<f64>, Vector3<f64>) {
    if dt < 0.0 {
        // Time reversal: run the reversed velocity forwards.
        let (r, v) = kepler(r0, &-v0, -dt);
        return (r, -v);
    }
    if dt == 0.0 {
        return (*r0, *v0);
    }
    let mu = itokawa::GM;
    let sm = mu.sqrt();
    let r0n = r0.norm();
    let sigma = r0.dot(v0) / sm; // r0 · v0 / √μ
    let alpha = 2.0 / r0n - v0.norm_squared() / mu;
    // F(χ) = σ χ² C + (1 − α r0) χ³ S + r0 χ − √μ dt, increasing (F' = r > 0).
    let eval = |chi: f64| {
        let z = alpha * chi * chi;
        let (c, s) = stumpff(z);
        let f =
            sigma * chi * chi * c + (1.0 - alpha * r0n) * chi * chi * chi * s + r0n * chi - sm * dt;
        let r = chi * chi * c + sigma * chi * (1.0 - z * s) + r0n * (1.0 - z * c);
        (f, r)
    };
    let target = sm * dt;
    let (mut lo, mut hi) = (0.0, target / r0n);
    while eval(hi).0 < 0.0 {
        lo = hi;
        hi *= 2.0;
    }
    let mut chi = 0.5 * (lo + hi);
    for _ in 0..200 {
        let (f, r) = eval(chi);
        if f == 0.0 {
            break;
        }
        if f < 0.0 {
            lo = chi;
        } else {
            hi = chi;
        }
        let mut next = chi - f / r;
        if !(next >= lo && next <= hi) {
            next = 0.5 * (lo + hi);
        }
        let step = (next - chi).abs();
        chi = next;
        if step <= 1e-15 * chi.abs() || hi - lo <= 1e-15 * hi {
            break;
        }
    }
    let z = alpha * chi * chi;
    let (c, s) = stumpff(z);
    let f = 1.0 - chi * chi / r0n * c;
    let g = dt - chi * chi * chi * s / sm;
    let r = f * r0 + g * v0;
    let rn = r.norm();
    let fdot = sm / (rn * r0n) * (z * s - 1.0) * chi;
    let gdot = 1.0 - chi * chi * c / rn;
    (r, fdot * r0 + gdot * v0)
}

/// The outward radial speed at `range_m` that brings the spacecraft back to `range_m` after
/// `period_s` of free fall (radial Kepler motion: r = a (1 − cos η), t = √(a³/μ)(η − sin η)),
/// by bisection on the semi-major axis.
fn radial_hop_speed(range_m: f64, period_s: f64) -> f64 {
    let mu = itokawa::GM;
    // Time from range_m up to the apex 2a and back.
    let flight = |a: f64| {
        let eta = (1.0 - range_m / a).clamp(-1.0, 1.0).acos();
        2.0 * (a * a * a / mu).sqrt() * (std::f64::consts::PI - eta + eta.sin())
    };
    let (mut lo, mut hi) = (0.5 * range_m, range_m);
    while flight(hi) < period_s {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if flight(mid) < period_s {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-14 * hi {
            break;
        }
    }
    let a = 0.5 * (lo + hi);
    (2.0 * mu * (1.0 / range_m - 0.5 / a)).max(0.0).sqrt()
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

/// The families: 32 missions of 6 to 24 hours that span what a proximity mission brings —
/// circular orbits of 0.8–4 km at inclinations 0–180°, eccentric orbits, hovers at latitudes
/// on both sides of the equator, hyperbolic flybys, a plane change and hovers kept by periodic
/// impulses — at phase angles from 0° to 180° (the extremes included), sampled every 60, 300
/// or 600 s. Fixed: tests and benches compare runs on it; nothing of a facility is tuned to
/// any of them.
pub fn families() -> Vec<Spec> {
    let h = 3600.0;
    let orbit = |r, i| Motion::Orbit {
        radius_m: r,
        inclination_deg: i,
    };
    let ellipse = |p, a, i| Motion::Ellipse {
        periapsis_m: p,
        apoapsis_m: a,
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
    let keep = |r, lat, p| Motion::StationKeeping {
        range_m: r,
        latitude_deg: lat,
        period_s: p,
    };
    let spec = |motion, phase_deg, hours: f64, step_s| Spec {
        motion,
        phase_deg,
        duration_s: hours * h,
        step_s,
    };
    vec![
        // Circular orbits, 0.8–4 km, i = 0–180°.
        spec(orbit(1500.0, 60.0), 90.0, 12.0, 300.0),
        spec(orbit(1500.0, 60.0), 45.0, 12.0, 300.0),
        spec(orbit(1500.0, 60.0), 135.0, 12.0, 300.0),
        spec(orbit(2500.0, 20.0), 90.0, 12.0, 600.0),
        spec(orbit(1000.0, 80.0), 90.0, 8.0, 60.0),
        spec(orbit(2000.0, 100.0), 60.0, 12.0, 600.0),
        spec(orbit(2000.0, 0.0), 120.0, 12.0, 300.0),
        spec(orbit(800.0, 30.0), 100.0, 12.0, 300.0),
        spec(orbit(4000.0, 150.0), 80.0, 24.0, 600.0),
        spec(orbit(3000.0, 180.0), 70.0, 12.0, 300.0),
        spec(orbit(1800.0, 45.0), 2.0, 12.0, 300.0),
        spec(orbit(1800.0, 135.0), 178.0, 12.0, 300.0),
        // Eccentric orbits.
        spec(ellipse(800.0, 2500.0, 40.0), 90.0, 24.0, 600.0),
        spec(ellipse(1200.0, 4000.0, 120.0), 60.0, 24.0, 300.0),
        // Hovers.
        spec(hover(1500.0, 30.0), 90.0, 6.0, 300.0),
        spec(hover(1500.0, -30.0), 90.0, 6.0, 300.0),
        spec(hover(1000.0, 10.0), 60.0, 6.0, 60.0),
        spec(hover(2500.0, 45.0), 120.0, 6.0, 600.0),
        spec(hover(2000.0, -60.0), 30.0, 6.0, 300.0),
        spec(hover(1200.0, 5.0), 150.0, 6.0, 300.0),
        spec(hover(800.0, 0.0), 0.0, 6.0, 300.0),
        spec(hover(3500.0, 20.0), 180.0, 6.0, 600.0),
        // Hyperbolic flybys.
        spec(flyby(1500.0, 0.05, 20.0), 90.0, 8.0, 300.0),
        spec(flyby(1000.0, 0.03, -20.0), 60.0, 8.0, 60.0),
        spec(flyby(2000.0, 0.08, 40.0), 120.0, 8.0, 600.0),
        spec(flyby(800.0, 0.04, 0.0), 10.0, 8.0, 300.0),
        spec(flyby(3000.0, 0.1, -45.0), 170.0, 12.0, 300.0),
        // A plane change.
        spec(manoeuvre(1500.0, 60.0, 40.0), 90.0, 12.0, 300.0),
        spec(manoeuvre(2000.0, 30.0, -50.0), 60.0, 12.0, 600.0),
        // Hovers kept by impulses.
        spec(keep(1000.0, 20.0, 10_800.0), 90.0, 12.0, 60.0),
        spec(keep(2000.0, -40.0, 14_400.0), 45.0, 12.0, 300.0),
        spec(keep(3000.0, 60.0, 7200.0), 150.0, 12.0, 600.0),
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
