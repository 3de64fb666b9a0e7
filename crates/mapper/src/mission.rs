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
    /// Angular velocity of {T} relative to {N}, in {N} components (ᴺω_T/N, rad/s), when the
    /// input gives it (`Ṙ_N/T = [ᴺω_T/N]× R_N/T`). Without it, the pre-processing
    /// differentiates the attitude samples ([`crate::preprocess::target_angular_velocity`]).
    pub w_n_t: Option<Vector3<f64>>,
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

use std::path::Path;

use hifitime::Epoch;

use crate::ccsds::{kvn, Aem, Oem};
use crate::input_error::{InputError, InputErrorKind, Result};

impl Mission {
    /// Reads a mission from three CCSDS KVN files (see [`crate::ccsds`]):
    /// the spacecraft OEM (state relative to the target, `CENTER_NAME` = the target), the target
    /// AEM (quaternions between the OEM's `REF_FRAME` and the target body frame) and the Sun OEM
    /// (Sun relative to the target, same `REF_FRAME`).
    ///
    /// # Behaviour
    /// - {N} is the spacecraft OEM's `REF_FRAME` (centred on its `CENTER_NAME`); the Sun OEM must
    ///   use the same frame and centre, and one of the AEM's `REF_FRAME_A`/`REF_FRAME_B` must be
    ///   that frame (the other is {T}); direction keywords are resolved so that
    ///   [`MissionSample::q_n_t`] is always `R_N/T`.
    /// - Mission samples are the spacecraft OEM records (all segments, in order). Where one
    ///   segment ends at the epoch the next begins (an impulsive manoeuvre), the later segment's
    ///   state is kept; overlapping segments are refused.
    /// - The Sun position is interpolated at every spacecraft epoch with the Sun OEM's declared
    ///   method and degree (see [`crate::ccsds::OemSegment::position_at`]) and normalised;
    ///   the attitude is slerped ([`crate::ccsds::AemSegment::attitude_at`]). Epochs outside
    ///   their coverage are refused.
    /// - [`MissionSample::w_n_t`] is always set: the AEM's rates where it gives them, else the
    ///   derivative of the slerp ([`crate::ccsds::AemSegment::rate_at`]), turned into ᴺω_T/N.
    /// - Epochs in different time systems are converted by hifitime; systems hifitime does not
    ///   model (MET, MRT, …) must then be the same in all three files.
    /// - `t = 0` at the first spacecraft record; [`Mission::epoch0`] records it with the
    ///   spacecraft OEM's time system. The spin axis in {T} is body +z.
    pub fn from_ccsds(spacecraft_oem: &Path, target_aem: &Path, sun_oem: &Path) -> Result<Mission> {
        let sc = Oem::from_path(spacecraft_oem)?;
        let att = Aem::from_path(target_aem)?;
        let sun = Oem::from_path(sun_oem)?;
        Mission::from_ccsds_parts(&sc, &att, &sun)
    }

    /// [`Mission::from_ccsds`] on texts; the `*_name`s name the sources in errors.
    pub fn from_ccsds_str(
        spacecraft_oem: &str,
        spacecraft_name: &str,
        target_aem: &str,
        target_name: &str,
        sun_oem: &str,
        sun_name: &str,
    ) -> Result<Mission> {
        let sc = Oem::parse(spacecraft_oem, Path::new(spacecraft_name))?;
        let att = Aem::parse(target_aem, Path::new(target_name))?;
        let sun = Oem::parse(sun_oem, Path::new(sun_name))?;
        Mission::from_ccsds_parts(&sc, &att, &sun)
    }

