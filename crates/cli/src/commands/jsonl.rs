//! The JSON-lines loop shared by `fk` and `ik`: one request per input line, one answer per
//! output line, bad lines answered with `{"line":N,"error":"..."}` and counted.

use crate::Outcome;
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};
use serde_json::Value;
use std::io::{self, BufRead, Write};

/// Run `answer` on every non-blank line of `input`, writing its JSON to `output`.
///
/// Blank lines are skipped (not errors). Each answer is flushed at once so an interactive
/// caller (a script holding both pipes) gets its reply before sending the next line.
/// A broken pipe on `output` ends the run quietly with success (the reader went away).
pub(crate) fn run<R, W, F>(input: R, mut output: W, mut answer: F) -> anyhow::Result<Outcome>
where
    R: BufRead,
    W: Write,
    F: FnMut(&Value) -> Result<Value, String>,
{
    let mut failed = 0usize;
    for (i, line) in input.lines().enumerate() {
        let n = i + 1;
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let reply = match serde_json::from_str::<Value>(&line) {
            Ok(v) => answer(&v),
            Err(e) => Err(format!("not JSON: {e}")),
        };
        let reply = reply.unwrap_or_else(|e| {
            failed += 1;
            serde_json::json!({ "line": n, "error": e })
        });
        let written = serde_json::to_writer(&mut output, &reply)
            .map_err(io::Error::from)
            .and_then(|()| output.write_all(b"\n"))
            .and_then(|()| output.flush());
        match written {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::BrokenPipe => return Ok(Outcome::Success),
            Err(e) => return Err(e.into()),
        }
    }
    if failed > 0 {
        Ok(Outcome::Failure(format!("{failed} input line(s) failed")))
    } else {
        Ok(Outcome::Success)
    }
}

/// Read a field of `n` finite numbers.
pub(crate) fn numbers<const N: usize>(v: &Value, key: &str) -> Result<[f64; N], String> {
    let arr = v
        .get(key)
        .ok_or_else(|| format!("missing field \"{key}\""))?
        .as_array()
        .ok_or_else(|| format!("\"{key}\" must be an array of {N} numbers"))?;
    if arr.len() != N {
        return Err(format!(
            "\"{key}\" must have {N} numbers, has {}",
            arr.len()
        ));
    }
    let mut out = [0.0; N];
    for (k, x) in arr.iter().enumerate() {
        let f = x
            .as_f64()
            .ok_or_else(|| format!("\"{key}\"[{k}] is not a number"))?;
        if !f.is_finite() {
            return Err(format!("\"{key}\"[{k}] is not finite"));
        }
        out[k] = f;
    }
    Ok(out)
}

/// Read a 4×4 row-major homogeneous transform and check it is rigid within `tol`.
pub(crate) fn transform(v: &Value, key: &str, tol: f64) -> Result<Isometry3<f64>, String> {
    let rows = v
        .get(key)
        .ok_or_else(|| format!("missing field \"{key}\""))?
        .as_array()
        .ok_or_else(|| format!("\"{key}\" must be a 4x4 array of rows"))?;
    if rows.len() != 4 {
        return Err(format!("\"{key}\" must have 4 rows, has {}", rows.len()));
    }
    let mut m = Matrix4::zeros();
    for (r, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| format!("\"{key}\"[{r}] must be an array of 4 numbers"))?;
        if row.len() != 4 {
            return Err(format!(
                "\"{key}\"[{r}] must have 4 numbers, has {}",
                row.len()
            ));
        }
        for (c, x) in row.iter().enumerate() {
            let f = x
                .as_f64()
                .ok_or_else(|| format!("\"{key}\"[{r}][{c}] is not a number"))?;
            if !f.is_finite() {
                return Err(format!("\"{key}\"[{r}][{c}] is not finite"));
            }
            m[(r, c)] = f;
        }
    }
    let bottom = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)] - 1.0];
    if bottom.iter().any(|x| x.abs() > tol) {
        return Err(format!(
            "\"{key}\" bottom row must be [0,0,0,1], is [{}, {}, {}, {}]",
            m[(3, 0)],
            m[(3, 1)],
            m[(3, 2)],
            m[(3, 3)]
        ));
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let err = (r.transpose() * r - Matrix3::identity()).norm();
    if err > tol {
        return Err(format!(
            "\"{key}\" rotation is not orthonormal: |RᵀR − I| = {err:.3e} > {tol:.1e}"
        ));
    }
    if r.determinant() < 0.0 {
        return Err(format!("\"{key}\" rotation is a reflection (det < 0)"));
    }
    // Within tolerance: project onto SO(3) so downstream code gets an exact rotation.
    let rot = Rotation3::from_matrix_eps(&r, 1e-15, 100, Rotation3::identity());
    Ok(Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        UnitQuaternion::from_rotation_matrix(&rot),
    ))
}

/// A pose as 4×4 row-major nested lists.
pub(crate) fn rows(t: &Isometry3<f64>) -> Vec<[f64; 4]> {
    let m = t.to_homogeneous();
    (0..4)
        .map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)], m[(r, 3)]])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_lines_are_answered_and_counted() {
        let input = "{\"q\":[1]}\n\nnot json\n{\"q\":[1,2]}\n";
        let mut out = Vec::new();
        let outcome = run(input.as_bytes(), &mut out, |v| {
            let [a] = numbers::<1>(v, "q")?;
            Ok(serde_json::json!({ "a": a }))
        })
        .unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], "{\"a\":1.0}");
        assert!(
            lines[1].starts_with("{\"error\":\"not JSON"),
            "{}",
            lines[1]
        );
        assert!(lines[1].contains("\"line\":3"));
        assert!(lines[2].contains("\"line\":4"));
        assert!(matches!(outcome, Outcome::Failure(_)));
    }

    #[test]
    fn transform_checks_rigidity() {
        let ok = serde_json::json!({"T": [[1,0,0,1],[0,1,0,2],[0,0,1,3],[0,0,0,1]]});
        let t = transform(&ok, "T", 1e-6).unwrap();
        assert_eq!(t.translation.vector.z, 3.0);
        let scaled = serde_json::json!({"T": [[2,0,0,1],[0,1,0,2],[0,0,1,3],[0,0,0,1]]});
        assert!(transform(&scaled, "T", 1e-6)
            .unwrap_err()
            .contains("orthonormal"));
        let mirror = serde_json::json!({"T": [[-1,0,0,1],[0,1,0,2],[0,0,1,3],[0,0,0,1]]});
        assert!(transform(&mirror, "T", 1e-6)
            .unwrap_err()
            .contains("reflection"));
        let short = serde_json::json!({"T": [[1,0,0,1],[0,1,0,2],[0,0,1,3]]});
        assert!(transform(&short, "T", 1e-6).unwrap_err().contains("4 rows"));
        let bottom = serde_json::json!({"T": [[1,0,0,1],[0,1,0,2],[0,0,1,3],[0,0,1,1]]});
        assert!(transform(&bottom, "T", 1e-6)
            .unwrap_err()
            .contains("bottom row"));
        let back = rows(&t);
        assert_eq!(back[0], [1.0, 0.0, 0.0, 1.0]);
    }
}
