//! Writing a synthetic sequence: the folder layout every crowdtrack command reads.
//!
//! ```text
//! DIR/sequence.toml                 manifest (views, frame range, ground truth)
//! DIR/ground_truth.csv              frame,id,x,y (metres): where every person stands
//! DIR/<view>/calibration.xml        PETS 2009 Tsai calibration
//! DIR/<view>/img/000001.jpg ...     frames
//! DIR/<view>/gt.txt                 MOT17: frame,id,x,y,w,h,consider,class,visibility
//! ```

use std::io::Write;
use std::path::Path;

use crowdtrack_shared::annotations::{TrackRow, write_ground_csv};
use crowdtrack_shared::geometry::{GroundPoint, TsaiCamera};
use image::ExtendedColorType;
use image::codecs::jpeg::JpegEncoder;
use rayon::prelude::*;

use crate::SynthError;
use crate::appearance::{Appearance, appearance};
use crate::background::Surroundings;
use crate::cameras::check_sees;
use crate::render::{FrameScratch, SensorOptions, ViewBox, ViewRenderer};
use crate::scene::{Area, Occluder};
use crate::trajectory::Trajectories;

/// Everything that defines a synthetic sequence.
pub struct SequenceSpec {
    pub name: String,
    pub cameras: Vec<TsaiCamera>,
    pub trajectories: Trajectories,
    pub area: Area,
    pub occluders: Vec<Occluder>,
    pub seed: u64,
    pub sensor: SensorOptions,
    pub jpeg_quality: u8,
    /// Lines written at the top of the manifest as comments (how it was made).
    pub provenance: Vec<String>,
}

/// What was written for one view.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewSummary {
    pub name: String,
    /// Ground-truth rows (people whose figure reaches into the image).
    pub boxes: usize,
    /// Rows with visibility at least 0.5.
    pub half_visible: usize,
    /// Rows with nothing visible (fully occluded or only outside the image).
    pub hidden: usize,
    pub mean_visibility: f64,
}

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct SequenceSummary {
    pub frames: u32,
    pub people: usize,
    pub ground_rows: usize,
    pub views: Vec<ViewSummary>,
}

