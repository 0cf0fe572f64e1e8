#!/bin/bash
# test_fulldisk.sh - a full disk ends the take cleanly: mocapd records onto
# a 2 MiB tmpfs (in the test's own mount namespace) until it is full; the
# take keeps every whole event, reads back, and status says what happened,
# while the stream goes on.
cd "$(dirname "$0")/../.."
. tests/lib.sh
if [ -z "${IN_NS:-}" ]; then
	IN_NS=1 exec unshare -m -n bash -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec bash "$0"' "$0"
fi
need_python_lcm
tmp=$(mktemp -d)
mkdir "$tmp/takes"
mount -t tmpfs -o size=2m tmpfs "$tmp/takes" || skip "cannot mount a tmpfs here"
cat >"$tmp/d.conf" <<CONF
[mocapd]
lcm_url = $LCM_TEST_URL
record_dir = $tmp/takes
record_at_start = yes
camera_images = yes
[sim]
width = 160
height = 120
[fusion]
face_detection = 0
[recorder]
compress = none
CONF
"$BIN/mocapd" --foreground --config "$tmp/d.conf" 2>"$tmp/d.log" &
pid=$!
for _ in $(seq 100); do grep -q 'take ended:' "$tmp/d.log" && break; sleep 0.1; done
sleep 1.2
status=$("$BIN/mocapctl" --lcm-url "$LCM_TEST_URL" status 2>&1)
watch=$("$BIN/mocap-watch" --lcm-url "$LCM_TEST_URL" --duration 1 --quiet --summary)
kill -TERM "$pid"; wait "$pid"; rc=$?
check "the take ended on the full disk, logged: $(grep -m1 'take ended:' "$tmp/d.log")" \
	grep -q 'take 1: take ended: .*No space left on device' "$tmp/d.log"
check "status reports the take ended on an error" \
	bash -c '[[ "$0" == *"take:       ended on error"* ]]' "$status"
echo "$status" | sed 's/^/# /' | head -20
check "the stream went on after the disk filled" bash -c '[[ "$0" == *received=[1-9]* ]]' "$watch"
check "mocapd still stopped cleanly (exit $rc)" [ "$rc" -eq 0 ]
take=$(ls "$tmp/takes"/*.lcmlog | head -n1)
s=$(BUILD=$BUILD python3 tests/system/take_summary.py "$take" 2>&1); prc=$?
check "the take reads back to its last whole event (python rc $prc)" [ "$prc" -eq 0 ]
n=$(echo "$s" | sed -n 's/^count_MOCAP_CAMERA=//p')
check "it kept the camera frames written before the disk filled ($n)" [ "${n:-0}" -ge 10 ]
umount "$tmp/takes"
rm -rf "$tmp"
done_testing
