//! Every parser of shared fed damaged copies of the real files in data/ (and a real
//! S2.L1 frame): each answers with a value or an error naming the file, never a panic. Bounded
//! for CI; `CROWDTRACK_MUTATIONS=20000 cargo test --release -p crowdtrack-shared --test
//! mutated_inputs` is the longer run docs/reliability.md reports.

use std::path::{Path, PathBuf};

use crowdtrack_shared::annotations::{read_ground_csv, read_mot_csv, read_tracks};
use crowdtrack_shared::data_paths::{cache_dir, data_file};
use crowdtrack_shared::geometry::TsaiCamera;
use crowdtrack_shared::mutate::cases;
use crowdtrack_shared::sequence::{SequenceManifest, decode_frame_into, frame_dimensions};

/// [`crowdtrack_shared::mutate::survive`] in a fresh folder; fails the test on any failure.
fn survive(name: &str, original: &[u8], n: usize, seed: u64, parse: impl Fn(&Path) -> Result<(), String>) {
    let dir = tempfile::tempdir().unwrap();
    match crowdtrack_shared::mutate::survive(dir.path(), name, original, n, seed, parse) {
        Ok(s) => eprintln!(
            "{name}: {n} damaged copies, {} refused with the file named, {} accepted",
            s.refused, s.accepted
        ),
        Err(e) => panic!("{e}"),
    }
}

fn real(rel: &str) -> Vec<u8> {
    std::fs::read(data_file(rel).unwrap()).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

#[test]
fn pets_xml_annotations() {
    let original = real("pets2009/annotations/PETS2009-S2L1-cropped.xml");
    survive("annotations.xml", &original, cases(60), 1, |p| {
        read_tracks(p).map(|_| ()).map_err(|e| e.to_string())
    });
}

#[test]
fn motchallenge_csv() {
    let original = real("motmetrics/TUD-Campus/gt.txt");
    survive("gt.txt", &original, cases(400), 2, |p| {
        read_mot_csv(p).map(|_| ()).map_err(|e| e.to_string())
    });
    let original = real("pets2009/mot/PETS09-S2L2/det/det.txt");
    survive("det.txt", &original, cases(40), 3, |p| {
        read_tracks(p).map(|_| ()).map_err(|e| e.to_string())
    });
}

#[test]
fn ground_csv() {
    // A ground-plane table as `crowdtrack ground-truth` and the launcher write it.
    let table = read_tracks(data_file("motmetrics/TUD-Campus/gt.txt").unwrap())
        .unwrap()
        .0;
    let mut text = String::from("frame,id,x,y\n");
    for r in table.rows().iter().take(400) {
        let b = r.bbox.unwrap();
        text.push_str(&format!("{},{},{:.3},{:.3}\n", r.frame, r.id, b.x / 100.0, b.y / 100.0));
    }
    survive("tracks.csv", text.as_bytes(), cases(400), 4, |p| {
        read_ground_csv(p).map(|_| ()).map_err(|e| e.to_string())
    });
}

#[test]
fn calibration_xml() {
    let original = real("pets2009/calibration/View_001.xml");
    survive("View_001.xml", &original, cases(1500), 5, |p| {
        TsaiCamera::from_xml_file(p).map(|_| ()).map_err(|e| e.to_string())
    });
}

#[test]
fn sequence_manifest() {
    let data = data_file("pets2009").unwrap();
    let text = format!(
        "name = \"PETS09-S2L1\"\nfps = 7.0\nfirst_frame = 1\nlast_frame = 795\npedestrian_radius_m = 0.5\n\
         area = [-14.0, -10.0, 12.0, 12.0]\n\n[[views]]\nname = \"View_001\"\nframes = \"img\"\n\
         pattern = \"{{frame:06}}.jpg\"\ncalibration = \"{}\"\nannotations = \"{}\"\n",
        data.join("calibration/View_001.xml").display(),
        data.join("annotations/PETS2009-S2L1.xml").display()
    );
    SequenceManifest::parse(&text, Path::new("sequence.toml")).unwrap();
    survive("sequence.toml", text.as_bytes(), cases(1500), 6, |p| {
        SequenceManifest::load(p).map(|_| ()).map_err(|e| e.to_string())
    });
}

#[test]
fn jpeg_frames() {
    let frame: PathBuf = cache_dir().join("pets2009-s2l1/View_001/img/000001.jpg");
    let original =
        std::fs::read(&frame).unwrap_or_else(|e| panic!("{}: {e} (run scripts/get-pets2009-s2l1.sh)", frame.display()));
    let mut rgb = vec![0u8; 768 * 576 * 3];
    let rgb = std::cell::RefCell::new(rgb.as_mut_slice());
    survive("000001.jpg", &original, cases(150), 7, |p| {
        let (w, h) = frame_dimensions(p).map_err(|e| e.to_string())?;
        if (w, h) != (768, 576) {
            return Err(format!("{} is {w}x{h}", p.display()));
        }
        decode_frame_into(p, w, h, &mut rgb.borrow_mut())
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
}
