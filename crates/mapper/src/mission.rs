//! The mission: what the spacecraft, the target and the Sun do, in the target-centred
//! inertial frame {N}. SI units (m, m/s, s, rad) throughout.

use nalgebra::{Unit, UnitQuaternion, Vector3};

/// One mission sample in {N}.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionSample {
    /// Time since [`Mission::epoch0`], s.
    pub t: f64,
    /// Spacecraft position relative to the target centre, ᴺr_C, m.
    pub r_n: Vector3<f64>,
    /// Spacecraft velocity relative to the target centre, ᴺv_C, m/s.
    pub v_n: Vector3<f64>,
    /// Target attitude `R_N/T` (maps {T} vectors to {N}).
    pub q_n_t: UnitQuaternion<f64>,
    /// Unit vector from the target to the Sun, in {N}.
    pub sun_n: Unit<Vector3<f64>>,
    /// Spacecraft (camera) attitude `R_N/C`, when the input gives it.
    pub q_n_c: Option<UnitQuaternion<f64>>,
}

/// A whole mission, samples strictly increasing in time.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    /// Human-readable name (object name from the input, or the scenario's).
    pub name: String,
    /// Epoch of `t = 0`, ISO 8601 in the time system of the input (e.g. `2026-03-01T00:00:00 TDB`).
    pub epoch0: String,
    /// The target's major spin axis in {T} (unit), used for hemisphere slicing.
    pub spin_axis_t: Unit<Vector3<f64>>,
    /// Samples, strictly increasing in `t`.
    pub samples: Vec<MissionSample>,
}
