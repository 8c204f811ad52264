#!/usr/bin/env bash
# The README's main command: installs dependencies, builds, and runs the whole pipeline on the
# reduced presets: the 3D sweep (4 outlet radii), the quasi-2D slab sweep (4 slits), the analysis
# and the figures. About 10-15 minutes on 2 free cores. Rerunning continues where it stopped.
# Outputs: runs/3d, runs/2d (run directories and analysis.json), runs/figures/*.png|pdf, runs/report.md
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
hg=build/bin/hourglass
jobs=$(( $(nproc) >= 2 ? 2 : 1 ))
$hg sweep examples/reduced.toml --out runs/3d --radii-rp 6,7,8,10 --jobs "$jobs"
$hg sweep examples/reduced_slab.toml --out runs/2d --radii-rp 8,10,12,16 --jobs "$jobs"
$hg analyze runs/3d
$hg analyze runs/2d
$hg figures runs
echo
echo "Done. Figures: runs/figures/ (PNG and PDF); report with the fitted numbers: runs/report.md"
