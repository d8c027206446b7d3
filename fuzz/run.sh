#!/usr/bin/env bash
# Runs fuzz targets one after another at the lowest priority, each for SECONDS (default 600),
# from the already built binaries (`cargo +nightly fuzz build -s none [--features checkpoints]`).
# Logs go to LOGS (default fuzz/logs/<target>.log), crashes to fuzz/artifacts/<target>/.
#   fuzz/run.sh 600 scan_bin labels poses
set -uo pipefail
cd "$(dirname "$0")"
seconds="${1:-600}"
shift
logs="${LOGS:-logs}"
mkdir -p "$logs"
for target in "$@"; do
    mkdir -p "corpus/$target" "artifacts/$target"
    echo "$(date -u +%FT%TZ) start $target (load: $(cut -d' ' -f1-3 /proc/loadavg))" >> "$logs/run.log"
    nice -n 19 "./target/x86_64-unknown-linux-gnu/release/$target" "corpus/$target" \
        -artifact_prefix="artifacts/$target/" -max_total_time="$seconds" -timeout=20 \
        -rss_limit_mb=2048 -print_final_stats=1 > "$logs/$target.log" 2>&1
    echo "$(date -u +%FT%TZ) end $target rc=$? (load: $(cut -d' ' -f1-3 /proc/loadavg))" >> "$logs/run.log"
done
