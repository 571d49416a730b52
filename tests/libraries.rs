//! Every algorithm library builds without the pipeline's transport: iceoryx2 is a dependency
//! of the stage binaries only (their `stage` feature), never of the libraries.

#[test]
fn algorithm_libraries_do_not_depend_on_iceoryx2() {
    for package in [
        "crowdtrack-shared",
        "detector",
        "frame-tracker",
        "crowd-sim",
        "fuser",
        "synth",
    ] {
        let out = std::process::Command::new(env!("CARGO"))
            .args([
                "tree",
                "--offline",
                "--locked",
                "-p",
                package,
                "--no-default-features",
                "-e",
                "normal",
                "--prefix",
                "none",
            ])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("cargo tree runs");
        assert!(
            out.status.success(),
            "{package}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let tree = String::from_utf8_lossy(&out.stdout);
        assert!(tree.starts_with(package), "{tree}");
        assert!(!tree.contains("iceoryx2"), "{package} pulls in iceoryx2:\n{tree}");
    }
    // The check can fail: with its stage feature a stage crate does pull iceoryx2 in.
    let out = std::process::Command::new(env!("CARGO"))
        .args([
            "tree",
            "--offline",
            "--locked",
            "-p",
            "fuser",
            "-e",
            "normal",
            "--prefix",
            "none",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(String::from_utf8_lossy(&out.stdout).contains("iceoryx2"));
}
