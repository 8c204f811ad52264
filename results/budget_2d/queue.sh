#!/bin/bash
# The 2D budget's runs, one at a time: each line of the queue file is "ROW RP BINARY DECK [--set ...]";
# every run starts from the baseline's settled fill (baseline/fill/checkpoint.h5; the gap rows from
# their own fill) and opens at once. A finished run (run_info.json with t_end, marker .done) is skipped.
#   results/budget_2d/queue.sh QUEUE_FILE [RUN_DIR]    (RUN_DIR: default runs/slab_budget in the repository)
set -u
queue=$(realpath "${1:?usage: queue.sh QUEUE_FILE [RUN_DIR]}")
repo=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "${2:-$repo/runs/slab_budget}"
cd "${2:-$repo/runs/slab_budget}"
while read -r row rp bin deck args; do
  [ -z "$row" ] && continue
  case $row in \#*) continue;; esac
  out=$row/R$rp
  if [ "$rp" = sh ]; then
    [ -f $row/.done ] && continue
    mkdir -p $row
    echo "$(date -u +%T) start sh $row: $args" >> queue.log
    nice -n 10 bash -c "$args" > $row/sh.log 2>&1 && touch $row/.done
    echo "$(date -u +%T) end sh $row rc $?" >> queue.log
    continue
  fi
  if [ "$rp" = analyze ]; then
    [ -f $row/analysis.json ] && continue
    echo "$(date -u +%T) start analyze $row" >> queue.log
    /usr/bin/time -f "$row analyze %e s wall %U s user" nice -n 10 $bin analyze $(for d in $row/R[0-9]*; do [ -f $d/.done ] && echo $d; done) --out $row/analysis.json \
       --threads 1 --contact-integral nodes $args > $row/analyze.log 2>> queue.log
    echo "$(date -u +%T) end analyze $row rc $?" >> queue.log
    continue
  fi
  if [ "$rp" = fill ]; then
    out=$row/fill
    [ -f $out/.done ] && continue
    mkdir -p $row
    echo "$(date -u +%T) start $out ($args)" >> queue.log
    /usr/bin/time -f "$out %e s wall %U s user" nice -n 10 $bin run $deck --out $out --threads 1 \
       --set run.discharge_time=0 $args > $row/fill.log 2>> queue.log && touch $out/.done
    echo "$(date -u +%T) end $out rc $?" >> queue.log
    continue
  fi
  [ -f $out/.done ] && continue
  R=$(python3 -c "print($rp*0.0005)")
  fill=baseline/fill/checkpoint.h5
  [ -f $row/fill/checkpoint.h5 ] && fill=$row/fill/checkpoint.h5
  mkdir -p $row
  echo "$(date -u +%T) start $out ($args)" >> queue.log
  /usr/bin/time -f "$out %e s wall %U s user" nice -n 10 $bin run $deck --out $out --threads 1 \
     --set outlet.half_width=$R --set fill.settle_min_time=0 --set fill.settle_energy=1 \
     --set initial.state=\"$PWD/$fill\" $args > $row/R$rp.log 2>> queue.log && touch $out/.done
  echo "$(date -u +%T) end $out rc $?" >> queue.log
done < "$queue"