/// Renders and writes the sequence to `out`; `progress(n)` is called as frames finish.
pub fn write_sequence(
    spec: &SequenceSpec,
    out: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<SequenceSummary, SynthError> {
    let positions: Vec<[f64; 2]> = spec.trajectories.positions().collect();
    for c in &spec.cameras {
        check_sees(c, &positions)?;
    }
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| SynthError::Io { path, source }
    };
    let names = view_names(&spec.cameras);
    for n in &names {
        let img = out.join(n).join("img");
        std::fs::create_dir_all(&img).map_err(io(&img))?;
    }
    let looks: Vec<Appearance> = spec
        .trajectories
        .people
        .iter()
        .map(|p| appearance(spec.seed, p.id))
        .collect();
    let world = Surroundings::new(&spec.area, &spec.cameras);
    let renderers: Vec<ViewRenderer> = spec
        .cameras
        .iter()
        .enumerate()
        .map(|(k, c)| ViewRenderer::new(c.clone(), k, &spec.area, &world, &spec.occluders, spec.seed))
        .collect();
    let frames = spec.trajectories.frames;
    let jobs: Vec<(usize, u32)> = (0..renderers.len())
        .flat_map(|v| (1..=frames).map(move |f| (v, f)))
        .collect();
    let results: Vec<Result<Vec<ViewBox>, SynthError>> = jobs
        .par_iter()
        .map_init(
            || (FrameScratch::default(), Vec::new()),
            |(scratch, jpeg), &(v, f)| {
                let r = &renderers[v];
                let mut boxes = Vec::new();
                let rgb = r.render(f, &spec.trajectories, &looks, &spec.sensor, scratch, &mut boxes);
                let path = out.join(&names[v]).join("img").join(format!("{f:06}.jpg"));
                jpeg.clear();
                JpegEncoder::new_with_quality(&mut *jpeg, spec.jpeg_quality)
                    .encode(rgb, r.width() as u32, r.height() as u32, ExtendedColorType::Rgb8)
                    .map_err(|e| SynthError::Encode {
                        path: path.clone(),
                        message: e.to_string(),
                    })?;
                std::fs::write(&path, &jpeg).map_err(io(&path))?;
                progress(1);
                Ok(boxes)
            },
        )
        .collect();
    let mut per_view: Vec<Vec<(u32, ViewBox)>> = vec![Vec::new(); renderers.len()];
    for ((v, f), r) in jobs.iter().zip(results) {
        per_view[*v].extend(r?.into_iter().map(|b| (*f, b)));
    }
    let mut views = Vec::new();
    for (v, rows) in per_view.iter_mut().enumerate() {
        rows.sort_by_key(|(f, b)| (*f, b.id));
        let dir = out.join(&names[v]);
        let gt = dir.join("gt.txt");
        let mut text = String::with_capacity(rows.len() * 40);
        for (f, b) in rows.iter() {
            use std::fmt::Write as _;
            let r = b.rect;
            let _ = writeln!(
                text,
                "{f},{},{},{},{},{},1,1,{:.4}",
                b.id,
                r.x0,
                r.y0,
                r.width(),
                r.height(),
                b.visibility()
            );
        }
        std::fs::write(&gt, text).map_err(io(&gt))?;
        let calib = dir.join("calibration.xml");
        let mut cam = spec.cameras[v].clone();
        cam.name = names[v].clone();
        std::fs::write(&calib, cam.to_xml()).map_err(io(&calib))?;
        let n = rows.len();
        views.push(ViewSummary {
            name: names[v].clone(),
            boxes: n,
            half_visible: rows.iter().filter(|(_, b)| b.visibility() >= 0.5).count(),
            hidden: rows.iter().filter(|(_, b)| b.visible_pixels == 0).count(),
            mean_visibility: if n == 0 {
                0.0
            } else {
                rows.iter().map(|(_, b)| b.visibility()).sum::<f64>() / n as f64
            },
        });
    }
    let mut ground: Vec<TrackRow> = Vec::new();
    for f in 1..=frames {
        let mut here: Vec<TrackRow> = spec
            .trajectories
            .at(f)
            .map(|(k, g)| TrackRow::with_ground(f, spec.trajectories.people[k].id, GroundPoint::new(g.x, g.y)))
            .collect();
        here.sort_by_key(|r| r.id);
        ground.extend(here);
    }
    let gpath = out.join("ground_truth.csv");
    let mut file = std::io::BufWriter::new(std::fs::File::create(&gpath).map_err(io(&gpath))?);
    write_ground_csv(&mut file, &ground).map_err(io(&gpath))?;
    file.flush().map_err(io(&gpath))?;
    let manifest = out.join("sequence.toml");
    std::fs::write(&manifest, manifest_text(spec, &names)).map_err(io(&manifest))?;
    Ok(SequenceSummary {
        frames,
        people: spec.trajectories.num_ids(),
        ground_rows: ground.len(),
        views,
    })
}

/// View folder names: the cameras' names, made unique and safe for paths.
fn view_names(cameras: &[TsaiCamera]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for (k, c) in cameras.iter().enumerate() {
        let mut n: String = c
            .name
            .chars()
            .map(|ch| {
                if ch.is_ascii_alphanumeric() || ch == '_' || ch == '-' {
                    ch
                } else {
                    '_'
                }
            })
            .collect();
        if n.is_empty() || names.contains(&n) {
            n = format!("View_{:03}", k + 1);
        }
        names.push(n);
    }
    names
}

/// How far the manifest's `area` reaches beyond the area people walk in, metres.
pub const AREA_MARGIN_M: f64 = 1.0;

fn manifest_text(spec: &SequenceSpec, names: &[String]) -> String {
    let mut s = String::new();
    for line in &spec.provenance {
        s.push_str(&format!("# {line}\n"));
    }
    s.push_str(&format!(
        "name = {}\nfps = {:?}\nfirst_frame = 1\nlast_frame = {}\npedestrian_radius_m = 0.5\nground_truth = \"ground_truth.csv\"\n",
        toml_string(&spec.name),
        spec.trajectories.fps,
        spec.trajectories.frames
    ));
    // The ground people walk on, with a margin of a metre: the region tracked and annotated.
    let a = &spec.area;
    s.push_str(&format!(
        "area = [{:.2}, {:.2}, {:.2}, {:.2}]\n",
        a.x0 - AREA_MARGIN_M,
        a.y0 - AREA_MARGIN_M,
        a.x1 + AREA_MARGIN_M,
        a.y1 + AREA_MARGIN_M
    ));
    for n in names {
        s.push_str(&format!(
            "\n[[views]]\nname = \"{n}\"\nframes = \"{n}/img\"\npattern = \"{{frame:06}}.jpg\"\ncalibration = \"{n}/calibration.xml\"\nannotations = \"{n}/gt.txt\"\n"
        ));
    }
    s
}

fn toml_string(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The default output folder name for a sequence.
pub fn default_name(out: &Path) -> String {
    out.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "synthetic".into())
}
