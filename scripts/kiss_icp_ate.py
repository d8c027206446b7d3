#!/usr/bin/env python3
"""KISS-ICP odometry on a sequence in the SemanticKITTI layout, and its absolute trajectory
error against the sequence's poses.txt.

    pip install kiss-icp
    python3 scripts/kiss_icp_ate.py --dataset DIR --sequence 00 [--frames 0:1000] [--deskew] --out FILE

Reads DIR/sequences/NN/velodyne/NNNNNN.bin (x, y, z, remission as float32), runs KISS-ICP
(its default configuration: 100 m range, voxel size 1 m, adaptive threshold), and writes the
estimated LiDAR poses in the camera frame, in the KITTI poses format (12 numbers a line), to
FILE.

Without `--deskew` the scans are registered as they are, as KISS-ICP runs on KITTI odometry
(its KITTI loader gives no point times: KITTI's odometry scans are already compensated for
the ego-motion, says the devkit's readme). With `--deskew` each point is stamped by its
azimuth as a spinning LiDAR records it (0 at the start of the sweep, behind the sensor, 0.5
facing forward; the simulated scans' timestamp is the middle of the sweep) and KISS-ICP
deskews it with its constant-velocity model.

KITTI's own scans need KISS-ICP's vertical-angle correction (a calibration error of the real
sensor); simulated scans do not have that error, so it is not applied.

The ATE is the RMSE of the positions after a rigid (SE(3), no scale) least-squares alignment
of the estimated to the ground-truth positions (Umeyama 1991), both in the LiDAR frame of the
first scan; the drift-without-alignment figure (end-point error) is printed too. The result
is also written as JSON to FILE.json.
"""

import argparse
import json
import os
import sys

import numpy as np


def read_poses(path):
    rows = np.loadtxt(path, dtype=np.float64).reshape(-1, 12)
    poses = np.tile(np.eye(4), (len(rows), 1, 1))
    poses[:, :3, :4] = rows.reshape(-1, 3, 4)
    return poses


def read_calib(path):
    with open(path) as f:
        for line in f:
            if line.startswith("Tr:"):
                tr = np.eye(4)
                tr[:3, :4] = np.array(line.split()[1:], dtype=np.float64).reshape(3, 4)
                return tr
    sys.exit(f"{path}: no Tr: line")


def azimuth_timestamps(points):
    """0 behind the sensor, 0.25 left, 0.5 forward, 0.75 right (KISS-ICP's KITTI stamps)."""
    yaw = -np.arctan2(points[:, 1], points[:, 0])
    return 0.5 * (yaw / np.pi + 1.0)


def umeyama(source, target):
    """The rotation and translation that best map `source` onto `target` (N x 3)."""
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    cov = (target - mu_t).T @ (source - mu_s) / len(source)
    u, _, vt = np.linalg.svd(cov)
    d = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[2, 2] = -1
    r = u @ d @ vt
    return r, mu_t - r @ mu_s


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--sequence", required=True)
    parser.add_argument("--frames", default=None, help="A:B, end exclusive")
    parser.add_argument("--deskew", action="store_true")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()

    from kiss_icp.config import KISSConfig
    from kiss_icp.kiss_icp import KissICP

    seq = os.path.join(args.dataset, "sequences", args.sequence)
    tr = read_calib(os.path.join(seq, "calib.txt"))
    gt_camera = read_poses(os.path.join(seq, "poses.txt"))
    first, last = 0, len(gt_camera)
    if args.frames:
        a, b = args.frames.split(":")
        first, last = int(a), min(int(b), last)
    frames = list(range(first, last))
    missing = [f for f in frames if not os.path.exists(os.path.join(seq, "velodyne", f"{f:06d}.bin"))]
    if missing:
        sys.exit(f"{seq}/velodyne: {len(missing)} of {len(frames)} scans missing (first {missing[0]:06d})")

    config = KISSConfig()
    config.data.deskew = args.deskew
    config.mapping.voxel_size = config.data.max_range / 100.0
    config.registration.max_num_threads = 1
    odometry = KissICP(config)
    estimated = []
    for k, f in enumerate(frames):
        scan = np.fromfile(os.path.join(seq, "velodyne", f"{f:06d}.bin"), dtype=np.float32)
        points = scan.reshape(-1, 4)[:, :3].astype(np.float64)
        stamps = azimuth_timestamps(points) if args.deskew else np.array([])
        odometry.register_frame(points, stamps)
        estimated.append(odometry.last_pose.copy())
        if k % 100 == 0:
            print(f"frame {f}", file=sys.stderr)
    estimated = np.array(estimated)

    # Ground truth as LiDAR poses relative to the first scan's.
    tr_inv = np.linalg.inv(tr)
    gt_lidar = np.array([tr_inv @ p @ tr for p in gt_camera[first:last]])
    gt_lidar = np.linalg.inv(gt_lidar[0]) @ gt_lidar
    r, t = umeyama(estimated[:, :3, 3], gt_lidar[:, :3, 3])
    aligned = estimated[:, :3, 3] @ r.T + t
    ate = float(np.sqrt(np.mean(np.sum((aligned - gt_lidar[:, :3, 3]) ** 2, axis=1))))
    end = float(np.linalg.norm(estimated[-1, :3, 3] - gt_lidar[-1, :3, 3]))
    length = float(np.sum(np.linalg.norm(np.diff(gt_lidar[:, :3, 3], axis=0), axis=1)))

    camera = np.array([tr @ p @ tr_inv for p in estimated])
    with open(args.out, "w") as f:
        for p in camera:
            f.write(" ".join(f"{v:.9e}" for v in p[:3, :4].ravel()) + "\n")
    result = {
        "sequence": args.sequence,
        "frames": [first, last],
        "length_m": length,
        "ate_rmse_m": ate,
        "end_point_error_m": end,
        "alignment": "SE(3) Umeyama, no scale",
        "deskew": args.deskew,
    }
    with open(args.out + ".json", "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
