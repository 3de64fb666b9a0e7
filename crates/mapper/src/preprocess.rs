//! Trajectory pre-processing (thesis sec. 2.3.2): slicing into legs, spacecraft pointing,
//! the Sun-fixed frame {S}, angular velocities, the transport theorem and Buckingham scaling.
//! Input: a [`Mission`] in {N}; output: [`Leg`]s in {S}, scaled, for the mapper core.
//!
//! # Slicing ([`slice()`])
//! - **Manoeuvres**: h_k = |ᴺr_k × ᴺv_k|; a cut is placed between samples k−1 and k when
//!   |h_k − h_{k−1}| exceeds the threshold ([`PreprocessSettings::manoeuvre_threshold`], m²/s). The
//!   default ([`default_manoeuvre_threshold`]) is robust to the smooth drift of h under
//!   perturbations and to print noise: with the steps d_k = |h_k − h_{k−1}|,
//!   `max(median(d) + 20 · 1.4826 · MAD(d), 1e-4 · median(h))`, i.e. twenty robust standard
//!   deviations above the typical step, floored at 10⁻⁴ of the typical |h| (noise-free data have a
//!   MAD of almost zero). As the thesis notes, pure plane changes (|h| unchanged) are not seen.
//!   No overlap at manoeuvre cuts: the leg after the cut starts with the post-manoeuvre sample.
//! - **Hemispheres**: the hemisphere of sample k is the sign of ᴺr_k · ᴺs_k with
//!   ᴺs_k = R_N/T(t_k) · [`Mission::spin_axis_t`] (North when ≥ 0). Where it changes between
//!   samples k−1 and k (inside a manoeuvre-free piece) the piece is cut, and each side is
//!   extended by [`PreprocessSettings::hemisphere_overlap`] samples across the cut (clamped to the piece), so
//!   with the default of 1 the two legs share samples k−1 and k and both reach the crossing.
//! - Each [`Slice`] keeps its `core` range (without overlap): the cores partition the mission.
//!   Slices of a single sample (two manoeuvres in a row) cannot give velocities: [`legs`] skips
//!   them (they stay visible in [`slice()`]'s output).
//!
//! # Spacecraft attitude (`R_N/C`, thesis "Spacecraft attitude")
//! Columns ê₁ ê₂ ê₃ of `R_N/C`, built per leg:
//! - ê₁ = −ᴺr/|ᴺr|: from the spacecraft to the target centre (the camera boresight, {C} x axis).
//! - [`AttitudeMode::OrbitDirection`] (the thesis' choice): d = ᴺr_{k+1} − ᴺr_{k−1} (central
//!   difference inside the leg, ᴺr_1 − ᴺr_0 and ᴺr_n − ᴺr_{n−1} at the ends); ê₂ = unit(d −
//!   (d·ê₁)ê₁) — the Gram–Schmidt step the thesis leaves implicit, so that `R_N/C` is a rotation.
//! - [`AttitudeMode::NPlane`]: ê₂ = unit(ẑ_N × ê₁), parallel to the xy-plane of {N}.
//! - ê₃ = ê₁ × ê₂ (unit by construction).
//! - Degenerate cases: if d is (numerically) radial or zero — its part across ê₁ below 10⁻⁹ of
//!   |d| or of |ᴺr| (a hover, a radial hop's apex, where d is round-off) — that sample uses the
//!   NPlane rule; if ê₁ ∥ ẑ_N, the NPlane rule uses ê₂ = x̂_N. A spacecraft at the target centre is an error.
//! - [`AttitudeMode::Auto`] (default) uses the mission's `q_n_c` when every sample of the leg has
//!   one, and `OrbitDirection` otherwise.
//!
//! # Sun-fixed frame ([`r_s_n`])
//! Per leg, the reference is the Sun direction at the leg's first sample, ŝ_ref = ᴺŝ(t_0) (the
//! thesis' choice; any reference gives the same trajectory in {F}); [`Leg::sun_s`] = ŝ_ref and
//! {S} coincides with {N} at t_0. `R_S/N(t)` is the minimal rotation taking ᴺŝ(t) onto ŝ_ref:
//! k = ŝ(t) × ŝ_ref, sin ψ = |k|, cos ψ = ŝ(t)·ŝ_ref, ψ = atan2(sin ψ, cos ψ); eq. 2.16
//! `I + sin ψ [k̂]× + (1 − cos ψ)[k̂]×²` for ψ ≥ 10⁻⁴ rad and the small-angle form eq. 2.17
//! `I + [k]× + ½[k]×²` below (its error, ψ⁴/8, is below 10⁻¹⁷ there). An antiparallel Sun
//! (ψ ≈ π within a leg) is an error.
//!
//! # Angular velocities ([`angular_velocity`])
//! For a sequence `R_a_b(t_k)`, eq. 2.19–2.21 with the attitudes interpolated by slerp (a
//! constant rate per interval, as [`crate::mission::ccsds::AemSegment::attitude_at`] does): on interval
//! k the exact derivative is ω_{k+½} = log(R_{k+1} R_kᵀ)/(t_{k+1} − t_k); at a sample between
//! two intervals of lengths h₁, h₂, ω_k = (h₂ ω_{k−½} + h₁ ω_{k+½})/(h₁ + h₂) (second order, and
//! exact when the two agree — a uniform spin, sampled at any steps below half a turn); at the
//! ends, the adjacent interval's rate (one-sided). This is the angular velocity of b relative
//! to a, in a-components (Ṙ_a_b = \[ω\]× R_a_b). The log map is computed from the quaternion as
//! 2·atan2(|q_v|, q_w) q_v/|q_v|, accurate at small angles (unlike acos of the trace,
//! eq. 2.20, which loses everything below ~10⁻⁸ rad).
//! - [`LegSample::w_s_n`] = ω of {S} relative to {N} in {S} = −(output for `R_S/N`), unscaled.
//! - The target's ᴺω_T/N ([`target_angular_velocity`]): the mission's rates
//!   ([`Mission`]'s `w_n_t`: the file's, or the exact spin of the embedded mission) where it
//!   gives them, else the output for the mission's `R_N/T` over the whole mission.
//! - The camera's ᴺω_C/N: the output for the leg's `R_N/C`.
//! - [`LegSample::w_s_t`], [`LegSample::w_s_c`]: ˢω_X/S = R_S/N ᴺω_X/N − ˢω_S/N (from
//!   R_S/X = R_S/N R_N/X), divided by δ_T. Composing the rates, rather than differencing
//!   `R_S/T` itself, keeps the target's rate exact: the same ω_S/N enters ˢv (transport theorem)
//!   and ˢω_S/T, so it cancels from the relative velocity ᵀv = R_T/S (ˢv − ˢω_T/S × ˢr) =
//!   R_T/N (ᴺv − ᴺω_T/N × ᴺr), and from ᴺv rebuilt in {N}.
//!
//! # Transport theorem ([`transport`])
//! ˢr = R_S/N ᴺr, so ˢv = R_S/N ᴺv + Ṙ_S/N ᴺr = R_S/N ᴺv + ω_{N/S} × ˢr
//! = R_S/N (ᴺv − ᴺω_{S/N} × ᴺr), with ω_{N/S} = −ω_{S/N} (in {S}). Eq. 2.22 of the thesis writes
//! the cross product with ᴺr; with the eq. 2.21 ω (which is ω_{N/S} in {S}) the consistent vector
//! is ˢr, which is what we use (the test against an analytically rotating frame checks the sign).
//!
//! # Scaling
//! r′ = δ_L r, v′ = δ_L/δ_T v, t′ = δ_T (t − t_0), ω′ = ω/δ_T (Buckingham, sec. 2.3.2).
//! δ_L = [`PreprocessSettings::length_scale`] (default 1/2000); δ_T from [`TimeScale`]: a fixed factor
//! (default 1/60: one mission minute per facility second) or, per leg, a target facility duration.

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};

