"""Subscribes to a topic with rospy.AnyMsg, as any ROS 1 node would, and writes one JSON line
per message: the type and md5 of the connection as rospy received them, the fields of an
ackermann_msgs/AckermannDriveStamped read from the raw bytes with struct (an independent reader),
and when the callback ran (for latency: BENCHMARKS.md, ROS 1).

usage: listen.py TOPIC OUT.jsonl NODE_NAME   (runs until killed; OUT.jsonl.ready once subscribed)
"""

import json
import struct
import sys
import time

import rospy


def main():
    topic, out_path, name = sys.argv[1:4]
    out = open(out_path, "w", buffering=1)

    def got(msg):
        recv_ns = time.time_ns()
        b = msg._buff
        seq, secs, nsecs, n = struct.unpack_from("<IIII", b, 0)
        frame_id = b[16 : 16 + n].decode()
        steering, _, speed, _, _ = struct.unpack_from("<5f", b, 16 + n)
        h = msg._connection_header
        row = {
            "type": h["type"],
            "md5": h["md5sum"],
            "seq": seq,
            "stamp_ns": secs * 1_000_000_000 + nsecs,
            "frame_id": frame_id,
            "steering": steering,
            "speed": speed,
            "bytes": len(b),
            "recv_ns": recv_ns,
        }
        out.write(json.dumps(row) + "\n")

    rospy.init_node(name, disable_signals=True)
    rospy.Subscriber(topic, rospy.AnyMsg, got)
    open(out_path + ".ready", "w").close()
    rospy.spin()


if __name__ == "__main__":
    main()
