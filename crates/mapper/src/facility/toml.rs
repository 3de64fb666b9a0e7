//! A facility as a TOML file: reading ([`Facility::from_toml_str`], [`Facility::load`]) with
//! errors that name the key and line, printing ([`Facility::to_toml`]) with each value's source
//! as a comment, and the serde plumbing between the two (the mock-up's printed mounts, exactly
//! two `[[robots]]` tables).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::raffaello::note;
use super::{Facility, FacilityError, FacilityErrorKind, Mockup, RobotMount};
use crate::leg::Hemisphere;

impl Facility {
    /// Parses and validates a TOML facility description. `source` names the text in errors
    /// (a path or `"<embedded>"`).
    ///
    /// # Errors
    ///
    /// [`FacilityError`] with the key and line: TOML syntax, wrong types, unknown keys
    /// (every table rejects keys it does not define), missing keys, other than two
    /// `[[robots]]` tables, invalid values ([`Facility::validate`]), a stated mock-up mount
    /// off the seated one ([`Mockup::check_stated_mount`]).
    pub fn from_toml_str(text: &str, source: &str) -> Result<Facility, FacilityError> {
        let facility: Facility =
            ::toml::from_str(text).map_err(|e| parse_error(&e, text, source))?;
        facility
            .validate()
            .and_then(|()| check_stated_mounts(&facility, text))
            .map_err(|e| {
                let line = locate_key(text, e.key());
                e.at(source, line)
            })?;
        Ok(facility)
    }

    /// Reads, parses and validates a TOML facility file.
    ///
    /// # Errors
    ///
    /// [`FacilityErrorKind::Io`] when the file cannot be read, else as
    /// [`Facility::from_toml_str`].
    pub fn load(path: &Path) -> Result<Facility, FacilityError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            FacilityError::new(FacilityErrorKind::Io, "", e.to_string()).at(&origin, None)
        })?;
        Self::from_toml_str(&text, &origin)
    }

    /// The facility as TOML, with comments giving each value's source (thesis table or
    /// documented assumption). [`Facility::from_toml_str`] reads it back to an identical value.
    pub fn to_toml(&self) -> String {
        let body = ::toml::to_string(self).unwrap_or_default();
        let mut out = String::with_capacity(body.len() * 2);
        out.push_str(HEADER);
        let mut tables = TableNames::default();
        for line in body.lines() {
            let trimmed = line.trim();
            if tables.read(trimmed) {
                out.push('\n');
                if let Some(c) = note(tables.current(), "") {
                    push_comment(&mut out, c);
                }
                out.push_str(line);
                out.push('\n');
                continue;
            }
            if let Some((key, _)) = trimmed.split_once('=') {
                if let Some(c) = note(tables.current(), key.trim()) {
                    push_comment(&mut out, c);
                }
            }
            if !trimmed.is_empty() {
                out.push_str(line);
                out.push('\n');
            }
        }
        out
    }
}

/// The first lines of a printed facility.
const HEADER: &str = "\
# RAFFAELLO facility (raffaello-map). Frame {G}: origin at the base of GP12_1, z up, metres.
# Angles named *_deg are degrees; rpy = roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll).
# Values marked \"assumption\" are not given by the thesis; they are documented choices.
# Optional in each robots table: goal_joint_names = [six names, S to T], the joint names
# its goals carry (default: the controller's, see `map --controller`).
";

/// Appends `text` as `# ` comment lines.
fn push_comment(out: &mut String, text: &str) {
    for l in text.lines() {
        out.push_str("# ");
        out.push_str(l);
        out.push('\n');
    }
}

/// The error of a text that does not deserialise, with the key and line it is at.
fn parse_error(e: &::toml::de::Error, text: &str, source: &str) -> FacilityError {
    let msg = e.message().to_owned();
    let kind = if msg.contains("unknown field") {
        FacilityErrorKind::UnknownKey
    } else if msg.contains("missing field") {
        FacilityErrorKind::MissingKey
    } else {
        FacilityErrorKind::Syntax
    };
    let start = e.span().map(|s| s.start);
    let line = start.map(|s| line_of_offset(text, s));
    if msg.contains(TWO_ROBOTS) {
        // Name the first table beyond the second (or the array when there are fewer).
        let headers: Vec<usize> = text
            .lines()
            .enumerate()
            .filter(|(_, l)| l.trim().replace(' ', "") == "[[robots]]")
            .map(|(n, _)| n + 1)
            .collect();
        let (key, line) = match headers.get(2) {
            Some(&l) => ("robots[2]", Some(l)),
            None => ("robots", headers.first().copied().or(line)),
        };
        return FacilityError::invalid(key, msg).at(source, line);
    }
    let key = match kind {
        FacilityErrorKind::MissingKey => {
            let field = backticked(&msg).unwrap_or_default();
            join_key(&table_at_offset(text, start.unwrap_or(0)), &field)
        }
        _ => start.map(|s| key_at_offset(text, s)).unwrap_or_default(),
    };
    FacilityError::new(kind, key, msg).at(source, line)
}

