//! Ground truth, detections and tracks as tables of per-frame rows, with readers and writers
//! for the files the field uses: PETS 2009 XML annotations, MOTChallenge CSV (`gt.txt`,
//! `det.txt`, results) and ground-plane track CSV (`frame,id,x,y` in metres).
//!
//! Frame numbers are MOTChallenge's, 1-based, everywhere in crowdtrack. PETS 2009 XML counts
//! from 0, so its frame `n` is read as frame `n + 1` (and video frame 0 is frame 1).

mod error;
mod ground_csv;
mod ground_truth;
mod mot_csv;
mod pets_xml;
mod table;

use std::path::Path;

pub use error::AnnotationError;
pub use ground_csv::{GROUND_CSV_HEADER, read_ground_csv, write_ground_csv, write_ground_row};
pub use ground_truth::{GroundAgreement, GroundDrops, compare_ground, feet_on_ground, feet_on_ground_counted};
pub use mot_csv::{read_mot_csv, write_mot_csv};
pub use pets_xml::read_pets_xml;
pub use table::{TrackRow, TrackTable};

/// The file formats crowdtrack reads tracks and annotations from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackFormat {
    /// PETS 2009 / CVML-like XML: `<frame number>` / `<object id>` / `<box h w xc yc>`.
    PetsXml,
    /// MOTChallenge CSV: `frame,id,x,y,w,h,conf[,...]`.
    MotCsv,
    /// Ground-plane tracks: `frame,id,x,y` in metres (optional header line).
    GroundCsv,
}

/// Reads `path` in whichever format it holds: XML by extension or a leading `<`, otherwise
/// CSV with four columns (ground-plane tracks) or six or more (MOTChallenge).
pub fn read_tracks(path: impl AsRef<Path>) -> Result<(TrackTable, TrackFormat), AnnotationError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| AnnotationError::Io {
        path: path.into(),
        source,
    })?;
    parse_tracks(&text, path)
}

/// [`read_tracks`] on text held in memory; `path` names it in errors and, by its extension,
/// may mark it as XML.
pub fn parse_tracks(text: &str, path: &Path) -> Result<(TrackTable, TrackFormat), AnnotationError> {
    let format = detect_format(path, text)?;
    let table = match format {
        TrackFormat::PetsXml => pets_xml::parse(text, path)?,
        TrackFormat::MotCsv => mot_csv::parse(text, path)?,
        TrackFormat::GroundCsv => ground_csv::parse(text, path)?,
    };
    Ok((table, format))
}

fn detect_format(path: &Path, text: &str) -> Result<TrackFormat, AnnotationError> {
    let is_xml_ext = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("xml"));
    if is_xml_ext || text.trim_start().starts_with('<') {
        return Ok(TrackFormat::PetsXml);
    }
    let first = text.lines().map(str::trim).find(|l| !l.is_empty());
    match first.map(|l| table::split_fields(l).len()) {
        None => Ok(TrackFormat::MotCsv), // an empty file is an empty table
        Some(4) => Ok(TrackFormat::GroundCsv),
        Some(n) if n >= 6 => Ok(TrackFormat::MotCsv),
        Some(n) => Err(AnnotationError::Malformed {
            path: path.into(),
            line: text
                .lines()
                .position(|l| !l.trim().is_empty())
                .map_or(1, |i| i as u64 + 1),
            message: format!("{n} fields: expected 4 (frame,id,x,y ground-plane tracks) or 6 or more (MOTChallenge)"),
        }),
    }
}
