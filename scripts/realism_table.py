#!/usr/bin/env python3
"""The semsim realism table: each phenomenon of `semsim` switched on in turn, then all of
them, against the baseline with all of them off.

    python3 scripts/realism_table.py --work DIR [--rows baseline,terrain,...,all]

For each row it simulates, along the real KITTI trajectories in ../shared/kitti (seed 0):
  - 06, every frame, and 08, every 2nd frame (`--stride-08`), then builds their semantic
    graphs and scores the published pair lists (../shared/kitti/pair_lists/NN.txt, labelled
    by the simulated poses with the 3 m / 20 m protocol; for 08 only the pairs whose two
    frames were simulated) with the released checkpoint
    (../shared/reference/checkpoints/slc_fusion_best.pth), and reports max F1 on all pairs
    and on revisits only (positives at least 100 frames apart, negatives unchanged);
  - 00, frames 0..1000, and runs KISS-ICP on it (scripts/kiss_icp_ate.py) as on KITTI
    odometry (no deskewing), and for the rows with motion distortion also with deskewing.
Scans are deleted once their graphs (or odometry) are done; graphs, pair lists, scores and
results stay in DIR/ROW/. Every step is skipped when its output exists, so a stopped run
resumes. Binaries: target/release/xtask (build it with `cargo build --release -p xtask`).
Results: DIR/ROW/results.json, and the Markdown table of all rows in DIR/table.md.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.environ.get("SEMLOOP_SHARED", os.path.join(ROOT, "..", "shared"))
XTASK = os.path.join(ROOT, "target", "release", "xtask")
CHECKPOINT = os.path.join(SHARED, "reference", "checkpoints", "slc_fusion_best.pth")

PHENOMENA = [
    "motion-distortion",
    "body-motion",
    "ray-drop",
    "remission",
    "porous-vegetation",
    "parked-turnover",
    "repetition",
    "terrain",
]
ROWS = ["baseline"] + PHENOMENA + ["all"]
REVISIT_GAP = 100


def phenomena_of(row):
    return {"baseline": "none", "all": "all"}.get(row, row)


def run(cmd, log):
    print("+", " ".join(cmd), file=sys.stderr)
    with open(log, "a") as f:
        subprocess.run(cmd, check=True, stdout=f, stderr=subprocess.STDOUT)


def simulate(row_dir, row, seq, stride=1, frames=None):
    args = [
        XTASK, "simulate", "--sequence", seq, "--out", os.path.join(row_dir, "dataset"),
        "--trajectory", "kitti", "--kitti", os.path.join(SHARED, "kitti"), "--seed", "0",
        "--phenomena", phenomena_of(row), "--stride", str(stride), "--jobs", "0",
    ]
    if frames:
        args += ["--frames", frames]
    run(args, os.path.join(row_dir, "log.txt"))


def drop_scans(row_dir, seq):
    for sub in ("velodyne", "labels"):
        shutil.rmtree(os.path.join(row_dir, "dataset", "sequences", seq, sub), ignore_errors=True)


def max_f1(scores, labels):
    """Best F1 over all thresholds (ties share a threshold), and the number of positives."""
    order = sorted(range(len(scores)), key=lambda i: -scores[i])
    positives = sum(labels)
    if positives == 0:
        return float("nan"), 0
    best, tp, fp, k = 0.0, 0, 0, 0
    while k < len(order):
        s = scores[order[k]]
        while k < len(order) and scores[order[k]] == s:
            tp += labels[order[k]]
            fp += 1 - labels[order[k]]
            k += 1
        p, r = tp / (tp + fp), tp / positives
        if p + r > 0:
            best = max(best, 2 * p * r / (p + r))
    return best, positives


def slim(graph):
    return {k: graph[k] for k in ("nodes", "centers", "bboxes") if k in graph}


def score_sequence(row_dir, seq, stride):
    result_path = os.path.join(row_dir, f"score_{seq}.json")
    if os.path.exists(result_path):
        return json.load(open(result_path))
    dataset = os.path.join(row_dir, "dataset")
    graphs = os.path.join(row_dir, "graphs")
    log = os.path.join(row_dir, "log.txt")
    labelled = os.path.join(row_dir, f"pairs_{seq}.txt")
    if not os.path.exists(labelled):
        run([XTASK, "pairs", "--dataset", dataset, "--sequence", seq, "--list",
             os.path.join(SHARED, "kitti", "pair_lists", f"{seq}.txt"), "--out", labelled], log)
    pairs = []
    for line in open(labelled):
        f = line.split()
        if len(f) < 3 or line.startswith("#"):
            continue
        i, j, label = int(f[0]), int(f[1]), f[2] in ("1", "true", "True")
        if i % stride == 0 and j % stride == 0:
            pairs.append((i, j, int(label)))
    cache = {}

    def graph(frame):
        if frame not in cache:
            cache[frame] = slim(json.load(open(os.path.join(graphs, seq, f"{frame:06d}.json"))))
        return cache[frame]

    pairs_json = os.path.join(row_dir, f"pairs_{seq}.json")
    with open(pairs_json, "w") as f:
        json.dump({"pairs": [{"graph_1": graph(i), "graph_2": graph(j)} for i, j, _ in pairs]}, f)
    scores_json = os.path.join(row_dir, f"scores_{seq}.json")
    run([XTASK, "score", "--model", "slc", "--checkpoint", CHECKPOINT, "--pairs", pairs_json,
         "--out", scores_json], log)
    os.remove(pairs_json)
    scores = json.load(open(scores_json))["scores"]
    labels = [p[2] for p in pairs]
    f1_all, positives = max_f1(scores, labels)
    keep = [k for k, p in enumerate(pairs) if not p[2] or abs(p[0] - p[1]) >= REVISIT_GAP]
    f1_rev, revisits = max_f1([scores[k] for k in keep], [labels[k] for k in keep])
    result = {
        "pairs": len(pairs), "positives": positives, "revisit_positives": revisits,
        "negatives": len(pairs) - positives, "max_f1": f1_all, "max_f1_revisits": f1_rev,
        "chance_max_f1": 2 * positives / (len(pairs) + positives),
    }
    json.dump(result, open(result_path, "w"), indent=2)
    return result


def place_recognition(row_dir, row, seq, stride):
    done = os.path.join(row_dir, f"score_{seq}.json")
    if not os.path.exists(done):
        graphs_dir = os.path.join(row_dir, "graphs", seq)
        if not os.path.exists(os.path.join(row_dir, f"graphs_{seq}.done")):
            simulate(row_dir, row, seq, stride)
            run([XTASK, "graphs", "--dataset", os.path.join(row_dir, "dataset"), "--sequence",
                 seq, "--out", os.path.join(row_dir, "graphs")], os.path.join(row_dir, "log.txt"))
            open(os.path.join(row_dir, f"graphs_{seq}.done"), "w").close()
            drop_scans(row_dir, seq)
        assert os.path.isdir(graphs_dir), graphs_dir
    return score_sequence(row_dir, seq, stride)


def odometry(row_dir, row):
    """KISS-ICP's ATE without deskewing, and with it where the row has motion distortion."""
    modes = [("", [])]
    if row in ("motion-distortion", "all"):
        modes.append(("_deskew", ["--deskew"]))
    outs = [(os.path.join(row_dir, f"kiss_icp_00{tag}.txt"), flags) for tag, flags in modes]
    for out, flags in outs:
        if not os.path.exists(out + ".json"):
            simulate(row_dir, row, "00", 1, "0..1000")
            run([sys.executable, os.path.join(ROOT, "scripts", "kiss_icp_ate.py"), "--dataset",
                 os.path.join(row_dir, "dataset"), "--sequence", "00", "--frames", "0:1000",
                 "--out", out] + flags, os.path.join(row_dir, "log.txt"))
    drop_scans(row_dir, "00")
    result = json.load(open(outs[0][0] + ".json"))
    if len(outs) > 1:
        result["ate_rmse_m_deskewed"] = json.load(open(outs[1][0] + ".json"))["ate_rmse_m"]
    return result


