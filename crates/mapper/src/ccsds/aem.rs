//! CCSDS Attitude Ephemeris Message (AEM) 1.0/2.0, KVN, quaternion attitude types.
//!
//! Quaternion conventions (CCSDS 504.0-B): the quaternion describes the rotation *from* frame
//! A *to* frame B (`ATTITUDE_DIR = A2B`), i.e. frame B is frame A rotated about the Euler axis
//! by the Euler angle. With nalgebra's (active, Hamilton) [`UnitQuaternion`] built from the same
//! four numbers, that rotation maps B-components into A-components: it is `R_A/B`, and the
//! CCSDS direction cosine matrix A→B (`v_B = M v_A`) is its transpose. `B2A` swaps the roles.
//!
//! Component order:
//! - AEM 1.0: `QUATERNION_TYPE = FIRST` (QC Q1 Q2 Q3) or `LAST` (Q1 Q2 Q3 QC), mandatory for
//!   quaternion types; `ATTITUDE_DIR` mandatory.
//! - AEM 2.0: always Q1 Q2 Q3 QC; `QUATERNION_TYPE` is not an AEM 2.0 keyword and is refused;
//!   the direction is A→B (an `ATTITUDE_DIR` keyword, if present, is honoured).
//!
//! Supported `ATTITUDE_TYPE`s: `QUATERNION`, `QUATERNION/DERIVATIVE`, `QUATERNION/RATE` (1.0),
//! `QUATERNION/ANGVEL` (2.0); only the quaternion is kept. Euler angles, spin and the other
//! types are refused with [`InputErrorKind::UnsupportedAttitudeType`]. Quaternions whose norm
//! differs from 1 by more than [`crate::input_error::QUATERNION_NORM_TOLERANCE`] are refused,
//! the others renormalised.

use std::path::{Path, PathBuf};

use hifitime::{Epoch, TimeScale};
use nalgebra::{Quaternion, UnitQuaternion};

use super::kvn::{self, Item};
use super::oem::data_values;
use super::{
    check_in_span, is_marker, is_repeated_record, keyword_choice, missing_keyword, read_block,
    read_message, record_epoch, segment_times, unknown_keyword,
};
use crate::input_error::{InputError, InputErrorKind, Result, QUATERNION_NORM_TOLERANCE};

const HEADER_KEYS: &[&str] = &[
    "CCSDS_AEM_VERS",
    "CREATION_DATE",
    "ORIGINATOR",
    "MESSAGE_ID",
];
const META_KEYS: &[&str] = &[
    "OBJECT_NAME",
    "OBJECT_ID",
    "CENTER_NAME",
    "REF_FRAME_A",
    "REF_FRAME_B",
    "ATTITUDE_DIR",
    "TIME_SYSTEM",
    "START_TIME",
    "USEABLE_START_TIME",
    "USEABLE_STOP_TIME",
    "STOP_TIME",
    "ATTITUDE_TYPE",
    "QUATERNION_TYPE",
    "EULER_ROT_SEQ",
    "RATE_FRAME",
    "ANGVEL_FRAME",
    "INTERPOLATION_METHOD",
    "INTERPOLATION_DEGREE",
];

/// `ATTITUDE_DIR`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AttitudeDir {
    /// Rotation from frame A to frame B.
    A2B,
    /// Rotation from frame B to frame A.
    B2A,
}

/// Position of the scalar component in the data lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuaternionOrder {
    /// QC Q1 Q2 Q3 (AEM 1.0 `QUATERNION_TYPE = FIRST`).
    ScalarFirst,
    /// Q1 Q2 Q3 QC (AEM 1.0 `LAST`, always in AEM 2.0).
    ScalarLast,
}

