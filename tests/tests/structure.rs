//! The layering the architecture promises, checked on the manifests and sources: no service
//! crate depends on another service's crate (models live in `services/models/`), every
//! service binary only wires topics to its library's node, and no function outside the tests
//! is longer than 80 lines.

use std::path::{Path, PathBuf};

use syn::visit::Visit;

use react_e2e::{files_below, repo_root};

/// The service crates: one per process of the graph.
const SERVICES: [(&str, &str); 7] = [
    ("react-mapping", "services/mapping"),
    ("react-tether", "services/tether"),
    ("react-replanner", "services/replanner"),
    ("react-control", "services/control"),
    ("react-coverage", "services/coverage"),
    ("react-sim", "sim"),
    ("react-bridge", "services/bridge"),
];

/// The names under `[dependencies]` of a manifest (not dev-dependencies: a test may run
/// another service).
fn dependencies(manifest: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(manifest).unwrap();
    let value: toml::Value = toml::from_str(&text).unwrap();
    value
        .get("dependencies")
        .and_then(|d| d.as_table())
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default()
}

#[test]
fn no_service_crate_depends_on_another_services_crate() {
    for (name, dir) in SERVICES {
        let deps = dependencies(&repo_root().join(dir).join("Cargo.toml"));
        let others: Vec<&str> = SERVICES
            .iter()
            .map(|(other, _)| *other)
            .filter(|other| *other != name && deps.iter().any(|d| d == other))
            .collect();
        assert!(others.is_empty(), "{name} depends on {others:?}");
    }
}

#[test]
fn every_service_binary_is_a_thin_main() {
    for (_, dir) in SERVICES {
        let bins = repo_root().join(dir).join("src/bin");
        for entry in std::fs::read_dir(&bins).unwrap().flatten() {
            let text = std::fs::read_to_string(entry.path()).unwrap();
            let lines = text.lines().count();
            assert!(
                lines <= 80,
                "{}: {lines} lines; the logic belongs in the library's node",
                entry.path().display()
            );
        }
    }
}

/// The topics a service binary opens, read off its source: `publisher(&ROV_STATE)` and
/// the like, the map's ports by their own names.
fn opened_topics(source: &str) -> (Vec<String>, Vec<String>) {
    let constant_to_name = |constant: &str| -> String {
        shared_types::bus::raw::all_topics()
            .iter()
            .map(|t| t.name)
            .find(|name| name.to_uppercase().replace('/', "_") == constant)
            .unwrap_or_else(|| panic!("{constant} is not a topic of the table"))
            .to_string()
    };
    let after = |call: &str| -> Vec<String> {
        source
            .match_indices(call)
            .map(|(at, _)| {
                let rest = &source[at + call.len()..];
                let end = rest
                    .find(|c: char| !(c.is_ascii_uppercase() || c == '_'))
                    .unwrap_or(rest.len());
                constant_to_name(&rest[..end])
            })
            .collect()
    };
    let mut publishes = after("publisher(&");
    let mut subscribes = after("subscriber(&");
    if source.contains("map_publisher(") {
        publishes.push("map/sdf".into());
    }
    if source.contains("map_subscriber(") {
        subscribes.push("map/sdf".into());
    }
    for list in [&mut publishes, &mut subscribes] {
        list.sort();
        list.dedup();
    }
    (publishes, subscribes)
}

#[test]
fn the_topics_react_routes_between_hosts_are_the_ones_each_service_opens() {
    for (name, dir) in SERVICES {
        let source =
            std::fs::read_to_string(repo_root().join(dir).join(format!("src/bin/{name}.rs")))
                .unwrap();
        let known = react_supervisor::hosts::known_ports(name)
            .unwrap_or_else(|| panic!("{name} is not in the table of hosts.rs"));
        let sorted = |list: &[&str], skip: &str| {
            let mut list: Vec<String> = list
                .iter()
                .filter(|t| **t != skip)
                .map(|t| t.to_string())
                .collect();
            list.sort();
            list
        };
        let (publishes, subscribes) = opened_topics(&source);
        if name == "react-bridge" {
            // Its topics are its arguments.
            assert!(publishes.is_empty() && subscribes.is_empty());
            continue;
        }
        // Heartbeats are sent by the bus of every node, not opened in its main.
        assert_eq!(
            sorted(&known.publishes, "graph/heartbeat"),
            publishes,
            "{name}"
        );
        assert_eq!(sorted(&known.subscribes, ""), subscribes, "{name}");
    }
}

