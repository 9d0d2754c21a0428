#!/usr/bin/env bash
# Runs every libFuzzer target of BUILD_DIR (the `fuzz` preset) for SECONDS
# each, one after the other, and fails if any finds a crash, a leak, a
# timeout or an out-of-memory. Seeds are written at run time (tslam_fuzz_seeds:
# our own outputs, and ../shared/data through TSLAM_DATA_DIR) beside the
# inputs of tests/hostile/; the corpus grows in BUILD_DIR/fuzz-corpus/<target>.
# A finding is saved as BUILD_DIR/fuzz-findings/<target>-crash-*; make it a
# regression input of tests/hostile/. Prints executions and execs/s per target.
#   tests/fuzz/run_fuzzers.sh BUILD_DIR SECONDS [TARGET...]
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:?usage: run_fuzzers.sh BUILD_DIR SECONDS [TARGET...]}"
seconds="${2:?usage: run_fuzzers.sh BUILD_DIR SECONDS [TARGET...]}"
shift 2
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(ply pcd lzf kitti g2o tum relations carmen config site mcap_reader mcap_recover
                                    message_codec ros2_cdr bag_source vlp16 slcan xsens)
data="${TSLAM_DATA_DIR:-$here/../../../shared/data}"
fuzz_bin="$build/tests/fuzz"
seeds="$build/fuzz-seeds"
rm -rf "$seeds"
"$fuzz_bin/tslam_fuzz_seeds" "$seeds" "$data" >/dev/null || { echo "run_fuzzers: writing the seeds failed" >&2; exit 1; }
inputs="$here/../hostile/inputs"
add_inputs() {  # target, glob
  mkdir -p "$seeds/fuzz_$1"
  for f in "$inputs"/$2; do [ -e "$f" ] && cp "$f" "$seeds/fuzz_$1/hostile_$(basename "$f")"; done
}
add_inputs mcap_reader '*.mcap'; add_inputs mcap_recover '*.mcap'; add_inputs pcd '*.pcd'; add_inputs ply '*.ply'; add_inputs carmen '*.clf'
dict_of() {
  case "$1" in
    mcap_reader|mcap_recover|bag_source) echo mcap ;;
    tum|relations) echo stamps ;;
    site) echo config ;;
    message_codec|lzf|ros2_cdr) echo "" ;;
    *) echo "$1" ;;
  esac
}
failed=()
printf '%-15s %12s %10s  %s\n' target executions "execs/s" result
for t in "${targets[@]}"; do
  exe="$fuzz_bin/fuzz_$t"
  [ -x "$exe" ] || { echo "run_fuzzers: $exe not built" >&2; failed+=("$t"); continue; }
  corpus="$build/fuzz-corpus/$t"
  findings="$build/fuzz-findings"
  mkdir -p "$corpus" "$findings" "$seeds/fuzz_$t"
  dict="$(dict_of "$t")"
  args=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
        -artifact_prefix="$findings/$t-")
  [ -z "$dict" ] || args+=(-dict="$here/dicts/$dict.dict")
  log="$build/fuzz-$t.log"
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 "$exe" "${args[@]}" "$corpus" "$seeds/fuzz_$t" >"$log" 2>&1
  rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  time_s=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)
  [ -n "$time_s" ] && [ "$time_s" -gt 0 ] || time_s="$seconds"
  result=ok
  if [ $rc -ne 0 ]; then result="FINDING (exit $rc, see $log)"; failed+=("$t"); fi
  printf '%-15s %12s %10s  %s\n' "$t" "${runs:-?}" "$(( ${runs:-0} / time_s ))" "$result"
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "run_fuzzers: findings in: ${failed[*]} (inputs in $build/fuzz-findings/)" >&2
  exit 1
fi