/// Metadata of one AEM segment.
#[derive(Clone, Debug, PartialEq)]
pub struct AemMetadata {
    /// `OBJECT_NAME`.
    pub object_name: String,
    /// `OBJECT_ID`.
    pub object_id: String,
    /// `CENTER_NAME`, when given.
    pub center_name: Option<String>,
    /// `REF_FRAME_A`.
    pub ref_frame_a: String,
    /// `REF_FRAME_B`.
    pub ref_frame_b: String,
    /// Direction (`A2B` when absent in AEM 2.0).
    pub attitude_dir: AttitudeDir,
    /// `TIME_SYSTEM`, upper case.
    pub time_system: String,
    /// hifitime scale of `time_system` (see [`super::OemMetadata::time_scale`]).
    pub time_scale: Option<TimeScale>,
    /// `START_TIME`.
    pub start_time: Epoch,
    /// `STOP_TIME`.
    pub stop_time: Epoch,
    /// `ATTITUDE_TYPE`, upper case.
    pub attitude_type: String,
    /// Component order of the data lines.
    pub quaternion_order: QuaternionOrder,
    /// `INTERPOLATION_METHOD`, as written (records are slerped regardless, see
    /// [`AemSegment::attitude_at`]).
    pub interpolation_method: Option<String>,
    /// Line of `META_START`.
    pub line: usize,
}

/// One attitude record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeRecord {
    /// Epoch.
    pub epoch: Epoch,
    /// 1-based line.
    pub line: usize,
    /// `R_A/B`: maps vectors in `REF_FRAME_B` components to `REF_FRAME_A` components, whatever
    /// the file's direction and order keywords (renormalised).
    pub q_a_b: UnitQuaternion<f64>,
}

/// One AEM segment.
#[derive(Clone, Debug, PartialEq)]
pub struct AemSegment {
    /// Metadata.
    pub metadata: AemMetadata,
    /// Records, strictly increasing epochs, at least one.
    pub records: Vec<AttitudeRecord>,
}

/// A parsed AEM.
#[derive(Clone, Debug, PartialEq)]
pub struct Aem {
    /// Where it was read from.
    pub source: PathBuf,
    /// `CCSDS_AEM_VERS`.
    pub version: String,
    /// `CREATION_DATE`.
    pub creation_date: String,
    /// `ORIGINATOR`.
    pub originator: String,
    /// Segments in file order.
    pub segments: Vec<AemSegment>,
}

impl Aem {
    /// Reads and parses an AEM file.
    pub fn from_path(path: &Path) -> Result<Aem> {
        let text = crate::input_error::read_text(path)?;
        Aem::parse(&text, path)
    }

    /// Parses AEM KVN text; `source` names it in errors.
    pub fn parse(text: &str, source: &Path) -> Result<Aem> {
        let file = source;
        let (header, segments) = read_message(
            text,
            file,
            "CCSDS_AEM_VERS",
            HEADER_KEYS,
            "META_START (no attitude segment)",
            |lines, pos, meta_line, header| {
                parse_segment(lines, pos, meta_line, header.version.trim() == "2.0", file)
            },
        )?;
        Ok(Aem {
            source: source.to_path_buf(),
            version: header.version,
            creation_date: header.creation_date,
            originator: header.originator,
            segments,
        })
    }
}

