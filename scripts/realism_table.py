#!/usr/bin/env python3
"""The semsim realism table: each phenomenon of `semsim` switched on in turn, then all of
them, against the baseline with all of them off.

    python3 scripts/realism_table.py --work DIR [--rows baseline,all,terrain,...]
        [--odometry-rows baseline,all,...] [--stride-06 2] [--stride-08 4] [--xtask BIN]

For each row of `--rows` it simulates, along the real KITTI trajectories in ../shared/kitti
(seed 0), every `--stride-06`-th frame of 06 and every `--stride-08`-th frame of 08, builds
their semantic graphs, and scores the published pair list (../shared/kitti/pair_lists/NN.txt,
only the pairs whose two frames were simulated) with `xtask evaluate`: the released checkpoint
(../shared/reference/checkpoints/slc_fusion_best.pth) on the graphs, Scan Context and ISC on
the scans. `xtask evaluate` labels the pairs from the poses (revisit within 3 m, non-revisit
beyond 20 m). Reported: max F1 on all pairs and on revisits only (positives at least 100
frames apart, negatives unchanged), each beside its chance level.

For each row of `--odometry-rows` it simulates 00, frames 0..1000 (end exclusive: 1,000 scans), and runs KISS-ICP on it
(scripts/kiss_icp_ate.py) as on KITTI odometry (no deskewing), and with deskewing on the
rows where motion distortion is on and on the baseline.

Scans are deleted once their graphs, descriptors or odometry are done, so at most one
sequence's scans are on disk; scores and results stay in DIR/ROW/. Every step is skipped
when its output exists, so a stopped run resumes. Binary: target/release/xtask (build it
with `cargo build --release -p xtask`) or `--xtask`. Results: DIR/ROW/place_recognition.json and DIR/ROW/odometry.json, and the
Markdown table of all rows in DIR/table.md.
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.environ.get("SEMLOOP_SHARED", os.path.join(ROOT, "..", "shared"))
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
METHODS = ["slc", "sc", "isc"]
REVISIT_GAP = 100
ODOMETRY_FRAMES = (0, 1000)  # end exclusive, as `--frames 0..1000`
# Deskewing is the remedy for motion distortion: run with it where that is on, and on the
# baseline to see what it costs scans that need none.
DESKEW_ROWS = ("baseline", "motion-distortion", "all")


def phenomena_of(row):
    return {"baseline": "none", "all": "all"}.get(row, row)


class Row:
    """One row's folder, its log and the commands it runs."""

    def __init__(self, work, name, xtask):
        self.name = name
        self.dir = os.path.join(work, name)
        self.xtask = xtask
        os.makedirs(self.dir, exist_ok=True)
        self.dataset = os.path.join(self.dir, "dataset")

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def run(self, cmd):
        start = time.time()
        print("+", " ".join(cmd), file=sys.stderr, flush=True)
        with open(self.path("log.txt"), "a") as f:
            print("+", " ".join(cmd), file=f, flush=True)
            subprocess.run(cmd, check=True, stdout=f, stderr=subprocess.STDOUT)
            print(f"  ({time.time() - start:.0f} s)", file=f, flush=True)

    def simulate(self, seq, stride, frames=None):
        args = [
            self.xtask, "simulate", "--sequence", seq, "--out", self.dataset,
            "--trajectory", "kitti", "--kitti", os.path.join(SHARED, "kitti"), "--seed", "0",
            "--phenomena", phenomena_of(self.name), "--stride", str(stride), "--jobs", "0",
        ]
        if frames:
            args += ["--frames", f"{frames[0]}..{frames[1]}"]
        self.run(args)

    def drop_scans(self, seq):
        for sub in ("velodyne", "labels"):
            shutil.rmtree(os.path.join(self.dataset, "sequences", seq, sub), ignore_errors=True)


def max_f1(scored):
    """Best F1 over all thresholds of (score, label) pairs, tied scores sharing one."""
    positives = sum(label for _, label in scored)
    if positives == 0 or positives == len(scored):
        return float("nan")
    scored = sorted(scored, key=lambda p: -p[0])
    best, tp, fp, k = 0.0, 0, 0, 0
    while k < len(scored):
        s = scored[k][0]
        while k < len(scored) and scored[k][0] == s:
            tp += scored[k][1]
            fp += 1 - scored[k][1]
            k += 1
        p, r = tp / (tp + fp), tp / positives
        if p + r > 0:
            best = max(best, 2 * p * r / (p + r))
    return best


