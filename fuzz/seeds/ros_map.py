#!/usr/bin/env python3
"""Writes the seeds of the `ros_map` fuzz target into corpus/ros_map/ (run from fuzz/).

An input is a ROS map YAML, a NUL byte, then the image's bytes. The seeds: the shipped
`lab` map (scenarios/files/maps/lab.yaml + lab.pgm), and a tiny 8 x 6 PNG map written here
with the standard library (zlib, struct): grey 8-bit, a wall along the top row, an unknown
cell, free elsewhere, with `negate`, `mode` and a PNG filter of each kind on its rows.
"""
import os
import struct
import zlib


def chunk(kind, body):
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def png(width, height, rows):
    # Each row a filter byte then the pixels; filters 0..4 in turn (pixel values are chosen so
    # every filter decodes to them: the filter only changes the stored bytes).
    raw = b""
    for j, row in enumerate(rows):
        f = j % 5
        prev = rows[j - 1] if j > 0 else [0] * width
        out = []
        for i, v in enumerate(row):
            a = row[i - 1] if i > 0 else 0
            b = prev[i]
            c = prev[i - 1] if i > 0 else 0
            if f == 0:
                pred = 0
            elif f == 1:
                pred = a
            elif f == 2:
                pred = b
            elif f == 3:
                pred = (a + b) // 2
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            out.append((v - pred) % 256)
        raw += bytes([f] + out)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw, 9))
            + chunk(b"IEND", b""))


def main():
    out = "corpus/ros_map"
    os.makedirs(out, exist_ok=True)
    maps = "../scenarios/files/maps"
    with open(os.path.join(maps, "lab.yaml"), "rb") as f:
        yaml = f.read()
    with open(os.path.join(maps, "lab.pgm"), "rb") as f:
        pgm = f.read()
    with open(os.path.join(out, "seed-lab-pgm"), "wb") as f:
        f.write(yaml + b"\0" + pgm)
    w, h = 8, 6
    rows = [[0] * w] + [[254] * w for _ in range(h - 1)]
    rows[2][3] = 205
    rows[4][0] = 0
    yaml = (b"image: tiny.png\nresolution: 0.1\norigin: [-0.4, -0.3, 0.0]\nnegate: 0\n"
            b"occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")
    with open(os.path.join(out, "seed-tiny-png"), "wb") as f:
        f.write(yaml + b"\0" + png(w, h, rows))
    neg = [[255 - v for v in row] for row in rows]
    yaml = (b"image: tiny.png\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 1\n"
            b"occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    with open(os.path.join(out, "seed-tiny-png-negate"), "wb") as f:
        f.write(yaml + b"\0" + png(w, h, neg))


if __name__ == "__main__":
    main()