/// Checks the mock-up mounts the text states against the seated ones.
fn check_stated_mounts(facility: &Facility, text: &str) -> Result<(), FacilityError> {
    let stated: StatedMounts = ::toml::from_str(text).unwrap_or_default();
    for (hemisphere, xyz) in [
        (Hemisphere::North, stated.mockup.face_a_xyz_m),
        (Hemisphere::South, stated.mockup.face_b_xyz_m),
    ] {
        if let Some(xyz) = xyz {
            facility.mockup.check_stated_mount(hemisphere, &xyz)?;
        }
    }
    Ok(())
}

/// The mounts a facility file states, read beside the facility to check them
/// ([`Mockup::check_stated_mount`]).
#[derive(Default, Deserialize)]
struct StatedMounts {
    #[serde(default)]
    mockup: StatedMockup,
}

/// The stated mounts of [`StatedMounts`], each optional.
#[derive(Default, Deserialize)]
struct StatedMockup {
    face_a_xyz_m: Option<[f64; 3]>,
    face_b_xyz_m: Option<[f64; 3]>,
}

/// The mock-up as written in a facility file: the mounts are printed (derived) and optional
/// when read.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MockupToml {
    name: String,
    body_semi_axes_m: [f64; 3],
    delta_l: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    face_a_xyz_m: Option<[f64; 3]>,
    face_a_rpy_deg: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    face_b_xyz_m: Option<[f64; 3]>,
    face_b_rpy_deg: [f64; 3],
    support_radius_m: f64,
    support_length_m: f64,
}

impl From<MockupToml> for Mockup {
    /// Drops the stated mounts: [`Facility::from_toml_str`] checks them against the derived
    /// ones.
    fn from(m: MockupToml) -> Mockup {
        Mockup {
            name: m.name,
            body_semi_axes_m: m.body_semi_axes_m,
            delta_l: m.delta_l,
            face_a_rpy_deg: m.face_a_rpy_deg,
            face_b_rpy_deg: m.face_b_rpy_deg,
            support_radius_m: m.support_radius_m,
            support_length_m: m.support_length_m,
        }
    }
}

impl From<Mockup> for MockupToml {
    /// States the derived (seated) mounts.
    fn from(m: Mockup) -> MockupToml {
        let a = m.seated_centre(Hemisphere::North);
        let b = m.seated_centre(Hemisphere::South);
        MockupToml {
            face_a_xyz_m: Some([a.x, a.y, a.z]),
            face_b_xyz_m: Some([b.x, b.y, b.z]),
            name: m.name,
            body_semi_axes_m: m.body_semi_axes_m,
            delta_l: m.delta_l,
            face_a_rpy_deg: m.face_a_rpy_deg,
            face_b_rpy_deg: m.face_b_rpy_deg,
            support_radius_m: m.support_radius_m,
            support_length_m: m.support_length_m,
        }
    }
}

/// The start of the message of a file whose `[[robots]]` tables are not exactly two.
const TWO_ROBOTS: &str = "a facility has exactly two [[robots]] tables";

/// Deserialises `[[robots]]`, refusing any number of tables but two.
pub(super) fn exactly_two_robots<'de, D>(d: D) -> Result<[RobotMount; 2], D::Error>
where
    D: serde::Deserializer<'de>,
{
    let robots = Vec::<RobotMount>::deserialize(d)?;
    let n = robots.len();
    <[RobotMount; 2]>::try_from(robots).map_err(|_| {
        serde::de::Error::custom(format!(
            "{TWO_ROBOTS} (GP12_1 with the camera, then GP12_2 with the mock-up), found {n}"
        ))
    })
}

/// The table in force while reading a TOML text line by line, named as keys name it:
/// `room`, or `robots[1]` for the second `[[robots]]` table.
#[derive(Default)]
struct TableNames {
    current: String,
    /// Tables read so far of each array of tables.
    counts: Vec<(String, usize)>,
}