def chance_max_f1(positives, total):
    """Max F1 of a constant score: everything called a revisit."""
    return 2 * positives / (total + positives)


def read_scores(path):
    rows = []
    with open(path) as f:
        next(f)
        for line in f:
            i, j, label, score = line.strip().split(",")
            rows.append((int(i), int(j), int(label), float(score)))
    return rows


def summarise(scores_csv, metrics_json):
    """Max F1 on all pairs and on revisits only, with the pair counts and chance levels."""
    rows = read_scores(scores_csv)
    every = [(s, label) for _, _, label, s in rows]
    revisits = [(s, label) for i, j, label, s in rows if not label or abs(i - j) >= REVISIT_GAP]
    f1_all = max_f1(every)
    published = json.load(open(metrics_json))["max_f1"]
    if not math.isclose(f1_all, published, abs_tol=1e-9):
        sys.exit(f"{scores_csv}: max F1 {f1_all} here but {published} in {metrics_json}")
    positives = sum(label for _, label in every)
    revisit_positives = sum(label for _, label in revisits)
    return {
        "pairs": len(every), "positives": positives, "negatives": len(every) - positives,
        "revisit_positives": revisit_positives,
        "max_f1": f1_all, "chance_max_f1": chance_max_f1(positives, len(every)),
        "max_f1_revisits": max_f1(revisits),
        "chance_max_f1_revisits": chance_max_f1(revisit_positives, len(revisits)),
    }


def subset_list(work, seq, stride):
    """The published pair list of `seq` cut to the pairs whose two frames are simulated."""
    out = os.path.join(work, "lists", f"{seq}_stride{stride}.txt")
    if not os.path.exists(out):
        os.makedirs(os.path.dirname(out), exist_ok=True)
        kept = []
        for line in open(os.path.join(SHARED, "kitti", "pair_lists", f"{seq}.txt")):
            f = line.split()
            if len(f) < 2 or line.startswith("#"):
                continue
            if int(f[0]) % stride == 0 and int(f[1]) % stride == 0:
                kept.append(f"{f[0]} {f[1]}\n")
        with open(out + ".tmp", "w") as f:
            f.writelines(kept)
        os.replace(out + ".tmp", out)
    return out


def place_recognition(row, work, seq, stride):
    """The three methods' figures on `seq`, simulating and scoring only what is missing."""
    pairs = subset_list(work, seq, stride)
    eval_dir = lambda method: row.path("eval", f"{seq}-{method}")  # noqa: E731
    done = lambda method: os.path.exists(os.path.join(eval_dir(method), "metrics.json"))  # noqa: E731
    if not all(done(m) for m in METHODS):
        graphs = row.path("graphs")
        if not os.path.exists(row.path(f"graphs_{seq}.done")):
            row.simulate(seq, stride)
            row.run([row.xtask, "graphs", "--dataset", row.dataset, "--sequence", seq,
                     "--out", graphs])
            open(row.path(f"graphs_{seq}.done"), "w").close()
        common = ["--pairs", pairs, "--dataset", row.dataset, "--sequence", seq]
        if not done("slc"):
            row.run([row.xtask, "evaluate", "--method", "network", "--model", "slc",
                     "--checkpoint", CHECKPOINT, "--graphs", os.path.join(graphs, seq),
                     "--out", eval_dir("slc")] + common)
        for method in ("sc", "isc"):
            if not done(method):
                if not os.path.isdir(os.path.join(row.dataset, "sequences", seq, "velodyne")):
                    row.simulate(seq, stride)
                row.run([row.xtask, "evaluate", "--method", method, "--out", eval_dir(method)]
                        + common)
    row.drop_scans(seq)
    result = {
        m: summarise(os.path.join(eval_dir(m), "scores.csv"),
                     os.path.join(eval_dir(m), "metrics.json"))
        for m in METHODS
    }
    result["stride"] = stride
    return result


