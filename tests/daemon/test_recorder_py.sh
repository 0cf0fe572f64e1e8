#!/bin/bash
# test_recorder_py.sh - takes are LCM logs the LCM Python EventLog reads:
# a finished take, a take whose writer was killed with SIGKILL, and that
# take torn 10 bytes short of its end (a power cut mid-write), each
# compared (event count, numbering, and an FNV-1a digest of channel, utime
# and data) with what test_recorder --make sent and liblcm read back.
cd "$(dirname "$0")/../.." || exit 1
. tests/lib.sh
T=${BUILD:-build}/tests/daemon/test_recorder
if [ ! -x "$T" ]; then
	echo "FAIL - $T is not built"; echo "0 passed, 1 failed"; exit 1
fi
python3 -c 'import lcm' 2>/dev/null ||
	skip "Python lcm is not installed (tools/deps.sh runs pip install lcm)"
dir=$(mktemp -d /tmp/mocap-py-XXXXXX)
trap 'rm -rf "$dir"' EXIT
"$T" --make "$dir" >"$dir/manifest" 2>"$dir/err"
check "test_recorder --make wrote a finished, a killed and a torn take" \
	[ "$(grep -c lcmlog "$dir/manifest")" -eq 3 ]
while read -r path n digest; do
	check "Python lcm.EventLog reads $(basename "$(dirname "$path")")/$(basename "$path"): $n events, numbered, same bytes" \
		python3 - "$path" "$n" "$digest" <<'PY'
import sys, struct, lcm
path, n, digest = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
h = 0xcbf29ce484222325
count = 0
first = None
for e in lcm.EventLog(path, "r"):
    if e.eventnum != count:
        print("# event %d has number %d" % (count, e.eventnum)); sys.exit(1)
    if first is None:
        first = e.channel
    for b in e.channel.encode() + b"\0" + struct.pack("<q", e.timestamp) + e.data:
        h = ((h ^ b) * 0x100000001b3) & 0xffffffffffffffff
    count += 1
print("# %s: %d events (expected %d), first on %s, digest %s" %
      (path, count, n, first, "equal" if h == digest else "DIFFERENT"))
sys.exit(0 if count == n and h == digest and first == "MOCAP_TRIGGER" else 1)
PY
done < <(grep lcmlog "$dir/manifest")
done_testing
