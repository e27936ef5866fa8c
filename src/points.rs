//! Reading 2D point clouds (`x,y` rows) for `phpush h0`.

use std::path::Path;

use glam::DVec2;

use crate::error::{Error, Result};

/// Reads `x,y` rows. A first row of exactly `x,y` is a header; blank lines and
/// lines starting with `#` are skipped.
pub fn read_points_csv(path: &Path) -> Result<Vec<DVec2>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_points_csv(&bytes, path)
}

/// Parses `x,y` rows from memory; `path` only names the source in errors.
pub fn parse_points_csv(bytes: &[u8], path: &Path) -> Result<Vec<DVec2>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let mut points = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let record = record.map_err(|e| Error::invalid(path, format!("not valid CSV: {e}")))?;
        let line = record.position().map_or(k as u64 + 1, |p| p.line());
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
