#!/usr/bin/env bash
# tools/sim/paper_table.py on a made-up sweep folder whose means are known: the differences, the
# paper's figures beside them, the runs whose VIO failed left out of the means, the folders of
# another suffix left out, and exit 2 with a one-line error when a world has no run.
#   test/paper_table_test.sh SOURCE_DIR
set -euo pipefail
src=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
# metrics.json with two runs: one with the given values, one whose VIO failed (wild values).
# A sixth value "-" leaves out rms_pos_error_m, as a sweep flown before that metric.
write() {  # folder error std omega features speed [rms]
  mkdir -p "$dir/$1"
  local rms=""
  [ "${7:--}" = - ] || rms="\"rms_pos_error_m\": $7,"
  cat > "$dir/$1/metrics.json" <<JSON
{"runs": [
 {"vio_failure": false, $rms "final_pos_error_m": $2, "mean_pos_std_m": $3, "mean_angular_velocity_rad_s": $4,
  "mean_features_in_fov": $5, "mean_speed_m_s": $6},
 {"vio_failure": true, "rms_pos_error_m": 99, "final_pos_error_m": 99, "mean_pos_std_m": 99, "mean_angular_velocity_rad_s": 99,
  "mean_features_in_fov": 99, "mean_speed_m_s": 99}]}
JSON
}
for w in indoor road forest; do
  rms_ag=0.4 rms_aw=0.3
  [ $w != forest ] || rms_aw=-
  write ${w}_ws1_agnostic_c3000 1.0 1.0 2.0 40 2.0 $rms_ag
  write ${w}_ws1_aware_c3000 0.5 0.9 1.0 50 1.5 $rms_aw
  write ${w}_ws1_aware_c3000_yaware 7 7 7 7 7  # another suffix: not read
done
out=$(/usr/bin/python3 "$src/tools/sim/paper_table.py" "$dir")
echo "$out"
grep -q '^| final position error | −50 % (−19 %) | −50 % | −50 % |$' <<< "$out"
grep -q '^| RMS position error | −25 % | −25 % | n/a |$' <<< "$out"
grep -q '^| position std | −10 % | −10 % (−18 %) | −10 % (−26 %) |$' <<< "$out"
grep -q '^| angular velocity | −50 % (−24 %) | −50 % (−4 %) | −50 % (−14 %) |$' <<< "$out"
grep -q '^| features in view | +25 % (+6 %) | +25 % (+12 %) | +25 % (+21 %) |$' <<< "$out"
grep -q '^| speed | −25 % (−6 %) | −25 % (−8 %) | −25 % (−6 %) |$' <<< "$out"
grep -q 'indoor aware 1, indoor agnostic 1' <<< "$out"
# The suffixed sweep alone.
/usr/bin/python3 "$src/tools/sim/paper_table.py" "$dir" _yaware 2> "$dir/err" && exit 1 || test $? -eq 2
grep -q 'paper_table: no indoor agnostic run' "$dir/err"
test "$(wc -l < "$dir/err")" -eq 1
echo "paper_table: ok"
