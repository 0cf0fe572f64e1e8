#!/bin/bash
# test_mocapctl.sh - mocapctl against a peer that speaks the LCM contract
# through bindings lcm-gen generates for Python from lcm_types/ (an
# independent encoder of the same schema), over real udpm multicast in a
# private network namespace: `status` prints a status_t and skips a
# malformed one (a take_file length of 2^31-1) without crashing;
# `take start|stop` publish a trigger_t request and return when the
# matching event arrives; no daemon means exit 1 after the timeout.
cd "$(dirname "$0")/../.." || exit 1
. tests/lib.sh
CTL=$BIN/mocapctl
if [ "${1:-}" != --inner ]; then
	[ -x "$CTL" ] || { echo "FAIL - $CTL is not built"; echo "0 passed, 1 failed"; exit 1; }
	python3 -c 'import lcm' 2>/dev/null ||
		skip "Python lcm is not installed (tools/deps.sh runs pip install lcm)"
	unshare -n true 2>/dev/null || skip "no network namespaces here (needs root)"
	in_netns bash "$0" --inner
	exit $?
fi

tmp=$(mktemp -d /tmp/mocap-ctl-XXXXXX)
trap 'kill $peer 2>/dev/null; rm -rf "$tmp"' EXIT
lcm-gen -p --ppath "$tmp/gen" lcm_types/*.lcm >/dev/null
cat >"$tmp/peer.py" <<'PY'
import sys, time, struct, select, lcm
sys.path.insert(0, sys.argv[1])
from mocap import status_t, camera_status_t, trigger_t
url, mode = sys.argv[2], sys.argv[3]
lc = lcm.LCM(url)
def on_trigger(channel, data):
    t = trigger_t.decode(data)
    if t.kind != trigger_t.KIND_REQUEST or mode == "silent":
        return
    e = trigger_t()
    e.utime, e.kind, e.source = t.utime, trigger_t.KIND_EVENT, t.source
    e.action, e.take, e.frame = t.action, 7, 4242
    e.counter, e.mac = 0, bytes(32)  # as mocapd sends its events
    lc.publish("MOCAP_TRIGGER", e.encode())
lc.subscribe("MOCAP_TRIGGER", on_trigger)
s = status_t()
s.utime, s.uptime_us = int(time.time() * 1e6), 3723 * 1000000
s.framesets, s.published, s.dropped, s.malformed = 1000, 998, 2, 1
s.fusion_p50_ms, s.fusion_p99_ms = 0.5, 0.9
s.ncameras = 2
s.cameras = []
for i in range(8):
    c = camera_status_t()
    c.camera, c.state, c.fps = i, 1 if i < 2 else 0, 30.0 if i < 2 else 0.0
    c.frames, c.dropped, c.clock_offset_us = 100 * i, i, -12 * i
    c.last_error = "usb timeout" if i == 1 else ""
    c.tracker_state = 2 if i == 0 else -1
    if i == 0:
        c.tracker_confidence, c.tracker_ms, c.tracker_max_ms = 0.875, 3.25, 4.5
        c.tracker_acquisitions, c.tracker_losses = 3, 2
    s.cameras.append(c)
s.take_state, s.take_number = 1, 7
s.take_file = "/var/lib/mocapd/takes/mocap-20261212-083015Z-take0007.lcmlog"
s.take_bytes, s.take_dropped, s.disk_free_bytes = 123456789, 0, 5 * 2**30
s.message = "streaming 2 cameras"
good = s.encode()
n = len(s.take_file) + 1
i = good.find(struct.pack(">i", n) + s.take_file.encode())
bad = good[:i] + struct.pack(">i", 2**31 - 1) + good[i + 4:]
end = time.time() + 20
nxt = 0
while time.time() < end:
    if time.time() >= nxt:
        if mode in ("bad", "mixed"):
            lc.publish("MOCAP_STATUS", bad)
        if mode in ("good", "mixed"):
            lc.publish("MOCAP_STATUS", good)
        nxt = time.time() + 0.2
    if select.select([lc.fileno()], [], [], 0.05)[0]:
        lc.handle()
PY
url=$LCM_TEST_URL
start_peer() {
	python3 "$tmp/peer.py" "$tmp/gen" "$url" "$1" &
	peer=$!
	sleep 0.7
}
stop_peer() { kill $peer 2>/dev/null; wait $peer 2>/dev/null; }

start_peer mixed
"$CTL" --lcm-url "$url" --timeout 5 status >"$tmp/out" 2>"$tmp/err"; rc=$?
sed 's/^/# /' "$tmp/out" "$tmp/err"
check "status: exit 0 with a peer publishing bad and good status_t ($rc)" [ "$rc" -eq 0 ]
check "status: prints the take (number, file, state)" \
	grep -q 'recording, take 7, /var/lib/mocapd/takes/mocap-20261212-083015Z-take0007.lcmlog' "$tmp/out"
check "status: prints each camera, with its last error" \
	grep -q 'camera 1: streaming, 30.0 fps, 100 frames, 1 dropped, clock offset -12 us, last error: usb timeout' "$tmp/out"
check "status: each camera's tracker: state, confidence, cost, acquisitions, losses" \
	grep -q 'tracker: tracking, confidence 0.88, 3.25 ms per frame (max 4.50), 3 acquired, 2 lost$' "$tmp/out"
check "status: a camera whose tracker does not run says so" \
	grep -q 'tracker: off (frames bring their own skeleton, or enable = no)' "$tmp/out"
check "status: uptime, latency, disk free" \
	sh -c "grep -q 'up 1h02m03s' '$tmp/out' && grep -q 'p50 0.50 ms, p99 0.90 ms' '$tmp/out' && grep -q 'disk free:  5.0 GiB' '$tmp/out'"
check "status: the malformed one is named and skipped" grep -q 'malformed status_t.*take_file length' "$tmp/err"
stop_peer

start_peer bad
"$CTL" --lcm-url "$url" --timeout 1 status >"$tmp/out" 2>"$tmp/err"; rc=$?
check "status: only malformed messages: exit 1, no crash ($rc)" [ "$rc" -eq 1 ]
check "status: and it says no valid status arrived" grep -q 'no valid status' "$tmp/err"
stop_peer

start_peer good
"$CTL" --lcm-url "$url" --timeout 5 take start >"$tmp/out" 2>"$tmp/err"; rc=$?
sed 's/^/# /' "$tmp/out" "$tmp/err"
check "take start: confirmed by the event (exit $rc)" [ "$rc" -eq 0 ]
check "take start: prints the take number and frameset" grep -q '^take 7 started .*frameset 4242' "$tmp/out"
"$CTL" --lcm-url "$url" --timeout 5 take stop >"$tmp/out" 2>"$tmp/err"; rc=$?
check "take stop: confirmed (exit $rc)" sh -c "[ $rc -eq 0 ] && grep -q '^take 7 stopped' '$tmp/out'"
stop_peer

start_peer silent
"$CTL" --lcm-url "$url" --timeout 0.5 take stop >"$tmp/out" 2>"$tmp/err"; rc=$?
check "take stop with nobody answering: exit 1 after the timeout ($rc)" [ "$rc" -eq 1 ]
check "and a message naming the URL" grep -qF "$url" "$tmp/err"
stop_peer

"$CTL" take sideways >/dev/null 2>"$tmp/err"; rc=$?
check "an unknown command: usage, exit 2 ($rc)" sh -c "[ $rc -eq 2 ] && grep -q usage '$tmp/err'"
"$CTL" --timeout -1 status >/dev/null 2>"$tmp/err"; rc=$?
check "--timeout -1: exit 2 naming the value ($rc)" sh -c "[ $rc -eq 2 ] && grep -q \"'-1'\" '$tmp/err'"
done_testing
