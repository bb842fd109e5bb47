//! The supervisor's view of one process of the graph.

use std::process::{Child, ExitStatus};
use std::time::{Duration, Instant};

use crate::graph::NodeSpec;

/// The recorder is supervised like any node, under this reserved id.
pub const RECORDER_ID: &str = "recorder";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeStatus {
    Running,
    /// Exited and waiting for its restart.
    Restarting,
    /// Exited for good.
    Finished,
}

#[derive(Debug)]
pub struct Managed {
    pub spec: NodeSpec,
    pub child: Option<Child>,
    pub last_pid: u32,
    pub status: NodeStatus,
    pub ready: bool,
    pub spawned_at: Option<Instant>,
    pub last_heartbeat: Option<Instant>,
    pub restarts: u32,
    pub restart_at: Option<Instant>,
    /// The process was killed for missing its liveness deadline: a failure, whatever its
    /// exit status says.
    pub killed_as_hung: bool,
    /// A node of another host: its own `react` runs it; this one only waits for it to be
    /// ready before starting the mission.
    pub remote: bool,
}

impl Managed {
    pub fn new(spec: NodeSpec) -> Self {
        Managed {
            spec,
            child: None,
            last_pid: 0,
            status: NodeStatus::Restarting,
            ready: false,
            spawned_at: None,
            last_heartbeat: None,
            restarts: 0,
            restart_at: None,
            killed_as_hung: false,
            remote: false,
        }
    }

    /// A node another host runs, known here from its heartbeats alone.
    pub fn remote(spec: NodeSpec) -> Self {
        Managed {
            remote: true,
            ..Managed::new(spec)
        }
    }

    pub fn started(&mut self, child: Child) {
        self.last_pid = child.id();
        self.child = Some(child);
        self.status = NodeStatus::Running;
        self.spawned_at = Some(Instant::now());
        self.last_heartbeat = None;
        // A new process is ready when it says so, whatever the last one said.
        self.ready = false;
        self.killed_as_hung = false;
    }

    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// The exit status if the process has exited since the last call.
    pub fn try_reap(&mut self) -> Option<ExitStatus> {
        let status = self.child.as_mut()?.try_wait().ok().flatten()?;
        self.child = None;
        self.status = NodeStatus::Restarting;
        Some(status)
    }

    /// How long a running process has been silent: since its last heartbeat, or since it
    /// started if it has sent none.
    pub fn silence(&self, now: Instant) -> Option<Duration> {
        if self.child.is_none() || self.killed_as_hung {
            return None;
        }
        self.last_heartbeat.or(self.spawned_at).map(|t| now - t)
    }

    pub fn kill_as_hung(&mut self) {
        if let Some(child) = &self.child {
            super::process::signal(child, libc::SIGKILL);
        }
        self.killed_as_hung = true;
    }
}