    /// [`Mission::from_ccsds`] on already parsed messages.
    pub fn from_ccsds_parts(spacecraft: &Oem, target: &Aem, sun: &Oem) -> Result<Mission> {
        let sc_file = spacecraft.source.as_path();
        let Some(first_seg) = spacecraft.segments.iter().find(|s| !s.states.is_empty()) else {
            return Err(InputError::new(sc_file, 0, "", InputErrorKind::Empty));
        };
        let first_meta = &first_seg.metadata;
        let frame = first_meta.ref_frame.to_ascii_uppercase();
        let centre = first_meta.center_name.to_ascii_uppercase();
        let incons = |file: &Path, line: usize, field: &'static str, msg: String| {
            InputError::new(file, line, field, InputErrorKind::Inconsistent(msg))
        };
        // Time systems: a system hifitime cannot model must be shared by all files.
        let ts0 = first_meta.time_system.clone();
        let all_ts = spacecraft
            .segments
            .iter()
            .map(|s| {
                (
                    &s.metadata.time_system,
                    s.metadata.time_scale,
                    sc_file,
                    s.metadata.line,
                )
            })
            .chain(sun.segments.iter().map(|s| {
                (
                    &s.metadata.time_system,
                    s.metadata.time_scale,
                    sun.source.as_path(),
                    s.metadata.line,
                )
            }))
            .chain(target.segments.iter().map(|s| {
                (
                    &s.metadata.time_system,
                    s.metadata.time_scale,
                    target.source.as_path(),
                    s.metadata.line,
                )
            }));
        let uniform_needed = first_meta.time_scale.is_none();
        for (ts, scale, file, line) in all_ts {
            if (uniform_needed || scale.is_none()) && *ts != ts0 {
                return Err(incons(
                    file,
                    line,
                    "TIME_SYSTEM",
                    format!("time system {ts} cannot be combined with {ts0} (hifitime does not model one of them)"),
                ));
            }
        }
        for seg in &spacecraft.segments {
            let m = &seg.metadata;
            if !m.ref_frame.eq_ignore_ascii_case(&frame)
                || !m.center_name.eq_ignore_ascii_case(&centre)
            {
                return Err(incons(
                    sc_file,
                    m.line,
                    "REF_FRAME",
                    format!(
                        "segment uses {} centred on {}, the first segment {} centred on {}",
                        m.ref_frame, m.center_name, first_meta.ref_frame, first_meta.center_name
                    ),
                ));
            }
        }
        for seg in &sun.segments {
            let m = &seg.metadata;
            if !m.ref_frame.eq_ignore_ascii_case(&frame)
                || !m.center_name.eq_ignore_ascii_case(&centre)
            {
                return Err(incons(
                    sun.source.as_path(),
                    m.line,
                    "REF_FRAME",
                    format!(
                        "Sun OEM uses {} centred on {}, the spacecraft OEM {} centred on {}",
                        m.ref_frame, m.center_name, first_meta.ref_frame, first_meta.center_name
                    ),
                ));
            }
        }
        // Which AEM frame is {N}?
        let mut a_is_n = Vec::with_capacity(target.segments.len());
        for seg in &target.segments {
            let m = &seg.metadata;
            if m.ref_frame_a.eq_ignore_ascii_case(&frame) {
                a_is_n.push(true);
            } else if m.ref_frame_b.eq_ignore_ascii_case(&frame) {
                a_is_n.push(false);
            } else {
                return Err(incons(
                    target.source.as_path(),
                    m.line,
                    "REF_FRAME_A",
                    format!(
                        "neither REF_FRAME_A ({}) nor REF_FRAME_B ({}) is the OEM frame {}",
                        m.ref_frame_a, m.ref_frame_b, first_meta.ref_frame
                    ),
                ));
            }
        }

