#!/usr/bin/env bash
# Fuzzes hourglass's readers of untrusted input with libFuzzer in an ASan + UBSan build, one
# target after the other (see docs/reliability.md). Installs clang and libFuzzer when missing,
# builds build-fuzz/ (HOURGLASS_BUILD_FUZZ=ON), runs each target for SECONDS on a working copy of
# its corpus (fuzz/corpus/<target>/ stays as checked in), prints executions, executions/s and
# totals, and exits non-zero if any target crashed, hung (-timeout), leaked, ran out of memory or
# printed a sanitizer report. Findings are written to build-fuzz/artifacts/<target>/.
#
#   scripts/fuzz.sh [-t SECONDS] [TARGET ...]     (default: 60 s each, every target)
#   nice -n 5 scripts/fuzz.sh -t 300 fuzz_config  (leave CPU to other work)
#   build-fuzz/fuzz/fuzz_config FILE              (replay one input)
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=60
while getopts "t:h" opt; do
  case "$opt" in
    t) seconds="$OPTARG" ;;
    *) sed -n '2,12p' "$0"; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
all_targets=(fuzz_config fuzz_liggghts_dump fuzz_tracking_csv fuzz_snapshot_file fuzz_checkpoint)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=("${all_targets[@]}")
for t in "${targets[@]}"; do
  [ -d "fuzz/corpus/$t" ] || { echo "fuzz.sh: unknown target '$t' (known: ${all_targets[*]})" >&2; exit 2; }
done

# The project's own dependencies, then clang with libFuzzer and the OpenMP runtime for clang.
bash scripts/install_deps.sh --fuzz

launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo "${launcher[@]}" \
  -DHOURGLASS_BUILD_FUZZ=ON -DHOURGLASS_BUILD_TESTS=OFF -DHOURGLASS_BUILD_PYTHON=OFF -DHOURGLASS_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target "${targets[@]}"

# Leaks inside HDF5 itself are not ours (fuzz/lsan.supp says which and why). A malloc that
# cannot be served returns NULL as in a normal build (HDF5 checks it and fails cleanly); a C++
# `new` that cannot be served, or any allocation above 2 GB, is still a finding.
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export ASAN_OPTIONS="allocator_may_return_null=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
failed=0
total_execs=0
summary=()
for t in "${targets[@]}"; do
  work="build-fuzz/corpus/$t"
  artifacts="build-fuzz/artifacts/$t/"
  log="build-fuzz/logs/$t.log"
  mkdir -p "$work" "$artifacts" "$(dirname "$log")"
  extra=()
  [ -f "fuzz/$t.dict" ] && extra+=("-dict=fuzz/$t.dict")
  echo "== $t: ${seconds} s (log: $log)"
  rc=0
  # New inputs go to the working corpus; the checked-in seeds are only read.
  "build-fuzz/fuzz/$t" "$work" "fuzz/corpus/$t" "${extra[@]}" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$artifacts" >"$log" 2>&1 || rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  units=$(sed -n 's/^stat::new_units_added: *//p' "$log" | tail -1)
  rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)
  result="ok"
  if [ "$rc" -ne 0 ] || grep -qE "ERROR: (AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|libFuzzer)|runtime error:|SUMMARY: " "$log"; then
    result="FAILED (exit $rc)"
    failed=1
    grep -E "ERROR:|runtime error:|SUMMARY:|Test unit written to" "$log" | head -5 | sed 's/^/   /'
  fi
  total_execs=$((total_execs + ${execs:-0}))
  summary+=("$(printf '%-20s %12s executions %8s exec/s %5s new units %6s MB peak  %s' "$t" "${execs:-?}" "${rate:-?}" \
    "${units:-?}" "${rss:-?}" "$result")")
done

echo
echo "fuzzing summary (${seconds} s per target, $(date -u +%Y-%m-%d), $(clang --version | head -1)):"
printf '  %s\n' "${summary[@]}"
echo "  total: $total_execs executions over ${#targets[@]} targets"
if [ "$failed" -ne 0 ]; then
  echo "fuzz.sh: at least one target failed; the inputs are in build-fuzz/artifacts/" >&2
  exit 1
fi