fn parse_segment(
    lines: &[kvn::Line<'_>],
    pos: &mut usize,
    meta_line: usize,
    v2: bool,
    file: &Path,
) -> Result<AemSegment> {
    let block = read_block(lines, pos, META_KEYS, Some("META_STOP"), meta_line, file)?;
    let object_name = block.text("OBJECT_NAME", file)?;
    let object_id = block.text("OBJECT_ID", file)?;
    let ref_frame_a = block.text("REF_FRAME_A", file)?;
    let ref_frame_b = block.text("REF_FRAME_B", file)?;
    let (attitude_type, at_line) = block.require("ATTITUDE_TYPE", file)?;
    let attitude_type = attitude_type.to_ascii_uppercase();
    let times = segment_times(&block, meta_line, file)?;
    let (scale, start_time, stop_time) = (times.scale, times.start, times.stop);
    // Values per record after the epoch.
    let count = match (v2, attitude_type.as_str()) {
        (_, "QUATERNION") => 4,
        (_, "QUATERNION/DERIVATIVE") => 8,
        (false, "QUATERNION/RATE") => 7,
        (true, "QUATERNION/ANGVEL") => 7,
        (_, other) => {
            return Err(InputError::new(
                file,
                at_line,
                "ATTITUDE_TYPE",
                InputErrorKind::UnsupportedAttitudeType(format!(
                    "{other} (in AEM {})",
                    if v2 { "2.0" } else { "1.0" }
                )),
            ))
        }
    };
    let attitude_dir = match block.get("ATTITUDE_DIR") {
        None if v2 => AttitudeDir::A2B,
        None => {
            return Err(missing_keyword(
                file,
                meta_line,
                "ATTITUDE_DIR",
                "ATTITUDE_DIR",
            ))
        }
        Some((v, line)) => keyword_choice(
            v,
            &[("A2B", AttitudeDir::A2B), ("B2A", AttitudeDir::B2A)],
            "ATTITUDE_DIR",
            line,
            file,
            |other| format!("`{other}` (expected A2B or B2A)"),
        )?,
    };
    let quaternion_order = match (v2, block.get("QUATERNION_TYPE")) {
        (true, None) => QuaternionOrder::ScalarLast,
        (true, Some((_, line))) => return Err(InputError::new(
            file,
            line,
            "QUATERNION_TYPE",
            InputErrorKind::Inconsistent(
                "QUATERNION_TYPE is an AEM 1.0 keyword; AEM 2.0 quaternions are always Q1 Q2 Q3 QC"
                    .into(),
            ),
        )),
        (false, None) => {
            return Err(missing_keyword(
                file,
                meta_line,
                "QUATERNION_TYPE",
                "QUATERNION_TYPE",
            ))
        }
        (false, Some((v, line))) => keyword_choice(
            v,
            &[
                ("FIRST", QuaternionOrder::ScalarFirst),
                ("LAST", QuaternionOrder::ScalarLast),
            ],
            "QUATERNION_TYPE",
            line,
            file,
            |other| format!("`{other}` (expected FIRST or LAST)"),
        )?,
    };
    let metadata = AemMetadata {
        object_name,
        object_id,
        center_name: block.get("CENTER_NAME").map(|v| v.0.to_string()),
        ref_frame_a,
        ref_frame_b,
        attitude_dir,
        time_system: times.time_system,
        time_scale: times.time_scale,
        start_time,
        stop_time,
        attitude_type,
        quaternion_order,
        interpolation_method: block.get("INTERPOLATION_METHOD").map(|v| v.0.to_string()),
        line: meta_line,
    };

    // DATA_START ... DATA_STOP
    loop {
        match lines.get(*pos) {
            None => return Err(missing_keyword(file, meta_line, "DATA_START", "DATA_START")),
            Some(l) if matches!(l.item, Item::Comment) => *pos += 1,
            Some(l) => match &l.item {
                Item::Bare(t) if t.len() == 1 && t[0] == "DATA_START" => {
                    *pos += 1;
                    break;
                }
                _ => return Err(missing_keyword(file, l.no, "DATA_START", "DATA_START")),
            },
        }
    }
    let fields: [&'static str; 8] = match quaternion_order {
        QuaternionOrder::ScalarFirst => [
            "QC", "Q1", "Q2", "Q3", "QC_DOT", "Q1_DOT", "Q2_DOT", "Q3_DOT",
        ],
        QuaternionOrder::ScalarLast => [
            "Q1", "Q2", "Q3", "QC", "Q1_DOT", "Q2_DOT", "Q3_DOT", "QC_DOT",
        ],
    };
    let mut records: Vec<AttitudeRecord> = Vec::new();
    loop {
        let Some(l) = lines.get(*pos) else {
            return Err(InputError::new(
                file,
                lines.last().map_or(meta_line, |l| l.no),
                "DATA_STOP",
                InputErrorKind::Truncated("DATA_STOP"),
            ));
        };
        *pos += 1;
        match &l.item {
            Item::Comment => {}
            Item::Keyword { key, .. } => return Err(unknown_keyword(file, l.no, key)),
            Item::Bare(t) if t.len() == 1 && t[0] == "DATA_STOP" => break,
            Item::Bare(t) if is_marker(t) => {
                return Err(InputError::new(
                    file,
                    l.no,
                    "DATA_STOP",
                    InputErrorKind::Truncated("DATA_STOP"),
                ))
            }
            Item::Bare(t) => {
                let epoch_text = t[0];
                let epoch = record_epoch(epoch_text, scale, l.no, file)?;
                let vals = data_values(&t[1..], &[], &fields, l.no, file)?;
                if vals.len() != count {
                    return Err(InputError::new(
                        file,
                        l.no,
                        "",
                        InputErrorKind::FieldCount {
                            expected: format!("epoch + {count} for {}", metadata.attitude_type),
                            found: vals.len(),
                        },
                    ));
                }
                check_in_span(epoch, start_time, stop_time, epoch_text, l.no, file)?;
                let (w, x, y, z) = match quaternion_order {
                    QuaternionOrder::ScalarFirst => (vals[0], vals[1], vals[2], vals[3]),
                    QuaternionOrder::ScalarLast => (vals[3], vals[0], vals[1], vals[2]),
                };
                let q = Quaternion::new(w, x, y, z);
                let norm = q.norm();
                if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                    return Err(InputError::new(
                        file,
                        l.no,
                        fields[0],
                        InputErrorKind::NonUnitQuaternion { norm },
                    ));
                }
                let q = UnitQuaternion::new_normalize(q);
                let q_a_b = match attitude_dir {
                    AttitudeDir::A2B => q,
                    AttitudeDir::B2A => q.inverse(),
                };
                let previous = records.last().map(|p| (p.epoch, p.line));
                let same = records.last().is_some_and(|p| p.q_a_b == q_a_b);
                if is_repeated_record(previous, epoch, same, epoch_text, l.no, file)? {
                    continue;
                }
                records.push(AttitudeRecord {
                    epoch,
                    line: l.no,
                    q_a_b,
                });
            }
        }
    }
    if records.is_empty() {
        return Err(missing_keyword(
            file,
            meta_line,
            "DATA",
            "attitude data lines",
        ));
    }
    Ok(AemSegment { metadata, records })
}

