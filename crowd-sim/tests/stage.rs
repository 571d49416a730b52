//! The crowd-sim stage as a process over real shared memory, fed S2.L2's ground-truth tracks
//! (metres) frame by frame: it answers every frame with samples for the next one.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crowdtrack_shared::annotations::read_mot_csv;
use crowdtrack_shared::data_paths::data_file;
use crowdtrack_shared::messages::{Stamps, TimingKind, Track};
use crowdtrack_shared::transport::{
    Inbox, Outbox, RunPrefix, SamplesStream, ServiceSettings, StreamKind, StreamServices, TimingStream, TracksStream,
    TransportPlan, open_node,
};

fn wait_for<T>(mut f: impl FnMut() -> Option<T>, what: &str) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_micros(200));
    }
}

fn run_stage(model: &str, samples: usize) {
    let gt = read_mot_csv(data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap()).unwrap();
    let prefix = RunPrefix::new(&format!("cttest_crowdsim_{model}_{}", std::process::id()).replace('-', "_")).unwrap();
    let node = open_node(&prefix, "test").unwrap();
    let plan = TransportPlan {
        stages: 1,
        max_in_flight: 2,
        frame_bytes: 0,
        frames_may_be_skipped: false,
    };
    let _services: Vec<_> = [
        StreamServices::create::<TracksStream>(&node, &prefix, None, &ServiceSettings::of(StreamKind::Tracks, &plan))
            .unwrap(),
        StreamServices::create::<SamplesStream>(&node, &prefix, None, &ServiceSettings::of(StreamKind::Samples, &plan))
            .unwrap(),
        StreamServices::create::<TimingStream>(&node, &prefix, None, &ServiceSettings::of(StreamKind::Timing, &plan))
            .unwrap(),
    ]
    .into();
    let timing = Inbox::<TimingStream>::open(&node, &prefix, None).unwrap();
    let samples_in = Inbox::<SamplesStream>::open(&node, &prefix, None).unwrap();
    let tracks_out = Outbox::<TracksStream>::open(&node, &prefix, None, 64, true, Duration::from_secs(5)).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_crowd-sim"))
        .args([
            "stage",
            "--prefix",
            prefix.as_str(),
            "--stage-name",
            "crowd-sim",
            "--model",
            model,
            "--samples",
            &samples.to_string(),
            "--fps",
            "7",
        ])
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    wait_for(
        || {
            timing
                .receive()
                .unwrap()
                .filter(|m| m.records()[0].kind == TimingKind::Ready as u16)
                .map(|_| ())
        },
        "ready",
    );
    samples_in.connect().unwrap();
    let mut frames = 0;
    for (frame, rows) in gt.frames() {
        let tracks: Vec<Track> = rows
            .iter()
            .map(|r| Track {
                id: r.id as u32,
                x: r.ground.unwrap().x,
                y: r.ground.unwrap().y,
                ..Track::default()
            })
            .collect();
        tracks_out
            .send(frame, tracks.len(), Stamps::default(), |_, out| {
                out.copy_from_slice(&tracks)
            })
            .unwrap();
        let reply = wait_for(|| samples_in.receive().unwrap(), "samples");
        let h = reply.header();
        assert_eq!(h.stream.frame, frame + 1);
        let per = if model == "none" { 0 } else { samples };
        assert_eq!(h.samples_per_pedestrian as usize, per);
        assert_eq!(reply.records().len(), h.pedestrians as usize * per);
        if per > 0 {
            // Everyone tracked in this frame has samples, near where they are.
            for t in &tracks {
                let mine: Vec<_> = reply.records().iter().filter(|s| s.pedestrian_id == t.id).collect();
                assert_eq!(mine.len(), per, "pedestrian {} in frame {frame}", t.id);
                assert!(
                    mine.iter().all(|s| (s.x - t.x).hypot(s.y - t.y) < 2.0),
                    "pedestrian {} strays",
                    t.id
                );
            }
        }
        frames += 1;
    }
    assert_eq!(frames, 436);
    tracks_out.send_end(436).unwrap();
    let end = wait_for(|| samples_in.receive().unwrap(), "end of samples");
    assert!(end.is_end());
    let finished = wait_for(
        || {
            timing
                .receive()
                .unwrap()
                .filter(|m| m.records()[0].kind == TimingKind::Finished as u16)
                .map(|m| m.records()[0])
        },
        "finished",
    );
    assert_eq!(finished.value, 436);
    assert_eq!(finished.dropped, 0);
    assert!(child.wait().unwrap().success());
    drop((end, tracks_out, samples_in, timing, _services, node));
    assert_eq!(
        crowdtrack_shared::transport::remove_run_files(&prefix),
        0,
        "shared memory left behind"
    );
}

#[test]
fn orca_stage_answers_every_s2l2_frame() {
    run_stage("orca", 20);
}

#[test]
fn none_and_constant_velocity_models_answer_too() {
    run_stage("none", 20);
    run_stage("constant-velocity", 4);
}
