//! Rendering against its own ground truth: boxes enclose their figures, hidden people are
//! marked hidden, and the same seed writes the same bytes.

use std::path::Path;

use crowdtrack_shared::annotations::read_mot_csv;
use crowdtrack_shared::sequence::SequenceManifest;
use synth::appearance::appearance;
use synth::background::Surroundings;
use synth::cameras::{RingSpec, ring};
use synth::render::{FrameScratch, SensorOptions, ViewRenderer};
use synth::scene::{Occluder, OccluderKind};
use synth::sequence::{SequenceSpec, write_sequence};
use synth::trajectory::{Area, GroundPose, PersonTrack, Trajectories};

fn standing(id: i64, x: f64, y: f64, frames: usize) -> PersonTrack {
    PersonTrack {
        id,
        first_frame: 1,
        poses: (0..frames)
            .map(|k| GroundPose {
                x: x + 0.1 * k as f64,
                y,
                heading: 0.0,
                phase: k as f64,
                speed: 0.7,
            })
            .collect(),
    }
}

fn one_camera(area: Area) -> synth::render::ViewRenderer {
    let cams = ring(&RingSpec {
        count: 1,
        area,
        distance_m: 12.0,
        height_m: 5.0,
        tilt_deg: None,
        width: 320,
        height: 240,
    })
    .unwrap();
    // The camera stands at 45 degrees: (8.49, 8.49). A wide post between it and (-2, -2).
    let wall = Occluder {
        x: 3.0,
        y: 3.0,
        kind: OccluderKind::Post {
            height: 6.0,
            radius: 0.9,
        },
    };
    let world = Surroundings::new(&area, &cams);
    ViewRenderer::new(cams[0].clone(), 0, &area, &world, &[wall], 5)
}

#[test]
fn boxes_enclose_figures_and_hidden_people_are_marked_hidden() {
    let area = Area::square(10.0);
    let r = one_camera(area);
    let t = Trajectories {
        frames: 3,
        fps: 7.0,
        people: vec![
            standing(1, -3.0, 2.0, 3),
            standing(2, 2.0, -3.0, 3),
            standing(3, -2.3, -2.0, 3),
        ],
    };
    let looks: Vec<_> = t.people.iter().map(|p| appearance(5, p.id)).collect();
    let mut scratch = FrameScratch::default();
    let sensor = SensorOptions { noise: 0.0, blur: 0 };
    for frame in 1..=3 {
        let mut boxes = Vec::new();
        r.render(frame, &t, &looks, &sensor, &mut scratch, &mut boxes);
        let canvas = scratch.canvas().unwrap();
        assert_eq!(boxes.len(), 3, "all three reach into the image");
        for (k, b) in boxes.iter().enumerate() {
            let tag = k as u32 + 1;
            let mut seen = 0;
            for (i, &id) in canvas.ids.iter().enumerate() {
                if id == tag {
                    let (x, y) = ((i % canvas.width) as i32, (i / canvas.width) as i32);
                    assert!(x >= b.rect.x0 && x < b.rect.x1 && y >= b.rect.y0 && y < b.rect.y1);
                    seen += 1;
                }
            }
            assert_eq!(seen, b.visible_pixels);
        }
        let by_id = |id: i64| boxes.iter().find(|b| b.id == id).unwrap();
        // Persons 1 and 2 stand in the open; person 3 stands behind the post.
        assert!(by_id(1).visibility() > 0.97, "{:?}", by_id(1));
        assert!(by_id(2).visibility() > 0.97, "{:?}", by_id(2));
        assert_eq!(by_id(3).visible_pixels, 0, "{:?}", by_id(3));
        assert!(by_id(3).figure_pixels > 100, "{:?}", by_id(3));
        // A figure is about as tall as its person: 1.6-1.9 m at 13-16 m.
        let h = by_id(1).rect.height();
        assert!((25..110).contains(&h), "{h}");
        assert!(by_id(1).rect.height() > 2 * by_id(1).rect.width());
    }
}

fn all_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((
                    p.strip_prefix(dir).unwrap().display().to_string(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

fn spec(seed: u64) -> SequenceSpec {
    let area = Area::square(10.0);
    let cameras = ring(&RingSpec {
        count: 2,
        area,
        distance_m: 12.0,
        height_m: 6.0,
        tilt_deg: None,
        width: 256,
        height: 192,
    })
    .unwrap();
    let trajectories = synth::trajectory::simulate_crowd(
        &synth::trajectory::CrowdSpec {
            count: 6,
            area,
            frames: 4,
            fps: 7.0,
            seed,
        },
        &[],
    )
    .unwrap();
    SequenceSpec {
        name: "det".into(),
        cameras,
        trajectories,
        area,
        occluders: synth::scene::place_occluders(&area, 2, seed),
        seed,
        sensor: SensorOptions::default(),
        jpeg_quality: 90,
        provenance: vec!["test".into()],
    }
}

#[test]
fn the_same_seed_writes_the_same_bytes_and_the_sequence_reads_back() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    let s1 = write_sequence(&spec(4), a.path(), &|_| {}).unwrap();
    write_sequence(&spec(4), b.path(), &|_| {}).unwrap();
    write_sequence(&spec(5), c.path(), &|_| {}).unwrap();
    let (fa, fb, fc) = (all_files(a.path()), all_files(b.path()), all_files(c.path()));
    assert_eq!(
        fa.len(),
        2 * (4 + 2) + 2,
        "{:?}",
        fa.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert!(fa == fb, "same seed, same bytes");
    let differing = fa.iter().zip(&fc).filter(|(x, y)| x.1 != y.1).count();
    assert!(differing >= 8, "another seed, other frames: {differing}");
    let m = SequenceManifest::load(a.path().join("sequence.toml")).unwrap();
    assert_eq!((m.first_frame, m.last_frame, m.views.len()), (1, 4, 2));
    let gt = read_mot_csv(a.path().join("View_001/gt.txt")).unwrap();
    assert_eq!(gt.len(), s1.views[0].boxes);
    assert!(
        gt.rows()
            .iter()
            .all(|r| r.visibility.is_some_and(|v| (0.0..=1.0).contains(&v)))
    );
    assert_eq!(s1.ground_rows, 6 * 4);
}
