//! Typed ports over real iceoryx2 services within one process: payloads and headers arrive
//! intact, losses are counted, and a lossless publisher facing a full queue fails in bounded
//! time instead of dropping silently.

use std::time::Duration;

use crowdtrack_shared::messages::{Stamps, Track};
use crowdtrack_shared::transport::{
    Inbox, Outbox, RunPrefix, ServiceSettings, StreamKind, StreamServices, TracksStream, TransportError, TransportPlan,
    open_node,
};

fn prefix(name: &str) -> RunPrefix {
    RunPrefix::new(&format!("cttest_ports_{name}_{}", std::process::id())).unwrap()
}

/// Removes the run's files once its ports are gone, and checks nothing else was left.
fn clean(p: &RunPrefix) {
    assert_eq!(
        crowdtrack_shared::transport::remove_run_files(p),
        0,
        "files other than iceoryx2's global_mgmt were left"
    );
    assert!(crowdtrack_shared::transport::run_files(p).is_empty());
}

fn plan(skip: bool) -> TransportPlan {
    TransportPlan {
        stages: 1,
        max_in_flight: 1,
        frame_bytes: 16,
        frames_may_be_skipped: skip,
    }
}

#[test]
fn records_and_headers_arrive_and_the_end_marker_is_seen() {
    let p = prefix("roundtrip");
    let node = open_node(&p, "test").unwrap();
    let settings = ServiceSettings::of(StreamKind::Tracks, &plan(false));
    let _svc = StreamServices::create::<TracksStream>(&node, &p, None, &settings).unwrap();
    let inbox = Inbox::<TracksStream>::open(&node, &p, None).unwrap();
    let outbox = Outbox::<TracksStream>::open(&node, &p, None, 4, true, Duration::from_secs(1)).unwrap();
    assert_eq!(outbox.subscribers(), 1);
    assert_eq!(inbox.publishers(), 1);
    let tracks = [
        Track {
            id: 3,
            x: 1.5,
            y: -2.0,
            ..Track::default()
        },
        Track {
            id: 9,
            x: 0.25,
            y: 4.0,
            ..Track::default()
        },
    ];
    // Larger than the initial slice: the memory grows.
    let many: Vec<Track> = (0..100)
        .map(|i| Track {
            id: i,
            x: i as f64,
            ..Track::default()
        })
        .collect();
    outbox
        .send(
            7,
            2,
            Stamps {
                source_ns: 11,
                ..Stamps::default()
            },
            |_, r| r.copy_from_slice(&tracks),
        )
        .unwrap();
    let m = inbox.receive().unwrap().unwrap();
    assert_eq!(m.records(), &tracks);
    let h = m.header();
    assert_eq!((h.frame, h.count, h.sequence, h.stamps.source_ns), (7, 2, 0, 11));
    assert!(h.stamps.sent_ns > 0 && m.received_ns >= h.stamps.sent_ns);
    assert_eq!(h.run, p.run_id());
    drop(m);
    outbox
        .send(8, 100, Stamps::default(), |_, r| r.copy_from_slice(&many))
        .unwrap();
    assert_eq!(inbox.receive().unwrap().unwrap().records(), &many[..]);
    outbox.send_end(8).unwrap();
    assert!(inbox.receive().unwrap().unwrap().is_end());
    assert!(inbox.ended());
    assert_eq!(inbox.lost(), 0);
    drop((inbox, outbox, _svc, node));
    clean(&p);
}

#[test]
fn a_full_lossless_queue_fails_the_send_in_bounded_time() {
    let p = prefix("lossless");
    let node = open_node(&p, "test").unwrap();
    let settings = ServiceSettings::of(StreamKind::Tracks, &plan(false));
    let _svc = StreamServices::create::<TracksStream>(&node, &p, None, &settings).unwrap();
    let inbox = Inbox::<TracksStream>::open(&node, &p, None).unwrap();
    let outbox = Outbox::<TracksStream>::open(&node, &p, None, 1, true, Duration::from_millis(100)).unwrap();
    // Until the subscriber connects (on receive), iceoryx2 would discard instead of waiting.
    inbox.connect().unwrap();
    // The queue holds max_in_flight + 2 = 3 messages; nobody reads.
    for f in 0..settings.buffer as u32 {
        outbox.send(f, 0, Stamps::default(), |_, _| {}).unwrap();
    }
    let err = outbox.send(99, 0, Stamps::default(), |_, _| {}).unwrap_err();
    assert!(matches!(err, TransportError::Undeliverable { .. }), "{err}");
    assert_eq!(outbox.undeliverable(), 1);
    // What was queued is intact and in order.
    for f in 0..settings.buffer as u32 {
        assert_eq!(inbox.receive().unwrap().unwrap().header().frame, f);
    }
    drop((inbox, outbox, _svc, node));
    clean(&p);
}

