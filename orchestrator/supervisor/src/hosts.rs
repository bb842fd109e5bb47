//! Graphs that span computers: which node runs where, and which topics must cross.
//!
//! Each host's `react` runs its own nodes and one bridge. A topic crosses from host A to
//! host B exactly when something on A publishes it and something on B reads it. What each
//! program publishes and reads is known here for the project's own services; a foreign
//! program declares it in the graph file (`publishes`, `subscribes`).

use std::collections::BTreeSet;
use std::path::Path;

use shared_types::bus::raw::find_topic;
use shared_types::topics::*;

use crate::Error;
use crate::graph::{Graph, NodeSpec};

/// The node id of each host's bridge.
pub const BRIDGE_ID: &str = "bridge";

/// What a program publishes and what it reads.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Ports {
    pub publishes: Vec<&'static str>,
    pub subscribes: Vec<&'static str>,
}

fn ports(publishes: &[&'static str], subscribes: &[&'static str]) -> Ports {
    Ports {
        publishes: publishes.to_vec(),
        subscribes: subscribes.to_vec(),
    }
}

/// The topics of the project's services, by program name; every node also publishes
/// heartbeats. `tests/tests/structure.rs` checks this table against the services' code.
pub fn known_ports(program: &str) -> Option<Ports> {
    let heartbeat = GRAPH_HEARTBEAT.name;
    let mut known = match program {
        "react-mapping" => ports(&[MAP_SDF.name], &[MAP_POINTS.name]),
        "react-coverage" => ports(&[MISSION_WAYPOINTS.name], &[]),
        "react-tether" => ports(&[TETHER_PATH.name], &[MAP_SDF.name, ROV_STATE.name]),
        "react-replanner" => ports(
            &[
                MISSION_STATUS.name,
                PLANNER_RECOVERY_PATH.name,
                PLANNER_REFERENCE.name,
            ],
            &[
                MAP_SDF.name,
                MISSION_WAYPOINTS.name,
                ROV_STATE.name,
                TETHER_PATH.name,
            ],
        ),
        "react-control" => ports(
            &[CONTROL_WRENCH.name, GRAPH_EVENTS.name],
            &[
                MAP_SDF.name,
                PLANNER_REFERENCE.name,
                ROV_STATE.name,
                TETHER_PATH.name,
            ],
        ),
        "react-sim" => ports(
            &[ROV_STATE.name, SIM_COVERAGE.name, SIM_TETHER_TRUTH.name],
            &[
                CONTROL_WRENCH.name,
                GRAPH_COMMAND.name,
                GRAPH_RECORDER.name,
                PLANNER_REFERENCE.name,
            ],
        ),
        // Its own topics only: what it forwards are its arguments, and its `graph/clock`
        // describes its own host, so it never crosses.
        "react-bridge" => ports(&[GRAPH_CLOCK.name], &[]),
        _ => return None,
    };
    known.publishes.push(heartbeat);
    Some(known)
}

/// The topics a node of the graph publishes and reads: as the file says, or as known.
fn node_ports(node: &NodeSpec) -> Option<Ports> {
    let program = node.program.file_name()?.to_str()?;
    let mut known = known_ports(program).unwrap_or_default();
    let declared = |list: &Option<Vec<String>>| {
        list.as_ref().map(|names| {
            names
                .iter()
                .filter_map(|n| find_topic(n).map(|t| t.name))
                .collect::<Vec<_>>()
        })
    };
    if node.publishes.is_none() && node.subscribes.is_none() && known_ports(program).is_none() {
        return None;
    }
    if let Some(publishes) = declared(&node.publishes) {
        known.publishes = publishes;
        known.publishes.push(GRAPH_HEARTBEAT.name);
    }
    if let Some(subscribes) = declared(&node.subscribes) {
        known.subscribes = subscribes;
    }
    Some(known)
}

/// What `react` itself and the recorder use on a host: the owner commands the mission,
/// watches every heartbeat and records everything; another host's `react` only follows
/// the owner's commands and the mission's status, and sends its events to the recording.
fn supervisor_ports(owner: bool, records: bool) -> Ports {
    let mut ports = if owner {
        ports(
            &[GRAPH_COMMAND.name, GRAPH_EVENTS.name],
            &[GRAPH_HEARTBEAT.name, MISSION_STATUS.name],
        )
    } else {
        // Its own STOP at shutdown stays on its host: it is not listed here.
        ports(
            &[GRAPH_EVENTS.name],
            &[GRAPH_COMMAND.name, MISSION_STATUS.name],
        )
    };
    if owner && records {
        ports.publishes.push(GRAPH_RECORDER.name);
        ports
            .subscribes
            .extend(shared_types::bus::raw::all_topics().iter().map(|t| t.name));
    }
    ports
}

