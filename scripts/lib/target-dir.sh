# Sourced by the scripts that run built binaries: `cargo_target_dir` prints where cargo puts its
# builds (honouring CARGO_TARGET_DIR and build.target-dir), and `$release` is its release folder.
cargo_target_dir() {
  cargo metadata --format-version 1 --no-deps --locked \
    --manifest-path "$(dirname "${BASH_SOURCE[0]}")/../../Cargo.toml" | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p'
}
release="$(cargo_target_dir)/release"
