"""Reads a split DROW dataset the way DR-SPAAM's training loader does, and checks it.

DR-SPAAM's `DROWDataset(data_path, split)` (dr_spaam/utils/dataset.py) globs
`<data_path>/<split>/*.csv`, reads each sequence's scans with
`np.genfromtxt(seq + '.csv', delimiter=',')` (column 0 `seq` as uint32, 1 the time, the rest
the ranges), its `.wc`, `.wa` and `.wp` files as `seq,` then a JSON list of `[r, phi]`
(asserting the three list the same scans), and maps every annotated scan to its scan with
`np.where(scans_ns == det_ns)[0][0]`; its handle reads `.odom2` as `seq,t,x,y,a`. The beams'
bearings are `get_laser_phi(angle_inc, num_pts)`: `linspace(-fov / 2, fov / 2, num_pts)` with
`fov = (num_pts - 1) * angle_inc` (DROW's 0.5 degrees and 450 beams by default). A training
target is every beam whose point lies within 0.35 m of an annotated person (`radius_wp`).

This follows those steps with numpy only (torch is not needed to read the data) and prints one
JSON object: per split, the sequences and their counts, and what failed.

usage: python3 read_drow_dataset.py DATASET_DIR
"""

import glob
import json
import os
import sys

import numpy as np


def get_laser_phi(angle_inc=np.radians(0.5), num_pts=450):
    laser_fov = (num_pts - 1) * angle_inc
    return np.linspace(-laser_fov * 0.5, laser_fov * 0.5, num_pts)


def load_scan_file(seq_name):
    data = np.genfromtxt(seq_name + ".csv", delimiter=",")
    return data[:, 0].astype(np.uint32), data[:, 1].astype(np.float32), data[:, 2:].astype(np.float32)


def load_det_file(seq_name):
    def do_load(f_name):
        seqs, dets = [], []
        with open(f_name) as f:
            for line in f:
                seq, tail = line.split(",", 1)
                seqs.append(int(seq))
                dets.append(json.loads(tail))
        return seqs, dets

    s1, wcs = do_load(seq_name + ".wc")
    s2, was = do_load(seq_name + ".wa")
    s3, wps = do_load(seq_name + ".wp")
    assert all(a == b == c for a, b, c in zip(s1, s2, s3)), seq_name
    assert len(s1) == len(s2) == len(s3), seq_name
    return np.array(s1), wcs, was, wps


def main(root):
    with open(os.path.join(root, "manifest.json")) as f:
        manifest = json.load(f)
    layout = {}
    for run in manifest["runs"]:
        for s in run["sequences"]:
            layout[os.path.join(root, s["stem"])] = s["layout"]
    out = {"splits": {}, "errors": []}
    for split in ["train", "val", "test"]:
        seq_names = sorted(f[:-4] for f in glob.glob(os.path.join(root, split, "*.csv")))
        report = {"sequences": [], "scans": 0, "samples": 0, "people": 0, "people_with_target": 0}
        for seq in seq_names:
            scans_ns, _scans_t, scans = load_scan_file(seq)
            dets_ns, _wc, _wa, wp = load_det_file(seq)
            odom = np.genfromtxt(seq + ".odom2", delimiter=",")
            lay = layout.get(seq)
            if lay is None:
                out["errors"].append(f"{seq}: not in the manifest")
                continue
            if scans.shape[1] != lay["beams"]:
                out["errors"].append(f"{seq}: {scans.shape[1]} beams, manifest {lay['beams']}")
            if odom.shape != (len(scans_ns), 5) or not np.array_equal(odom[:, 0].astype(np.uint32), scans_ns):
                out["errors"].append(f"{seq}: .odom2 does not list the scans")
            # idet2iscan: every annotated scan is a scan of the sequence.
            idet2iscan = {}
            for i, d in enumerate(dets_ns):
                hits = np.where(scans_ns == d)[0]
                if len(hits) == 0:
                    out["errors"].append(f"{seq}: annotated scan {d} is not in the .csv")
                    break
                idet2iscan[i] = hits[0]
            phi = get_laser_phi(lay["angle_increment"], lay["beams"])
            manifest_phi = lay["angle_min"] + lay["angle_increment"] * np.arange(lay["beams"])
            if np.max(np.abs(phi - manifest_phi)) > 1e-6:
                out["errors"].append(f"{seq}: get_laser_phi is not the manifest's bearings")
            for i, persons in enumerate(wp):
                if i not in idet2iscan:
                    continue
                scan = scans[idet2iscan[i]]
                xs, ys = scan * np.cos(phi), scan * np.sin(phi)
                for r, p in persons:
                    report["people"] += 1
                    d = np.hypot(xs - r * np.cos(p), ys - r * np.sin(p))
                    report["people_with_target"] += int(np.min(d) < 0.35)
            report["sequences"].append(os.path.relpath(seq, root))
            report["scans"] += len(scans_ns)
            report["samples"] += len(dets_ns)
        out["splits"][split] = report
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
