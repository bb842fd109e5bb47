//! Every command line and graph file the README and `docs/` show is checked against the
//! code, so that a renamed flag, a removed subcommand or a stale node argument fails here
//! instead of in a reader's terminal.
//!
//! - A `react …` or `react-<service> …` command is run with `REACT_CHECK_ARGS` set: the
//!   binary parses its command line as it would for real and exits, 0 or the parser's error.
//!   `react run GRAPH` also loads the graph and has every node's binary check its own
//!   arguments. Placeholders (`FILE.mcap`, `X,Y,Z`, `M`…) are replaced by values of their
//!   kind, and `a|b` alternatives are each checked.
//! - A graph file shown as a TOML block is checked the same way through `react run`.
//! - A `cargo test|bench … -p PKG [--test T]` line must name a package of the workspace and
//!   a target it has.
//!
//! Figures are not run here: what produces them is a benchmark or an experiment, each of
//! which has its own test on a short setting.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use react_e2e::{bin_dir, files_below, react, repo_root};

/// The documents a reader is pointed at. Superseded results under `docs/results/` keep the
/// commands of their day and are not checked.
fn documents() -> Vec<PathBuf> {
    let root = repo_root();
    let mut docs = vec![root.join("README.md"), root.join("ARCHITECTURE.md")];
    for dir in ["docs", "examples"] {
        let found = files_below(&root.join(dir), "md");
        docs.extend(
            found
                .into_iter()
                .filter(|p| !p.starts_with(root.join("docs/results"))),
        );
    }
    docs
}

/// One command or graph file as a document shows it.
#[derive(Debug, Clone)]
struct Shown {
    place: String,
    text: String,
}

/// The commands (from `sh` blocks and inline code) and TOML blocks of one document.
fn shown_in(doc: &Path) -> (Vec<Shown>, Vec<Shown>) {
    let text = std::fs::read_to_string(doc).unwrap();
    let name = doc.strip_prefix(repo_root()).unwrap().display().to_string();
    let (mut commands, mut graphs) = (Vec::new(), Vec::new());
    let mut block: Option<(String, usize, String)> = None;
    let mut carried: Option<(String, String)> = None;
    for (i, line) in text.lines().enumerate() {
        let place = format!("{name}:{}", i + 1);
        if let Some(fence) = line.trim_start().strip_prefix("```") {
            match block.take() {
                Some((lang, start, body)) => {
                    if lang == "toml" && body.contains("[[node]]") {
                        graphs.push(Shown {
                            place: format!("{name}:{start}"),
                            text: body,
                        });
                    }
                }
                None => block = Some((fence.trim().to_string(), i + 1, String::new())),
            }
            continue;
        }
        if let Some((lang, _, body)) = block.as_mut() {
            body.push_str(line);
            body.push('\n');
            if lang == "sh" {
                let command = line.split(" #").next().unwrap().trim();
                if !command.is_empty() {
                    commands.push(Shown {
                        place,
                        text: command.to_string(),
                    });
                }
            }
            continue;
        }
        // Inline code may break across lines: the line is read together with the next.
        let joined = match carried.take() {
            Some((start, text)) => (start, format!("{text} {}", line.trim())),
            None => (place.clone(), line.to_string()),
        };
        if joined.1.matches('`').count() % 2 == 1 {
            carried = Some(joined);
            continue;
        }
        let (place, line) = joined;
        for (k, span) in line.split('`').enumerate() {
            // Odd pieces lie between backticks.
            if k % 2 == 1 && is_command(span) {
                commands.push(Shown {
                    place: place.clone(),
                    text: span.replace("\\|", "|"),
                });
            }
        }
    }
    (commands, graphs)
}

const SERVICES: [&str; 6] = [
    "react-mapping",
    "react-tether",
    "react-replanner",
    "react-control",
    "react-coverage",
    "react-sim",
];

fn is_command(span: &str) -> bool {
    let first = span.split_whitespace().next().unwrap_or("");
    ["react", "./target/release/react", "cargo", "python3"].contains(&first)
        || SERVICES.contains(&first)
}

/// The subcommand words of `react`: a span of nothing else names a verb in prose.
const VERBS: [&str; 33] = [
    "run",
    "metrics",
    "record",
    "inspect",
    "echo",
    "replay",
    "path",
    "recover",
    "experiment",
    "profile",
    "coverage",
    "plan",
    "eval",
    "sdf",
    "build",
    "query",
    "tether",
    "simulate",
    "cable",
    "settle",
    "clean",
    "bench",
    "bus",
    "idle",
    "sim",
    "recovery",
    "soak",
    "test",
    "help",
    "--workspace",
    "--release",
    "--help",
    "--version",
];

