//! Ground-plane tracks: `frame,id,x,y` with x and y in metres, one row per person and frame,
//! after an optional header line `frame,id,x,y`; fields separated by commas or by whitespace.

use std::io::Write;
use std::path::Path;

use super::error::AnnotationError;
use super::table::{OrderCheck, TrackRow, TrackTable, parse_frame, parse_id, parse_number, split_fields};
use crate::geometry::GroundPoint;

/// The header line [`write_ground_csv`] writes.
pub const GROUND_CSV_HEADER: &str = "frame,id,x,y";

/// Reads a ground-plane track file.
pub fn read_ground_csv(path: impl AsRef<Path>) -> Result<TrackTable, AnnotationError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| AnnotationError::Io {
        path: path.into(),
        source,
    })?;
    parse(&text, path)
}

pub(super) fn parse(text: &str, path: &Path) -> Result<TrackTable, AnnotationError> {
    let mut rows = Vec::new();
    let mut order = OrderCheck::default();
    for (index, raw) in text.lines().enumerate() {
        let line = index as u64 + 1;
        let content = raw.trim();
        if content.is_empty()
            || (rows.is_empty() && split_fields(content).join(",").eq_ignore_ascii_case(GROUND_CSV_HEADER))
        {
            continue;
        }
        let bad = |message: String| AnnotationError::Malformed {
            path: path.into(),
            line,
            message,
        };
        let fields = split_fields(content);
        if fields.len() != 4 {
            return Err(bad(format!("{} fields, expected 4 (frame,id,x,y)", fields.len())));
        }
        let frame =
            parse_frame(fields[0]).ok_or_else(|| bad(format!("frame `{}` is not a positive integer", fields[0])))?;
        let id = parse_id(fields[1]).ok_or_else(|| bad(format!("id `{}` is not an integer", fields[1])))?;
        let x = parse_number(fields[2]).ok_or_else(|| bad(format!("x `{}` is not a number", fields[2])))?;
        let y = parse_number(fields[3]).ok_or_else(|| bad(format!("y `{}` is not a number", fields[3])))?;
        order.check(path, line, frame, id)?;
        rows.push(TrackRow::with_ground(frame, id, GroundPoint::new(x, y)));
    }
    Ok(TrackTable::from_rows(rows))
}

/// Writes the header and one `frame,id,x,y` line per row that has a ground position; returns
/// how many rows had none (and were skipped) so callers can report them.
pub fn write_ground_csv(mut out: impl Write, rows: &[TrackRow]) -> std::io::Result<usize> {
    writeln!(out, "{GROUND_CSV_HEADER}")?;
    let mut skipped = 0;
    for r in rows {
        match r.ground {
            Some(g) => write_ground_row(&mut out, r.frame, r.id, g)?,
            None => skipped += 1,
        }
    }
    Ok(skipped)
}

/// One `frame,id,x,y` line, as [`write_ground_csv`] writes them (for writers that stream rows).
pub fn write_ground_row(mut out: impl Write, frame: u32, id: i64, at: GroundPoint) -> std::io::Result<()> {
    writeln!(out, "{frame},{id},{},{}", at.x, at.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_with_header() {
        let rows = vec![
            TrackRow::with_ground(1, 4, GroundPoint::new(-1.25, 3.5)),
            TrackRow::with_ground(2, 4, GroundPoint::new(0.1, 0.2)),
        ];
        let mut out = Vec::new();
        write_ground_csv(&mut out, &rows).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with("frame,id,x,y\n1,4,-1.25,3.5\n"));
        assert_eq!(parse(&text, Path::new("t.csv")).unwrap().rows(), &rows[..]);
    }

    #[test]
    fn bad_lines_are_named() {
        let e = |s: &str| parse(s, Path::new("t.csv")).unwrap_err().to_string();
        assert_eq!(
            e("frame,id,x,y\n1,1,0.5\n"),
            "t.csv:2: 3 fields, expected 4 (frame,id,x,y)"
        );
        assert_eq!(e("1,1,0.5,nan\n"), "t.csv:1: y `nan` is not a number");
        assert_eq!(
            e("2,1,0,0\n1,1,0,0\n"),
            "t.csv:2: frame 1 comes after frame 2 for id 1; frames must increase"
        );
    }
}
