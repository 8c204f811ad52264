#!/bin/bash
# Prepare and run the LIGGGHTS / LAMMPS peer cases of issue 4 in a scratch dir outside the repo,
# following ../shared/peers/liggghts/README.md (beside the repository; env PEER_DECKS), but on
# 1 MPI rank each and under nice (the 2 cores are shared). Each stage is skipped when its product
# already exists, so the script can be re-run after an interruption.
#
# usage: bench/peer_prepare.sh [stage ...]     (default: all, in this order)
#   fill20k   random gas of 20000 grains settled in the closed silo (dt 5e-6, 110000 steps)
#   flow      open R = 8 and 12 r_p outlets, discharge with re-insertion: a = 0.1 s, b = 0.3 s,
#             c = 0.4 s more (dt 5e-6); R8 and R12 run side by side (1 rank each)
#   closed    20k settled closed silo throughput, dt 1e-6 (also dumps dump.settled20k)
#   lammps    LAMMPS gran/hooke/history on that same configuration
#   replica   R = 8 r_p continuation from flow_R8_b with another insertion seed (in.discharge_seed),
#             0.4 s: an independent second sample for the flow-rate error bar
#   bflow     20k flowing throughput, dt 1e-6, from flow_R8_b (steady) and flow_R8_a (early)
#   s60k      ~60k column: 3 stacked settled 20k columns, closed settle, R8 discharge 0.1 s
#   b60k      60k flowing throughput, 60k closed throughput (LIGGGHTS), LAMMPS on that closed state
# env: SCRATCH (default ../scratch/bench beside the repository), NP (ranks, default 1), NRUN20 (default 20000),
#      NRUN60 (default 10000), NICE (default 15)
set -e
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/peer_lib.sh"
NP=${NP:-1}
NRUN20=${NRUN20:-20000}
NRUN60=${NRUN60:-10000}
A=$PEER_DECKS
peer_setup

stage_fill20k() {
  [ -s restart/fill_20000.restart ] && return 0
  run_peer liggghts "$NP" fill20k -in "$A/in.fill" -var NP 20000 -var HFILL 1.5 -var DTP 5e-6 \
    -var NSETTLE 110000 -var ZTOP 1.6
}

discharge_chain() {   # R
  local R=$1
  [ -s restart/flow_R${R}_a.restart ] || run_peer liggghts 1 flowR${R}a -in "$A/in.discharge" \
    -var RESTART restart/fill_20000.restart -var PLATE meshes/plate_R$R.stl -var DT 5e-6 -var NRUN 20000 \
    -var THERMO 2000 -var ZINS0 0.70 -var ZINS1 0.80 -var RESOUT restart/flow_R${R}_a.restart
  [ -s restart/flow_R${R}_b.restart ] || run_peer liggghts 1 flowR${R}b -in "$A/in.discharge" \
    -var RESTART restart/flow_R${R}_a.restart -var PLATE meshes/plate_R$R.stl -var DT 5e-6 -var NRUN 60000 \
    -var THERMO 1000 -var ZINS0 0.70 -var ZINS1 0.80 -var RESOUT restart/flow_R${R}_b.restart
  [ -s restart/flow_R${R}_c.restart ] || run_peer liggghts 1 flowR${R}c -in "$A/in.discharge" \
    -var RESTART restart/flow_R${R}_b.restart -var PLATE meshes/plate_R$R.stl -var DT 5e-6 -var NRUN 80000 \
    -var THERMO 1000 -var ZINS0 0.70 -var ZINS1 0.80 -var RESOUT restart/flow_R${R}_c.restart
}

stage_flow() {
  discharge_chain 8 &
  local p8=$!
  discharge_chain 12 &
  local p12=$!
  wait $p8; wait $p12
}

stage_replica() {
  [ -s restart/flow_R8_r.restart ] && return 0
  run_peer liggghts 1 flowR8r -in "$HERE/in.discharge_seed" -var SEED 15485867 \
    -var RESTART restart/flow_R8_b.restart -var PLATE meshes/plate_R8.stl -var DT 5e-6 -var NRUN 80000 \
    -var THERMO 1000 -var ZINS0 0.70 -var ZINS1 0.80 -var RESOUT restart/flow_R8_r.restart
}

stage_closed() {
  [ -s log.closed20k_np$NP ] && [ -s dump.settled20k ] && return 0
  run_peer liggghts "$NP" closed20k_np$NP -in "$A/in.bench_closed" -var RESTART restart/fill_20000.restart \
    -var NRUN "$NRUN20" -var THERMO 5000 -var DUMPF dump.settled20k
}

stage_lammps() {
  [ -s data.settled20k ] || $PY "$A/dump2lammpsdata.py" dump.settled20k data.settled20k
  [ -s log.lammps20k_np$NP ] && return 0
  run_peer lmp "$NP" lammps20k_np$NP -in "$A/in.lammps_closed" -var DATA data.settled20k \
    -var NRUN "$NRUN20" -var THERMO 5000
}

stage_bflow() {
  local res
  for res in flow_R8_b flow_R8_a; do
    [ -s log.bflow20k_${res}_np$NP ] && continue
    run_peer liggghts "$NP" bflow20k_${res}_np$NP -in "$A/in.bench" -var RESTART restart/$res.restart \
      -var PLATE meshes/plate_R8.stl -var NRUN "$NRUN20" -var THERMO 5000 -var ZINS0 0.70 -var ZINS1 0.80
  done
}

stage_s60k() {
  [ -s data.stack60k ] || $PY "$A/dump2lammpsdata.py" dump.settled20k data.stack60k 3 0.732 2.6 0.70
  [ -s restart/fill_60k.restart ] || run_peer liggghts "$NP" fill60k -in "$A/in.fill_data" \
    -var DATA data.stack60k -var DTP 5e-6 -var NSETTLE 20000 -var RESOUT restart/fill_60k.restart
  [ -s restart/flow60k_R8_a.restart ] || run_peer liggghts "$NP" flow60k -in "$A/in.discharge" \
    -var RESTART restart/fill_60k.restart -var PLATE meshes/plate_R8.stl -var DT 5e-6 -var NRUN 20000 \
    -var THERMO 2000 -var ZINS0 2.03 -var ZINS1 2.13 -var RESOUT restart/flow60k_R8_a.restart
}

stage_b60k() {
  [ -s log.bflow60k_np$NP ] || run_peer liggghts "$NP" bflow60k_np$NP -in "$A/in.bench" \
    -var RESTART restart/flow60k_R8_a.restart -var PLATE meshes/plate_R8.stl -var NRUN "$NRUN60" \
    -var THERMO 5000 -var ZINS0 2.03 -var ZINS1 2.13
  [ -s log.closed60k_np$NP ] && [ -s dump.fill60k ] || run_peer liggghts "$NP" closed60k_np$NP \
    -in "$A/in.bench_closed" -var RESTART restart/fill_60k.restart -var NRUN "$NRUN60" -var THERMO 5000 \
    -var DUMPF dump.fill60k
  [ -s data.fill60k ] || $PY "$A/dump2lammpsdata.py" dump.fill60k data.fill60k
  [ -s log.lammps60k_np$NP ] || run_peer lmp "$NP" lammps60k_np$NP -in "$A/in.lammps_closed" \
    -var DATA data.fill60k -var NRUN "$NRUN60" -var THERMO 5000
}

stages=${*:-fill20k closed lammps flow bflow s60k b60k}
for s in $stages; do
  echo "[$(date -u +%H:%M:%S)] stage $s"
  "stage_$s"
done
echo "[$(date -u +%H:%M:%S)] done: $stages"