/// Checks a graph's hosts: names, one owner, every node on a declared host, and that the
/// topics of every node are known or declared.
pub fn check(graph: &Graph) -> Result<(), Error> {
    let path = || graph.path.clone();
    let bad = |why: String| Error::Hosts { path: path(), why };
    if graph.hosts.is_empty() {
        if let Some(node) = graph.nodes.iter().find(|n| n.host.is_some()) {
            return Err(bad(format!(
                "node '{}' names host '{}', but the graph declares no [[host]]",
                node.id,
                node.host.as_deref().unwrap_or_default()
            )));
        }
        return Ok(());
    }
    let mut names = BTreeSet::new();
    for host in &graph.hosts {
        if shared_types::Namespace::new(&host.name).is_err() || host.name.len() > 10 {
            return Err(bad(format!(
                "host name '{}' must be 1 to 10 characters from a-z, 0-9 and '-'",
                host.name
            )));
        }
        if !names.insert(host.name.as_str()) {
            return Err(bad(format!("host '{}' is declared twice", host.name)));
        }
    }
    if graph.hosts.len() != 2 {
        // A vehicle and a topside: each topic has one sending bridge, which is what the
        // bridges' once-only delivery counts on.
        return Err(bad(format!(
            "a graph spans exactly two hosts; this one declares {}",
            graph.hosts.len()
        )));
    }
    let owners = graph.hosts.iter().filter(|h| h.owner).count();
    if owners != 1 {
        return Err(bad(format!(
            "exactly one [[host]] must have owner = true (the one that starts, ends and records the mission); {owners} do"
        )));
    }
    for node in &graph.nodes {
        match &node.host {
            None => {
                return Err(bad(format!(
                    "node '{}' has no host; declared hosts: {}",
                    node.id,
                    names.iter().copied().collect::<Vec<_>>().join(", ")
                )));
            }
            Some(host) if !names.contains(host.as_str()) => {
                return Err(bad(format!("node '{}': unknown host '{host}'", node.id)));
            }
            Some(_) => {}
        }
        for name in node.publishes.iter().chain(&node.subscribes).flatten() {
            if find_topic(name).is_none() {
                return Err(bad(format!(
                    "node '{}': '{name}' is not a topic of the table",
                    node.id
                )));
            }
        }
        if node_ports(node).is_none() {
            return Err(bad(format!(
                "node '{}' runs '{}', whose topics react does not know: give it publishes = [...] and subscribes = [...]",
                node.id,
                node.program.display()
            )));
        }
    }
    Ok(())
}

/// The topics host `host`'s bridge sends and receives.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Routes {
    pub export: Vec<String>,
    pub import: Vec<String>,
}

/// Which topics cross to and from `host`, for a checked graph; `records` says whether the
/// owner runs a recorder.
pub fn routes(graph: &Graph, host: &str, records: bool) -> Routes {
    let mut on_host: Vec<(String, Ports)> = graph
        .nodes
        .iter()
        .filter_map(|n| Some((n.host.clone()?, node_ports(n)?)))
        .collect();
    for h in &graph.hosts {
        on_host.push((h.name.clone(), supervisor_ports(h.owner, records)));
    }
    let uses = |here: bool, pick: fn(&Ports) -> &Vec<&'static str>| {
        on_host
            .iter()
            .filter(|(h, _)| (h == host) == here)
            .flat_map(|(_, p)| pick(p).iter().copied())
            .collect::<BTreeSet<&str>>()
    };
    let published_here = uses(true, |p| &p.publishes);
    let read_here = uses(true, |p| &p.subscribes);
    let published_elsewhere = uses(false, |p| &p.publishes);
    let read_elsewhere = uses(false, |p| &p.subscribes);
    let crosses = |t: &&&str| **t != GRAPH_CLOCK.name;
    Routes {
        export: published_here
            .intersection(&read_elsewhere)
            .filter(crosses)
            .map(|t| t.to_string())
            .collect(),
        import: read_here
            .intersection(&published_elsewhere)
            .filter(crosses)
            .map(|t| t.to_string())
            .collect(),
    }
}

/// The host `--host` names, or an error listing the graph's hosts.
pub fn named_host<'a>(graph: &'a Graph, host: &str) -> Result<&'a crate::graph::HostSpec, Error> {
    graph.host(host).ok_or_else(|| Error::Hosts {
        path: graph.path.clone(),
        why: if graph.hosts.is_empty() {
            format!("--host {host}: the graph declares no [[host]]")
        } else {
            let names: Vec<&str> = graph.hosts.iter().map(|h| h.name.as_str()).collect();
            format!("--host {host}: the graph's hosts are {}", names.join(", "))
        },
    })
}