/// The longest a function outside the tests may be, from `fn` to its closing brace.
const MAX_FUNCTION_LINES: usize = 80;

/// The library and binary sources of every crate: `src/` folders, not tests or benches.
fn sources() -> Vec<PathBuf> {
    let root = repo_root();
    let mut crates = vec![
        root.join("shared-types"),
        root.join("sim"),
        root.join("tests"),
    ];
    for group in ["services", "services/models", "orchestrator"] {
        for entry in std::fs::read_dir(root.join(group)).unwrap().flatten() {
            if entry.path().join("Cargo.toml").is_file() {
                crates.push(entry.path());
            }
        }
    }
    let mut files: Vec<PathBuf> = crates
        .iter()
        .flat_map(|dir| files_below(&dir.join("src"), "rs"))
        .collect();
    files.sort();
    files
}

fn is_test(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().any(|a| {
        a.path().is_ident("test")
            || (a.path().is_ident("cfg") && a.parse_args::<syn::Ident>().is_ok_and(|i| i == "test"))
    })
}

/// Functions longer than the limit, as `name (lines)`, outside `#[cfg(test)]` and `#[test]`.
#[derive(Default)]
struct LongFunctions(Vec<String>);

impl LongFunctions {
    fn measure(&mut self, name: &syn::Ident, sig: &syn::Signature, body: &syn::Block) {
        let start = sig.fn_token.span.start().line;
        let end = body.brace_token.span.close().end().line;
        let lines = end + 1 - start;
        if lines > MAX_FUNCTION_LINES {
            self.0
                .push(format!("{name} at line {start} ({lines} lines)"));
        }
    }
}

impl<'ast> Visit<'ast> for LongFunctions {
    fn visit_item_mod(&mut self, module: &'ast syn::ItemMod) {
        if !is_test(&module.attrs) {
            syn::visit::visit_item_mod(self, module);
        }
    }

    fn visit_item_fn(&mut self, f: &'ast syn::ItemFn) {
        if !is_test(&f.attrs) {
            self.measure(&f.sig.ident, &f.sig, &f.block);
            syn::visit::visit_item_fn(self, f);
        }
    }

    fn visit_impl_item_fn(&mut self, f: &'ast syn::ImplItemFn) {
        if !is_test(&f.attrs) {
            self.measure(&f.sig.ident, &f.sig, &f.block);
            syn::visit::visit_impl_item_fn(self, f);
        }
    }

    fn visit_trait_item_fn(&mut self, f: &'ast syn::TraitItemFn) {
        if let Some(body) = &f.default {
            self.measure(&f.sig.ident, &f.sig, body);
        }
        syn::visit::visit_trait_item_fn(self, f);
    }
}

/// The functions over the limit in `source`.
fn long_functions(source: &str) -> Vec<String> {
    let file = syn::parse_file(source).expect("the workspace's sources parse");
    let mut long = LongFunctions::default();
    long.visit_file(&file);
    long.0
}

#[test]
fn no_function_outside_the_tests_is_over_80_lines() {
    let files = sources();
    assert!(files.len() > 100, "only {} source files found", files.len());
    let mut found = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        for f in long_functions(&text) {
            found.push(format!(
                "{}: {f}",
                file.strip_prefix(repo_root()).unwrap().display()
            ));
        }
    }
    assert!(
        found.is_empty(),
        "split these into named steps:\n{}",
        found.join("\n")
    );
}

#[test]
fn a_long_function_is_found_and_a_long_test_is_not() {
    let body = "    let x = 1;\n".repeat(MAX_FUNCTION_LINES);
    let source = format!(
        "fn long() {{\n{body}}}\n#[cfg(test)]\nmod tests {{\n    fn helper() {{\n{body}    }}\n}}\n"
    );
    let found = long_functions(&source);
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(
        found[0].starts_with("long at line 1 (82 lines)"),
        "{found:?}"
    );
}
