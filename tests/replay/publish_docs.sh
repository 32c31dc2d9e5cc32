#!/usr/bin/env bash
# Regenerates docs/replay/ from a real run: every built-in scenario through a footfall-server
# started by footfall-replay, then the reports and the derived-contact plots (PNG) copied in
# (the per-scenario report.json are all in the top one; the SVGs, the curve-mode plots and
# frames.csv stay in the run folder: too large to commit).
#   bash tests/replay/publish_docs.sh [RUN_DIR]     (default RUN_DIR: build/replay-run)
set -euo pipefail
cd "$(dirname "$0")/../.."
run="${1:-build/replay-run}"
rm -rf "$run"
build/bin/footfall-replay --all-scenarios --out "$run"
docs=docs/replay
rm -rf "$docs"
mkdir -p "$docs"
cp "$run/report.json" "$run/stairs_root.png" "$docs/"
# Links to files that are not published are dropped from the copied reports.
sed -e 's/^Plots: \[profile.svg\].*Wall time/Wall time/' \
    -e 's/ Plots: \[profile.svg\][^.]*\. Wall time/ Wall time/' "$run/report.md" > "$docs/report.md"
for dir in "$run"/*/; do
  name=$(basename "$dir")
  mkdir -p "$docs/$name"
  cp "$dir/profile.png" "$dir/footprints.png" "$docs/$name/"
  sed -e 's/^Plots: \[profile.svg\].*Wall time/Wall time/' "$dir/report.md" > "$docs/$name/report.md"
done
du -sh "$docs"
