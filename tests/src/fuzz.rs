//! Fuzzing the parsers with proptest: inputs are valid seed files with a few mutations each
//! (bits flipped, bytes set, ranges deleted, duplicated or cut, and tokens that parsers get
//! wrong: NaN, infinities, huge counts, format keywords) spliced in. Each case runs the
//! parser under `catch_unwind`; a panic is a failure, shrunk by proptest to a small input.
//!
//! Each target runs for `REACT_FUZZ_SECS` (default 3 s), so CI runs a bounded fuzz and a
//! longer one is one variable away. Stable Rust, no instrumentation: the seeds and
//! the tokens stand in for coverage guidance (cargo-fuzz needs a nightly compiler).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

/// Tokens that break parsers: non-finite numbers, counts past any capacity, negative and
/// zero sizes, keywords of the formats under test, and separators.
const TOKENS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e309",
    "-1",
    "0",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "99999999999999999999",
    "2147483648",
    "1e-320",
    "0x10",
    " ",
    "\n",
    "\r\n",
    ",",
    ":",
    "=",
    "\"",
    "[",
    "]",
    "{",
    "}",
    "#",
    "\0",
    "ascii",
    "binary",
    "binary_compressed",
    "DATA",
    "POINTS",
    "WIDTH",
    "FIELDS",
    "SIZE",
    "TYPE",
    "COUNT",
    "end_header",
    "element vertex",
    "element face",
    "property float",
    "property list uchar int",
    "format binary_little_endian 1.0",
    "v ",
    "f ",
    "vn",
    "//",
    "solid",
    "facet normal",
    "outer loop",
    "vertex",
    "endloop",
    "endfacet",
    "endsolid",
    "[[node]]",
    "[graph]",
    "id",
    "run",
    "args",
    "TIMESTAMP:",
    "X:",
    "YAW:",
];

