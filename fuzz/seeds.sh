#!/usr/bin/env bash
# Fills fuzz/corpus/<target>/ with valid inputs to start from: the class maps of the repo,
# the shared KITTI poses, calibrations, pair lists, reference graphs and the released SGPR
# checkpoint (read from ../shared or $SEMLOOP_SHARED; never committed), small generated
# scans and labels, and a saved model of the project's own format.
set -euo pipefail
cd "$(dirname "$0")"
shared="${SEMLOOP_SHARED:-../../shared}"
corpus=corpus
mkdir -p "$corpus"/{scan_bin,labels,poses,calib,graph_json,pair_list,class_map,pytorch_checkpoint,own_checkpoint,g2o,model_config,pth_tensor_data}
cp ../semgraph/classmaps/*.json "$corpus/class_map/"
if [ -d "$shared/kitti" ]; then
    for s in 00 05; do
        head -c 4096 "$shared/kitti/poses/$s.txt" | head -n 20 > "$corpus/poses/$s.txt"
        cp "$shared/kitti/calib/$s.txt" "$corpus/calib/$s.txt"
    done
    head -n 50 "$shared/kitti/pair_lists/$(ls "$shared/kitti/pair_lists" | head -n 1)" \
        > "$corpus/pair_list/head.txt"
    cp "$shared"/reference/graphs/*.json "$corpus/graph_json/"
    cp "$shared/reference/checkpoints/sgpr_model.pth" "$corpus/pytorch_checkpoint/"
    # pth_tensor_data: [which tensor record][its bytes], for the first three tensor records.
    python3 - "$shared/reference/checkpoints/sgpr_model.pth" "$corpus/pth_tensor_data" <<'PY'
import sys, zipfile
archive = zipfile.ZipFile(sys.argv[1])
tensors = [i for i in archive.infolist() if "/data/" in i.filename]
for pick, info in enumerate(tensors[:3]):
    open(f"{sys.argv[2]}/record{pick}", "wb").write(bytes([pick]) + archive.read(info))
PY
else
    echo "no shared data at $shared: text seeds only" >&2
fi
python3 - "$corpus" <<'PY'
import math, struct, sys
corpus = sys.argv[1]
# Two car instances and a road plane: 400 points, x y z remission as little-endian f32.
points, labels = [], []
for i in range(400):
    if i < 200:
        x, y, z, sem, inst = (i % 20) * 0.5, (i // 20) * 0.5, -1.7, 40, 0
    else:
        j = i - 200
        cx = 8.0 if j < 100 else -6.0
        x, y, z, sem, inst = cx + 0.04 * (j % 10), 2.0 + 0.04 * ((j // 10) % 10), -1.0 + 0.01 * j, 10, 1 + (j >= 100)
    points.append(struct.pack("<4f", x, y, z, 0.3))
    labels.append(struct.pack("<I", sem | (inst << 16)))
open(f"{corpus}/scan_bin/cars.bin", "wb").write(b"".join(points))
open(f"{corpus}/labels/cars.label", "wb").write(b"".join(labels))
# A g2o square of four poses, 2 m a side: three odometry edges, a loop, the first pose fixed.
info = " ".join(f"{100.0 if r == c else 0.0:.1f}" for r in range(6) for c in range(r, 6))
poses = [(0, 0, 0.0), (2, 0, 0.5), (2, 2, 1.0), (0, 2, 1.5)]
lines = []
for i, (x, y, yaw) in enumerate(poses):
    lines.append(f"VERTEX_SE3:QUAT {i} {x} {y} 0 0 0 {math.sin(yaw / 2):.6f} {math.cos(yaw / 2):.6f}")
for i, j in [(0, 1), (1, 2), (2, 3), (3, 0)]:
    if j == 0:
        lines.append("# loop")
    lines.append(f"EDGE_SE3:QUAT {i} {j} 2 0 0 0 0 0.247404 0.968912 {info}")
lines.append("FIX 0")
open(f"{corpus}/g2o/square.g2o", "w").write("\n".join(lines) + "\n")
PY
# model_config: the published models' JSON and a small one (the target writes them and exits).
SEMLOOP_FUZZ_WRITE_SEED="$PWD/$corpus/model_config" \
    ./target/x86_64-unknown-linux-gnu/release/model_config "$(mktemp)" > /dev/null 2>&1 || true
seed="$PWD/$corpus/own_checkpoint/sgpr.seed"
# The target writes the seed and exits (libFuzzer then reports "fuzz target exited").
SEMLOOP_FUZZ_WRITE_SEED="$seed" \
    ./target/x86_64-unknown-linux-gnu/release/own_checkpoint "$(mktemp)" > /dev/null 2>&1 || true
[ -s "$seed" ] && [ -s "$corpus/model_config/paper.json" ] || echo "build the targets first (cargo +nightly fuzz build -s none --features checkpoints) for the own_checkpoint and model_config seeds" >&2
