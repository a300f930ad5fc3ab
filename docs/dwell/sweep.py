#!/usr/bin/env python3
"""The study behind `perception.dwell_m`, `dwell_s` and `dwell_gap_s` (docs/dwell.md), on
simulated data only.

Trains the wheelchair robot's knowledge bases (wheelchair-robot.toml with
wheelchair-robot-still.toml, GA seeds 1-5), simulates fresh scenes (seeds 1001-1003) and
scores, for each dwell setting given as RADIUS,HOLD,GAP (or `off`):
- the three still built-ins with people walking, at leg level (a walking person's leg seen by
  at least 3 beams is truth; other legs seen are "don't care"), the whole field of view;
- the same three with nobody in them: detections per scan;
- the robot driving in its hall with people walking, at person level;
- the robot driving through its hall and the four buildings with nobody about (GA seeds 1-3,
  seed 1001, as tests/real_data.rs's people-free gate).

Usage: sweep.py QFTR_BINARY WORK_DIR SETTING...   e.g.  sweep.py target/release/qftr /tmp/dwell off 0.15,3,3
"""
import json
import math
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FILES = os.path.join(REPO, "scenarios", "files")
STILL = ["still-lobby", "still-doorway", "still-open"]
SEEDS = [1001, 1002, 1003]
GA = [1, 2, 3, 4, 5]
BUILDINGS = [
    ("hall", ""),
    ("office-floor", "length_m = 36.0\nwidth_m = 14.0"),
    ("hospital-ward", "length_m = 40.0\nwidth_m = 16.0"),
    ("atrium", "length_m = 30.0\nwidth_m = 24.0"),
    ("station-concourse", "length_m = 48.0\nwidth_m = 30.0"),
]
MOVING_SPEED = 0.1  # the scenarios' dataset.moving_speed_mps


def run(q, *args):
    return subprocess.run([q, *args], capture_output=True, text=True, check=True).stdout


def laser_poses(d):
    """Per scan: the laser's odometric pose and its mount on the robot, from ROBOTLASER1."""
    out = []
    for line in open(f"{d}/scans.clf"):
        f = line.split()
        if f and f[0] == "ROBOTLASER1":
            n = int(f[8])
            b = 9 + n
            b += 1 + int(f[b])
            lx, ly, lt, rx, ry, rt = map(float, f[b : b + 6])
            c, s = math.cos(rt), math.sin(rt)
            out.append(((lx, ly, lt), (c * (lx - rx) + s * (ly - ry), -s * (lx - rx) + c * (ly - ry), lt - rt)))
    return out


def beams_per_leg(frame):
    beams = {}
    for label, n in frame["labels"]:
        m = re.fullmatch(r"P(\d+)L(\d)", label)
        if m:
            k = (int(m.group(1)), int(m.group(2)))
            beams[k] = beams.get(k, 0) + n
    return beams


def laser_frame(frame, mount):
    """The true pose of the laser: world -> laser frame."""
    tp = frame["true_pose"]
    mx, my, mt = mount
    c, s = math.cos(tp["theta"]), math.sin(tp["theta"])
    x0, y0, th = tp["x"] + c * mx - s * my, tp["y"] + s * mx + c * my, tp["theta"] + mt
    c, s = math.cos(th), math.sin(th)
    return lambda x, y: (c * (x - x0) + s * (y - y0), -s * (x - x0) + c * (y - y0))


def walks(p):
    return math.hypot(*p["velocity"]) >= MOVING_SPEED and not p["standing"]


def write_truth(d):
    """legs.csv / legs-dc.csv (leg level) and persons.csv (person level) of dataset `d`."""
    poses = laser_poses(d)
    head = "scan_index,timestamp,person_id,x,y\n"
    legs, dc, persons = [head], [head], [head]
    for line in open(f"{d}/truth.jsonl"):
        fr = json.loads(line)
        k = fr["scan"]
        to = laser_frame(fr, poses[k][1])
        beams = beams_per_leg(fr)
        for p in fr["people"]:
            seen = [beams.get((p["id"], leg["leg"]), 0) for leg in p["legs"]]
            for leg, b in zip(p["legs"], seen):
                if b > 0:
                    x, y = to(*leg["position"])
                    row = f"{k},{fr['time']},{p['id'] * 2 + leg['leg']},{x:.4f},{y:.4f}\n"
                    (legs if walks(p) and b >= 3 else dc).append(row)
            if walks(p) and max(seen, default=0) >= 3:
                x, y = to(*p["position"])
                persons.append(f"{k},{fr['time']},{p['id']},{x:.4f},{y:.4f}\n")
    for name, rows in [("legs.csv", legs), ("legs-dc.csv", dc), ("persons.csv", persons)]:
        with open(f"{d}/{name}", "w") as f:
            f.writelines(rows)