/// The bridge node of `host`: `react-bridge` beside `react`, with its routes and the
/// host's endpoints.
pub fn bridge_spec(
    graph: &Graph,
    host: &str,
    run_id: &str,
    records: bool,
    sibling_dir: &Path,
) -> Result<NodeSpec, Error> {
    let spec = named_host(graph, host)?;
    let program = sibling_dir.join("react-bridge");
    let routes = routes(graph, host, records);
    let mut args = vec![
        "--run-id".to_string(),
        run_id.to_string(),
        "--host".to_string(),
        host.to_string(),
    ];
    if !routes.export.is_empty() {
        args.extend(["--export".to_string(), routes.export.join(",")]);
    }
    if !routes.import.is_empty() {
        args.extend(["--import".to_string(), routes.import.join(",")]);
    }
    for endpoint in &spec.listen {
        args.extend(["--listen".to_string(), endpoint.clone()]);
    }
    for endpoint in &spec.connect {
        args.extend(["--connect".to_string(), endpoint.clone()]);
    }
    Ok(NodeSpec {
        id: BRIDGE_ID.into(),
        program,
        args,
        env: Default::default(),
        restart: Default::default(),
        liveness_ms: 3000,
        required: true,
        host: Some(host.to_string()),
        publishes: None,
        subscribes: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The example split: the vehicle runs the sim and the controller, the topside the rest.
    fn split(extra: &str) -> Result<Graph, Error> {
        let mut text = String::from(
            "[graph]\nname = \"split\"\n\
             [[host]]\nname = \"vehicle\"\nlisten = [\"tcp/127.0.0.1:7447\"]\n\
             [[host]]\nname = \"topside\"\nowner = true\nconnect = [\"tcp/127.0.0.1:7447\"]\n",
        );
        for (id, run, host) in [
            ("mapping", "react-mapping", "topside"),
            ("coverage", "react-coverage", "topside"),
            ("tether", "react-tether", "topside"),
            ("replanner", "react-replanner", "topside"),
            ("sim", "react-sim", "vehicle"),
            ("control", "react-control", "vehicle"),
        ] {
            text += &format!("[[node]]\nid = \"{id}\"\nrun = \"{run}\"\nhost = \"{host}\"\n");
        }
        text += extra;
        text += "[record]\npath = \"x.mcap\"\n";
        // The services' programs need not exist: `sh` stands in, renamed by a symlink.
        let dir = std::env::temp_dir().join(format!("react-hosts-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for program in [
            "react-mapping",
            "react-coverage",
            "react-tether",
            "react-replanner",
            "react-sim",
            "react-control",
            "foreign",
        ] {
            let _ = std::os::unix::fs::symlink("/bin/sh", dir.join(program));
        }
        crate::graph::parse(&dir.join("graph.toml"), &text, &dir)
    }

    #[test]
    fn exactly_the_topics_read_across_the_link_cross_it() {
        let graph = split("").unwrap();
        let vehicle = routes(&graph, "vehicle", true);
        let topside = routes(&graph, "topside", true);
        assert_eq!(
            vehicle.import,
            [
                "graph/command",
                "graph/recorder",
                "map/sdf",
                "mission/status",
                "planner/reference",
                "tether/path"
            ]
        );
        // Everything the vehicle publishes is recorded on the topside.
        assert_eq!(
            vehicle.export,
            [
                "control/wrench",
                "graph/events",
                "graph/heartbeat",
                "rov/state",
                "sim/coverage",
                "sim/tether_truth"
            ]
        );
        // What one host sends the other receives, and nothing else.
        assert_eq!(topside.export, vehicle.import);
        assert_eq!(topside.import, vehicle.export);
        // Without a recorder, only what the vehicle's nodes feed the topside's crosses.
        let unrecorded = routes(&graph, "vehicle", false);
        assert_eq!(unrecorded.export, ["graph/heartbeat", "rov/state"]);
    }

    #[test]
    fn a_foreign_program_crosses_by_the_topics_it_declares() {
        let graph = split(
            "[[node]]\nid = \"viewer\"\nrun = \"foreign\"\nhost = \"vehicle\"\n\
             subscribes = [\"tether/path\"]\npublishes = []\n",
        )
        .unwrap();
        assert!(
            routes(&graph, "vehicle", true)
                .import
                .contains(&"tether/path".to_string())
        );
    }

    #[test]
    fn bad_hosts_are_one_line_errors_naming_what_is_wrong() {
        let cases = [
            (
                "[[node]]\nid = \"x\"\nrun = \"foreign\"\nhost = \"vehicle\"\n",
                "whose topics react does not know",
            ),
            (
                "[[node]]\nid = \"x\"\nrun = \"react-sim\"\nhost = \"boat\"\n",
                "unknown host 'boat'",
            ),
            (
                "[[node]]\nid = \"x\"\nrun = \"react-sim\"\n",
                "node 'x' has no host",
            ),
            (
                "[[node]]\nid = \"x\"\nrun = \"foreign\"\nhost = \"vehicle\"\npublishes = [\"rov/stat\"]\n",
                "'rov/stat' is not a topic",
            ),
            (
                "[[host]]\nname = \"vehicle\"\n",
                "host 'vehicle' is declared twice",
            ),
            (
                "[[host]]\nname = \"boat\"\n",
                "a graph spans exactly two hosts; this one declares 3",
            ),
        ];
        for (extra, expected) in cases {
            let err = split(extra).unwrap_err().to_string();
            assert!(err.contains(expected), "{err}");
            assert!(!err.contains('\n'), "{err}");
        }
        let two_owners = split("").map(|mut g| {
            g.hosts[0].owner = true;
            check(&g)
        });
        let err = two_owners.unwrap().unwrap_err().to_string();
        assert!(
            err.contains("exactly one [[host]] must have owner = true"),
            "{err}"
        );
    }
}
