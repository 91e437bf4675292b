#!/bin/bash
# bench/compare_rappids_frame.py on the real frame bench, with a stand-in for RAPPIDS's
# Benchmarker that prints its statistics lines (RAPPIDS itself is not part of the repository);
# a missing Benchmarker is a one-line error with exit code 2.
# Usage: compare_rappids_frame_test.sh SOURCE_DIR BUILD_DIR
set -u
src=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/rappids" <<'STAND_IN'
#!/bin/sh
echo "numTrajGen.mean:   4000"
echo "numTrajGen.median:   3000"
STAND_IN
chmod +x "$work/rappids"
out=$(/usr/bin/python3 "$src/bench/compare_rappids_frame.py" --build "$build" --rappids "$work/rappids" --rounds 1) || {
  echo "the comparison failed"; exit 1; }
echo "$out"
grep -q 'RAPPIDS 4000 (mean per 50 ms; median scene 3000)' <<<"$out" || { echo "RAPPIDS's figures not read"; exit 1; }
grep -Eq 'ratio per frame: [0-9.]+; per second of one core: [0-9.]+' <<<"$out" || { echo "no ratio"; exit 1; }
/usr/bin/python3 "$src/bench/compare_rappids_frame.py" --build "$build" --rappids "$work/none" 2> "$work/err"
rc=$?
[ $rc -eq 2 ] || { echo "a missing Benchmarker exited $rc, not 2"; exit 1; }
[ "$(wc -l < "$work/err")" -eq 1 ] && grep -q -- "--rappids: $work/none is not an executable" "$work/err" || {
  echo "not a one-line error naming --rappids:"; cat "$work/err"; exit 1; }
