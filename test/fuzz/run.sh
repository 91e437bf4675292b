#!/usr/bin/env bash
# Runs each libFuzzer target of test/fuzz for SECONDS (default 60), JOBS at a time (default 2),
# starting from its committed corpus. New inputs go to WORK/<target>/corpus, a crash or timeout
# to WORK/<target>/crash-* (or timeout-*, oom-*): fix it, then copy it into corpus/<target>/ as a
# regression input (every ctest of the fuzz build replays the corpus).
#
#   test/fuzz/run.sh build-clang 45     # as .ci/run does
#   test/fuzz/run.sh build-clang 300    # a longer run on demand
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$root/build-clang}"
seconds="${2:-60}"
jobs="${JOBS:-2}"
work="${WORK:-$build/fuzz-work}"
targets=(frame_json cost_scenario depth_png planner_config)

for t in "${targets[@]}"; do
  mkdir -p "$work/$t/corpus"
  (
    rc=0
    "$build/test/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$work/$t/" "$work/$t/corpus" "$root/test/fuzz/corpus/$t" >"$work/$t/log.txt" 2>&1 || rc=$?
    echo "$rc" >"$work/$t/rc"
  ) &
  while (($(jobs -rp | wc -l) >= jobs)); do wait -n || true; done
done
wait

failed=0
total=0
for t in "${targets[@]}"; do
  rc="$(cat "$work/$t/rc")"
  execs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/$t/log.txt" | grep -o '[0-9]*$' || echo 0)"
  total=$((total + execs))
  echo "fuzz_$t: ${seconds} s, ${execs} executions, exit ${rc}" >&2
  if [ "$rc" != 0 ]; then
    failed=1
    grep -m5 -E 'ERROR|runtime error|deadly signal|Test unit written' "$work/$t/log.txt" >&2 || true
  fi
done
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, ${total} executions in total" >&2
exit "$failed"
