"""Publishes camera frames as a ROS 1 camera driver would: sensor_msgs/Image on TOPIC (rgb8,
bgr8 and mono8 in turn, rows padded) and sensor_msgs/CompressedImage (PNG, written here with
zlib) on TOPIC/compressed. Waits until both topics have a subscriber, publishes COUNT of each
at 20 Hz, then exits. Frame k is stamped FIRST_SEC + k seconds and k microseconds; its pixels
follow pattern() so the receiver can check every byte.

usage: publish_images.py TOPIC FIRST_SEC COUNT NODE_NAME
"""

import struct
import sys
import time
import zlib

import rospy
from sensor_msgs.msg import CompressedImage, Image

W, H = 40, 24
ENCODINGS = ["rgb8", "bgr8", "mono8"]


def pattern(k, x, y):
    """The RGB of pixel (x, y) of frame k (mono8 frames: the red value in every channel)."""
    return ((x * 5 + k) % 256, (y * 9 + 2 * k) % 256, (x + y + 3 * k) % 256)


def raw(k, encoding):
    pad = 3
    rows = []
    for y in range(H):
        row = bytearray()
        for x in range(W):
            r, g, b = pattern(k, x, y)
            row += {"rgb8": bytes([r, g, b]), "bgr8": bytes([b, g, r]), "mono8": bytes([r])}[encoding]
        rows.append(bytes(row) + b"\x00" * pad)
    return bytes(b"".join(rows)), len(rows[0])


def png(k):
    rows = b"".join(
        b"\x00" + bytes(c for x in range(W) for c in pattern(k, x, y)) for y in range(H)
    )

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    ihdr = struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def main():
    topic, first_sec, count, name = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    rospy.init_node(name, disable_signals=True)
    raw_pub = rospy.Publisher(topic, Image, queue_size=100)
    png_pub = rospy.Publisher(topic + "/compressed", CompressedImage, queue_size=100)
    deadline = time.time() + 60
    while raw_pub.get_num_connections() == 0 or png_pub.get_num_connections() == 0:
        if time.time() > deadline:
            sys.exit("no subscriber on %s and %s/compressed within 60 s" % (topic, topic))
        time.sleep(0.05)
    time.sleep(0.3)
    for k in range(count):
        stamp = rospy.Time(first_sec + k, k * 1000)
        encoding = ENCODINGS[k % 3]
        data, step = raw(k, encoding)
        img = Image(height=H, width=W, encoding=encoding, is_bigendian=0, step=step, data=data)
        img.header.stamp = stamp
        img.header.seq = k
        raw_pub.publish(img)
        c = CompressedImage(format="png", data=png(k))
        c.header.stamp = stamp
        png_pub.publish(c)
        time.sleep(0.05)
    time.sleep(0.5)
    print("published %d frames on each topic" % count)


if __name__ == "__main__":
    main()
