#!/usr/bin/env python3
"""Real SemanticKITTI scans against simulated scans at the same poses.

    python3 scripts/real_vs_simulated.py --real DIR --work WORK [--sequences 00,01,...]
        [--frames 0..10] [--seed 7] [--draws 5] [--xtask BIN]

DIR is a SemanticKITTI-layout folder holding `sequences/NN/{velodyne,labels}` of real scans
(for instance frames 0-9 of every sequence, from the public repository
rancheng/mini_kitti_dataset; keep real data out of this repository). For each sequence the
script simulates the same frames along the real KITTI trajectory (`xtask simulate`, its
poses and calib from ../shared/kitti) `--draws` times, each draw a world of its own, measures
real and simulated scans with `xtask scan-stats` and writes, to WORK/table.md and
WORK/table.json, the means over every frame of every sequence: points per scan, each class's
share of the points and mean remission, the range histogram, semantic-graph nodes per class
per scan, Scan Context bin occupancy and mean bin height, and the ground's roughness; beside
the simulated mean, the lowest and highest mean of one draw.

Every KITTI sequence starts at the origin of its poses, so one world seed would put the
first frames of every sequence in the same place of the same world: draw `d` of the `k`-th
sequence has the world seed `seed + 100 * d + k`. Steps whose output exists are skipped.
Binary: target/release/xtask (`cargo build --release -p xtask`) or `--xtask`.
"""

import argparse
import json
import os
import statistics
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RANGE_BINS = ["0-10 m", "10-20 m", "20-40 m", "40-80 m", "80 m and beyond"]


def run(xtask, *args):
    subprocess.run([xtask, *args], check=True, stdout=subprocess.DEVNULL)


def stats_of(xtask, dataset, sequence, frames, out):
    if not os.path.exists(out):
        run(xtask, "scan-stats", "--dataset", dataset, "--sequence", sequence,
            "--frames", frames, "--out", out)
    with open(out) as f:
        return json.load(f)


def summary(records):
    """Means over the frames (class shares and remissions over the frames that have the class)."""
    n = len(records)
    points = [r["points"] for r in records]
    classes = sorted({c for r in records for c in r["class_points"]})
    share = {c: sum(r["class_points"].get(c, 0) / r["points"] for r in records) / n for c in classes}
    remission = {}
    for c in classes:
        values = [r["class_remission"][c] for r in records if c in r["class_remission"]]
        remission[c] = sum(values) / len(values)
    ranges = [sum(r["range_points"][k] / r["points"] for r in records) / n for k in range(len(RANGE_BINS))]
    node_classes = sorted({c for r in records for c in r["nodes"]})
    nodes = {c: sum(r["nodes"].get(c, 0) for r in records) / n for c in node_classes}
    totals = [sum(r["nodes"].values()) for r in records]
    return {
        "frames": n,
        "points": sum(points) / n,
        "class_share": share,
        "class_remission": remission,
        "range_share": dict(zip(RANGE_BINS, ranges)),
        "nodes": nodes,
        "nodes_median": statistics.median(totals),
        "sc_occupancy": sum(r["sc_occupancy"] for r in records) / n,
        "sc_mean_height": sum(r["sc_mean_height"] for r in records) / n,
        "ground_roughness": sum(r["ground_roughness"] for r in records) / n,
    }


def table(real, sim, draws):
    """The rows: real, simulated (all draws), and the range of the draws' own means."""
    def row(label, get, fmt):
        values = [get(d) for d in draws]
        spread = f"{fmt.format(min(values))} - {fmt.format(max(values))}"
        return f"| {label} | {fmt.format(get(real))} | {fmt.format(get(sim))} | {spread} |"

    lines = ["| measure | real | simulated | one draw, lowest - highest |",
             "| --- | --- | --- | --- |"]
    lines.append(row("points per scan", lambda t: t["points"], "{:.0f}"))
    for key, label, fmt in [("sc_occupancy", "Scan Context bins holding a point", "{:.3f}"),
                            ("sc_mean_height", "Scan Context mean bin height (m)", "{:.2f}"),
                            ("ground_roughness", "ground roughness, 1 m cells (m)", "{:.3f}"),
                            ("nodes_median", "graph nodes per scan (median)", "{:.0f}")]:
        lines.append(row(label, lambda t, key=key: t[key], fmt))
    for b in RANGE_BINS:
        lines.append(row(f"points at {b}", lambda t, b=b: t["range_share"][b], "{:.1%}"))
    for c in sorted(set(real["class_share"]) | set(sim["class_share"])):
        lines.append(row(f"{c}: share of points",
                         lambda t, c=c: t["class_share"].get(c, 0.0), "{:.1%}"))
    for c in sorted(set(real["class_remission"]) & set(sim["class_remission"])):
        if all(c in d["class_remission"] for d in draws):
            lines.append(row(f"{c}: mean remission",
                             lambda t, c=c: t["class_remission"][c], "{:.3f}"))
    for c in sorted(set(real["nodes"]) | set(sim["nodes"])):
        lines.append(row(f"{c}: nodes per scan", lambda t, c=c: t["nodes"].get(c, 0.0), "{:.1f}"))
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--real", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--sequences", default=",".join(f"{k:02}" for k in range(11)))
    parser.add_argument("--frames", default="0..10")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--draws", type=int, default=5)
    parser.add_argument("--xtask", default=os.path.join(ROOT, "target", "release", "xtask"))
    args = parser.parse_args()
    os.makedirs(args.work, exist_ok=True)
    real, sim, draws = [], [], [[] for _ in range(args.draws)]
    for k, sequence in enumerate(args.sequences.split(",")):
        real += stats_of(args.xtask, args.real, sequence, args.frames,
                         os.path.join(args.work, f"real-{sequence}.json"))
        for d in range(args.draws):
            sim_root = os.path.join(args.work, f"simulated-{d}")
            velodyne = os.path.join(sim_root, "sequences", sequence, "velodyne")
            if not os.path.isdir(velodyne):
                run(args.xtask, "simulate", "--sequence", sequence, "--frames", args.frames,
                    "--seed", str(args.seed + 100 * d + k), "--out", sim_root)
            records = stats_of(args.xtask, sim_root, sequence, args.frames,
                               os.path.join(args.work, f"simulated-{d}-{sequence}.json"))
            sim += records
            draws[d] += records
    result = {"real": summary(real), "simulated": summary(sim),
              "draws": [summary(d) for d in draws]}
    with open(os.path.join(args.work, "table.json"), "w") as f:
        json.dump(result, f, indent=1)
    text = table(result["real"], result["simulated"], result["draws"])
    with open(os.path.join(args.work, "table.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
