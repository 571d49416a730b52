//! MOTChallenge CSV: `frame,id,x,y,w,h,conf` followed by, in 10-column files (MOT15 and
//! detections), world `x,y,z` (`-1` when absent; PETS09 `gt.txt` has metres there) or, in
//! 9-column files (MOT16/17 ground truth), `class,visibility`. The 3D layout writes `-1` for the
//! whole box and the position in world `x,y`: such rows have no box, only a ground position.
//! Fields are separated by commas or, as in many published results, by whitespace (as
//! py-motmetrics reads them).

use std::io::Write;
use std::path::Path;

use super::error::AnnotationError;
use super::table::{OrderCheck, TrackRow, TrackTable, parse_frame, parse_id, parse_number, split_fields};
use crate::geometry::{BBox, GroundPoint};

/// Reads a MOTChallenge CSV file (`gt.txt`, `det.txt` or tracker results).
pub fn read_mot_csv(path: impl AsRef<Path>) -> Result<TrackTable, AnnotationError> {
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
        let record = split_fields(raw.trim());
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        let bad = |message: String| AnnotationError::Malformed {
            path: path.into(),
            line,
            message,
        };
        if record.len() < 6 {
            return Err(bad(format!(
                "{} fields, expected at least 6 (frame,id,x,y,w,h)",
                record.len()
            )));
        }
        let frame =
            parse_frame(record[0]).ok_or_else(|| bad(format!("frame `{}` is not a positive integer", record[0])))?;
        let id = parse_id(record[1]).ok_or_else(|| bad(format!("id `{}` is not an integer", record[1])))?;
        let num = |i: usize, name: &str| {
            parse_number(record[i]).ok_or_else(|| bad(format!("{name} `{}` is not a number", record[i])))
        };
        let (x, y, w, h) = (num(2, "x")?, num(3, "y")?, num(4, "width")?, num(5, "height")?);
        // The 3D layout (MOT15 3D, PETS09 ground truth in metres) writes -1 for the whole box.
        let bbox = if (x, y, w, h) == (-1.0, -1.0, -1.0, -1.0) && record.len() >= 9 {
            None
        } else if w < 0.0 || h < 0.0 {
            return Err(bad(format!("negative box size {w}x{h}")));
        } else {
            Some(BBox::new(x, y, w, h))
        };
        let confidence = if record.len() > 6 { num(6, "confidence")? } else { 1.0 };
        let mut row = TrackRow {
            frame,
            id,
            bbox,
            ground: None,
            confidence,
            class: None,
            visibility: None,
        };
        match record.len() {
            9 if bbox.is_some() => {
                let class = num(7, "class")?;
                row.class = Some(class as i32);
                row.visibility = Some(num(8, "visibility")?);
            }
            n if n >= 9 => {
                let (wx, wy) = (num(7, "world x")?, num(8, "world y")?);
                if (wx, wy) != (-1.0, -1.0) {
                    row.ground = Some(GroundPoint::new(wx, wy));
                } else if bbox.is_none() {
                    return Err(bad("neither a box nor a world position (all -1)".into()));
                }
            }
            _ => {}
        }
        order.check(path, line, frame, id)?;
        rows.push(row);
    }
    Ok(TrackTable::from_rows(rows))
}

