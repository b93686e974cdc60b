"""A camera driver's load for latency measurements (BENCHMARKS.md, ROS 1): publishes COUNT
sensor_msgs/Image rgb8 frames of WxH at RATE Hz on TOPIC, each stamped with the time of its
publish, once the topic has a subscriber.

usage: camera_driver.py TOPIC W H RATE COUNT NODE_NAME
"""

import sys
import time

import rospy
from sensor_msgs.msg import Image


def main():
    topic, w, h, rate, count, name = sys.argv[1:7]
    w, h, rate, count = int(w), int(h), float(rate), int(count)
    rospy.init_node(name, disable_signals=True)
    pub = rospy.Publisher(topic, Image, queue_size=4)
    deadline = time.time() + 60
    while pub.get_num_connections() == 0:
        if time.time() > deadline:
            sys.exit("no subscriber on %s within 60 s" % topic)
        time.sleep(0.05)
    time.sleep(0.3)
    data = bytes((x * 7) % 256 for x in range(w * h * 3))
    start = time.time()
    for k in range(count):
        img = Image(height=h, width=w, encoding="rgb8", is_bigendian=0, step=w * 3, data=data)
        img.header.seq = k
        img.header.stamp = rospy.Time.now()
        pub.publish(img)
        time.sleep(max(0.0, start + (k + 1) / rate - time.time()))
    time.sleep(0.5)
    print("published %d frames of %dx%d" % (count, w, h))


if __name__ == "__main__":
    main()