use serde::{Deserialize, Serialize};

use crate::leg::{Hemisphere, Leg, LegSample, Scaling};
use crate::mission::{Mission, MissionError};

/// How the spacecraft attitude `R_N/C` is obtained. JSON: `"auto"`, `"orbit_direction"`,
/// `"n_plane"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeMode {
    /// The mission's `q_n_c` when every sample of the leg has it, else [`AttitudeMode::OrbitDirection`].
    #[default]
    Auto,
    /// ê₂ from the direction of motion (consecutive positions), thesis' first approach.
    OrbitDirection,
    /// ê₂ parallel to the xy-plane of {N}, thesis' second approach.
    NPlane,
}

/// How δ_T is chosen. JSON: `{"factor": 0.0166}` or `{"leg_duration_s": 600}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum TimeScale {
    /// δ_T = the factor (facility seconds per mission second) for every leg.
    #[serde(rename = "factor")]
    Factor(f64),
    /// Per leg, δ_T = this facility duration (s) / the leg's mission duration.
    #[serde(rename = "leg_duration_s")]
    LegDuration(f64),
}

impl TimeScale {
    /// δ_T of a leg lasting `leg_duration` mission seconds.
    pub fn delta_t(&self, leg_duration: f64) -> f64 {
        match *self {
            TimeScale::Factor(f) => f,
            TimeScale::LegDuration(d) => d / leg_duration,
        }
    }
}

