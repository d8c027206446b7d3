#!/usr/bin/env python3
"""KISS-ICP on a SemanticKITTI-layout sequence, scored like `cargo xtask odometry`.

Runs KISS-ICP (`pip install kiss-icp`, default configuration, deskewing off as the
simulated scans have no motion distortion) on the scans of one sequence, writes its poses in
the dataset's camera frame (P = P0 Tr L Tr^-1) in the KITTI format, and prints the ATE after
an SE(3) Umeyama alignment, the same measure as semeval::ate. Outside CI.

    python3 scripts/kiss_icp_compare.py --dataset DIR --sequence 00 --frames 0..500 \
        --out out/kiss-icp-00.txt
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np
from kiss_icp.config import load_config
from kiss_icp.kiss_icp import KissICP


def read_rows(path):
    rows = [np.array([float(v) for v in line.split()]) for line in open(path) if line.strip()]
    mats = []
    for r in rows:
        m = np.eye(4)
        m[:3, :4] = r.reshape(3, 4)
        mats.append(m)
    return mats


def read_tr(path):
    for line in open(path):
        if line.startswith("Tr:"):
            m = np.eye(4)
            m[:3, :4] = np.array([float(v) for v in line[3:].split()]).reshape(3, 4)
            return m
    raise SystemExit(f"{path}: no Tr: line")


def umeyama_ate(est, ref):
    """RMSE of positions after the rigid transform that best maps est onto ref."""
    e, r = np.array([p[:3, 3] for p in est]), np.array([p[:3, 3] for p in ref])
    me, mr = e.mean(0), r.mean(0)
    sigma = (r - mr).T @ (e - me) / len(e)
    u, _, vt = np.linalg.svd(sigma)
    s = np.eye(3)
    if np.linalg.det(u @ vt) < 0:
        s[2, 2] = -1
    rot = u @ s @ vt
    t = mr - rot @ me
    err = np.linalg.norm(r - (e @ rot.T + t), axis=1)
    return float(np.sqrt((err**2).mean()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--sequence", required=True)
    parser.add_argument("--frames", help="A..B, end exclusive")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    seq = Path(args.dataset) / "sequences" / args.sequence
    frames = sorted(int(p.stem) for p in (seq / "velodyne").glob("*.bin"))
    if args.frames:
        a, b = (int(v) for v in args.frames.split(".."))
        frames = [f for f in frames if a <= f < b]
    config = load_config(None)
    config.data.deskew = False
    odometry = KissICP(config)
    lidar = []
    busy = 0.0
    for f in frames:
        points = np.fromfile(seq / "velodyne" / f"{f:06d}.bin", dtype=np.float32).reshape(-1, 4)
        start = time.perf_counter()
        odometry.register_frame(points[:, :3].astype(np.float64), np.array([]))
        busy += time.perf_counter() - start
        lidar.append(odometry.last_pose.copy())
    tr = read_tr(seq / "calib.txt")
    truth = read_rows(seq / "poses.txt")
    start = truth[frames[0]]
    camera = [start @ tr @ l @ np.linalg.inv(tr) for l in lidar]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w") as out:
        for p in camera:
            out.write(" ".join(f"{v:.9e}" for v in p[:3, :4].reshape(-1)) + "\n")
    ate = umeyama_ate(camera, [truth[f] for f in frames])
    result = {"sequence": args.sequence, "frames": len(frames), "ate_rmse": ate,
              "scans_per_second": len(frames) / busy}
    print(json.dumps(result))


if __name__ == "__main__":
    main()
