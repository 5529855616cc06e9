#!/bin/bash
# Sweep throughput (issue 17.3): wall clock of a fixed small sweep through the `compliant`
# binary, as one process with --jobs 1 and --jobs 2, and as two concurrent --shard I/2
# processes (--jobs 1 each) joined by `compliant merge`. Each mode REPEATS times, interleaved
# (j1, j2, shards, j1, ...), so slow drifts of the machine's load hit every mode alike; the
# 1-min load average is read before and after every repeat. Writes OUT/sweep.json, read by
# bench_report (the report's sweep table, fitted scaling and docs/figures/bench_sweep.*).
#
#   bash scripts/bench-sweep.sh COMPLIANT OUT [REPEATS]
#
# COMPLIANT: a release build of the binary (scripts/bench-all.sh passes the one it built);
# REPEATS: default 3 (BENCH_SWEEP_REPEATS overrides it in bench-all.sh). The config is
# bench/configs/sweep_throughput.toml (8 catch_ball trials). A run or merge that fails is not
# timed (`compliant run` exits non-zero when a trial fails): the script exits 1 and writes no
# sweep.json. Runs under `nice -n 10`.
set -uo pipefail
cd "$(dirname "$0")/.."
C=${1:?usage: bench-sweep.sh COMPLIANT OUT [REPEATS]}
OUT=${2:?usage: bench-sweep.sh COMPLIANT OUT [REPEATS]}
REPEATS=${3:-3}
CFG=$PWD/bench/configs/sweep_throughput.toml
TRIALS=8
NICE="nice -n 10"
W=$OUT/sweep; rm -rf "$W"; mkdir -p "$W"
load() { cut -d' ' -f1 /proc/loadavg; }
declare -A WALL CPU LB LA
ok=1
one() { # mode dir: one timed command of the mode
  case $1 in
    j1) $NICE "$C" run "$CFG" --jobs 1 --no-db --quiet --out "$2" >/dev/null || return 1 ;;
    j2) $NICE "$C" run "$CFG" --jobs 2 --no-db --quiet --out "$2" >/dev/null || return 1 ;;
    sh2)
      local p0 rc=0
      $NICE "$C" run "$CFG" --jobs 1 --no-db --quiet --shard 0/2 --out "$2.s0" >/dev/null & p0=$!
      $NICE "$C" run "$CFG" --jobs 1 --no-db --quiet --shard 1/2 --out "$2.s1" >/dev/null || rc=1
      wait $p0 || rc=1
      $NICE "$C" merge "$2.s0" "$2.s1" --out "$2" >/dev/null || rc=1
      return $rc ;;
  esac
}
# `time` reports the wall clock and the user + system CPU seconds of every process the mode
# ran (the CPU figure does not depend on how much of the cores other processes took).
TIMEFORMAT='%3R %3U %3S'
for r in $(seq 1 "$REPEATS"); do
  for mode in j1 j2 sh2; do
    lb=$(load)
    t=$( { time one $mode "$W/$mode-$r" 2>/dev/null; } 2>&1 ) || ok=0
    read -r wall usr sys <<< "$(echo "$t" | tail -1)"
    cpu=$(awk "BEGIN{print $usr + $sys}")
    WALL[$mode]="${WALL[$mode]:-}${WALL[$mode]:+, }$wall"; CPU[$mode]="${CPU[$mode]:-}${CPU[$mode]:+, }$cpu"
    LB[$mode]="${LB[$mode]:-}${LB[$mode]:+, }$lb"; LA[$mode]="${LA[$mode]:-}${LA[$mode]:+, }$(load)"
    echo "bench-sweep: $mode repeat $r: wall $wall s, CPU $cpu s (load $lb -> $(load))" >&2
  done
done
if [ $ok != 1 ]; then echo "bench-sweep: a compliant run or merge failed (see $W)" >&2; exit 1; fi
run() { # label mode workers key
  echo "{\"label\": \"$1\", \"mode\": \"$2\", \"workers\": $3, \"wall_s\": [${WALL[$4]}], \"cpu_s\": [${CPU[$4]}], \"load_before\": [${LB[$4]}], \"load_after\": [${LA[$4]}]}"
}
{
  echo "{\"config\": \"bench/configs/sweep_throughput.toml\", \"trials\": $TRIALS, \"repeats\": $REPEATS, \"cores\": $(nproc), \"runs\": ["
  run "compliant run --jobs 1" jobs 1 j1; echo ","
  run "compliant run --jobs 2" jobs 2 j2; echo ","
  run "2 x compliant run --jobs 1 --shard I/2 (concurrent) + compliant merge" shards 2 sh2
  echo "]}"
} > "$OUT/sweep.json"
python3 -m json.tool "$OUT/sweep.json" >/dev/null || { echo "bench-sweep: sweep.json does not parse" >&2; exit 1; }
