//! The layering the architecture promises, checked on the manifests and sources: no service
//! crate depends on another service's crate (models live in `services/models/`), and every
//! service binary only wires topics to its library's node.

use std::path::Path;

use react_e2e::repo_root;

/// The service crates: one per process of the graph.
const SERVICES: [(&str, &str); 6] = [
    ("react-mapping", "services/mapping"),
    ("react-tether", "services/tether"),
    ("react-replanner", "services/replanner"),
    ("react-control", "services/control"),
    ("react-coverage", "services/coverage"),
    ("react-sim", "sim"),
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