/// Pre-processing settings. Defaults: threshold from [`default_manoeuvre_threshold`],
/// [`AttitudeMode::Auto`], δ_L = 1/2000, δ_T = 1/60, overlap 1.
///
/// JSON (serde; a missing field takes its default, an unknown one is refused):
/// `{"manoeuvre_threshold": null, "attitude": "auto", "length_scale": 0.0005,
/// "time_scale": {"factor": 0.0166}, "hemisphere_overlap": 1}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PreprocessSettings {
    /// |h| step (m²/s) above which a manoeuvre is declared; `None` = robust default.
    pub manoeuvre_threshold: Option<f64>,
    /// Spacecraft attitude source.
    pub attitude: AttitudeMode,
    /// δ_L (mock-up length / real length).
    pub length_scale: f64,
    /// δ_T choice.
    pub time_scale: TimeScale,
    /// Samples each leg extends across a hemisphere cut.
    pub hemisphere_overlap: usize,
}

impl Default for PreprocessSettings {
    fn default() -> Self {
        PreprocessSettings {
            manoeuvre_threshold: None,
            attitude: AttitudeMode::Auto,
            length_scale: 1.0 / 2000.0,
            time_scale: TimeScale::Factor(1.0 / 60.0),
            hemisphere_overlap: 1,
        }
    }
}

/// Largest [`PreprocessSettings::hemisphere_overlap`] accepted.
pub const MAX_HEMISPHERE_OVERLAP: usize = 1000;

impl PreprocessSettings {
    /// Checks the values: positive finite scales and threshold, overlap ≤
    /// [`MAX_HEMISPHERE_OVERLAP`].
    ///
    /// # Errors
    ///
    /// The first bad value among the length scale, the time scale, the manoeuvre threshold and
    /// the overlap, in this order.
    pub fn validate(&self) -> Result<(), PreprocessSettingsError> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !pos(self.length_scale) {
            return Err(PreprocessSettingsError::LengthScale(self.length_scale));
        }
        match self.time_scale {
            TimeScale::Factor(f) if !pos(f) => {
                return Err(PreprocessSettingsError::TimeScaleFactor(f))
            }
            TimeScale::LegDuration(d) if !pos(d) => {
                return Err(PreprocessSettingsError::LegDuration(d))
            }
            _ => {}
        }
        if let Some(t) = self.manoeuvre_threshold.filter(|&t| !pos(t)) {
            return Err(PreprocessSettingsError::ManoeuvreThreshold(t));
        }
        if self.hemisphere_overlap > MAX_HEMISPHERE_OVERLAP {
            return Err(PreprocessSettingsError::HemisphereOverlap(
                self.hemisphere_overlap,
            ));
        }
        Ok(())
    }
}

/// An invalid [`PreprocessSettings`] value (the value is carried).
#[non_exhaustive]
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PreprocessSettingsError {
    /// [`PreprocessSettings::length_scale`] is not positive and finite.
    #[error("invalid pre-processing settings: length_scale {0} must be positive and finite")]
    LengthScale(f64),
    /// A [`TimeScale::Factor`] that is not positive and finite.
    #[error("invalid pre-processing settings: time scale factor {0} must be positive and finite")]
    TimeScaleFactor(f64),
    /// A [`TimeScale::LegDuration`] that is not positive and finite.
    #[error("invalid pre-processing settings: leg duration {0} s must be positive and finite")]
    LegDuration(f64),
    /// [`PreprocessSettings::manoeuvre_threshold`] is given but not positive and finite.
    #[error(
        "invalid pre-processing settings: manoeuvre_threshold {0} must be positive and finite"
    )]
    ManoeuvreThreshold(f64),
    /// [`PreprocessSettings::hemisphere_overlap`] exceeds [`MAX_HEMISPHERE_OVERLAP`].
    #[error("invalid pre-processing settings: hemisphere_overlap {0} is absurd (> {MAX_HEMISPHERE_OVERLAP})")]
    HemisphereOverlap(usize),
}