/// Values of the placeholders the documents use, by kind.
fn placeholder(word: &str, scratch: &Path) -> String {
    let file = |name: &str| scratch.join(name).display().to_string();
    match word {
        "X,Y,Z" => "0,0,0".into(),
        "M" | "R" | "S" | "SECS" | "N" | "SEED" | "F" | "L" | "PASSES" => "1".into(),
        "GRAPH" | "GRAPH.toml" => "pipe".into(),
        "NAME" => "pipe-sim".into(),
        "RUN" | "ID" => "docs-check".into(),
        "PORT" => "8765".into(),
        "INPUT" => "scene:pipe".into(),
        "FLAG" => "--look-ahead".into(),
        "A..B" => "1..2".into(),
        "L1,L2" => "4,6".into(),
        w if is_file_placeholder(w) => file(w),
        w => w.to_string(),
    }
}

/// `FILE.mcap`, `MAP`, `DIR`: a path whose name says what it holds.
fn is_file_placeholder(word: &str) -> bool {
    let stem = word.split('.').next().unwrap_or("");
    stem.len() >= 2 && stem.chars().all(|c| c.is_ascii_uppercase() || c == '_')
}

/// The command lines a shown command stands for: placeholders filled in, `[optional]`
/// brackets dropped, and one line for each of `a|b|c`.
fn expand(command: &str, scratch: &Path) -> Vec<Vec<String>> {
    let mut lines: Vec<Vec<String>> = vec![Vec::new()];
    for word in command.split_whitespace() {
        let word = word.trim_start_matches('[').trim_end_matches(']');
        let (flag, value) = match word.split_once('=') {
            Some((flag, value)) if flag.starts_with("--") => (Some(flag), value),
            _ => (None, word),
        };
        let choices: Vec<String> = value
            .split('|')
            .map(|v| {
                let v = placeholder(v, scratch);
                flag.map_or(v.clone(), |f| format!("{f}={v}"))
            })
            .collect();
        lines = lines
            .into_iter()
            .flat_map(|line| {
                choices.iter().map(move |c| {
                    let mut l = line.clone();
                    l.push(c.clone());
                    l
                })
            })
            .collect();
    }
    lines
}

/// Runs `words` (a `react` or service command line) in check mode from the repository root.
fn check_command(words: &[String]) -> Result<(), String> {
    let program = match words[0].as_str() {
        "react" | "./target/release/react" => react(),
        service => bin_dir().join(service),
    };
    let out = Command::new(&program)
        .args(&words[1..])
        .current_dir(repo_root())
        .env(shared_types::service::CHECK_ARGS_ENV, "1")
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("{}: {e}", program.display()))?;
    if out.status.success() {
        Ok(())
    } else {
        let stderr = String::from_utf8_lossy(&out.stderr);
        Err(stderr
            .lines()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("failed without a message")
            .to_string())
    }
}

/// A `python3 SCRIPT …` line names a script of the repository; the Python coverage source
/// checks its command line as the Rust binaries do. `python3 -m pip …` installs what the
/// examples need, as `.ci/run` does, and is not run here.
fn check_python(words: &[String]) -> Result<(), String> {
    if words[1] == "-m" {
        return Ok(());
    }
    let script = repo_root().join(&words[1]);
    if !script.is_file() {
        return Err(format!("no script {}", words[1]));
    }
    if !script.ends_with("coverage.py") {
        return Ok(());
    }
    let out = Command::new("python3")
        .args(&words[1..])
        .current_dir(repo_root())
        .env(shared_types::service::CHECK_ARGS_ENV, "1")
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("python3: {e}"))?;
    match out.status.success() {
        true => Ok(()),
        false => Err(String::from_utf8_lossy(&out.stderr).trim().to_string()),
    }
}

/// The workspace's packages and, for each, its test and bench targets.
fn workspace_targets() -> Vec<(String, Vec<String>)> {
    let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args([
            "metadata",
            "--no-deps",
            "--format-version",
            "1",
            "--offline",
        ])
        .current_dir(repo_root())
        .output()
        .expect("cargo metadata");
    assert!(out.status.success(), "cargo metadata failed");
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let targets = p["targets"]
                .as_array()
                .unwrap()
                .iter()
                .map(|t| t["name"].as_str().unwrap().to_string())
                .collect();
            (p["name"].as_str().unwrap().to_string(), targets)
        })
        .collect()
}

