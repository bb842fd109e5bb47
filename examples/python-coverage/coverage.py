#!/usr/bin/env python3
"""A coverage-path source in Python: a drop-in for the Rust `react-coverage` service.

It speaks the graph's protocol exactly as `shared-types` does (see README.md):

* iceoryx2 config: the default one with the run's file prefix `rx_<run>_`;
* service names `react/<run>/<topic>`, with the QoS of `shared-types/src/topics.rs`;
* `mission/waypoints` (latched): one `react::WaypointList`, stamp seq 1, then a notification on
  the `mission/waypoints` event service; late subscribers ask on `mission/waypoints.connect`
  and get the history through `update_connections`;
* `graph/heartbeat`: a `react::NodeHeartbeat` with state READY every 250 ms;
* exits 0 on SIGTERM/SIGINT.

Usage: coverage.py [--home X,Y,Z] [--plan PLAN.csv | helix options]
"""

import signal


class Terminated(BaseException):
    """SIGTERM/SIGINT before iceoryx2's own handler takes over (at the first WaitSet wait).

    A BaseException, like KeyboardInterrupt, so that no `except Exception` swallows it."""


def _terminate(signum, frame):
    raise Terminated()


if __name__ == "__main__":  # as early as possible: the rest of start-up is then covered
    signal.signal(signal.SIGTERM, _terminate)
    signal.signal(signal.SIGINT, _terminate)

import argparse  # noqa: E402
import ctypes  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

PROG = "coverage.py"

# --------------------------------------------------------------------------------------------
# The fixed layouts, mirrored from shared-types/src/{stamp,messages}.rs.
# --------------------------------------------------------------------------------------------

MAX_WAYPOINTS = 4096
NODE_ID_BYTES = 48
STATE_STARTING = 0
STATE_READY = 1


