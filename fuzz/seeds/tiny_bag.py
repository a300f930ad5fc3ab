#!/usr/bin/env python3
"""Writes a tiny, valid ROS 1 bag (format 2.0, one uncompressed chunk) as a fuzz seed:
/scan (sensor_msgs/LaserScan, 3 scans of 9 beams), /odom (nav_msgs/Odometry), /tf
(tf2_msgs/TFMessage: odom -> base_link, base_link -> laser) and /people (leg_tracker/Person).
Usage: tiny_bag.py OUT.bag [bz2] (bz2: the chunk compressed with bzip2)"""
import bz2, struct, sys

def field(name, value):
    b = name.encode() + b"=" + value
    return struct.pack("<I", len(b)) + b

def record(fields, data):
    h = b"".join(fields)
    return struct.pack("<I", len(h)) + h + struct.pack("<I", len(data)) + data

def u32(v): return struct.pack("<I", v)
def u64(v): return struct.pack("<Q", v)
def time(t): return struct.pack("<II", int(t), int(round((t % 1) * 1e9)))
def string(s): return u32(len(s)) + s.encode()
def header(seq, t, frame): return u32(seq) + time(t) + string(frame)
def pose(x, y, qz, qw): return struct.pack("<7d", x, y, 0.0, 0.0, 0.0, qz, qw)

def scan(seq, t):
    ranges = [1.0 + 0.25 * i for i in range(9)]
    ranges[4] = float("nan")
    return (header(seq, t, "laser") + struct.pack("<7f", -0.8, 0.8, 0.2, 0.0, 0.1, 0.03, 11.0)
            + u32(9) + struct.pack("<9f", *ranges) + u32(0))

def odom(seq, t):
    return (header(seq, t, "odom") + string("base_link") + pose(0.1 * seq, 0.0, 0.0, 1.0)
            + struct.pack("<36d", *([0.0] * 36)) + struct.pack("<6d", 0.5, 0, 0, 0, 0, 0.01)
            + struct.pack("<36d", *([0.0] * 36)))

def tf(seq, t):
    def ts(parent, child, x, y):
        return header(seq, t, parent) + string(child) + pose(x, y, 0.0, 1.0)
    return u32(2) + ts("odom", "base_link", 0.1 * seq, 0.0) + ts("base_link", "laser", 0.2, 0.0)

def person(i):
    return pose(2.0 + 0.1 * i, -0.5, 0.0, 1.0) + u32(7)

conns = [("/scan", "sensor_msgs/LaserScan"), ("/odom", "nav_msgs/Odometry"),
         ("/tf", "tf2_msgs/TFMessage"), ("/people", "leg_tracker/Person")]

def conn_record(i):
    topic, tp = conns[i]
    data = (field("topic", topic.encode()) + field("type", tp.encode())
            + field("md5sum", b"0" * 32) + field("message_definition", b""))
    return record([field("op", b"\x07"), field("conn", u32(i)), field("topic", topic.encode())], data)

msgs = []  # (conn, t, payload)
for k in range(3):
    t = 100.0 + 0.1 * k
    msgs += [(2, t, tf(k, t)), (1, t, odom(k, t)), (0, t, scan(k, t)), (3, t, person(k))]

chunk = b"".join(conn_record(i) for i in range(len(conns)))
offsets = {i: [] for i in range(len(conns))}
for c, t, payload in msgs:
    offsets[c].append((t, len(chunk)))
    chunk += record([field("op", b"\x02"), field("conn", u32(c)), field("time", time(t))], payload)

HEADER_LEN = 4096
magic = b"#ROSBAG V2.0\n"
chunk_pos = len(magic) + HEADER_LEN
compressed = len(sys.argv) > 2 and sys.argv[2] == "bz2"
chunk_rec = record([field("op", b"\x05"), field("compression", b"bz2" if compressed else b"none"),
                    field("size", u32(len(chunk)))], bz2.compress(chunk) if compressed else chunk)
index = b""
for c in range(len(conns)):
    entries = b"".join(time(t) + u32(off) for t, off in offsets[c])
    index += record([field("op", b"\x04"), field("ver", u32(1)), field("conn", u32(c)),
                     field("count", u32(len(offsets[c])))], entries)
index_pos = chunk_pos + len(chunk_rec) + len(index)
tail = b"".join(conn_record(i) for i in range(len(conns)))
t0, t1 = min(m[1] for m in msgs), max(m[1] for m in msgs)
counts = b"".join(u32(c) + u32(len(offsets[c])) for c in range(len(conns)))
tail += record([field("op", b"\x06"), field("ver", u32(1)), field("chunk_pos", u64(chunk_pos)),
                field("start_time", time(t0)), field("end_time", time(t1)),
                field("count", u32(len(conns)))], counts)
hfields = [field("op", b"\x03"), field("index_pos", u64(index_pos)),
           field("conn_count", u32(len(conns))), field("chunk_count", u32(1))]
hlen = len(b"".join(hfields))
pad = HEADER_LEN - 4 - hlen - 4
head = record(hfields, b" " * pad)
assert len(head) == HEADER_LEN
open(sys.argv[1], "wb").write(magic + head + chunk_rec + index + tail)