/// A `cargo` line must name packages and targets that exist.
fn check_cargo(words: &[String], packages: &[(String, Vec<String>)]) -> Result<(), String> {
    let mut named = Vec::new();
    let mut it = words.iter().peekable();
    while let Some(word) = it.next() {
        match word.as_str() {
            "--" => break,
            "-p" | "--package" => named.push(("package", it.next().cloned().unwrap_or_default())),
            "--test" | "--bench" => named.push(("target", it.next().cloned().unwrap_or_default())),
            _ => {}
        }
    }
    let chosen: Vec<&(String, Vec<String>)> = named
        .iter()
        .filter(|(kind, _)| *kind == "package")
        .map(|(_, name)| {
            packages
                .iter()
                .find(|(p, _)| p == name)
                .ok_or_else(|| format!("no package '{name}' in the workspace"))
        })
        .collect::<Result<_, _>>()?;
    for (_, target) in named.iter().filter(|(kind, _)| *kind == "target") {
        // `--test NAME` in prose stands for any of the package's tests.
        let placeholder = target.chars().all(|c| c.is_ascii_uppercase());
        let exists = chosen.iter().any(|(_, targets)| targets.contains(target));
        if !placeholder && !exists {
            return Err(format!("no target '{target}' in the packages named"));
        }
    }
    Ok(())
}

#[test]
fn every_command_and_graph_file_the_documents_show_is_accepted_by_the_code() {
    let scratch = std::env::temp_dir().join(format!("react-docs-check-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let packages = workspace_targets();
    let (mut checked, mut failures) = (0, Vec::new());
    for doc in documents() {
        let (commands, graphs) = shown_in(&doc);
        for shown in commands {
            for part in shown.text.split("&&").map(str::trim) {
                let words: Vec<&str> = part.split_whitespace().collect();
                if words.len() < 2 || words.iter().any(|w| *w == "…" || *w == "...") {
                    continue;
                }
                // A verb named in prose (`react experiment`, `cargo test --workspace`) is no
                // command line of its own.
                if words[1..].iter().all(|w| VERBS.contains(w)) {
                    continue;
                }
                // `cargo` lines keep their placeholders: `--test NAME` stands for any test.
                let lines = match words[0] {
                    "cargo" | "python3" => vec![words.iter().map(|w| w.to_string()).collect()],
                    _ => expand(part, &scratch),
                };
                for line in lines {
                    checked += 1;
                    let result = match line[0].as_str() {
                        "cargo" => check_cargo(&line, &packages),
                        "python3" => check_python(&line),
                        _ => check_command(&line),
                    };
                    if let Err(e) = result {
                        failures.push(format!("{}: `{}`: {e}", shown.place, line.join(" ")));
                    }
                }
            }
        }
        for (k, graph) in graphs.iter().enumerate() {
            let file = scratch.join(format!("graph-{k}.toml"));
            std::fs::write(&file, &graph.text).unwrap();
            checked += 1;
            let line = vec!["react".into(), "run".into(), file.display().to_string()];
            if let Err(e) = check_command(&line) {
                failures.push(format!("{}: the graph file: {e}", graph.place));
            }
        }
    }
    std::fs::remove_dir_all(&scratch).unwrap();
    assert!(
        checked > 60,
        "only {checked} commands found: is the extraction broken?"
    );
    assert!(
        failures.is_empty(),
        "{} of {checked} shown commands are refused:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn a_stale_command_and_a_stale_node_argument_are_refused() {
    // The check itself must be able to fail: a flag that does not exist, and a graph whose
    // node is given an argument its binary no longer takes.
    let bad_flag = ["react", "inspect", "x.mcap", "--no-such-flag"].map(String::from);
    assert!(check_command(&bad_flag).is_err());
    let scratch = std::env::temp_dir().join(format!("react-docs-stale-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let graph = scratch.join("stale.toml");
    std::fs::write(
        &graph,
        "[graph]\nname = \"stale\"\n\n[[node]]\nid = \"coverage\"\nrun = \"react-coverage\"\nargs = [\"helix\"]\n",
    )
    .unwrap();
    let err =
        check_command(&["react".into(), "run".into(), graph.display().to_string()]).unwrap_err();
    assert!(err.contains("node 'coverage'"), "{err}");
    let cargo = check_cargo(
        &["cargo", "test", "-p", "react-no-such-crate"].map(String::from),
        &workspace_targets(),
    );
    assert!(cargo.is_err());
    std::fs::remove_dir_all(&scratch).unwrap();
}
