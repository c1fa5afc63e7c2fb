#!/usr/bin/env python3
"""Independent reading of a RealSense .bag with Debian's python3-rosbag (no facereg code):
prints JSON with what tests/test_bag.cpp compares against facereg's BagReader.

The depth->colour extrinsics are composed here from the two streams' tf messages (each the
reference stream -> that stream, metres + quaternion) with plain quaternion algebra."""
import json
import re
import sys

import rosbag


def rotation(q):
    w, x, y, z = q.w, q.x, q.y, q.z
    n = (w * w + x * x + y * y + z * z) ** 0.5
    w, x, y, z = w / n, x / n, y / n, z / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def transform(tf):  # 4x4, mm
    r = rotation(tf.rotation)
    t = [1000 * tf.translation.x, 1000 * tf.translation.y, 1000 * tf.translation.z]
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0, 0, 0, 1]]


def inverse(m):
    r = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(r[i][k] * m[k][3] for k in range(3)) for i in range(3)]
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0, 0, 0, 1]]


def multiply(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def main(path):
    bag = rosbag.Bag(path)
    topics = bag.get_type_and_topic_info().topics
    image = re.compile(r"^(/device_\d+/sensor_\d+)/(Depth|Color)_\d+/image/data$")
    streams = {}
    for topic in sorted(topics):
        m = image.match(topic)
        if m and m.group(2) not in streams:
            streams[m.group(2)] = (m.group(1), topic[: -len("/image/data")], topic)
    out = {}
    tfs = {}
    for kind, (sensor, stream, topic) in streams.items():
        key = "depth" if kind == "Depth" else "color"
        for _, msg, _ in bag.read_messages(topics=[stream + "/info/camera_info"]):
            out[key + "_camera"] = {"width": msg.width, "height": msg.height, "fx": msg.K[0], "fy": msg.K[4],
                                    "cx": msg.K[2], "cy": msg.K[5], "distortion_model": msg.distortion_model,
                                    "coeffs": list(msg.D)}
            break
        times = [t.to_sec() for _, _, t in bag.read_messages(topics=[topic])]
        out[key + "_frames"] = len(times)
        out[key + "_times_s"] = times
        for t in topics:
            if t.startswith(stream + "/tf/"):
                for _, msg, _ in bag.read_messages(topics=[t]):
                    tfs[key] = transform(msg)
                    break
        if key == "depth":
            out["depth_units"] = 0.001
            for _, msg, _ in bag.read_messages(topics=[sensor + "/option/Depth Units/value"]):
                out["depth_units"] = msg.data
                break
            # Raw depth of the first frame: count and median of the valid values.
            for _, msg, _ in bag.read_messages(topics=[topic]):
                data = msg.data
                values = sorted(v for v in (data[i] | data[i + 1] << 8 for i in range(0, 2 * msg.width * msg.height, 2)) if v)
                out["first_depth_valid"] = len(values)
                out["first_depth_median"] = values[len(values) // 2]
                break
    ref_to_depth = tfs.get("depth", [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    out["depth_to_color_mm"] = multiply(tfs["color"], inverse(ref_to_depth))
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
