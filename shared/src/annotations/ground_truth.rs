//! Ground-plane ground truth from image annotations: each box's bottom centre (the feet)
//! back-projected through the view's calibration, and how well two ground tables agree.

use std::collections::HashMap;

use serde::Serialize;

use super::table::{TrackRow, TrackTable};
use crate::geometry::TsaiCamera;

/// Sets every row's ground position to its box's foot point on the ground plane. Returns
/// the new table and how many rows were dropped because they had no box or their foot
/// point lies at or above the horizon.
pub fn feet_on_ground(table: &TrackTable, camera: &TsaiCamera) -> (TrackTable, usize) {
    let mut dropped = 0;
    let rows = table
        .rows()
        .iter()
        .filter_map(|r| {
            let ground = r.bbox.and_then(|b| camera.pixel_to_ground(&b.foot()));
            if ground.is_none() {
                dropped += 1;
            }
            ground.map(|g| TrackRow {
                ground: Some(g),
                ..r.clone()
            })
        })
        .collect();
    (TrackTable::from_rows(rows), dropped)
}

/// Distances between two ground tables' positions for the same (frame, id).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GroundAgreement {
    /// (frame, id) pairs present in both tables.
    pub matched: usize,
    pub mean_m: f64,
    pub median_m: f64,
    pub p95_m: f64,
    pub max_m: f64,
    /// Rows with a ground position only in the first table.
    pub only_in_first: usize,
    /// Rows with a ground position only in the second table.
    pub only_in_second: usize,
}

/// Compares the ground positions of rows sharing (frame, id); rows without a ground
/// position are ignored.
pub fn compare_ground(first: &TrackTable, second: &TrackTable) -> GroundAgreement {
    let index: HashMap<(u32, i64), _> = second
        .rows()
        .iter()
        .filter_map(|r| r.ground.map(|g| ((r.frame, r.id), g)))
        .collect();
    let mut distances = Vec::new();
    let mut only_in_first = 0;
    for r in first.rows() {
        let Some(g) = r.ground else { continue };
        match index.get(&(r.frame, r.id)) {
            Some(other) => distances.push(g.distance(other)),
            None => only_in_first += 1,
        }
    }
    let with_ground_second = second.rows().iter().filter(|r| r.ground.is_some()).count();
    distances.sort_by(f64::total_cmp);
    let n = distances.len();
    let pick = |q: f64| {
        if n == 0 {
            f64::NAN
        } else {
            distances[((q * (n - 1) as f64).round() as usize).min(n - 1)]
        }
    };
    GroundAgreement {
        matched: n,
        mean_m: if n == 0 {
            f64::NAN
        } else {
            distances.iter().sum::<f64>() / n as f64
        },
        median_m: pick(0.5),
        p95_m: pick(0.95),
        max_m: distances.last().copied().unwrap_or(f64::NAN),
        only_in_first,
        only_in_second: with_ground_second - n,
    }
}
