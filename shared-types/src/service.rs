//! What every service binary's `main` shares: logging set-up and one-line fatal errors.

use std::process::ExitCode;

use crate::Error;

/// Runs a service's body: logs go to stderr (filter with `RUST_LOG`), and an error ends the
/// process with one line naming the service and a non-zero exit code.
pub fn run_main(name: &str, body: impl FnOnce() -> anyhow::Result<()>) -> ExitCode {
    init_logging();
    // Every line of a graph's interleaved output says which node wrote it.
    let node = std::env::var(crate::namespace::NODE_ID_ENV).unwrap_or_else(|_| name.to_string());
    let _span = tracing::info_span!("node", id = %node).entered();
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        // `{e}`, not `{e:#}`: every error's own message already says all the user needs, on
        // one line.
        Err(e) => {
            eprintln!("{name}: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Set in a binary's environment, it checks its command line and exits without doing the
/// work: 0 when the line parses, the parser's error and 2 when it does not. The tests check
/// every command the documentation shows this way, so a stale one fails the build.
pub const CHECK_ARGS_ENV: &str = "REACT_CHECK_ARGS";

/// Whether the process was started only to check its command line ([`CHECK_ARGS_ENV`]).
pub fn only_checking_args() -> bool {
    std::env::var_os(CHECK_ARGS_ENV).is_some()
}

/// The parsed `args`, or the end of the process when only its command line was to be checked.
pub fn unless_only_checking<A>(args: A) -> A {
    if only_checking_args() {
        std::process::exit(0);
    }
    args
}

/// Parses `x,y,z` into three finite numbers; for command-line options.
pub fn parse_vec3(text: &str) -> Result<[f64; 3], Error> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(Error::NotVec3 {
            text: text.to_string(),
        });
    }
    let mut out = [0.0; 3];
    for (slot, part) in out.iter_mut().zip(&parts) {
        let value: f64 = part.parse().map_err(|_| Error::NotANumber {
            text: text.to_string(),
            part: part.to_string(),
        })?;
        if !value.is_finite() {
            return Err(Error::NotFinite {
                text: text.to_string(),
                part: part.to_string(),
            });
        }
        *slot = value;
    }
    Ok(out)
}

/// Logs to stderr, filtered by `RUST_LOG` (default `info`), coloured only on a terminal.
pub fn init_logging() {
    use std::io::IsTerminal;
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .try_init();
}

/// Checks that a command-line number is finite and above zero (NaN is refused too).
pub fn require_positive(flag: &str, value: f64) -> Result<(), Error> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::NotPositive {
            flag: flag.to_string(),
            value,
        })
    }
}

/// Messages a service refused (a NaN from a foreign peer, a count beyond the capacity): each
/// is logged with the running total, and the service goes on with its last good input.
#[derive(Debug)]
pub struct Rejections {
    topic: &'static str,
    count: u64,
}

impl Rejections {
    pub fn on(topic: &'static str) -> Self {
        Rejections { topic, count: 0 }
    }

    /// Counts and logs one refused message with sequence number `seq`.
    pub fn reject(&mut self, seq: u64, why: &str) {
        self.count += 1;
        tracing::warn!(
            topic = self.topic,
            seq,
            rejected = self.count,
            "{}: {why}: rejected",
            self.topic
        );
    }

    pub fn count(&self) -> u64 {
        self.count
    }
}

/// Whether every value is finite.
pub fn all_finite<'a>(values: impl IntoIterator<Item = &'a f64>) -> bool {
    values.into_iter().all(|v| v.is_finite())
}

/// The last answer a lockstep node sent, and to which state.
///
/// The sim sends a state again when no wrench came for it: a node down the chain was
/// restarted and missed a message. A node that already answered that state sends the same
/// answer again rather than stepping twice on one input, so a restart anywhere leaves the
/// mission exactly as it would have gone.
#[derive(Debug, Clone, Copy)]
pub struct LastAnswer<T> {
    cause: u64,
    message: Option<T>,
}

impl<T: Copy> Default for LastAnswer<T> {
    fn default() -> Self {
        LastAnswer {
            cause: 0,
            message: None,
        }
    }
}

impl<T: Copy> LastAnswer<T> {
    /// The answer already sent to state `cause`, if that was the last state answered.
    pub fn to(&self, cause: u64) -> Option<T> {
        self.message.filter(|_| self.cause == cause)
    }

    /// The last answer sent, and the state it answered.
    pub fn last(&self) -> Option<(u64, T)> {
        self.message.map(|message| (self.cause, message))
    }

    pub fn record(&mut self, cause: u64, message: T) {
        self.cause = cause;
        self.message = Some(message);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_answer_is_given_only_to_the_state_it_answered() {
        let mut last = LastAnswer::<u32>::default();
        assert_eq!(last.to(0), None, "nothing answered yet");
        last.record(7, 70);
        assert_eq!(last.to(7), Some(70));
        assert_eq!(last.to(8), None);
        last.record(8, 80);
        assert_eq!(last.to(7), None, "only the last one is kept");
    }
}
