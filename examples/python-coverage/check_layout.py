#!/usr/bin/env python3
"""Checks the ctypes mirrors in coverage.py against the Rust layouts stored in a recording.

The recorder writes every channel's schema as `react.layout.v1+json` (shared-types/src/layout.rs:
type name, size, alignment, every field's offset and type). This reads those schema records
straight from the MCAP file (no MCAP library needed) and compares them with what coverage.py
derives from its ctypes structs.

Usage: check_layout.py RECORDING.mcap     exit 0 if every mirrored type matches, 1 otherwise
"""

import json
import os
import struct
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import coverage  # noqa: E402

MAGIC = b"\x89MCAP0\r\n"
OP_SCHEMA = 0x03
ENCODING = "react.layout.v1+json"


def schemas(path):
    """Every top-level Schema record of the file: {name: parsed layout JSON}."""
    with open(path, "rb") as f:
        data = f.read()
    if not data.startswith(MAGIC):
        raise ValueError(f"{path}: not an MCAP file")
    found = {}
    pos = len(MAGIC)
    while pos + 9 <= len(data):
        op = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        body = data[pos + 9 : pos + 9 + length]
        pos += 9 + length
        if op != OP_SCHEMA:
            continue
        (name_len,) = struct.unpack_from("<I", body, 2)
        name = body[6 : 6 + name_len].decode()
        offset = 6 + name_len
        (enc_len,) = struct.unpack_from("<I", body, offset)
        encoding = body[offset + 4 : offset + 4 + enc_len].decode()
        offset += 4 + enc_len
        (data_len,) = struct.unpack_from("<I", body, offset)
        if encoding == ENCODING:
            found[name] = json.loads(body[offset + 4 : offset + 4 + data_len])
    return found


def main(argv):
    if len(argv) != 1:
        print("usage: check_layout.py RECORDING.mcap", file=sys.stderr)
        return 2
    try:
        rust = schemas(argv[0])
    except (OSError, ValueError) as e:
        print(f"check_layout.py: error: {e}", file=sys.stderr)
        return 2
    ok = True
    for ty in (coverage.WaypointList, coverage.NodeHeartbeat):
        mine = coverage.describe(ty)["layout"]
        theirs = rust.get(mine["type_name"])
        if theirs is None:
            print(f"{mine['type_name']}: not in the recording")
            ok = False
        elif theirs == mine:
            print(f"{mine['type_name']}: matches ({mine['size']} bytes, align {mine['align']})")
        else:
            print(f"{mine['type_name']}: DIFFERS\n  rust:   {json.dumps(theirs)}\n  python: {json.dumps(mine)}")
            ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