/// Writes rows as MOTChallenge results, `frame,id,x,y,w,h,conf,wx,wy,wz` with world
/// coordinates (metres) where a row has a ground position and `-1` otherwise. Rows without a
/// box are skipped; the number skipped is returned so callers can report it.
pub fn write_mot_csv(mut out: impl Write, rows: &[TrackRow]) -> std::io::Result<usize> {
    let mut skipped = 0;
    for r in rows {
        let Some(b) = r.bbox else {
            skipped += 1;
            continue;
        };
        match r.ground {
            Some(g) => writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},0",
                r.frame, r.id, b.x, b.y, b.w, b.h, r.confidence, g.x, g.y
            )?,
            None => writeln!(
                out,
                "{},{},{},{},{},{},{},-1,-1,-1",
                r.frame, r.id, b.x, b.y, b.w, b.h, r.confidence
            )?,
        }
    }
    Ok(skipped)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(text: &str) -> Result<TrackTable, AnnotationError> {
        parse(text, Path::new("gt.txt"))
    }

    #[test]
    fn reads_the_three_layouts() {
        let t =
            parse_str("1,1,18,152,20.4,64,1,-7.5,5.8,0\n1,2,5,6,7,8,1,-1,-1,-1\n2,1,1,2,3,4\n3,1,1,2,3,4,1,1,0.75\n")
                .unwrap();
        let rows = t.rows();
        assert_eq!(rows[0].ground, Some(GroundPoint::new(-7.5, 5.8)));
        assert_eq!(rows[0].bbox, Some(BBox::new(18.0, 152.0, 20.4, 64.0)));
        assert_eq!(rows[1].ground, None);
        assert_eq!(rows[2].confidence, 1.0);
        assert_eq!((rows[3].class, rows[3].visibility), (Some(1), Some(0.75)));
    }

    #[test]
    fn whitespace_separated_files_read_as_comma_separated_ones() {
        let commas = parse_str("1,1,18,152,20.4,64,1,-7.5,5.8,0\n2,3,1,2,3,4,0.5,-1,-1,-1\n").unwrap();
        let spaces = parse_str("1 1 18 152 20.4 64 1 -7.5 5.8 0\n2\t3  1 2 3 4 0.5 -1 -1 -1\n").unwrap();
        assert_eq!(spaces, commas);
        assert_eq!(
            parse_str("1, 1, 18, 152, 20.4, 64\n").unwrap().rows()[0].bbox,
            Some(BBox::new(18.0, 152.0, 20.4, 64.0))
        );
    }

    #[test]
    fn the_3d_layout_gives_ground_positions_without_boxes() {
        let t = parse_str("1,4,-1,-1,-1,-1,1,2.5,-3.25,0\n2 4 -1 -1 -1 -1 1 2.75 -3.5 0\n").unwrap();
        let rows = t.rows();
        assert_eq!(
            (rows[0].bbox, rows[0].ground),
            (None, Some(GroundPoint::new(2.5, -3.25)))
        );
        assert_eq!(rows[1].ground, Some(GroundPoint::new(2.75, -3.5)));
        assert!(t.has_ground() && !t.has_boxes());
        let e = parse_str("1,4,-1,-1,-1,-1,1,-1,-1,-1\n").unwrap_err().to_string();
        assert_eq!(e, "gt.txt:1: neither a box nor a world position (all -1)");
        // Without world columns a -1 box is just a bad box.
        let e = parse_str("1,4,-1,-1,-1,-1,1\n").unwrap_err().to_string();
        assert_eq!(e, "gt.txt:1: negative box size -1x-1");
        let e = parse_str("1,4,,2,3,4\n").unwrap_err().to_string();
        assert_eq!(e, "gt.txt:1: x `` is not a number");
    }

    #[test]
    fn files_sorted_by_id_are_accepted_and_sorted_by_frame() {
        let t = parse_str("1,1,0,0,1,1\n2,1,0,0,1,1\n1,2,0,0,1,1\n2,2,0,0,1,1\n").unwrap();
        let order: Vec<_> = t.rows().iter().map(|r| (r.frame, r.id)).collect();
        assert_eq!(order, [(1, 1), (1, 2), (2, 1), (2, 2)]);
        assert_eq!(t.frame(2).len(), 2);
        assert_eq!(t.frame(3).len(), 0);
    }

    #[test]
    fn bad_rows_name_the_line() {
        let e = |s: &str| parse_str(s).unwrap_err().to_string();
        assert_eq!(e("1,1,0,0,1,1\n2,1,0,zero,1,1\n"), "gt.txt:2: y `zero` is not a number");
        assert_eq!(
            e("1,1,0,0,1\n"),
            "gt.txt:1: 5 fields, expected at least 6 (frame,id,x,y,w,h)"
        );
        assert_eq!(e("0,1,0,0,1,1\n"), "gt.txt:1: frame `0` is not a positive integer");
        assert_eq!(
            e("3,1,0,0,1,1\n2,1,0,0,1,1\n"),
            "gt.txt:2: frame 2 comes after frame 3 for id 1; frames must increase"
        );
        assert_eq!(
            e("3,1,0,0,1,1\n3,1,0,0,1,1\n"),
            "gt.txt:2: id 1 appears twice in frame 3"
        );
        assert_eq!(e("1,1,0,0,-1,1\n"), "gt.txt:1: negative box size -1x1");
        // Anonymous detections (id -1) may share a frame.
        assert_eq!(parse_str("1,-1,0,0,1,1,0.9\n1,-1,5,5,1,1,0.8\n").unwrap().len(), 2);
    }

    #[test]
    fn written_results_read_back_identically() {
        let t = parse_str("1,3,10.5,20.25,30,60,0.5,-1,-1,-1\n2,3,11,21,30,60,1,1.5,-2.25,0\n").unwrap();
        let mut out = Vec::new();
        assert_eq!(write_mot_csv(&mut out, t.rows()).unwrap(), 0);
        assert_eq!(parse_str(std::str::from_utf8(&out).unwrap()).unwrap(), t);
    }
}