def odometry(row):
    """KISS-ICP's ATE on 00, frames 0..1000, without deskewing (as on KITTI) and with it."""
    result = {}
    modes = [("", [])]
    if row.name in DESKEW_ROWS:
        modes.append(("_deskew", ["--deskew"]))
    for tag, flags in modes:
        out = row.path(f"kiss_icp_00{tag}.txt")
        if not os.path.exists(out + ".json"):
            if not os.path.isdir(os.path.join(row.dataset, "sequences", "00", "velodyne")):
                row.simulate("00", 1, ODOMETRY_FRAMES)
                # KISS-ICP reads only the points: the labels would take 0.5 GB of disk.
                shutil.rmtree(os.path.join(row.dataset, "sequences", "00", "labels"), ignore_errors=True)
            start, end = ODOMETRY_FRAMES
            row.run([sys.executable, os.path.join(ROOT, "scripts", "kiss_icp_ate.py"),
                     "--dataset", row.dataset, "--sequence", "00", "--frames",
                     f"{start}:{end}", "--out", out] + flags)
        result["deskewed" if tag else "as_kitti"] = json.load(open(out + ".json"))
    row.drop_scans("00")
    return result


def write_atomic(path, text):
    with open(path + ".tmp", "w") as f:
        f.write(text)
    os.replace(path + ".tmp", path)


def write_json(path, value):
    write_atomic(path, json.dumps(value, indent=2))


def read_json(path):
    return json.load(open(path)) if os.path.exists(path) else None


def cell(figures):
    return f"{figures['max_f1']:.3f} / {figures['max_f1_revisits']:.3f}"


def table(work):
    """The Markdown table of every row measured so far, the paper's figures below them."""
    lines = [
        "| row | ours 06 | ours 08 | Scan Context 06 | Scan Context 08 | ISC 06 | ISC 08 "
        "| KISS-ICP ATE 00 (m) | deskewed (m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    first = None
    for name in ROWS:
        r = read_json(os.path.join(work, name, "place_recognition.json")) or {}
        odo = read_json(os.path.join(work, name, "odometry.json"))
        if not r and not odo:
            continue
        cells = []
        for method in METHODS:
            for seq in ("06", "08"):
                cells.append(cell(r[seq][method]) if seq in r else "not run")
        if first is None and "06" in r and "08" in r:
            first = r
        if odo:
            deskewed = odo.get("deskewed")
            cells += [f"{odo['as_kitti']['ate_rmse_m']:.3f}",
                      f"{deskewed['ate_rmse_m']:.3f}" if deskewed
                      else "not run" if name in DESKEW_ROWS else "-"]
        else:
            cells += ["not run", "not run"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    paper = os.path.join(SHARED, "paper", "tables.json")
    if os.path.exists(paper):
        published = json.load(open(paper))["max_f1_semantickitti"]
        cells = []
        for method in ("Ours", "SC", "ISC"):
            for seq in ("06", "08"):
                value = published[method][published["sequences"].index(seq)]
                cells.append(f"{value:.3f} / -")
        lines.append("| the paper, real SemanticKITTI (all pairs) | " + " | ".join(cells) + " | - | - |")
    if first:
        lines.append("")
        for seq in ("06", "08"):
            c = first[seq]["slc"]
            lines.append(
                f"{seq} (every {first[seq]['stride']} frame(s)): {c['pairs']} pairs, "
                f"{c['positives']} revisits ({c['revisit_positives']} at least {REVISIT_GAP} "
                f"frames apart), {c['negatives']} non-revisits; chance max F1 "
                f"{c['chance_max_f1']:.3f} / {c['chance_max_f1_revisits']:.3f}."
            )
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work", required=True)
    parser.add_argument("--rows", default=",".join(ROWS))
    parser.add_argument("--odometry-rows", default=",".join(ROWS))
    parser.add_argument("--stride-06", type=int, default=2)
    parser.add_argument("--stride-08", type=int, default=4)
    parser.add_argument("--xtask", default=os.path.join(ROOT, "target", "release", "xtask"))
    args = parser.parse_args()
    rows = [r for r in args.rows.split(",") if r]
    odometry_rows = [r for r in args.odometry_rows.split(",") if r]
    for name in rows + odometry_rows:
        if name not in ROWS:
            sys.exit(f"unknown row {name} (known: {', '.join(ROWS)})")
    for name in rows + [r for r in odometry_rows if r not in rows]:
        row = Row(args.work, name, os.path.abspath(args.xtask))
        if name in rows:
            result = {
                "06": place_recognition(row, args.work, "06", args.stride_06),
                "08": place_recognition(row, args.work, "08", args.stride_08),
            }
            write_json(row.path("place_recognition.json"), result)
            print(name, json.dumps(result), flush=True)
        if name in odometry_rows:
            result = odometry(row)
            write_json(row.path("odometry.json"), result)
            print(name, json.dumps(result), flush=True)
        write_atomic(os.path.join(args.work, "table.md"), table(args.work))

if __name__ == "__main__":
    main()
