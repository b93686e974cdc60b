#!/usr/bin/env python3
"""pattern_relay: republishes every received frame unchanged, as a gazeflow node in Python.

Each frame's FrameInfo and pixels are copied (one memcpy, shared memory to shared memory) into
a new sample with this node's own header: kind frame, its own sequence counter from 0,
producer = this node's id, and the input's capture_ns/source_sequence as lineage. Because the
sequence restarts at 0 and nothing is lost under `policy: block`, a `frame-check` downstream
sees exactly the test pattern `test-pattern` sent.

Ends with exit code 0 when its input is closed upstream and drained, or on SIGINT/SIGTERM.
"""

import sys

import gazeflow_node as gzf

MANIFEST = {
    "description": "Python relay: republishes every frame with its own header, keeping lineage.",
    "inputs": {"frame": {"type": "frame", "doc": "frames to relay", "optional": False}},
    "outputs": {"frame": {"type": "frame", "doc": "the same frames, re-sequenced from 0"}},
    "params": {},
}


def main():
    node = gzf.Node(MANIFEST)
    try:
        out = node.outputs["frame"]
        for msg in node.messages():
            try:
                gzf.unpack_frame_info(msg.payload)
            except gzf.MalformedError as e:
                print(f"pattern_relay: skipping frame {msg.header.sequence}: {e}",
                      file=sys.stderr)
                continue
            out.send_copy(msg.payload, lineage=msg.header)
        print(f"pattern_relay: relayed {out.stats['sent']} frames", file=sys.stderr)
    finally:
        node.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