#[derive(Debug, Clone)]
enum Mutation {
    FlipBit {
        at: u32,
        bit: u8,
    },
    SetByte {
        at: u32,
        byte: u8,
    },
    Delete {
        at: u32,
        len: u8,
    },
    Duplicate {
        at: u32,
        len: u8,
    },
    Truncate {
        at: u32,
    },
    InsertToken {
        at: u32,
        token: usize,
    },
    /// Replaces the word at `at` (up to the next whitespace or comma) with a token.
    ReplaceWord {
        at: u32,
        token: usize,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let at = any::<u32>();
    prop_oneof![
        (at, 0..8u8).prop_map(|(at, bit)| Mutation::FlipBit { at, bit }),
        (at, any::<u8>()).prop_map(|(at, byte)| Mutation::SetByte { at, byte }),
        (at, any::<u8>()).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (at, any::<u8>()).prop_map(|(at, len)| Mutation::Duplicate { at, len }),
        at.prop_map(|at| Mutation::Truncate { at }),
        (at, 0..TOKENS.len()).prop_map(|(at, token)| Mutation::InsertToken { at, token }),
        (at, 0..TOKENS.len()).prop_map(|(at, token)| Mutation::ReplaceWord { at, token }),
    ]
}

fn apply(input: &mut Vec<u8>, mutation: &Mutation) {
    let position = |at: u32, len: usize| if len == 0 { 0 } else { at as usize % (len + 1) };
    match *mutation {
        Mutation::FlipBit { at, bit } if !input.is_empty() => {
            let i = at as usize % input.len();
            input[i] ^= 1 << bit;
        }
        Mutation::SetByte { at, byte } if !input.is_empty() => {
            let i = at as usize % input.len();
            input[i] = byte;
        }
        Mutation::Delete { at, len } => {
            let start = position(at, input.len());
            let end = (start + len as usize).min(input.len());
            input.drain(start..end);
        }
        Mutation::Duplicate { at, len } => {
            let start = position(at, input.len());
            let end = (start + len as usize).min(input.len());
            let copy = input[start..end].to_vec();
            input.splice(end..end, copy);
        }
        Mutation::Truncate { at } => input.truncate(position(at, input.len())),
        Mutation::InsertToken { at, token } => {
            let i = position(at, input.len());
            input.splice(i..i, TOKENS[token].bytes());
        }
        Mutation::ReplaceWord { at, token } => {
            let start = position(at, input.len());
            let end = input[start..]
                .iter()
                .position(|b| b.is_ascii_whitespace() || *b == b',')
                .map_or(input.len(), |n| start + n);
            input.splice(start..end, TOKENS[token].bytes());
        }
        _ => {}
    }
}

/// Seed files, each mutated a few times.
pub fn mutated(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    assert!(!seeds.is_empty(), "a fuzz target needs a seed");
    let count = seeds.len();
    (0..count, proptest::collection::vec(mutation(), 0..6)).prop_map(move |(seed, mutations)| {
        let mut input = seeds[seed].clone();
        for m in &mutations {
            apply(&mut input, m);
        }
        input
    })
}

/// Time per target: `REACT_FUZZ_SECS`, 3 s by default.
pub fn budget() -> Duration {
    let secs = std::env::var("REACT_FUZZ_SECS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(3.0);
    Duration::from_secs_f64(secs)
}

/// Cases per proptest run; runs repeat, each from its own seed, until the budget is spent.
const BATCH: u32 = 500;

/// What one fuzz target did.
#[derive(Debug, Clone, Copy)]
pub struct FuzzReport {
    pub seeds: usize,
    pub cases: u32,
    pub accepted: u32,
    pub elapsed: Duration,
}

/// Fuzzes `parse` with mutations of `seeds`. `parse` returns whether it accepted the input
/// and may itself check what it accepted (an `Err` fails the case); it must not panic.
/// Panics with the shrunk input if a case fails. Prints and returns what ran.
pub fn fuzz(
    target: &str,
    seeds: Vec<Vec<u8>>,
    parse: impl Fn(&[u8]) -> Result<bool, String>,
) -> FuzzReport {
    let seed_count = seeds.len();
    // Every seed must parse: a seed the parser refuses tests nothing beyond its first byte.
    for (k, seed) in seeds.iter().enumerate() {
        assert_eq!(parse(seed), Ok(true), "{target}: seed {k} is not accepted");
    }
    let budget = budget();
    let strategy = mutated(seeds);
    let accepted = std::cell::Cell::new(0u32);
    let started = Instant::now();
    let mut cases = 0;
    // At least one batch, however small the budget.
    for batch in 0u32.. {
        if batch > 0 && started.elapsed() >= budget {
            break;
        }
        let config = Config {
            cases: BATCH,
            failure_persistence: None,
            ..Config::default()
        };
        // Seeded by target and batch, so a CI failure reproduces locally.
        let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed_of(target, batch));
        let mut runner = TestRunner::new_with_rng(config, rng);
        let result = runner.run(&strategy, |input| {
            match quietly(|| catch_unwind(AssertUnwindSafe(|| parse(&input)))) {
                Ok(Ok(true)) => {
                    accepted.set(accepted.get() + 1);
                    Ok(())
                }
                Ok(Ok(false)) => Ok(()),
                Ok(Err(why)) => Err(TestCaseError::fail(why)),
                Err(panic) => Err(TestCaseError::fail(format!(
                    "panicked: {}",
                    panic_message(&panic)
                ))),
            }
        });
        if let Err(e) = result {
            panic!("{target} (batch {batch}): {e}");
        }
        cases += BATCH;
    }
    let report = FuzzReport {
        seeds: seed_count,
        cases,
        accepted: accepted.get(),
        elapsed: started.elapsed(),
    };
    eprintln!(
        "fuzz {target}: {} seeds, {} cases ({} accepted) in {:.2} s",
        report.seeds,
        report.cases,
        report.accepted,
        report.elapsed.as_secs_f64()
    );
    report
}

thread_local! {
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` with panics on this thread unreported: the default hook would print every panic
/// proptest shrinks through. Other threads (tests running beside) report theirs as usual.
fn quietly<T>(f: impl FnOnce() -> T) -> T {
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(|q| q.get()) {
                default(info);
            }
        }));
    });
    QUIET.with(|q| q.set(true));
    let out = f();
    QUIET.with(|q| q.set(false));
    out
}

fn seed_of(target: &str, batch: u32) -> [u8; 32] {
    let mut seed = [0u8; 32];
    for (i, b) in target.bytes().enumerate() {
        seed[i % 28] ^= b;
    }
    seed[28..].copy_from_slice(&batch.to_le_bytes());
    seed
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

/// A parser's error must be one line: it names a file or line and says what is wrong.
pub fn one_line(error: &str) -> Result<bool, String> {
    if error.is_empty() || error.contains('\n') {
        Err(format!("not a one-line error: {error:?}"))
    } else {
        Ok(false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::strategy::ValueTree;

    #[test]
    fn mutations_stay_in_bounds_on_every_input_length() {
        let mut runner = TestRunner::deterministic();
        for len in [0usize, 1, 2, 7] {
            let strategy = (proptest::collection::vec(mutation(), 0..20), Just(len));
            for _ in 0..500 {
                let (mutations, len) = strategy.new_tree(&mut runner).unwrap().current();
                let mut input = vec![b'a'; len];
                for m in &mutations {
                    apply(&mut input, m);
                }
            }
        }
    }

    #[test]
    fn a_panicking_parser_fails_its_fuzz_target() {
        let outcome = catch_unwind(|| {
            fuzz("panics", vec![b"1 2 3".to_vec()], |input| {
                assert!(!input.contains(&b'9'), "a nine");
                Ok(true)
            })
        });
        assert!(outcome.is_err(), "the panic was not caught as a failure");
    }
}
