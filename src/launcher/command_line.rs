//! A stage's command line: the placeholders of a pipeline file's `command` expanded for one
//! instance, split into words by shell quoting rules.
//!
//! Placeholders in `command`: `{bin}` (this crowdtrack executable), `{bin_dir}` (its folder,
//! where `crowd-sim` and the other stage binaries are built), `{prefix}`, `{stage}`,
//! `{stage_index}`, `{view}` (name), `{view_index}`, `{views}` (comma list), `{manifest}`,
//! `{out}`, `{pipeline_dir}`, and `{common}` = `--prefix {prefix} --stage-index {stage_index}
//! --stage-name {stage} --views {views} --manifest {manifest}` plus `--view {view_index}` for
//! per-view stages, and `--shadow` for a shadow stage (`crowdtrack run --shadow`).

/// Values for the placeholders of one stage instance.
pub struct Placeholders<'a> {
    pub bin: &'a str,
    /// The folder of `bin`, where the other workspace binaries (`crowd-sim`, ...) are built.
    pub bin_dir: &'a str,
    pub prefix: &'a str,
    pub stage: &'a str,
    pub stage_index: usize,
    pub view: Option<(&'a str, usize)>,
    pub views: &'a str,
    pub manifest: &'a str,
    pub out: &'a str,
    pub pipeline_dir: &'a str,
    /// Adds `--shadow` to `{common}`.
    pub shadow: bool,
}

/// Expands the placeholders of `command` and splits it into words (shell quoting rules).
pub fn expand_command(command: &str, p: &Placeholders) -> Result<Vec<String>, String> {
    let quote = |s: &str| {
        shlex::try_quote(s)
            .map(|q| q.into_owned())
            .unwrap_or_else(|_| s.to_string())
    };
    let mut common = format!(
        "--prefix {} --stage-index {} --stage-name {} --views {} --manifest {}",
        quote(p.prefix),
        p.stage_index,
        quote(p.stage),
        quote(p.views),
        quote(p.manifest)
    );
    if let Some((_, index)) = p.view {
        common.push_str(&format!(" --view {index}"));
    }
    if p.shadow {
        common.push_str(" --shadow");
    }
    let mut s = command.replace("{common}", &common);
    for (key, value) in [
        ("{bin}", quote(p.bin)),
        ("{bin_dir}", quote(p.bin_dir)),
        ("{prefix}", quote(p.prefix)),
        ("{stage}", quote(p.stage)),
        ("{stage_index}", p.stage_index.to_string()),
        ("{views}", quote(p.views)),
        ("{manifest}", quote(p.manifest)),
        ("{out}", quote(p.out)),
        ("{pipeline_dir}", quote(p.pipeline_dir)),
    ] {
        s = s.replace(key, &value);
    }
    match p.view {
        Some((name, index)) => {
            s = s
                .replace("{view}", &quote(name))
                .replace("{view_index}", &index.to_string())
        }
        None if s.contains("{view}") || s.contains("{view_index}") => {
            return Err("{view} used in a stage that is not per_view".into());
        }
        None => {}
    }
    if let Some(start) = s.find('{').filter(|&i| s[i..].contains('}')) {
        let end = start + s[start..].find('}').unwrap();
        return Err(format!("unknown placeholder {}", &s[start..=end]));
    }
    shlex::split(&s)
        .filter(|w| !w.is_empty())
        .ok_or_else(|| "empty or unbalanced quotes".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A per-view stage's command, with a quoted path under the pipeline's folder.
    const COMMAND: &str = "{bin} stage replay-detector {common} --detections '{pipeline_dir}/d e.csv'";

    #[test]
    fn expands_commands() {
        let words = expand_command(
            COMMAND,
            &Placeholders {
                bin: "/b/crowdtrack",
                bin_dir: "/b",
                prefix: "ct_1",
                stage: "detector-View_001",
                stage_index: 0,
                view: Some(("View_001", 0)),
                views: "View_001,View_002",
                manifest: "/p/seq/sequence.toml",
                out: "/o",
                pipeline_dir: "/p",
                shadow: false,
            },
        )
        .unwrap();
        assert_eq!(words[0], "/b/crowdtrack");
        assert!(
            words.contains(&"--view".to_string()) && words.contains(&"/p/d e.csv".to_string()),
            "{words:?}"
        );
    }

    #[test]
    fn placeholders_that_cannot_be_expanded_are_named() {
        let ph = Placeholders {
            bin: "b",
            bin_dir: ".",
            prefix: "p",
            stage: "s",
            stage_index: 0,
            view: None,
            views: "",
            manifest: "m",
            out: "o",
            pipeline_dir: "d",
            shadow: false,
        };
        assert!(expand_command(COMMAND, &ph).is_ok());
        assert!(expand_command("x {view}", &ph).unwrap_err().contains("not per_view"));
        assert!(expand_command("x {nope}", &ph).unwrap_err().contains("{nope}"));
    }
}