impl TableNames {
    /// Reads one line; true when it is a table header (which then is in force).
    fn read(&mut self, line: &str) -> bool {
        let t = line.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|s| s.split("]]").next()) {
            let name = name.trim().to_owned();
            let n = match self.counts.iter_mut().find(|(k, _)| *k == name) {
                Some((_, c)) => {
                    *c += 1;
                    *c
                }
                None => {
                    self.counts.push((name.clone(), 0));
                    0
                }
            };
            self.current = format!("{name}[{n}]");
            true
        } else if let Some(name) = t.strip_prefix('[').and_then(|s| s.split(']').next()) {
            self.current = name.trim().to_owned();
            true
        } else {
            false
        }
    }

    /// The table in force (empty before the first header).
    fn current(&self) -> &str {
        &self.current
    }
}

/// 1-based line of byte `offset` in `text`.
fn line_of_offset(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The first `` `quoted` `` word of a serde message (the field it names).
fn backticked(msg: &str) -> Option<String> {
    let start = msg.find('`')? + 1;
    let len = msg[start..].find('`')?;
    Some(msg[start..start + len].to_owned())
}

/// `table.key`, or whichever of the two is not empty.
fn join_key(table: &str, key: &str) -> String {
    match (table.is_empty(), key.is_empty()) {
        (true, _) => key.to_owned(),
        (false, true) => table.to_owned(),
        (false, false) => format!("{table}.{key}"),
    }
}

/// The table (with array index for `[[robots]]`) in force at byte `offset`.
fn table_at_offset(text: &str, offset: usize) -> String {
    let mut tables = TableNames::default();
    let mut pos = 0;
    for line in text.split_inclusive('\n') {
        if pos > offset {
            break;
        }
        tables.read(line);
        pos += line.len();
    }
    tables.current
}

/// Dotted key at byte `offset`: the table in force and the key of that line.
fn key_at_offset(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = text[line_start..line_end].trim();
    if line.starts_with('[') {
        return line
            .trim_matches(|c| c == '[' || c == ']')
            .trim()
            .to_owned();
    }
    // The table in force is the last header strictly before this line.
    let table = table_at_offset(text, line_start.saturating_sub(1));
    let key = line
        .split('=')
        .next()
        .unwrap_or("")
        .trim()
        .trim_matches('"');
    join_key(&table, key)
}

/// 1-based line of a dotted key such as `robots[1].lower_deg[4]` in `text`, if present.
fn locate_key(text: &str, key: &str) -> Option<usize> {
    let (table, field) = match key.rsplit_once('.') {
        Some((t, f)) => (t, f),
        None => ("", key),
    };
    let field = field.split('[').next().unwrap_or(field);
    let mut tables = TableNames::default();
    for (n, line) in text.split_inclusive('\n').enumerate() {
        if tables.read(line) {
            continue;
        }
        let t = line.trim();
        if !t.starts_with('#') {
            if let Some((k, _)) = t.split_once('=') {
                if k.trim() == field && tables.current() == table {
                    return Some(n + 1);
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "top = 1\n[[robots]]\na = 1\n[room]\nb = 2\n[[robots]]\na = 3\n";

    #[test]
    fn tables_are_named_as_keys_name_them() {
        assert_eq!(table_at_offset(TEXT, 0), "");
        let second_a = TEXT.rfind("a = 3").unwrap();
        assert_eq!(table_at_offset(TEXT, second_a), "robots[1]");
        assert_eq!(key_at_offset(TEXT, second_a + 4), "robots[1].a");
        assert_eq!(key_at_offset(TEXT, TEXT.find("[room]").unwrap()), "room");
        assert_eq!(locate_key(TEXT, "robots[1].a"), Some(7));
        assert_eq!(locate_key(TEXT, "robots[0].a[2]"), Some(3));
        assert_eq!(locate_key(TEXT, "room.b"), Some(5));
        assert_eq!(locate_key(TEXT, "top"), Some(1));
        assert_eq!(locate_key(TEXT, "room.a"), None);
    }

    #[test]
    fn line_and_field_helpers() {
        assert_eq!(line_of_offset(TEXT, 0), 1);
        assert_eq!(line_of_offset(TEXT, TEXT.find("b = 2").unwrap()), 5);
        assert_eq!(line_of_offset(TEXT, usize::MAX), 8);
        assert_eq!(
            backticked("missing field `name` here").as_deref(),
            Some("name")
        );
        assert_eq!(backticked("no field"), None);
        assert_eq!(join_key("", "k"), "k");
        assert_eq!(join_key("t", ""), "t");
        assert_eq!(join_key("t", "k"), "t.k");
    }
}
