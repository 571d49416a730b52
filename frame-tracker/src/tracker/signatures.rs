//! The colour signatures a step reports for re-identification: taken from associated targets'
//! detections that no nearer person covers.

use crowdtrack_shared::appearance::{Signature, colour_signature};

use super::pixels::{Pixels, box_of};
use crate::config::TrackerConfig;
use crate::detection::Detection;
use crate::target::Target;

/// Signatures of the associated targets' detections that no nearer person covers (a box whose
/// foot is lower in the image stands in front).
pub(super) fn collect_signatures(
    c: &TrackerConfig,
    targets: &[Target],
    dets: &[Detection],
    det_of: &[Option<usize>],
    px: &Pixels,
    out: &mut Vec<(i64, Signature)>,
) {
    for (k, t) in targets.iter().enumerate() {
        let Some(d) = det_of[k].map(|d| dets[d]) else {
            continue;
        };
        let foot = d.y + d.h;
        let area = d.w * d.h;
        let covered = |o: &[f32; 4]| o[1] + o[3] > foot && overlap_area(&box_of(&d), o) > c.signature_cover * area;
        let in_front = dets
            .iter()
            .enumerate()
            .any(|(j, o)| Some(j) != det_of[k] && covered(&box_of(o)))
            || targets
                .iter()
                .enumerate()
                .any(|(j, o)| j != k && covered(&box_of(&o.bbox())));
        if in_front {
            continue;
        }
        if let Some(s) = colour_signature(px.rgb, px.width, px.height, box_of(&d)) {
            out.push((t.id, s));
        }
    }
}

/// Area shared by boxes (x, y, w, h).
fn overlap_area(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let w = (a[0] + a[2]).min(b[0] + b[2]) - a[0].max(b[0]);
    let h = (a[1] + a[3]).min(b[1] + b[3]) - a[1].max(b[1]);
    w.max(0.0) * h.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracker::FrameTracker;
    use crate::tracker::tests::{person, pets};

    #[test]
    fn signatures_come_from_associated_people_no_one_nearer_covers() {
        let (w, h) = (768usize, 576usize);
        let mut rgb = vec![90u8; w * h * 3];
        let mut paint = |d: &Detection, top: [u8; 3], legs: [u8; 3]| {
            for y in d.y as usize..(d.y + d.h) as usize {
                for x in d.x as usize..(d.x + d.w) as usize {
                    let c = if (y as f32) < d.y + 0.53 * d.h { top } else { legs };
                    rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&c);
                }
            }
        };
        // Person 1 stands behind person 2 (whose feet are lower in the image); person 3 alone.
        let (behind, front, alone) = (person(200.0, 300.0), person(210.0, 315.0), person(500.0, 300.0));
        paint(&behind, [200, 30, 30], [20, 20, 90]);
        paint(&front, [30, 180, 40], [60, 60, 60]);
        paint(&alone, [220, 200, 40], [20, 20, 90]);
        let c = TrackerConfig {
            auto_init: false,
            ..TrackerConfig::default()
        };
        let mut tr = FrameTracker::new(c, w as u32, h as u32, pets());
        for (id, d) in [(1, behind), (2, front), (3, alone)] {
            tr.add_target(id, 1, &d);
        }
        let px = Pixels {
            rgb: &rgb,
            width: w,
            height: h,
        };
        tr.step(1, &[behind, front, alone], Some(&px), None);
        let ids: Vec<i64> = tr.signatures().iter().map(|s| s.0).collect();
        assert_eq!(ids, vec![2, 3], "the covered person has no signature");
        let own = colour_signature(&rgb, w, h, box_of(&alone)).unwrap();
        let sent = tr.signatures()[1].1;
        assert!(crowdtrack_shared::appearance::similarity(&own, &sent) > 0.999);
        // Without detections nobody is observed.
        tr.step(2, &[], Some(&px), None);
        assert!(tr.signatures().is_empty());
    }
}
