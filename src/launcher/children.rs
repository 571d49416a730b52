//! Stage processes: started with their output going to a log file, watched for exits, and
//! stopped with SIGTERM then SIGKILL.

use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;

/// One running stage instance.
pub struct StageProcess {
    pub name: String,
    pub log: PathBuf,
    child: Child,
    pub exit: Option<ExitStatus>,
    /// Whether an unexpected exit has been reported already.
    pub reported: bool,
}

impl StageProcess {
    /// Starts `argv` `nice` steps nicer than the launcher (as `nice -n`; 0: as the launcher),
    /// with stdin closed and stdout/stderr appended to `log`.
    pub fn spawn(name: &str, argv: &[String], log: &Path, nice: i32) -> anyhow::Result<StageProcess> {
        let out = File::create(log).with_context(|| format!("creating {}", log.display()))?;
        let err = out.try_clone()?;
        let mut command = Command::new(&argv[0]);
        command.args(&argv[1..]).stdin(Stdio::null()).stdout(out).stderr(err);
        if nice != 0 {
            // Before exec, so that every thread the stage starts inherits it (Linux's niceness
            // is per thread). nice(2) adds to the current value and caps it at 19, so a positive
            // step never needs privilege; -1 is also a valid result, told apart by errno.
            // SAFETY: errno and nice are async-signal-safe (a thread-local and one system call).
            unsafe {
                command.pre_exec(move || {
                    *libc::__errno_location() = 0;
                    if libc::nice(nice) == -1 && *libc::__errno_location() != 0 {
                        Err(std::io::Error::last_os_error())
                    } else {
                        Ok(())
                    }
                });
            }
        }
        let child = command
            .spawn()
            .with_context(|| format!("stage `{name}`: cannot start `{}` with nice {nice}", argv.join(" ")))?;
        Ok(StageProcess {
            name: name.into(),
            log: log.into(),
            child,
            exit: None,
            reported: false,
        })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Polls for exit; returns the status the first time it is seen.
    pub fn poll(&mut self) -> Option<ExitStatus> {
        if self.exit.is_some() {
            return None;
        }
        match self.child.try_wait() {
            Ok(Some(status)) => {
                self.exit = Some(status);
                Some(status)
            }
            _ => None,
        }
    }

    fn signal(&self, sig: i32) {
        if self.exit.is_none() {
            // SAFETY: kill has no memory preconditions; the pid is our own unreaped child.
            unsafe { libc::kill(self.child.id() as i32, sig) };
        }
    }

    /// The last `lines` lines of the stage's log, for error reports.
    pub fn log_tail(&self, lines: usize) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let all: Vec<&str> = text.lines().collect();
        all[all.len().saturating_sub(lines)..].join("\n")
    }
}

/// Describes an exit status: `exit code 3` or `killed by signal 9 (SIGKILL)`.
pub fn describe_exit(status: &ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exit code {code}"),
        (None, Some(sig)) => format!("killed by signal {sig} ({})", signal_name(sig)),
        _ => "unknown exit".into(),
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        _ => "signal",
    }
}

/// Waits up to `grace` for every process to exit on its own; then sends SIGTERM and waits
/// up to `grace` again; then SIGKILL. Every process is reaped.
pub fn stop_all(stages: &mut [StageProcess], grace: Duration, terminate_first: bool) {
    let wait = |stages: &mut [StageProcess], limit: Duration| {
        let start = Instant::now();
        while stages.iter_mut().any(|s| {
            s.poll();
            s.exit.is_none()
        }) && start.elapsed() < limit
        {
            std::thread::sleep(Duration::from_millis(5));
        }
    };
    if !terminate_first {
        wait(stages, grace);
    }
    stages.iter().for_each(|s| s.signal(libc::SIGTERM));
    wait(stages, grace);
    for s in stages.iter_mut().filter(|s| s.exit.is_none()) {
        s.signal(libc::SIGKILL);
        if let Ok(status) = s.child.wait() {
            s.exit = Some(status);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stage_and_the_processes_it_starts_run_nicer_than_the_launcher() {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("stage.log");
        // SAFETY: getpriority has no memory preconditions (errno is cleared to tell -1 apart).
        let ours = unsafe {
            *libc::__errno_location() = 0;
            libc::getpriority(libc::PRIO_PROCESS, 0)
        };
        let expected = (ours + 4).min(19).to_string();
        // The niceness of the process and of one it starts (a subshell), inherited as by threads.
        let argv = ["sh", "-c", "nice; (nice) & wait"].map(String::from);
        let mut stage = StageProcess::spawn("probe", &argv, &log, 4).unwrap();
        stop_all(std::slice::from_mut(&mut stage), Duration::from_secs(5), false);
        assert!(stage.exit.is_some_and(|s| s.success()));
        let printed = std::fs::read_to_string(&log).unwrap();
        assert_eq!(
            printed.split_whitespace().collect::<Vec<_>>(),
            [expected.as_str(), expected.as_str()]
        );
    }
}