/// Why pre-processing failed.
#[non_exhaustive]
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PreprocessError {
    /// Invalid [`PreprocessSettings`].
    #[error(transparent)]
    Settings(#[from] PreprocessSettingsError),
    /// The mission breaks its invariants ([`Mission::validate`]).
    #[error("invalid mission: {0}")]
    Mission(#[from] MissionError),
    /// A geometric degeneracy at a mission sample.
    #[error("mission sample {index}: {what}")]
    Degenerate {
        /// Mission sample index.
        index: usize,
        /// What happened.
        what: &'static str,
    },
}

/// Why a slice starts or ends where it does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CutReason {
    /// First sample of the mission.
    MissionStart,
    /// Last sample of the mission.
    MissionEnd,
    /// An impulsive manoeuvre (|h| jump) between two samples.
    Manoeuvre,
    /// A change of hemisphere between two samples.
    Hemisphere,
}

/// A piece of the mission that becomes one leg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slice {
    /// Inclusive mission index range, with the hemisphere overlap.
    pub range: (usize, usize),
    /// Inclusive range without overlap; the cores of all slices partition the mission.
    pub core: (usize, usize),
    /// Why it starts there.
    pub start_reason: CutReason,
    /// Why it ends there.
    pub end_reason: CutReason,
    /// Hemisphere of the core samples.
    pub hemisphere: Hemisphere,
}

