#!/usr/bin/env python3
"""Watch a topic of a running REACT graph over Zenoh, from Python, with no project code.

A bridge that sends a topic answers `react/<run>/_layout/<topic>` with the topic's layout
(type name, size, and every field's offset and type, as JSON); the messages themselves are
the fixed-layout bytes on `react/<run>/<topic>`. This script asks for the layout, then
decodes each message with it alone and prints it as one JSON line.

    python3 -m pip install eclipse-zenoh==1.10.2
    python3 examples/two-hosts/watch_state.py --connect tcp/127.0.0.1:17447 --run demo

It prints `subscribed` on stderr once it listens, and exits after --count messages.
"""

import argparse
import json
import struct
import sys
import time

import zenoh

SCALARS = {
    "u8": "B", "u16": "H", "u32": "I", "u64": "Q",
    "i32": "i", "i64": "q", "f32": "f", "f64": "d",
}


def decode(field_type, data, offset):
    """The value of a field of `field_type` at `offset` of `data`, by the layout alone."""
    kind = field_type["kind"]
    if kind == "scalar":
        fmt = "<" + SCALARS[field_type["scalar"]]
        return struct.unpack_from(fmt, data, offset)[0]
    if kind == "array":
        element = field_type["element"]
        step = size_of(element)
        return [decode(element, data, offset + i * step) for i in range(field_type["len"])]
    return decode_struct(field_type["layout"], data, offset)


def size_of(field_type):
    kind = field_type["kind"]
    if kind == "scalar":
        return struct.calcsize("<" + SCALARS[field_type["scalar"]])
    if kind == "array":
        return size_of(field_type["element"]) * field_type["len"]
    return field_type["layout"]["size"]


def decode_struct(layout, data, offset=0):
    return {
        f["name"]: decode(f["type"], data, offset + f["offset"])
        for f in layout["fields"]
        if not f["name"].startswith("_")
    }


def ask_layout(session, run, topic, wait_s):
    """The topic's layout, asked for until a bridge answers."""
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline:
        for reply in session.get(f"react/{run}/_layout/{topic}", timeout=1.0):
            if reply.ok is not None:
                return json.loads(reply.ok.payload.to_bytes())
        time.sleep(0.2)
    sys.exit(f"watch_state: no bridge answered with the layout of '{topic}' in {wait_s} s")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", required=True, help="a bridge's endpoint, e.g. tcp/127.0.0.1:17447")
    parser.add_argument("--run", required=True, help="the run id both hosts were given")
    parser.add_argument("--topic", default="rov/state")
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--wait", type=float, default=60.0, help="how long to wait for a bridge (s)")
    args = parser.parse_args()

    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("peer"))
    config.insert_json5("connect/endpoints", json.dumps([args.connect]))
    config.insert_json5("listen/endpoints", json.dumps([]))
    config.insert_json5("scouting/multicast/enabled", json.dumps(False))
    with zenoh.open(config) as session:
        layout = ask_layout(session, args.run, args.topic, args.wait)
        with session.declare_subscriber(f"react/{args.run}/{args.topic}") as subscriber:
            print("subscribed", file=sys.stderr, flush=True)
            for received, sample in enumerate(subscriber, start=1):
                data = sample.payload.to_bytes()
                if len(data) != layout["size"]:
                    sys.exit(f"watch_state: {args.topic}: {len(data)} bytes, the layout says {layout['size']}")
                print(json.dumps(decode_struct(layout, data)), flush=True)
                if received >= args.count:
                    break


if __name__ == "__main__":
    main()