        // Spacecraft records, segments joined.
        let mut recs: Vec<&crate::ccsds::StateVector> = Vec::new();
        for seg in &spacecraft.segments {
            for s in &seg.states {
                if let Some(prev) = recs.last() {
                    if s.epoch < prev.epoch {
                        return Err(incons(sc_file, s.line, "EPOCH", format!(
                            "segment starts before the previous segment's last record (line {})", prev.line
                        )));
                    }
                    if s.epoch == prev.epoch {
                        recs.pop();
                    }
                }
                recs.push(s);
            }
        }
        let Some(e0) = recs.first().map(|r| r.epoch) else {
            return Err(InputError::new(sc_file, 0, "", InputErrorKind::Empty));
        };
        let scale0 = first_meta.time_scale.unwrap_or(hifitime::TimeScale::TAI);
        let mut samples = Vec::with_capacity(recs.len());
        for s in recs {
            let sun_r = sun
                .segments
                .iter()
                .find_map(|seg| seg.position_at(s.epoch))
                .ok_or_else(|| {
                    incons(
                        sc_file,
                        s.line,
                        "EPOCH",
                        format!(
                            "the Sun OEM {} does not cover this epoch",
                            sun.source.display()
                        ),
                    )
                })?;
            let sun_n = Unit::try_new(sun_r, 1e-9).ok_or_else(|| {
                incons(
                    sun.source.as_path(),
                    0,
                    "X",
                    "Sun position is zero at a spacecraft epoch".into(),
                )
            })?;
            let (q_n_t, w_n_t) = target
                .segments
                .iter()
                .zip(&a_is_n)
                .find_map(|(seg, a_is_n)| {
                    let q = seg.attitude_at(s.epoch)?;
                    let w = seg.rate_at(s.epoch)?;
                    // ᴬω_B/A: {T} relative to {N} when A is {N}; else ᴺω_T/N = −R_N/T ᵀω_N/T.
                    Some(if *a_is_n {
                        (q, w)
                    } else {
                        let q_n_t = q.inverse();
                        (q_n_t, -(q_n_t * w))
                    })
                })
                .ok_or_else(|| {
                    incons(
                        sc_file,
                        s.line,
                        "EPOCH",
                        format!(
                            "the target AEM {} does not cover this epoch",
                            target.source.display()
                        ),
                    )
                })?;
            samples.push(MissionSample {
                t: (s.epoch - e0).to_seconds(),
                r_n: s.r,
                v_n: s.v,
                q_n_t,
                sun_n,
                q_n_c: None,
                w_n_t: Some(w_n_t),
            });
        }
        Ok(Mission {
            name: first_meta.object_name.clone(),
            epoch0: format!("{} {}", kvn::format_epoch(&e0, scale0), ts0),
            spin_axis_t: Vector3::z_axis(),
            samples,
        })
    }

    /// The absolute epoch of `t = 0`, parsed from [`Mission::epoch0`] (`"<ISO epoch> <TIME_SYSTEM>"`;
    /// a missing time system means TDB). `None` if it does not parse. Time systems hifitime does
    /// not model are carried as TAI.
    pub fn start_epoch(&self) -> Option<Epoch> {
        let s = self.epoch0.trim();
        let (iso, ts) = match s.rsplit_once(' ') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (s, "TDB"),
        };
        let scale = kvn::time_scale(ts).unwrap_or(hifitime::TimeScale::TAI);
        kvn::epoch(iso, scale).ok()
    }

    /// The time system named in [`Mission::epoch0`] (`"TDB"` when none is named).
    pub fn time_system(&self) -> &str {
        match self.epoch0.trim().rsplit_once(' ') {
            Some((_, b)) => b.trim(),
            None => "TDB",
        }
    }

    /// Checks the invariants every reader guarantees: at least one sample, finite values,
    /// strictly increasing `t`. Readers call it; use it on hand-built missions.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.samples.is_empty() {
            return Err("mission has no samples".into());
        }
        for (i, s) in self.samples.iter().enumerate() {
            let finite = s.t.is_finite()
                && s.r_n.iter().all(|x| x.is_finite())
                && s.v_n.iter().all(|x| x.is_finite())
                && s.q_n_t.coords.iter().all(|x| x.is_finite())
                && s.sun_n.iter().all(|x| x.is_finite())
                && s.q_n_c
                    .is_none_or(|q| q.coords.iter().all(|x| x.is_finite()))
                && s.w_n_t.is_none_or(|w| w.iter().all(|x| x.is_finite()));
            if !finite {
                return Err(format!("sample {i} has a non-finite value"));
            }
            if i > 0 && s.t <= self.samples[i - 1].t {
                return Err(format!(
                    "sample {i}: time {} is not after {}",
                    s.t,
                    self.samples[i - 1].t
                ));
            }
        }
        Ok(())
    }
}
