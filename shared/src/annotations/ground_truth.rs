//! Ground-plane ground truth from image annotations: each box's bottom centre (the feet)
//! back-projected through the view's calibration, and how well two ground tables agree.

use std::collections::HashMap;

use serde::Serialize;

use super::table::{TrackRow, TrackTable};
use crate::geometry::TsaiCamera;

/// Sets every row's ground position to its box's foot point on the ground plane. Returns
/// the new table and how many rows were dropped ([`feet_on_ground_counted`] says why).
pub fn feet_on_ground(table: &TrackTable, camera: &TsaiCamera) -> (TrackTable, usize) {
    let (table, dropped) = feet_on_ground_counted(table, camera);
    (table, dropped.total())
}

/// Rows [`feet_on_ground_counted`] could not place on the ground, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct GroundDrops {
    /// Rows without an image box.
    pub no_box: usize,
    /// Boxes with a coordinate or size that is not a finite number, or a negative size.
    pub absurd_box: usize,
    /// Boxes whose foot point lies at or above the horizon (or maps to no finite point).
    pub above_horizon: usize,
}

impl GroundDrops {
    pub fn total(&self) -> usize {
        self.no_box + self.absurd_box + self.above_horizon
    }
}

/// [`feet_on_ground`], with the dropped rows counted by reason.
pub fn feet_on_ground_counted(table: &TrackTable, camera: &TsaiCamera) -> (TrackTable, GroundDrops) {
    let mut dropped = GroundDrops::default();
    let rows = table
        .rows()
        .iter()
        .filter_map(|r| {
            let Some(b) = r.bbox else {
                dropped.no_box += 1;
                return None;
            };
            if ![b.x, b.y, b.w, b.h].iter().all(|v| v.is_finite()) || b.w < 0.0 || b.h < 0.0 {
                dropped.absurd_box += 1;
                return None;
            }
            let Some(g) = camera
                .pixel_to_ground(&b.foot())
                .filter(|g| g.x.is_finite() && g.y.is_finite())
            else {
                dropped.above_horizon += 1;
                return None;
            };
            Some(TrackRow {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{BBox, GroundPoint};

    #[test]
    fn dropped_rows_are_counted_by_reason() {
        let camera =
            TsaiCamera::from_xml_file(crate::data_paths::data_file("pets2009/calibration/View_001.xml").unwrap())
                .unwrap();
        let table = TrackTable::from_rows(vec![
            TrackRow::with_box(1, 1, BBox::new(300.0, 200.0, 40.0, 100.0)),
            TrackRow::with_ground(1, 2, GroundPoint::new(1.0, 2.0)),
            TrackRow::with_box(1, 3, BBox::new(f64::NAN, 200.0, 40.0, 100.0)),
            TrackRow::with_box(1, 4, BBox::new(300.0, 200.0, 40.0, -5.0)),
            TrackRow::with_box(1, 5, BBox::new(300.0, 1e300, 40.0, 1e300)),
            // View 1 looks down at the square: image row -5000 is far above its horizon.
            TrackRow::with_box(1, 6, BBox::new(300.0, -5100.0, 40.0, 100.0)),
        ]);
        let (ground, dropped) = feet_on_ground_counted(&table, &camera);
        assert_eq!(ground.len(), 1);
        assert_eq!(
            dropped,
            GroundDrops {
                no_box: 1,
                absurd_box: 2,
                above_horizon: 2
            }
        );
        assert_eq!(feet_on_ground(&table, &camera).1, 5);
    }
}