def ate(r):
    text = f"{r['ate_rmse_m']:.3f}"
    if "ate_rmse_m_deskewed" in r:
        text += f" ({r['ate_rmse_m_deskewed']:.3f} deskewed)"
    return text


def table(work, rows):
    lines = [
        "| row | 06 max F1 (all / revisits) | 08 max F1 (all / revisits) | Scan Context 06 / 08 "
        "| ISC 06 / 08 | KISS-ICP ATE 00 (m) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        path = os.path.join(work, row, "results.json")
        if not os.path.exists(path):
            continue
        r = json.load(open(path))
        a, b = r["06"], r["08"]
        lines.append(
            f"| {row} | {a['max_f1']:.3f} / {a['max_f1_revisits']:.3f} "
            f"| {b['max_f1']:.3f} / {b['max_f1_revisits']:.3f} | pending | pending "
            f"| {ate(r['00'])} |"
        )
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work", required=True)
    parser.add_argument("--rows", default=",".join(ROWS))
    parser.add_argument("--stride-08", type=int, default=2)
    args = parser.parse_args()
    rows = args.rows.split(",")
    for row in rows:
        if row not in ROWS:
            sys.exit(f"unknown row {row} (known: {', '.join(ROWS)})")
    for row in rows:
        row_dir = os.path.join(args.work, row)
        os.makedirs(row_dir, exist_ok=True)
        result = {
            "06": place_recognition(row_dir, row, "06", 1),
            "08": place_recognition(row_dir, row, "08", args.stride_08),
            "00": odometry(row_dir, row),
        }
        json.dump(result, open(os.path.join(row_dir, "results.json"), "w"), indent=2)
        with open(os.path.join(args.work, "table.md"), "w") as f:
            f.write(table(args.work, ROWS))
        print(row, json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
