"""Writes a ROS 1 bag for the import tests with the PyPI `rosbags` package, an independent writer.

usage: write_bag.py SPEC.json

SPEC: {"path": OUT.bag, "compression": "lz4" | "bz2" | "none", "chunk_bytes": N,
       "command_topic": T, "commands": [[bag_time_ns, steering, speed], ...],
       "image_topic": T, "images": [[stamp_ns, "frame.jpg"], ...],
       "other_topic": T}   (a std_msgs/String topic nobody imports)
"""
import json
import sys

from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

DRIVE = """float32 steering_angle
float32 steering_angle_velocity
float32 speed
float32 acceleration
float32 jerk
"""
STAMPED = """std_msgs/Header header
ackermann_msgs/AckermannDrive drive
"""


def main():
    spec = json.load(open(sys.argv[1]))
    ts = get_typestore(Stores.ROS1_NOETIC)
    types = {}
    types.update(get_types_from_msg(DRIVE, "ackermann_msgs/msg/AckermannDrive"))
    types.update(get_types_from_msg(STAMPED, "ackermann_msgs/msg/AckermannDriveStamped"))
    ts.register(types)
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Drive = ts.types["ackermann_msgs/msg/AckermannDrive"]
    Stamped = ts.types["ackermann_msgs/msg/AckermannDriveStamped"]
    Compressed = ts.types["sensor_msgs/msg/CompressedImage"]
    String = ts.types["std_msgs/msg/String"]
    import numpy as np

    def stamp(ns):
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    writer = Writer(spec["path"])
    comp = spec.get("compression", "none")
    if comp == "lz4":
        writer.set_compression(Writer.CompressionFormat.LZ4)
    elif comp == "bz2":
        writer.set_compression(Writer.CompressionFormat.BZ2)
    if "chunk_bytes" in spec:
        writer.chunk_threshold = spec["chunk_bytes"]
    writer.open()
    events = []
    cmd = writer.add_connection(spec["command_topic"], Stamped.__msgtype__, typestore=ts)
    for i, (t, steer, speed) in enumerate(spec["commands"]):
        msg = Stamped(
            header=Header(seq=i, stamp=stamp(t), frame_id="base_link"),
            drive=Drive(steering_angle=steer, steering_angle_velocity=0.0, speed=speed,
                        acceleration=0.0, jerk=0.0),
        )
        events.append((t, cmd, ts.serialize_ros1(msg, Stamped.__msgtype__)))
    if spec.get("image_topic"):
        img = writer.add_connection(spec["image_topic"], Compressed.__msgtype__, typestore=ts)
        for i, (t, path) in enumerate(spec["images"]):
            data = np.frombuffer(open(path, "rb").read(), dtype=np.uint8)
            msg = Compressed(header=Header(seq=i, stamp=stamp(t), frame_id="camera"),
                             format="jpeg", data=data)
            events.append((t, img, ts.serialize_ros1(msg, Compressed.__msgtype__)))
    if spec.get("other_topic"):
        other = writer.add_connection(spec["other_topic"], String.__msgtype__, typestore=ts)
        t0 = min(e[0] for e in events)
        events.append((t0, other, ts.serialize_ros1(String(data="hello"), String.__msgtype__)))
    for t, conn, raw in sorted(events, key=lambda e: e[0]):
        writer.write(conn, t, raw)
    writer.close()


if __name__ == "__main__":
    main()
