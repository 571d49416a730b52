//! Pipelines built into the launcher: the pipelines/ files that need nothing but the stage
//! binaries beside crowdtrack, so that `crowdtrack run multiview ...` works from any folder and
//! after the binaries are installed.

use std::path::{Path, PathBuf};

use anyhow::Context;

/// Each built-in pipeline's name (its file's stem under pipelines/) and text.
pub const BUILTIN_PIPELINES: [(&str, &str); 4] = [
    ("multiview", include_str!("../../pipelines/multiview.toml")),
    (
        "multiview-vision-only",
        include_str!("../../pipelines/multiview-vision-only.toml"),
    ),
    (
        "multiview-constant-velocity",
        include_str!("../../pipelines/multiview-constant-velocity.toml"),
    ),
    (
        "pets2009-s2l1-single-view",
        include_str!("../../pipelines/pets2009-s2l1-single-view.toml"),
    ),
];

/// The whole method, as pipelines/multiview.toml ships it.
pub const MULTIVIEW: &str = BUILTIN_PIPELINES[0].1;

/// The built-in pipeline called `name`, if there is one.
pub fn builtin_pipeline(name: &str) -> Option<&'static str> {
    BUILTIN_PIPELINES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// The pipeline file a `PIPELINE` argument names: the file itself, or, for a bare name (no `/`,
/// no extension), the built-in pipeline of that name written to `out/pipeline.toml`.
pub fn resolve_pipeline(arg: &Path, out: &Path) -> anyhow::Result<PathBuf> {
    let text = arg.to_string_lossy();
    let bare = !text.contains('/') && arg.extension().is_none();
    if !bare {
        return Ok(arg.to_path_buf());
    }
    let names: Vec<&str> = BUILTIN_PIPELINES.iter().map(|(n, _)| *n).collect();
    let builtin = builtin_pipeline(&text).with_context(|| {
        format!(
            "pipeline `{text}`: no such built-in pipeline (built in: {}); give a pipeline file's path (e.g. pipelines/multiview.toml)",
            names.join(", ")
        )
    })?;
    std::fs::create_dir_all(out).with_context(|| format!("creating --out {}", out.display()))?;
    let path = out.join("pipeline.toml");
    std::fs::write(&path, builtin).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::launcher::pipeline::Pipeline;

    #[test]
    fn built_in_pipelines_load_and_start_stages_from_beside_crowdtrack() {
        for (name, text) in BUILTIN_PIPELINES {
            let p = Pipeline::parse(text, Path::new(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(
                p.stages.iter().all(|s| s.command.starts_with("{bin_dir}/")),
                "{name}: a stage not among the binaries beside crowdtrack"
            );
        }
    }

    #[test]
    fn bare_names_are_built_in_pipelines_and_paths_are_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = resolve_pipeline(Path::new("multiview"), dir.path()).unwrap();
        assert_eq!(std::fs::read_to_string(p).unwrap(), MULTIVIEW);
        let file = Path::new("pipelines/multiview.toml");
        assert_eq!(resolve_pipeline(file, dir.path()).unwrap(), file);
        let e = resolve_pipeline(Path::new("multiveiw"), dir.path())
            .unwrap_err()
            .to_string();
        assert!(e.contains("multiview-vision-only"), "{e}");
    }
}
