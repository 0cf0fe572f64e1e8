#!/bin/bash
# test_watchdog.sh - the systemd notify protocol as mocapd speaks it:
# READY=1 once fused frames flow, WATCHDOG=1 only while they flow (a
# source that stalls for 3 s sees the pings stop, and they resume with the
# frames), STOPPING=1 at the end. The notify socket is ours (Python).
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
tmp=$(mktemp -d)
"$BIN/mocap-sim" --frames 240 -o "$tmp/take.lcmlog" >/dev/null 2>&1
check "mocap-sim wrote an 8 s scenario" [ -s "$tmp/take.lcmlog" ]
# The source stalls: camera frames after the first 90 framesets come 3 s
# late (capture times shifted), so a real-time replay waits 3 s for them.
python3 - "$tmp/take.lcmlog" "$tmp/gap.lcmlog" <<'PY'
import struct, sys
src = open(sys.argv[1], 'rb').read(); out = bytearray(); off = 0; cams = 0
while off + 28 <= len(src):
    sync, num, ut, cl, dl = struct.unpack('>IqqII', src[off:off + 28])
    ch = src[off + 28:off + 28 + cl]; data = bytearray(src[off + 28 + cl:off + 28 + cl + dl])
    if ch == b'MOCAP_CAMERA':
        cams += 1
        if cams > 90 * 4:
            t = struct.unpack('>q', data[8:16])[0] + 3000000
            data[8:16] = struct.pack('>q', t)
            ut += 3000000
    out += struct.pack('>IqqII', sync, num, ut, cl, dl) + ch + data
    off += 28 + cl + dl
open(sys.argv[2], 'wb').write(out)
PY
python3 - "$tmp/notify.sock" "$tmp/notify.txt" 14 <<'PY' &
import socket, sys, time
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM); s.bind(sys.argv[1]); s.settimeout(0.2)
t0 = time.monotonic(); out = open(sys.argv[2], 'w')
while time.monotonic() - t0 < float(sys.argv[3]):
    try:
        msg = s.recv(4096).decode()
    except socket.timeout:
        continue
    for line in msg.split('\n'):
        out.write('%.3f %s\n' % (time.monotonic() - t0, line)); out.flush()
PY
listener=$!
sleep 0.5
NOTIFY_SOCKET=$tmp/notify.sock WATCHDOG_USEC=300000 "$BIN/mocapd" --foreground \
	--source "replay:$tmp/gap.lcmlog" --lcm-url "$LCM_TEST_URL" 2>"$tmp/d.log"
rc=$?
sleep 0.3
kill "$listener" 2>/dev/null; wait "$listener" 2>/dev/null
check "mocapd replayed the stalling log and exited 0 ($rc)" [ "$rc" -eq 0 ]
check "READY=1 was sent" grep -q ' READY=1' "$tmp/notify.txt"
check "STOPPING=1 was sent" grep -q ' STOPPING=1' "$tmp/notify.txt"
# Pings: count them, and find the longest silence between two.
read -r n longest at <<<"$(awk '$2 == "WATCHDOG=1" { if (n) { d = $1 - p; if (d > m) { m = d; at = p } } p = $1; n++ } END { printf "%d %.2f %.2f\n", n, m, at }' "$tmp/notify.txt")"
echo "# $n pings, longest silence ${longest}s after t=${at}s"
check "pings every ~150 ms while frames flow (>= 25 pings over ~5 s of frames: $n)" [ "$n" -ge 25 ]
check "the pings stop while the source stalls (longest silence ${longest}s >= 2.5 s)" \
	awk -v d="$longest" 'BEGIN { exit !(d >= 2.5) }'
last=$(awk '$2 == "WATCHDOG=1" { p = $1 } END { print p }' "$tmp/notify.txt")
check "and resume when frames flow again (last ping at ${last}s, after the stall)" \
	awk -v l="$last" -v a="$at" 'BEGIN { exit !(l > a + 3) }'
rm -rf "$tmp"
done_testing
