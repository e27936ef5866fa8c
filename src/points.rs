//! Reading 2D point clouds (`x,y` rows) for `phpush h0`.

use std::path::Path;

use glam::DVec2;

use crate::error::{Error, Result};

/// Reads `x,y` rows. A first row of exactly `x,y` is a header; blank lines and
/// lines starting with `#` are skipped.
pub fn read_points_csv(path: &Path) -> Result<Vec<DVec2>> {
    let bytes = crate::input::read_limited(path, crate::input::MAX_POINTS_BYTES, "points file")?;
    parse_points_csv(&bytes, path)
}

/// Parses `x,y` rows from memory; `path` only names the source in errors.
pub fn parse_points_csv(bytes: &[u8], path: &Path) -> Result<Vec<DVec2>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let mut points = Vec::new();
    // Comments are skipped here, not by the reader, which would leave them
    // out of the byte offsets too.
    let rows = reader.records().filter(|r| {
        r.as_ref()
            .map_or(true, |r| !r.get(0).is_some_and(|f| f.starts_with('#')))
    });
    for (k, record) in rows.enumerate() {
        let record = record.map_err(|e| Error::invalid(path, format!("not valid CSV: {e}")))?;
        let line = record
            .position()
            .map_or(k + 1, |p| line_at(bytes, p.byte()));
        if k == 0 && record.len() == 2 && record[0].eq_ignore_ascii_case("x") {
            continue;
        }
        if record.len() != 2 {
            return Err(Error::invalid(
                path,
                format!(
                    "line {line}: expected 2 columns x,y, found {}",
                    record.len()
                ),
            ));
        }
        let coord = |s: &str| -> Result<f64> {
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(Error::invalid(
                    path,
                    format!("line {line}: '{s}' is not a finite number"),
                )),
            }
        };
        points.push(DVec2::new(coord(&record[0])?, coord(&record[1])?));
    }
    if points.is_empty() {
        return Err(Error::invalid(
            path,
            "holds no x,y rows; expected at least one point",
        ));
    }
    Ok(points)
}

/// The line of the record the reader says starts at byte `at`: the reader's
/// own line count leaves out blank lines, and its offset is where it began
/// reading, before the line ends it skipped.
fn line_at(bytes: &[u8], at: u64) -> usize {
    let mut at = (at as usize).min(bytes.len());
    while at < bytes.len() && matches!(bytes[at], b'\n' | b'\r') {
        at += 1;
    }
    1 + bytes[..at].iter().filter(|&&b| b == b'\n').count()
}