/// |ᴺr × ᴺv| per sample, m²/s.
pub fn angular_momentum(m: &Mission) -> Vec<f64> {
    m.samples
        .iter()
        .map(|s| s.r_n.cross(&s.v_n).norm())
        .collect()
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The default manoeuvre threshold (m²/s), see the module doc.
pub fn default_manoeuvre_threshold(m: &Mission) -> f64 {
    let h = angular_momentum(m);
    let mut d: Vec<f64> = h.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let med = median(&mut d);
    let mut dev: Vec<f64> = d.iter().map(|x| (x - med).abs()).collect();
    let mad = median(&mut dev);
    let mut hs = h.clone();
    let floor = 1e-4 * median(&mut hs);
    (med + 20.0 * 1.4826 * mad)
        .max(floor)
        .max(f64::MIN_POSITIVE)
}

/// Indices k where a manoeuvre cut lies between samples k−1 and k.
pub fn manoeuvre_cuts(m: &Mission, threshold: f64) -> Vec<usize> {
    let h = angular_momentum(m);
    (1..h.len())
        .filter(|&k| (h[k] - h[k - 1]).abs() > threshold)
        .collect()
}

/// Hemisphere of mission sample `k` (sign of ᴺr · ᴺs); `None` if out of range.
pub fn hemisphere_of(m: &Mission, k: usize) -> Option<Hemisphere> {
    let s = m.samples.get(k)?;
    let axis = s.q_n_t * m.spin_axis_t.into_inner();
    Some(if s.r_n.dot(&axis) >= 0.0 {
        Hemisphere::North
    } else {
        Hemisphere::South
    })
}

/// Slices the mission at manoeuvres and hemisphere changes (see the module doc). An empty
/// mission gives no slices.
pub fn slice(m: &Mission, settings: &PreprocessSettings) -> Vec<Slice> {
    let n = m.samples.len();
    if n == 0 {
        return Vec::new();
    }
    let thr = settings
        .manoeuvre_threshold
        .unwrap_or_else(|| default_manoeuvre_threshold(m));
    let cuts = manoeuvre_cuts(m, thr);
    let mut pieces = Vec::with_capacity(cuts.len() + 1);
    let mut a = 0;
    for &c in &cuts {
        pieces.push((a, c - 1));
        a = c;
    }
    pieces.push((a, n - 1));
    let hem: Vec<Hemisphere> = (0..n).filter_map(|k| hemisphere_of(m, k)).collect();
    let mut out = Vec::new();
    for (pi, &piece) in pieces.iter().enumerate() {
        let start = if pi == 0 {
            CutReason::MissionStart
        } else {
            CutReason::Manoeuvre
        };
        let end = if pi + 1 == pieces.len() {
            CutReason::MissionEnd
        } else {
            CutReason::Manoeuvre
        };
        slice_piece(
            piece,
            (start, end),
            &hem,
            settings.hemisphere_overlap,
            &mut out,
        );
    }
    out
}

/// Cuts the manoeuvre-free `piece` (inclusive mission range, bounded by `reasons`) where the
/// hemisphere `hem` of consecutive samples changes, appending the slices to `out`.
fn slice_piece(
    piece: (usize, usize),
    reasons: (CutReason, CutReason),
    hem: &[Hemisphere],
    overlap: usize,
    out: &mut Vec<Slice>,
) {
    let mut push = |core: (usize, usize), start_reason, end_reason| {
        out.push(Slice {
            range: slice_range(core, piece, (start_reason, end_reason), overlap),
            core,
            start_reason,
            end_reason,
            hemisphere: hem[core.0],
        });
    };
    let (pa, pb) = piece;
    let (mut start, mut start_reason) = (pa, reasons.0);
    for k in pa + 1..=pb {
        if hem[k] != hem[k - 1] {
            push((start, k - 1), start_reason, CutReason::Hemisphere);
            start = k;
            start_reason = CutReason::Hemisphere;
        }
    }
    push((start, pb), start_reason, reasons.1);
}

/// The inclusive mission range of a slice with the given `core` inside `piece`: extended by
/// `overlap` samples across each end that is a hemisphere cut (`reasons`: why the core starts
/// and ends), clamped to the piece.
fn slice_range(
    core: (usize, usize),
    piece: (usize, usize),
    reasons: (CutReason, CutReason),
    overlap: usize,
) -> (usize, usize) {
    let extension = |r: CutReason| {
        if r == CutReason::Hemisphere {
            overlap
        } else {
            0
        }
    };
    (
        core.0.saturating_sub(extension(reasons.0)).max(piece.0),
        core.1.saturating_add(extension(reasons.1)).min(piece.1),
    )
}

/// Robust log map of a rotation: the rotation vector φ (axis × angle, |φ| ≤ π) with R = exp(\[φ\]×).
pub fn log_so3(r: &Rotation3<f64>) -> Vector3<f64> {
    crate::mission::ccsds::rotation_vector(&UnitQuaternion::from_rotation_matrix(r))
}

/// Angular velocities of a rotation sequence `R_a_b(t_k)`: the derivative of its slerp
/// interpolation (eq. 2.19–2.21 with a robust log map; per-interval rates, weighted at the
/// samples, one-sided at the ends, see the module doc): ω of b relative to a, in a. Fewer than
/// 2 samples give zeros. `t` must increase strictly and have the same length.
pub fn angular_velocity(rotations: &[Rotation3<f64>], t: &[f64]) -> Vec<Vector3<f64>> {
    let n = rotations.len().min(t.len());
    if n < 2 {
        return vec![Vector3::zeros(); n];
    }
    let interval: Vec<(Vector3<f64>, f64)> = (0..n - 1)
        .map(|i| {
            let h = t[i + 1] - t[i];
            (
                log_so3(&(rotations[i + 1] * rotations[i].transpose())) / h,
                h,
            )
        })
        .collect();
    (0..n)
        .map(|k| {
            if k == 0 {
                interval[0].0
            } else if k == n - 1 {
                interval[n - 2].0
            } else {
                let ((w1, h1), (w2, h2)) = (interval[k - 1], interval[k]);
                (w1 * h2 + w2 * h1) / (h1 + h2)
            }
        })
        .collect()
}

/// ᴺω_T/N per mission sample, rad/s: the mission's [`crate::mission::MissionSample::w_n_t`]
/// where given, else [`angular_velocity`] of the mission's `R_N/T` (all samples; the attitude
/// is continuous across manoeuvres).
pub fn target_angular_velocity(m: &Mission) -> Vec<Vector3<f64>> {
    let derived = if m.samples.iter().all(|s| s.w_n_t.is_some()) {
        Vec::new()
    } else {
        let rots: Vec<Rotation3<f64>> = m
            .samples
            .iter()
            .map(|s| s.q_n_t.to_rotation_matrix())
            .collect();
        let t: Vec<f64> = m.samples.iter().map(|s| s.t).collect();
        angular_velocity(&rots, &t)
    };
    m.samples
        .iter()
        .enumerate()
        .map(|(k, s)| s.w_n_t.unwrap_or_else(|| derived[k]))
        .collect()
}

fn skew(k: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0)
}

