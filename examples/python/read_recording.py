#!/usr/bin/env python3
"""Read a gazeflow recording with nothing but the official `mcap` packages.

    pip install mcap mcap-protobuf-support
    python3 read_recording.py drive.mcap                  # JSON summary per topic
    python3 read_recording.py drive.mcap --export camera/frame DIR   # frames as PPM files

Frames and attention maps are `foxglove.RawImage`, gaze points and detections
`foxglove.ImageAnnotations` (protobuf), everything else JSON. Every message carries its 64-byte
gazeflow header (docs/wire.md): in protobuf messages as unknown field 1000, in JSON messages as
the base64 string `gazeflow_header`.
"""
import argparse
import base64
import json
import os
import struct
import sys

from google.protobuf import unknown_fields
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

HEADER = struct.Struct("<4sHHQQQQII16s")
HEADER_FIELD = 1000


def gazeflow_header(raw):
    """The header fields as a dict (see docs/wire.md for the layout)."""
    magic, version, kind, seq, capture, publish, source, plen, _flags, producer = HEADER.unpack(raw)
    if magic != b"GZFL":
        raise ValueError("not a gazeflow header")
    return {
        "version": version,
        "kind": kind,
        "sequence": seq,
        "capture_ns": capture,
        "publish_ns": publish,
        "source_sequence": source,
        "payload_len": plen,
        "producer": producer.rstrip(b"\0").decode(),
    }


def header_of(channel, decoded):
    if channel.message_encoding == "json":
        return gazeflow_header(base64.b64decode(decoded["gazeflow_header"]))
    for field in unknown_fields.UnknownFieldSet(decoded):
        if field.field_number == HEADER_FIELD:
            return gazeflow_header(field.data)
    raise ValueError(f"{channel.topic}: message without a gazeflow header")


def json_decoder(message_encoding, schema):
    if message_encoding == "json":
        return lambda data: json.loads(data)
    return None


class JsonDecoderFactory:
    """mcap's decoder-factory protocol for our JSON channels."""

    def decoder_for(self, message_encoding, schema):
        return json_decoder(message_encoding, schema)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("file")
    ap.add_argument("--export", nargs=2, metavar=("TOPIC", "DIR"), help="write the topic's images as PPM/PGM")
    args = ap.parse_args()
    topics = {}
    exported = 0
    with open(args.file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            h = header_of(channel, decoded)
            t = topics.setdefault(channel.topic, {
                "schema": schema.name if schema else "",
                "kind": channel.metadata.get("gazeflow.kind", ""),
                "messages": 0,
                "first_sequence": h["sequence"],
            })
            t["messages"] += 1
            t["last_sequence"] = h["sequence"]
            if schema and schema.name == "foxglove.RawImage":
                t["size"] = [decoded.width, decoded.height, decoded.encoding]
                if args.export and channel.topic == args.export[0]:
                    os.makedirs(args.export[1], exist_ok=True)
                    magic = {"rgb8": b"P6", "mono8": b"P5"}.get(decoded.encoding)
                    if magic is None:
                        sys.exit(f"cannot export {decoded.encoding} images")
                    path = os.path.join(args.export[1], f"{h['sequence']:06d}.{'ppm' if magic == b'P6' else 'pgm'}")
                    with open(path, "wb") as out:
                        out.write(magic + f"\n{decoded.width} {decoded.height}\n255\n".encode())
                        channels = 3 if magic == b"P6" else 1
                        row = decoded.width * channels
                        for y in range(decoded.height):
                            out.write(decoded.data[y * decoded.step:y * decoded.step + row])
                    exported += 1
            elif schema and schema.name == "foxglove.ImageAnnotations":
                t["circles"] = t.get("circles", 0) + len(decoded.circles)
                t["boxes"] = t.get("boxes", 0) + len(decoded.points)
    json.dump({"topics": topics, "exported": exported}, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
