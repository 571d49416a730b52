//! The `crowd-sim` command as a user runs it.

use std::process::Command;

fn crowd_sim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_crowd-sim"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn scenario_csv_reproduces_rvo2_and_bench_reports_ms_per_step() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("blocks.csv");
    let o = crowd_sim(&[
        "scenario",
        "blocks",
        "--agents",
        "100",
        "--steps",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ours = std::fs::read_to_string(&out).unwrap();
    let reference =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/rvo2/blocks.csv")).unwrap();
    let parse = |l: &str| -> (String, f32, f32) {
        let f: Vec<&str> = l.split(',').collect();
        (
            format!("{},{}", f[0], f[1]),
            f[2].parse().unwrap(),
            f[3].parse().unwrap(),
        )
    };
    let ours: Vec<_> = ours.lines().skip(1).map(parse).collect();
    let reference: Vec<_> = reference.lines().skip(1).take(ours.len()).map(parse).collect();
    assert_eq!(ours.len(), 101 * 100);
    for (a, b) in ours.iter().zip(&reference) {
        assert_eq!(a.0, b.0);
        assert!((a.1 - b.1).abs() < 1e-3 && (a.2 - b.2).abs() < 1e-3, "{a:?} vs {b:?}");
    }
    let o = crowd_sim(&[
        "bench",
        "--scenario",
        "circle",
        "--agents",
        "300",
        "--steps",
        "5",
        "--threads",
        "2",
        "--json",
    ]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["agents"], 300);
    assert!(v["ms_per_step"].as_f64().unwrap() > 0.0);
}
