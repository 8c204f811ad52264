# Shared helpers for the peer (LIGGGHTS / LAMMPS) benchmark scripts. Source it, don't run it.
# Every run goes through run_peer so each log gets a matching per-rank /usr/bin/time -v record
# (max RSS) and the machine load at start, which is what makes a throughput number interpretable
# on a shared 2-core box.
# Defaults beside the repository (../shared holds the peers' decks); the environment overrides them.
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PEER_DECKS=${PEER_DECKS:-$(dirname "$REPO")/shared/peers/liggghts}
SCRATCH=${SCRATCH:-$(dirname "$REPO")/scratch/bench}
NICE=${NICE:-15}
PY=/usr/bin/python3

# run_peer EXE NP TAG [args...]   EXE = liggghts | lmp ; writes log.TAG, TAG.out, TAG.time.<rank>, TAG.load
run_peer() {
  local exe=$1 np=$2 tag=$3; shift 3
  cat /proc/loadavg > "$tag.load"
  # time -v per rank: mpirun's own RSS says nothing about the ranks; the rank records are summed later.
  nice -n "$NICE" mpirun --allow-run-as-root -np "$np" \
    sh -c 'exec /usr/bin/time -v -o "$0.time.${OMPI_COMM_WORLD_RANK:-0}" "$@"' "$tag" "$exe" -log "log.$tag" "$@" \
    > "$tag.out" 2>&1
  cat /proc/loadavg >> "$tag.load"
}

# the decks read meshes/ and common.in relative to the working directory
peer_setup() {
  mkdir -p "$SCRATCH/meshes" "$SCRATCH/restart"
  cd "$SCRATCH"
  cp -f "$PEER_DECKS/common.in" .
  [ -s meshes/plate_R8.stl ]    || $PY "$PEER_DECKS/make_stl.py" plate 0.125  0.52 128 meshes/plate_R8.stl
  [ -s meshes/plate_R12.stl ]   || $PY "$PEER_DECKS/make_stl.py" plate 0.1875 0.52 128 meshes/plate_R12.stl
  [ -s meshes/count_disk.stl ]  || $PY "$PEER_DECKS/make_stl.py" disk 0.5 -0.1 64 meshes/count_disk.stl
}
