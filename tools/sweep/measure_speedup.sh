#!/usr/bin/env bash
# The sweep tool's speed-up on this machine (docs/results/sweep_speedup.md): one study flown
# serially (`sweep run --serial`, no Dask) and on a LocalCluster of WORKERS workers (default: one
# per core), in one go, the two folders compared byte for byte (every cell's files but flown.json
# and sim.log, and the report), and the ratio of the wall times printed.
#
#   tools/sweep/measure_speedup.sh OUT [STUDY]     (STUDY: default tools/sweep/studies/speedup.yaml)
#
# The scheduling overhead a cell is the tool's own figure: wall time × worker slots minus the time
# inside paplan sim, per cell. PAPLAN is the binary.
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: $0 OUT [STUDY]" >&2
  exit 2
fi
out=$1
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
study=${2:-$here/studies/speedup.yaml}
workers=${WORKERS:-$(nproc)}
rm -rf "$out/serial" "$out/dask"
mkdir -p "$out"
t0=$(date +%s.%N)
/usr/bin/python3 "$here/sweep.py" run "$study" "$out/serial" --serial >/dev/null 2>"$out/serial.log"
t1=$(date +%s.%N)
/usr/bin/python3 "$here/sweep.py" run "$study" "$out/dask" --workers "$workers" >/dev/null 2>"$out/dask.log"
t2=$(date +%s.%N)
/usr/bin/python3 - "$out" <<'PY'
import filecmp, os, sys
out = sys.argv[1]
a, b = os.path.join(out, "serial"), os.path.join(out, "dask")
cells = sorted(n for n in os.listdir(os.path.join(a, "cells")) if not n.startswith("."))
assert cells == sorted(n for n in os.listdir(os.path.join(b, "cells")) if not n.startswith("."))
n = 0
for c in cells:
    for f in sorted(os.listdir(os.path.join(a, "cells", c))):
        if f not in ("flown.json", "sim.log"):
            assert filecmp.cmp(os.path.join(a, "cells", c, f), os.path.join(b, "cells", c, f), shallow=False), (c, f)
            n += 1
for f in sorted(os.listdir(a)):
    if os.path.isfile(os.path.join(a, f)) and not f.startswith("."):
        assert filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False), f
        n += 1
print("identical: %d cells, %d files" % (len(cells), n))
PY
grep -h '^sweep: flew' "$out/serial.log" "$out/dask.log"
awk -v s="$t0" -v m="$t1" -v e="$t2" -v w="$workers" \
  'BEGIN { printf "serial %.1f s, %d workers %.1f s: speed-up %.2f\n", m - s, w, e - m, (m - s) / (e - m) }'
