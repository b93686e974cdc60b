#!/usr/bin/env python3
"""Subscribe to a gazeflow edge that crosses machines, with the public `eclipse-zenoh` package.

A machine's bridge publishes every stream that another machine reads under
`gazeflow/<graph>/<node>/<output>/<codec>` (see docs/remote.md). This program dials that
machine like a gazeflow peer would, and prints each message's header. For `raw` streams the
payload follows the 64-byte header as it was in shared memory; for `jpeg`/`png` it is the
16-byte frame info followed by an image file.

    pip install eclipse-zenoh==1.10.2
    python3 zenoh_subscribe.py tcp/10.0.0.1:7447 gazeflow/demo/camera/frame/raw --count 30
"""

import argparse
import json
import struct
import sys
import threading

import zenoh

HEADER = struct.Struct("<4sHHQQQQII16s")  # magic, version, kind, sequence, capture_ns,
# publish_ns, source_sequence, payload_len, flags, producer
FRAME_INFO = struct.Struct("<IIII")  # width, height, stride, encoding
ATTACHMENT = struct.Struct("<4sBBHQ")  # "GZR1", codec id, flags (1 = end), 0, link sequence
CODECS = {0: "raw", 1: "lz4", 2: "zstd", 3: "jpeg", 4: "png"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("endpoint", help="the publishing machine's listen endpoint, e.g. tcp/10.0.0.1:7447")
    ap.add_argument("key", help="gazeflow/<graph>/<node>/<output>/<codec>")
    ap.add_argument("--count", type=int, default=10, help="messages to print before exiting")
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for them")
    args = ap.parse_args()

    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("connect/endpoints", json.dumps([args.endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    done = threading.Event()
    seen = []

    def on_sample(sample: zenoh.Sample) -> None:
        body = sample.payload.to_bytes()
        att = sample.attachment.to_bytes() if sample.attachment is not None else b""
        magic, codec, flags, _, link_seq = ATTACHMENT.unpack_from(att)
        if flags & 1:
            print("end of stream", flush=True)
            done.set()
            return
        (m, version, kind, seq, capture_ns, publish_ns, src_seq, plen, _, producer) = HEADER.unpack_from(body)
        line = {
            "magic": m.decode(), "kind": kind, "sequence": seq, "source_sequence": src_seq,
            "payload_len": plen, "producer": producer.rstrip(b"\0").decode(),
            "codec": CODECS.get(codec, codec), "link_seq": link_seq, "wire_bytes": len(body),
        }
        if kind == 2 and len(body) >= HEADER.size + FRAME_INFO.size:
            w, h, stride, enc = FRAME_INFO.unpack_from(body, HEADER.size)
            line.update(width=w, height=h, stride=stride, encoding=enc)
        print(json.dumps(line), flush=True)
        seen.append(seq)
        if len(seen) >= args.count:
            done.set()

    with zenoh.open(conf) as session:
        sub = session.declare_subscriber(args.key, on_sample)
        ok = done.wait(args.timeout)
        sub.undeclare()
    if not ok:
        print(f"only {len(seen)} of {args.count} messages within {args.timeout} s", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