/// `R_S/N` mapping the Sun direction `sun_n` onto `reference` (Rodrigues, eq. 2.16, and the
/// small-angle form eq. 2.17 below 10⁻⁴ rad). `None` when the two are antiparallel (within 10⁻⁹).
pub fn r_s_n(sun_n: &Unit<Vector3<f64>>, reference: &Unit<Vector3<f64>>) -> Option<Rotation3<f64>> {
    let k = sun_n.cross(reference);
    let s = k.norm();
    let c = sun_n.dot(reference);
    if c < 0.0 && s < 1e-9 {
        return None;
    }
    let psi = s.atan2(c);
    let m = if psi < 1e-4 {
        let kx = skew(&k);
        Matrix3::identity() + kx + 0.5 * kx * kx
    } else {
        let kx = skew(&(k / s));
        Matrix3::identity() + psi.sin() * kx + (1.0 - psi.cos()) * kx * kx
    };
    Some(Rotation3::from_matrix_unchecked(m))
}

/// Transport theorem: ˢv = R_S/N ᴺv − ω_{S/N} × ˢr, with `w_s_n` = ω of {S} relative to {N}
/// expressed in {S} and ˢr = R_S/N ᴺr.
pub fn transport(
    r_s_n: &Rotation3<f64>,
    w_s_n: &Vector3<f64>,
    r_n: &Vector3<f64>,
    v_n: &Vector3<f64>,
) -> Vector3<f64> {
    r_s_n * v_n - w_s_n.cross(&(r_s_n * r_n))
}

/// `R_N/C` per position (one leg), by the rule of `mode` (Auto is treated as OrbitDirection),
/// see the module doc. `Err(k)` if position k is zero.
pub fn camera_attitude(
    positions: &[Vector3<f64>],
    mode: AttitudeMode,
) -> Result<Vec<Rotation3<f64>>, usize> {
    let n = positions.len();
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let r = positions[k];
        let rn = r.norm();
        if rn == 0.0 || !rn.is_finite() {
            return Err(k);
        }
        let e1 = -r / rn;
        let nplane = || {
            let c = Vector3::z().cross(&e1);
            if c.norm() < 1e-9 {
                Vector3::x()
            } else {
                c.normalize()
            }
        };
        let e2 = match mode {
            AttitudeMode::NPlane => nplane(),
            AttitudeMode::OrbitDirection | AttitudeMode::Auto => {
                let d = if n < 2 {
                    Vector3::zeros()
                } else if k == 0 {
                    positions[1] - positions[0]
                } else if k == n - 1 {
                    positions[n - 1] - positions[n - 2]
                } else {
                    positions[k + 1] - positions[k - 1]
                };
                let perp = d - d.dot(&e1) * e1;
                // Radial (or no) motion, also when d is round-off: the two neighbours of a
                // hop's apex coincide, and what is left of d points anywhere.
                if d.norm() == 0.0 || perp.norm() <= 1e-9 * d.norm().max(rn) {
                    nplane()
                } else {
                    perp.normalize()
                }
            }
        };
        let e3 = e1.cross(&e2);
        out.push(Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
            e1, e2, e3,
        ])));
    }
    Ok(out)
}

/// Builds the legs (see the module doc). Legs are numbered in mission order.
///
/// # Errors
///
/// Invalid `settings` ([`PreprocessSettings::validate`]), a mission that breaks its
/// invariants ([`Mission::validate`]), or a geometric degeneracy at a sample (a Sun opposite
/// to the leg's reference direction, a spacecraft at the target centre).
pub fn legs(m: &Mission, settings: &PreprocessSettings) -> Result<Vec<Leg>, PreprocessError> {
    settings.validate()?;
    m.validate()?;
    let w_n_t_all = target_angular_velocity(m);
    let mut out = Vec::new();
    for sl in slice(m, settings) {
        // A single sample cannot give velocities.
        if sl.range.1 > sl.range.0 {
            out.push(leg(m, &sl, out.len(), settings, &w_n_t_all)?);
        }
    }
    Ok(out)
}