class Stamp(ctypes.Structure):
    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("mission_time_ns", ctypes.c_uint64),
        ("send_time_ns", ctypes.c_uint64),
        ("cause_seq", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name():
        return "react::Stamp"


class Waypoint(ctypes.Structure):
    _fields_ = [
        ("position", ctypes.c_double * 3),
        ("yaw", ctypes.c_double),
        ("pitch", ctypes.c_double),
    ]

    @staticmethod
    def type_name():
        return "react::Waypoint"


class WaypointList(ctypes.Structure):
    _fields_ = [
        ("stamp", Stamp),
        ("count", ctypes.c_uint32),
        ("_pad0", ctypes.c_uint8 * 4),
        ("home", ctypes.c_double * 3),
        ("waypoints", Waypoint * MAX_WAYPOINTS),
    ]

    @staticmethod
    def type_name():
        # iceoryx2's Python binding takes the payload type name from this method
        # (iceoryx2/type_name.py: get_type_name); it must equal the Rust #[type_name].
        return "react::WaypointList"


class NodeHeartbeat(ctypes.Structure):
    _fields_ = [
        ("stamp", Stamp),
        ("node_id", ctypes.c_uint8 * NODE_ID_BYTES),
        ("pid", ctypes.c_uint32),
        ("state", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name():
        return "react::NodeHeartbeat"


# (type, size, align, {field: offset}) as the Rust fixed_layout! asserts them.
EXPECTED_LAYOUTS = [
    (Stamp, 32, 8, {"seq": 0, "mission_time_ns": 8, "send_time_ns": 16, "cause_seq": 24}),
    (Waypoint, 40, 8, {"position": 0, "yaw": 24, "pitch": 32}),
    (WaypointList, 163904, 8, {"stamp": 0, "count": 32, "_pad0": 36, "home": 40, "waypoints": 64}),
    (NodeHeartbeat, 88, 8, {"stamp": 0, "node_id": 32, "pid": 80, "state": 84}),
]


def check_layouts():
    """Fails (one line) unless every mirror has the Rust size, alignment and offsets."""
    for ty, size, align, offsets in EXPECTED_LAYOUTS:
        if ctypes.sizeof(ty) != size or ctypes.alignment(ty) != align:
            raise LayoutError(
                f"{ty.type_name()}: ctypes gives size {ctypes.sizeof(ty)} align "
                f"{ctypes.alignment(ty)}, Rust has size {size} align {align}"
            )
        for name, offset in offsets.items():
            actual = getattr(ty, name).offset
            if actual != offset:
                raise LayoutError(f"{ty.type_name()}.{name}: offset {actual}, Rust has {offset}")


class LayoutError(Exception):
    pass


def _fnv1a(h, data):
    """shared-types/src/digest.rs Fnv1a::bytes: the bytes, then their length as u64 LE."""
    data = bytes(data)
    for b in data + len(data).to_bytes(8, "little"):
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def plan_digest(msg):
    """WaypointList::digest: what the replanner reports as `plan_digest` on mission/status."""
    h = 0xCBF29CE484222325
    h = _fnv1a(h, int(msg.count).to_bytes(4, "little"))
    for c in msg.home:
        h = _fnv1a(h, ctypes.c_double(c))
    for w in msg.waypoints[: min(msg.count, MAX_WAYPOINTS)]:
        h = _fnv1a(h, w)
    return h


_SCALARS = {
    ctypes.c_uint8: "u8",
    ctypes.c_uint16: "u16",
    ctypes.c_uint32: "u32",
    ctypes.c_uint64: "u64",
    ctypes.c_int32: "i32",
    ctypes.c_int64: "i64",
    ctypes.c_float: "f32",
    ctypes.c_double: "f64",
}


def describe(ty):
    """The layout of a ctypes type in the recorder's schema format (react.layout.v1+json)."""
    if isinstance(ty, type) and issubclass(ty, ctypes.Structure):
        return {
            "kind": "struct",
            "layout": {
                "type_name": ty.type_name(),
                "size": ctypes.sizeof(ty),
                "align": ctypes.alignment(ty),
                "fields": [
                    {"name": name, "offset": getattr(ty, name).offset, "type": describe(fty)}
                    for name, fty in ty._fields_
                ],
            },
        }
    if isinstance(ty, type) and issubclass(ty, ctypes.Array):
        return {"kind": "array", "element": describe(ty._type_), "len": ty._length_}
    for scalar, name in _SCALARS.items():
        if ty is scalar:
            return {"kind": "scalar", "scalar": name}
    raise LayoutError(f"no schema type for {ty!r}")


# --------------------------------------------------------------------------------------------
# Arguments and the plan.
# --------------------------------------------------------------------------------------------


class UsageError(Exception):
    pass


class Parser(argparse.ArgumentParser):
    """argparse, but an error is one line and exit code 2."""

    def error(self, message):
        raise UsageError(message)


def parse_vec3(text):
    """`x,y,z` into three finite numbers, as shared_types::service::parse_vec3."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"'{text}': expected x,y,z")
    out = []
    for part in parts:
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}': '{part}' is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"'{text}': '{part}' is not finite")
        out.append(value)
    return out


VEC3_OPTIONS = ("--home", "--axis-start", "--axis-end")
HELIX_DEFAULTS = {
    "axis_start": [-0.9, 0.0, 1.5],
    "axis_end": [0.9, 0.0, 1.5],
    "radius": 1.0,
    "turns": 2.0,
    "points_per_turn": 8,
    "turn": "clockwise",
}


def parse_args(argv):
    # Let `--home 0,-2.5,1.5` through as clap's allow_hyphen_values does: argparse would take
    # the value for an option.
    joined = []
    i = 0
    while i < len(argv):
        if argv[i] in VEC3_OPTIONS and i + 1 < len(argv):
            joined.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            joined.append(argv[i])
            i += 1
    parser = Parser(prog=PROG, description="Publishes a coverage plan on mission/waypoints.")
    parser.add_argument(
        "--home",
        type=parse_vec3,
        default=[0.0, -2.5, 1.5],
        help="tether deployment point x,y,z (m, NED); the mission starts and ends here",
    )
    parser.add_argument("--plan", help="CSV of waypoints: x,y,z,yaw[,pitch] per row, optional header")
    helix = parser.add_argument_group("helix (the default plan, as react-coverage helix)")
    helix.add_argument("--axis-start", type=parse_vec3)
    helix.add_argument("--axis-end", type=parse_vec3)
    helix.add_argument("--radius", type=float)
    helix.add_argument("--turns", type=float)
    helix.add_argument("--points-per-turn", type=int)
    helix.add_argument("--turn", choices=["clockwise", "counterclockwise"])
    parser.add_argument(
        "--print-layout",
        action="store_true",
        help="print the ctypes layouts as react.layout.v1+json and exit",
    )
    args = parser.parse_args(joined)
    given = [k for k in HELIX_DEFAULTS if getattr(args, k) is not None]
    if args.plan is not None and given:
        raise UsageError("--plan cannot be combined with helix options (--" + given[0].replace("_", "-") + ")")
    for key, value in HELIX_DEFAULTS.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    return args


def helix_waypoints(axis_start, axis_end, radius, turns, points_per_turn, turn):
    """Port of services/coverage/src/helix.rs: evenly spaced in angle, each looking at the axis."""
    axis = [e - s for s, e in zip(axis_start, axis_end)]
    length = math.sqrt(sum(a * a for a in axis))
    if length < 1e-9:
        raise UsageError("helix: the axis start and end coincide")
    if not (radius > 0.0 and math.isfinite(radius)):
        raise UsageError(f"helix: radius {radius} must be positive")
    if not (turns > 0.0 and math.isfinite(turns)):
        raise UsageError(f"helix: turns {turns} must be positive")
    if points_per_turn < 3:
        raise UsageError("helix: at least 3 points per turn are needed")
    along = [a / length for a in axis]
    # A unit vector across the axis, preferring "up" (-z in NED) so the helix starts above.
    up = [0.0, 0.0, -1.0]
    d = sum(a * b for a, b in zip(along, up))
    candidate = [u - a * d for u, a in zip(up, along)]
    norm = math.sqrt(sum(c * c for c in candidate))
    u = [c / norm for c in candidate] if norm > 1e-6 else [1.0, 0.0, 0.0]
    v = [
        along[1] * u[2] - along[2] * u[1],
        along[2] * u[0] - along[0] * u[2],
        along[0] * u[1] - along[1] * u[0],
    ]
    sign = 1.0 if turn == "clockwise" else -1.0
    # Rust's f64::round rounds half away from zero; the product is positive here.
    count = int(math.floor(turns * points_per_turn + 0.5)) + 1
    last_yaw = 0.0
    points = []
    for i in range(count):
        s = i / (count - 1)
        angle = sign * s * turns * math.tau
        radial = [ui * math.cos(angle) + vi * math.sin(angle) for ui, vi in zip(u, v)]
        position = [p + a * s + r * radius for p, a, r in zip(axis_start, axis, radial)]
        look = [-r for r in radial]
        horizontal = math.sqrt(look[0] * look[0] + look[1] * look[1])
        # Straight above or below the axis the heading is free: keep the last one.
        if horizontal > 0.2:
            last_yaw = math.atan2(look[1], look[0])
        # Pitch positive looking down (+z in NED), as the camera model takes it.
        points.append((position, last_yaw, math.atan2(look[2], horizontal)))
    return points


def read_plan(path):
    """As services/coverage/src/plan.rs parse_csv: rows `x,y,z,yaw[,pitch]`, blank lines and
    `#` comments skipped, a header allowed on line 1, pitch 0 when left out."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise UsageError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise UsageError(f"{path}: not UTF-8 text") from None
    points = []
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        try:
            values = [float(f.strip()) for f in text.split(",")]
        except ValueError:
            values = None
        if values is None or not all(math.isfinite(v) for v in values):
            if number == 1:
                continue  # a header row
            raise UsageError(f"{path}:{number}: expected finite numbers x,y,z,yaw[,pitch]")
        if len(values) not in (4, 5):
            raise UsageError(f"{path}:{number}: {len(values)} values, expected x,y,z,yaw[,pitch]")
        pitch = values[4] if len(values) == 5 else 0.0
        points.append((values[0:3], values[3], pitch))
    if not points:
        raise UsageError(f"{path}: the plan has no waypoints")
    return points


# --------------------------------------------------------------------------------------------
# The bus, as shared-types/src/bus does it.
# --------------------------------------------------------------------------------------------

# (history, buffer, max_publishers, max_subscribers, max_nodes, notify): shared-types/src/topics.rs
QOS_LATCHED = (1, 4, 2, 8, 64, True)
QOS_HEARTBEAT = (0, 64, 64, 4, 64, False)
HEARTBEAT_PERIOD_S = 0.25


def run_id_from_env():
    run = os.environ.get("REACT_NAMESPACE", "default")
    ok = 0 < len(run) <= 24 and all(c in "abcdefghijklmnopqrstuvwxyz0123456789-" for c in run)
    if not ok:
        raise UsageError(
            f"REACT_NAMESPACE: invalid run id '{run}': use 1 to 24 characters from a-z, 0-9 and '-'"
        )
    return run


def monotonic_ns():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def encode_node_id(node_id):
    raw = node_id.encode("utf-8")[:NODE_ID_BYTES]
    raw = raw.decode("utf-8", errors="ignore").encode("utf-8")  # cut at a character boundary
    return (ctypes.c_uint8 * NODE_ID_BYTES)(*raw)


class Bus:
    def __init__(self, iox2, run, node_id):
        self.iox2 = iox2
        self.run = run
        self.node_id = node_id
        config = iox2.config.default()  # = Config::default(), not a config file
        config.global_cfg.prefix = iox2.FileName.new(f"rx_{run}_")
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(node_id))
            .config(config)
            .create(iox2.ServiceType.Ipc)
        )

    def service_name(self, topic):
        return self.iox2.ServiceName.new(f"react/{self.run}/{topic}")

    def open_event(self, topic):
        return (
            self.node.service_builder(self.service_name(topic))
            .event()
            .max_notifiers(16)
            .max_listeners(16)
            .max_nodes(64)
            .open_or_create()
        )

    def publisher(self, topic, payload, qos):
        history, buffer, max_pub, max_sub, max_nodes, notify = qos
        service = (
            self.node.service_builder(self.service_name(topic))
            .publish_subscribe(payload)
            .history_size(history)
            .subscriber_max_buffer_size(buffer)
            .subscriber_max_borrowed_samples(2)
            .max_publishers(max_pub)
            .max_subscribers(max_sub)
            .max_nodes(max_nodes)
            .open_or_create()
        )
        port = service.publisher_builder().max_loaned_samples(1).create()
        notifier = self.open_event(topic).notifier_builder().create() if notify else None
        connect = self.open_event(f"{topic}.connect").listener_builder().create() if history > 0 else None
        return Publisher(topic, port, notifier, connect)


class Publisher:
    def __init__(self, topic, port, notifier, connect_listener):
        self.topic = topic
        self.port = port
        self.notifier = notifier
        self.connect_listener = connect_listener

    def send_with(self, size, fill):
        """Loans a sample, zeroes it, lets `fill` write it in place, stamps and sends it."""
        sample = self.port.loan_uninit()
        ctypes.memset(sample.payload_ptr, 0, size)
        msg = sample.payload().contents
        fill(msg)
        msg.stamp.send_time_ns = monotonic_ns()
        sample.assume_init().send()
        self.wake_subscribers()

    def wake_subscribers(self):
        if self.notifier is not None:
            self.notifier.notify()

    def serve(self):
        """A late subscriber asked for the history (Publisher::serve in publisher.rs)."""
        if self.connect_listener is not None and self.connect_listener.try_wait():
            self.port.update_connections()
            self.wake_subscribers()

    def close(self):
        for port in (self.connect_listener, self.notifier, self.port):
            if port is not None:
                port.delete()


def serve_forever(bus, plan, home):
    iox2 = bus.iox2
    heartbeat = bus.publisher("graph/heartbeat", NodeHeartbeat, QOS_HEARTBEAT)
    waypoints = bus.publisher("mission/waypoints", WaypointList, QOS_LATCHED)
    node_id = encode_node_id(bus.node_id)
    pid = os.getpid()
    beats = [0]

    def send_heartbeat(state):
        beats[0] += 1

        def fill(msg):
            msg.stamp.seq = beats[0]
            msg.node_id = node_id
            msg.pid = pid
            msg.state = state

        heartbeat.send_with(ctypes.sizeof(NodeHeartbeat), fill)

    digest = []

    def fill_plan(msg):
        msg.stamp.seq = 1
        msg.count = len(plan)
        msg.home[:] = home
        for slot, (position, yaw, pitch) in zip(msg.waypoints, plan):
            slot.position[:] = position
            slot.yaw = yaw
            slot.pitch = pitch
        digest.append(plan_digest(msg))  # of the bytes in shared memory, as sent

    waypoints.send_with(ctypes.sizeof(WaypointList), fill_plan)
    print(
        f"{PROG}: published {len(plan)} waypoints on react/{bus.run}/mission/waypoints"
        f" (plan digest {digest[0]:#018x})",
        file=sys.stderr,
    )
    send_heartbeat(STATE_READY)  # Bus::set_ready

    waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    connect_guard = waitset.attach_notification(waypoints.connect_listener)
    # Under the orchestrator, leave once it is gone (shared-types/src/bus/orphan.rs).
    parent = os.getppid() if "REACT_SUPERVISED" in os.environ else None
    exit_code = 0
    send_heartbeat(STATE_READY)  # EventLoop::run sends one before its first wait
    next_heartbeat = time.monotonic() + HEARTBEAT_PERIOD_S
    try:
        while True:
            timeout = max(0.0, next_heartbeat - time.monotonic())
            fired, result = waitset.wait_and_process_with_timeout(iox2.Duration.from_secs_f64(timeout))
            if result in (iox2.WaitSetRunResult.TerminationRequest, iox2.WaitSetRunResult.Interrupt):
                break
            if any(a.has_event_from(connect_guard) for a in fired):
                waypoints.serve()
            if time.monotonic() >= next_heartbeat:
                send_heartbeat(STATE_READY)
                next_heartbeat = time.monotonic() + HEARTBEAT_PERIOD_S
            if parent is not None and os.getppid() != parent:
                exit_code = 70
                break
    finally:
        connect_guard.delete()
        waitset.delete()
        waypoints.close()
        heartbeat.close()
    return exit_code


def main(argv):
    try:
        check_layouts()
        args = parse_args(argv)
        if os.environ.get("REACT_CHECK_ARGS"):
            return 0  # only the command line was to be checked, as the Rust binaries do
        if args.print_layout:
            import json

            for ty in (WaypointList, NodeHeartbeat):
                print(json.dumps(describe(ty)["layout"], separators=(",", ":")))
            return 0
        if args.plan is not None:
            plan = read_plan(args.plan)
        else:
            plan = helix_waypoints(
                args.axis_start, args.axis_end, args.radius, args.turns, args.points_per_turn, args.turn
            )
        if len(plan) > MAX_WAYPOINTS:
            raise UsageError(f"{len(plan)} waypoints exceed the capacity of {MAX_WAYPOINTS}")
    except UsageError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except Terminated:
        return 0
    except LayoutError as e:
        print(f"{PROG}: error: layout mismatch: {e}", file=sys.stderr)
        return 1

    try:
        import iceoryx2 as iox2
    except Terminated:
        return 0
    except ImportError as e:
        print(f"{PROG}: error: {e} (python3 -m pip install iceoryx2==0.10.0)", file=sys.stderr)
        return 1
    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    try:
        run = run_id_from_env()
    except UsageError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    try:
        bus = Bus(iox2, run, os.environ.get("REACT_NODE_ID", "coverage"))
        return serve_forever(bus, plan, args.home)
    except Terminated:
        return 0
    except Exception as e:  # one line, like shared_types::service::run_main
        print(f"{PROG}: error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
