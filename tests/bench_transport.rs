//! `crowdtrack bench transport` across real processes: every message arrives, the report has
//! its keys, and the run leaves no shared memory behind.

mod common;

use common::{crowdtrack, leftovers, unique_prefix};
use serde_json::Value;

#[test]
fn transport_bench_delivers_every_frame_and_reports_both_transports() {
    let prefix = unique_prefix("bench");
    let o = crowdtrack(&[
        "bench",
        "transport",
        "--views",
        "2",
        "--frames",
        "40",
        "--rate",
        "200",
        "--socket-frames",
        "20",
        "--prefix",
        &prefix,
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["frame_bytes"], 768 * 576 * 3);
    assert_eq!(r["frames_sent"], 80);
    assert_eq!(r["frames_lost"], 0);
    assert_eq!(r["small_sent"], 40);
    assert_eq!(r["small_lost"], 0);
    assert_eq!(r["socket_frames"], 20);
    for key in [
        "frame_p50_us",
        "frame_p99_us",
        "small_p50_us",
        "socket_frame_p50_us",
        "frame_write_zeroed_p50_us",
        "frame_write_uninit_p50_us",
    ] {
        assert!(r[key].as_f64().is_some_and(|v| v > 0.0), "{key}: {r}");
    }
    assert!(leftovers(&prefix).is_empty(), "{:?}", leftovers(&prefix));
}

#[test]
fn transport_bench_rejects_bad_arguments() {
    let o = crowdtrack(&["bench", "transport", "--rate", "0"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--rate"));
}
