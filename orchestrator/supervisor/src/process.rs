//! Starting and stopping the graph's OS processes.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use shared_types::namespace::{
    CLOCK_ENV, NAMESPACE_ENV, NODE_ID_ENV, SEED_ENV, SPIN_ENV, SUPERVISED_ENV,
};
use shared_types::{ClockMode, Namespace};

use crate::Error;

/// What every child of a run is told about the graph it belongs to.
#[derive(Debug, Clone)]
pub struct RunContext {
    pub namespace: Namespace,
    pub clock: ClockMode,
    pub seed: u64,
    pub spin_us: u64,
}

/// How long a node's binary may take to check its command line.
const CHECK_ARGS_TIMEOUT: Duration = Duration::from_secs(20);

/// Has `node`'s own binary check its command line (`REACT_CHECK_ARGS`) without running:
/// the parser's first error line when it refuses it.
pub fn check_args(node: &crate::graph::NodeSpec) -> Result<(), Error> {
    let program = || node.program.clone();
    let mut child = Command::new(&node.program)
        .args(&node.args)
        .envs(&node.env)
        .env(shared_types::service::CHECK_ARGS_ENV, "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|source| Error::ArgsCheck {
            program: program(),
            source,
        })?;
    let deadline = Instant::now() + CHECK_ARGS_TIMEOUT;
    let status = loop {
        let exited = child.try_wait().map_err(|source| Error::ArgsCheck {
            program: program(),
            source,
        })?;
        match exited {
            Some(status) => break status,
            None if Instant::now() > deadline => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(Error::ArgsCheckTimeout {
                    program: program(),
                    seconds: CHECK_ARGS_TIMEOUT.as_secs(),
                });
            }
            None => std::thread::sleep(Duration::from_millis(10)),
        }
    };
    if status.success() {
        return Ok(());
    }
    let mut stderr = String::new();
    if let Some(mut pipe) = child.stderr.take() {
        use std::io::Read;
        let _ = pipe.read_to_string(&mut stderr);
    }
    let first = stderr.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    Err(Error::ArgsRefused {
        program: program(),
        first_line: first.trim().to_string(),
    })
}

/// Starts `program` as node `node_id` of the run.
///
/// The child gets its own process group, so a terminal's Ctrl-C reaches only `react`, which
/// then stops the graph in order; and it gets SIGTERM the moment `react` dies
/// (`PR_SET_PDEATHSIG`), so no child outlives a killed orchestrator.
pub fn spawn(
    context: &RunContext,
    node_id: &str,
    program: &Path,
    args: &[String],
    env: &[(String, String)],
) -> std::io::Result<Child> {
    let mut command = Command::new(program);
    command
        .args(args)
        .env(NAMESPACE_ENV, context.namespace.run_id())
        .env(NODE_ID_ENV, node_id)
        .env(SUPERVISED_ENV, "1")
        .env(CLOCK_ENV, context.clock.as_str())
        .env(SEED_ENV, context.seed.to_string())
        .env(SPIN_ENV, context.spin_us.to_string())
        .envs(env.iter().map(|(k, v)| (k, v)))
        .stdin(Stdio::null())
        .process_group(0);
    // SAFETY: getpid is async-signal-safe and runs in the parent before the fork.
    let parent = unsafe { libc::getpid() };
    // SAFETY: the closure runs between fork and exec and only calls async-signal-safe
    // functions (prctl, getppid, _exit).
    unsafe {
        command.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The parent may have died before prctl took effect.
            if libc::getppid() != parent {
                libc::_exit(70);
            }
            Ok(())
        });
    }
    command.spawn()
}

/// Sends `signal` to a child process.
pub fn signal(child: &Child, signal: libc::c_int) {
    // SAFETY: kill has no memory-safety preconditions; a stale pid of our own unreaped child
    // cannot have been reused.
    unsafe {
        libc::kill(child.id() as libc::pid_t, signal);
    }
}

/// SIGTERM, up to `grace` to exit, then SIGKILL; reaps every child. Returns their statuses.
pub fn stop_all(children: &mut [&mut Child], grace: Duration) -> Vec<Option<ExitStatus>> {
    let mut statuses: Vec<Option<ExitStatus>> = children
        .iter_mut()
        .map(|c| c.try_wait().ok().flatten())
        .collect();
    for (child, status) in children.iter().zip(&statuses) {
        if status.is_none() {
            signal(child, libc::SIGTERM);
            // A stopped (SIGSTOPped) child would not act on SIGTERM until continued.
            signal(child, libc::SIGCONT);
        }
    }
    let deadline = Instant::now() + grace;
    while statuses.iter().any(Option::is_none) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
        for (child, status) in children.iter_mut().zip(statuses.iter_mut()) {
            if status.is_none() {
                *status = child.try_wait().ok().flatten();
            }
        }
    }
    for (child, status) in children.iter_mut().zip(statuses.iter_mut()) {
        if status.is_none() {
            signal(child, libc::SIGKILL);
            *status = child.wait().ok();
        }
    }
    statuses
}

/// An exit status as one number: the exit code, or minus the signal that killed it.
pub fn status_code(status: &ExitStatus) -> i32 {
    status
        .code()
        .or_else(|| status.signal().map(|s| -s))
        .unwrap_or(-1)
}

/// Human-readable exit status.
pub fn describe(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exit code {code}"),
        (None, Some(signal)) => format!("signal {signal}"),
        _ => "unknown status".into(),
    }
}