/// Spherical linear interpolation on the shorter arc, never panicking (nlerp for nearly equal
/// rotations).
pub(crate) fn slerp(
    a: &UnitQuaternion<f64>,
    b: &UnitQuaternion<f64>,
    s: f64,
) -> UnitQuaternion<f64> {
    let qa = a.quaternion();
    let mut qb = *b.quaternion();
    let mut d = qa.dot(&qb);
    if d < 0.0 {
        qb = -qb;
        d = -d;
    }
    if d > 0.9995 {
        return UnitQuaternion::new_normalize(qa * (1.0 - s) + qb * s);
    }
    let theta = d.min(1.0).acos();
    let sin = theta.sin();
    let wa = ((1.0 - s) * theta).sin() / sin;
    let wb = (s * theta).sin() / sin;
    UnitQuaternion::new_normalize(qa * wa + qb * wb)
}

impl AemSegment {
    /// `R_A/B` at `t` by slerp between the bracketing records (exact at the records); `None`
    /// outside the data span. Slerp is exact for rotation at a constant rate about a fixed axis
    /// (a principal-axis spinner) whatever `INTERPOLATION_METHOD` says.
    pub fn attitude_at(&self, t: Epoch) -> Option<UnitQuaternion<f64>> {
        let r = &self.records;
        if t < r.first()?.epoch || t > r.last()?.epoch {
            return None;
        }
        let k = r.partition_point(|x| x.epoch <= t).saturating_sub(1);
        if r[k].epoch == t || k + 1 >= r.len() {
            return Some(r[k].q_a_b);
        }
        let s = (t - r[k].epoch).to_seconds() / (r[k + 1].epoch - r[k].epoch).to_seconds();
        Some(slerp(&r[k].q_a_b, &r[k + 1].q_a_b, s))
    }
}
