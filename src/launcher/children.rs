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
    argv: Vec<String>,
    nice: i32,
    pub exit: Option<ExitStatus>,
    /// Whether an unexpected exit has been reported already.
    pub reported: bool,
}

impl StageProcess {
    /// Starts `argv` `nice` steps nicer than the launcher (as `nice -n`; 0: as the launcher),
    /// with stdin closed and stdout/stderr appended to `log`.
    pub fn spawn(name: &str, argv: &[String], log: &Path, nice: i32) -> anyhow::Result<StageProcess> {
        let out = File::create(log).with_context(|| format!("creating {}", log.display()))?;
        Self::spawn_logging_to(name, argv, log, out, nice, None)
    }

    /// Starts the same command again after this process exited, appending to the same log
    /// after a line saying why.
    pub fn respawn(&self, why: &str, restart: u32) -> anyhow::Result<StageProcess> {
        use std::io::Write as _;
        let mut out = File::options()
            .append(true)
            .open(&self.log)
            .with_context(|| format!("opening {}", self.log.display()))?;
        writeln!(out, "--- crowdtrack: restarting `{}`: {why} ---", self.name)
            .with_context(|| format!("writing {}", self.log.display()))?;
        Self::spawn_logging_to(&self.name, &self.argv, &self.log, out, self.nice, Some(restart))
    }

    fn spawn_logging_to(
        name: &str,
        argv: &[String],
        log: &Path,
        out: File,
        nice: i32,
        restart: Option<u32>,
    ) -> anyhow::Result<StageProcess> {
        let err = out.try_clone()?;
        let mut command = Command::new(&argv[0]);
        command.args(&argv[1..]).stdin(Stdio::null()).stdout(out).stderr(err);
        if let Some(n) = restart {
            command.env(crowdtrack_shared::transport::RESTARTED_ENV, n.to_string());
        }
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
            argv: argv.to_vec(),
            nice,
            exit: None,
            reported: false,
        })
    }

    /// Whether the process has exited, and how, without reaping it: until it is reaped its
    /// pid stays taken (a zombie), so its peers do not yet count it dead (the stage runtime's
    /// dead-peer check) while the launcher removes what it left in shared memory.
    pub fn peek_exit(&self) -> Option<ExitStatus> {
        use std::os::unix::process::ExitStatusExt;
        if self.exit.is_some() {
            return self.exit;
        }
        // SAFETY: a zeroed siginfo_t is a valid value; waitid only writes into it.
        let mut info: libc::siginfo_t = unsafe { std::mem::zeroed() };
        // SAFETY: the pid is our own unreaped child; WNOWAIT leaves it waitable.
        let r = unsafe {
            libc::waitid(
                libc::P_PID,
                self.child.id(),
                &mut info,
                libc::WEXITED | libc::WNOHANG | libc::WNOWAIT,
            )
        };
        // SAFETY: si_pid and si_status are set when waitid reports a child.
        let (pid, status) = unsafe { (info.si_pid(), info.si_status()) };
        if r != 0 || pid == 0 {
            return None;
        }
        // As wait(2) encodes it: the exit code in the second byte, or the signal.
        Some(match info.si_code {
            libc::CLD_EXITED => ExitStatus::from_raw((status & 0xff) << 8),
            libc::CLD_DUMPED => ExitStatus::from_raw(status | 0x80),
            _ => ExitStatus::from_raw(status),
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

    /// SIGKILL, if it has not exited.
    pub fn kill(&self) {
        self.signal(libc::SIGKILL);
    }

    fn signal(&self, sig: i32) {
        if self.exit.is_none() {
            // SAFETY: kill has no memory preconditions; the pid is our own unreaped child.
            unsafe { libc::kill(self.child.id() as i32, sig) };
        }
    }

    /// The last `lines` lines of the stage's log, for error reports.
    pub fn log_tail(&self, lines: usize) -> String {
        file_tail(&self.log, lines)
    }
}

/// The last `lines` lines of a log file (empty if it cannot be read), for error reports.
pub fn file_tail(path: &std::path::Path, lines: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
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