/// The leg `id` of the slice `sl` of `m` (at least two samples); `w_n_t_all`: ᴺω_T/N of every
/// mission sample ([`target_angular_velocity`]).
fn leg(
    m: &Mission,
    sl: &Slice,
    id: usize,
    settings: &PreprocessSettings,
    w_n_t_all: &[Vector3<f64>],
) -> Result<Leg, PreprocessError> {
    let (a, b) = sl.range;
    let ss = &m.samples[a..=b];
    let t: Vec<f64> = ss.iter().map(|s| s.t).collect();
    let reference = ss[0].sun_n;
    let mut r_s_n_seq = Vec::with_capacity(ss.len());
    for (i, s) in ss.iter().enumerate() {
        r_s_n_seq.push(
            r_s_n(&s.sun_n, &reference).ok_or(PreprocessError::Degenerate {
                index: a + i,
                what: "Sun direction opposite to the leg's reference Sun direction",
            })?,
        );
    }
    let r_n_c = spacecraft_attitude(ss, a, settings.attitude)?;
    let r_s_t: Vec<Rotation3<f64>> = ss
        .iter()
        .zip(&r_s_n_seq)
        .map(|(s, rsn)| rsn * s.q_n_t.to_rotation_matrix())
        .collect();
    let r_s_c: Vec<Rotation3<f64>> = r_n_c
        .iter()
        .zip(&r_s_n_seq)
        .map(|(rnc, rsn)| rsn * rnc)
        .collect();
    let w_n_s = angular_velocity(&r_s_n_seq, &t); // ω_{N/S} in {S}
    let w_n_t = &w_n_t_all[a..=b]; // ᴺω_T/N
    let w_n_c = angular_velocity(&r_n_c, &t); // ᴺω_C/N
    let duration = t[t.len() - 1] - t[0];
    let delta_t = settings.time_scale.delta_t(duration);
    let delta_l = settings.length_scale;
    let samples = (0..ss.len())
        .map(|i| {
            let s = &ss[i];
            let w_s_n = -w_n_s[i];
            LegSample {
                mission_index: a + i,
                t: delta_t * (t[i] - t[0]),
                r_s: delta_l * (r_s_n_seq[i] * s.r_n),
                v_s: delta_l / delta_t * transport(&r_s_n_seq[i], &w_s_n, &s.r_n, &s.v_n),
                r_s_t: r_s_t[i],
                r_s_c: r_s_c[i],
                // ˢω_X/S = R_S/N ᴺω_X/N − ˢω_S/N (module doc).
                w_s_t: (r_s_n_seq[i] * w_n_t[i] - w_s_n) / delta_t,
                w_s_c: (r_s_n_seq[i] * w_n_c[i] - w_s_n) / delta_t,
                r_s_n: r_s_n_seq[i],
                w_s_n,
            }
        })
        .collect();
    Ok(Leg {
        id,
        mission_range: (a, b),
        t0_mission: t[0],
        hemisphere: sl.hemisphere,
        scaling: Scaling { delta_l, delta_t },
        sun_s: reference,
        samples,
    })
}

/// `R_N/C` per sample of a leg (`ss`, starting at mission index `a`): the mission's when
/// `mode` is [`AttitudeMode::Auto`] and every sample has one, else [`camera_attitude`].
fn spacecraft_attitude(
    ss: &[crate::mission::MissionSample],
    a: usize,
    mode: AttitudeMode,
) -> Result<Vec<Rotation3<f64>>, PreprocessError> {
    let given: Option<Vec<Rotation3<f64>>> = match mode {
        AttitudeMode::Auto => ss
            .iter()
            .map(|s| s.q_n_c.map(|q| q.to_rotation_matrix()))
            .collect(),
        _ => None,
    };
    if let Some(r_n_c) = given {
        return Ok(r_n_c);
    }
    let pos: Vec<Vector3<f64>> = ss.iter().map(|s| s.r_n).collect();
    camera_attitude(&pos, mode).map_err(|k| PreprocessError::Degenerate {
        index: a + k,
        what: "spacecraft at the target centre",
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slice_range_extends_across_hemisphere_cuts_only_and_stays_in_the_piece() {
        use CutReason::{Hemisphere as H, Manoeuvre as M, MissionEnd, MissionStart};
        let piece = (10, 40);
        assert_eq!(slice_range((10, 20), piece, (MissionStart, H), 2), (10, 22));
        assert_eq!(slice_range((21, 30), piece, (H, H), 2), (19, 32));
        assert_eq!(slice_range((31, 40), piece, (H, M), 2), (29, 40));
        assert_eq!(slice_range((12, 38), piece, (H, H), 5), (10, 40));
        assert_eq!(slice_range((10, 40), piece, (M, MissionEnd), 5), (10, 40));
        assert_eq!(
            slice_range((0, 3), (0, 3), (H, H), usize::MAX),
            (0, 3),
            "no overflow"
        );
    }
}