def prepare(q, work):
    os.makedirs(work, exist_ok=True)
    os.chdir(work)
    for g in GA:
        if not os.path.exists(f"kb{g}.json"):
            run(q, "train", "--scenario", f"{FILES}/wheelchair-robot.toml", "--scenario",
                f"{FILES}/wheelchair-robot-still.toml", "--seed", str(g), "--out", f"kb{g}.json", "--quiet")
    scenes = []
    for place in STILL:
        with open(f"{place}-empty.toml", "w") as f:
            f.write(f'extends = "{place}"\nname = "{place}-empty"\n[crowd]\npeople = 0\n')
        for s in SEEDS:
            scenes += [(place, s, f"{place}-{s}"), (f"{place}-empty.toml", s, f"{place}-empty-{s}")]
    for s in SEEDS:
        scenes.append((f"{FILES}/wheelchair-robot.toml", s, f"drive-{s}"))
    for place, building in BUILDINGS:
        toml = f'extends = "{FILES}/wheelchair-robot.toml"\nname = "empty-{place}"\n[crowd]\npeople = 0\nstanding = 0\n'
        if building:
            toml += f'[hall]\n{building}\n[building]\nkind = "{place}"\n[route]\nthen = "back"\n'
        with open(f"empty-{place}.toml", "w") as f:
            f.write(toml)
        scenes.append((f"empty-{place}.toml", 1001, f"edrive-{place}"))
    for scenario, seed, out in scenes:
        if not os.path.exists(f"{out}/truth.jsonl"):
            run(q, "simulate", "--scenario", scenario, "--seed", str(seed), "--out", out, "--quiet")
            write_truth(out)


def with_dwell(g, setting):
    """kb{g}.json with the dwell setting in its perception settings."""
    kb = json.load(open(f"kb{g}.json"))
    if setting == "off":
        kb["perception"]["dwell_s"] = 0.0
    else:
        r, h, gap = map(float, setting.split(","))
        kb["perception"].update(dwell_m=r, dwell_s=h, dwell_gap_s=gap)
    name = f"kb{g}-{setting}.json"
    with open(name, "w") as f:
        json.dump(kb, f)
    return name


def score(q, kb, d, level):
    args = ["eval", "--kb", kb, "--log", f"{d}/scans.clf", "--window=-135,135", "--json"]
    if level == "legs":
        args += ["--truth", f"{d}/legs.csv", "--legs", "--dont-care", f"{d}/legs-dc.csv"]
    else:
        args += ["--truth", f"{d}/persons.csv"]
    r = json.loads(run(q, *args))
    r = r["leg_level"] if level == "legs" else r["person_level"]["all"]
    return r["precision"], r["recall"], r["f1"]


def per_scan(q, kb, d):
    lines = [json.loads(l) for l in run(q, "detect", "--kb", kb, "--log", f"{d}/scans.clf", "--json").splitlines()]
    return sum(len(l["detections"]) for l in lines) / len(lines)


def mean(v):
    return sum(v) / len(v)


def main():
    q, work, settings = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3:]
    prepare(q, work)
    pool = ThreadPoolExecutor(os.cpu_count() or 2)
    for setting in settings:
        kbs = {g: with_dwell(g, setting) for g in GA}
        print(f"dwell {setting}:")
        f1s = []
        for place in STILL:
            jobs = [(kbs[g], s) for g in GA for s in SEEDS]
            legs = list(pool.map(lambda j: score(q, j[0], f"{place}-{j[1]}", "legs"), jobs))
            empty = list(pool.map(lambda j: per_scan(q, j[0], f"{place}-empty-{j[1]}"), jobs))
            p, r, f1 = (mean([x[i] for x in legs]) for i in range(3))
            f1s.append(f1)
            print(f"  {place:14s} legs P {p:.3f} R {r:.3f} F1 {f1:.3f} | nobody: {mean(empty):.3f} per scan, at most {max(empty):.3f}")
        jobs = [(kbs[g], s) for g in GA for s in SEEDS]
        drive = list(pool.map(lambda j: score(q, j[0], f"drive-{j[1]}", "persons"), jobs))
        p, r, f1 = (mean([x[i] for x in drive]) for i in range(3))
        f1s.append(f1)
        print(f"  {'drive':14s} people P {p:.3f} R {r:.3f} F1 {f1:.3f}")
        empty = {
            place: mean(list(pool.map(lambda g: per_scan(q, kbs[g], f"edrive-{place}"), GA[:3])))
            for place, _ in BUILDINGS
        }
        print("  drives with nobody (GA 1-3): " + ", ".join(f"{k} {v:.3f}" for k, v in empty.items()))
        print(f"  mean F1 {mean(f1s):.4f}", flush=True)


if __name__ == "__main__":
    main()