#[test]
fn overwritten_frames_are_counted_by_the_receiver() {
    use crowdtrack_shared::transport::FramesStream;
    let p = prefix("skip");
    let node = open_node(&p, "test").unwrap();
    let settings = ServiceSettings::of(StreamKind::Frames, &plan(true));
    assert!(settings.safe_overflow);
    let _svc = StreamServices::create::<FramesStream>(&node, &p, Some(0), &settings).unwrap();
    let inbox = Inbox::<FramesStream>::open(&node, &p, Some(0)).unwrap();
    let outbox = Outbox::<FramesStream>::open(&node, &p, Some(0), 16, false, Duration::from_millis(100)).unwrap();
    for f in 1..=10 {
        outbox.send(f, 16, Stamps::default(), |_, b| b.fill(f as u8)).unwrap();
    }
    let mut got = Vec::new();
    while let Some(m) = inbox.receive().unwrap() {
        assert!(m.records().iter().all(|&b| b == m.header().stream.frame as u8));
        got.push(m.header().stream.frame);
    }
    // Only the newest fit; every overwritten one is counted.
    assert_eq!(got, (11 - settings.buffer as u32..=10).collect::<Vec<_>>());
    assert_eq!(inbox.lost(), 10 - settings.buffer as u64);
    drop((inbox, outbox, _svc, node));
    clean(&p);
}

#[test]
fn a_frame_filled_in_place_arrives_whole_and_a_failed_fill_sends_nothing() {
    use crowdtrack_shared::messages::FrameHeader;
    use crowdtrack_shared::transport::FramesStream;
    let p = prefix("filled");
    let node = open_node(&p, "test").unwrap();
    let plan = TransportPlan {
        frame_bytes: 4096,
        ..plan(false)
    };
    let settings = ServiceSettings::of(StreamKind::Frames, &plan);
    let _svc = StreamServices::create::<FramesStream>(&node, &p, Some(0), &settings).unwrap();
    let inbox = Inbox::<FramesStream>::open(&node, &p, Some(0)).unwrap();
    let outbox = Outbox::<FramesStream>::open(&node, &p, Some(0), 4096, true, Duration::from_secs(1)).unwrap();
    let pixels: Vec<u8> = (0..4096).map(|i| (i % 251) as u8).collect();
    for frame in 1..=3u32 {
        // A fill that fails (a frame that does not decode) sends nothing ...
        let failed = outbox
            .send_filled(frame, 4096, Stamps::default(), |_, bytes: &mut [u8]| {
                bytes[..100].fill(7);
                Err("corrupt")
            })
            .unwrap();
        assert_eq!(failed, Err("corrupt"));
        assert!(inbox.receive().unwrap().is_none(), "a failed fill was sent");
        // ... and one that writes every byte arrives as written, header included.
        outbox
            .send_filled(
                frame,
                4096,
                Stamps::default(),
                |h: &mut FrameHeader, bytes: &mut [u8]| {
                    h.width = 64;
                    bytes.copy_from_slice(&pixels);
                    Ok::<(), &str>(())
                },
            )
            .unwrap()
            .unwrap();
        let m = inbox.receive().unwrap().unwrap();
        assert_eq!(m.header().stream.frame, frame);
        assert_eq!(m.header().width, 64);
        assert_eq!(m.records(), &pixels[..]);
    }
    assert_eq!(inbox.lost(), 0);
    drop((inbox, outbox, _svc, node));
    clean(&p);
}

#[test]
fn a_header_that_disagrees_with_its_payload_is_reported_and_delivered_empty() {
    use crowdtrack_shared::messages::Particle;
    use crowdtrack_shared::transport::ParticlesStream;
    let p = prefix("malformed");
    let node = open_node(&p, "test").unwrap();
    let settings = ServiceSettings::of(StreamKind::Particles, &plan(false));
    let _svc = StreamServices::create::<ParticlesStream>(&node, &p, Some(0), &settings).unwrap();
    let inbox = Inbox::<ParticlesStream>::open(&node, &p, Some(0)).unwrap();
    let outbox = Outbox::<ParticlesStream>::open(&node, &p, Some(0), 64, true, Duration::from_secs(1)).unwrap();
    let send = |frame, trackers, per, len: usize| {
        outbox
            .send(frame, len, Stamps::default(), |h, r| {
                (h.trackers, h.particles_per_tracker) = (trackers, per);
                r.fill(Particle::default());
            })
            .unwrap();
    };
    // A well-formed set, one claiming more particles than it carries (a consumer indexing by
    // the header would read past the payload), one claiming fewer, and a well-formed one.
    let mut got = Vec::new();
    for (frame, trackers, per, len) in [(1, 2, 5, 10), (2, 3, 10, 5), (3, 1, 1, 4), (4, 1, 4, 4)] {
        send(frame, trackers, per, len);
        let m = inbox.receive().unwrap().unwrap();
        got.push((m.header().stream.frame, m.header().trackers, m.records().len()));
    }
    assert_eq!(got, vec![(1, 2, 10), (2, 0, 0), (3, 0, 0), (4, 1, 4)]);
    assert_eq!((inbox.malformed(), inbox.lost()), (2, 2));
    drop((inbox, outbox, _svc, node));
    clean(&p);
}
