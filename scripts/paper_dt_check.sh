#!/usr/bin/env bash
# The paper preset's time-step check (issue 18): two continuations of the steady R = 16 r_p flow
# from one state (its run's last checkpoint), at dt = 5e-6 s and the paper's 1e-6 s, 0.6 s each,
# snapshots t_d/16 apart from 0.1 s on (which also give the Δt_s = t_d/16 row of docs/gamma.md).
# The flowing state holds ~1e-2 J per grain, so the outlet opens at the first energy check
# (settle_energy 1e9 J). Resumable: rerun the same command (a resume passes over initial.state). About 0.15 and 0.75 CPU-h.
#   scripts/paper_dt_check.sh runs/paper_s13/R16/checkpoint.h5 runs/paper_dt
set -euo pipefail
cd "$(dirname "$0")/.."
state=${1:?usage: paper_dt_check.sh R16_CHECKPOINT [OUT_DIR]}
out=${2:-runs/paper_dt}
hg=build/bin/hourglass
mkdir -p "$out"
for spec in "C16_dt5 5e-6" "C16_dt1 1e-6"; do
  set -- $spec
  if grep -q "hourglass run: done" "$out/$1.log" 2>/dev/null; then continue; fi
  mode=(); [ -f "$out/$1/checkpoint.h5" ] && mode=(--resume)
  "$hg" run examples/paper.toml --out "$out/$1" --threads 2 "${mode[@]}" --set outlet.radius=0.25 --set run.dt="$2" \
    --set run.discharge_time=0.6 --set output.snapshot_start=0.1 --set output.snapshot_interval=0.004988678568860164 \
    --set output.checkpoint_interval=0.02 --set fill.settle_min_time=0 --set fill.settle_energy=1e9 \
    --set initial.state="$state" >> "$out/$1.log" 2>&1
done
