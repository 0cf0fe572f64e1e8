#!/bin/bash
# test_hostile_input.sh - issue 13: hostile and absurd input never silences,
# bends or stalls the stream. A take of the simulated rig is recorded, then
# replayed with one camera's hip at 200 m (and at 100 m), with one frame
# stamped 10 years ahead, and with a clock that steps back 10 s: the stream
# goes on from the other cameras, nothing published carries a joint beyond
# the room, and the refusal is logged and counted (daemon/gate.h).
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
export BUILD=${BUILD:-build}
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '[mocapd]\npublish_camera = yes\n' >"$tmp/rec.conf"
"$LCM_LOGGER" -q -f --lcm-url="$URL" "$tmp/take.lcmlog" &
logger=$!
sleep 0.5
"$BIN/mocapd" --foreground --config "$tmp/rec.conf" --lcm-url "$URL" \
	--duration 3 2>"$tmp/rec.log"
sleep 0.5
kill -INT "$logger"; wait "$logger"
check "a take of the simulated rig was recorded" [ -s "$tmp/take.lcmlog" ]

# replay LOG [real]: what a client hears (hostile_listen.py) into $tmp/out,
# the daemon's log into $tmp/log
replay() {
	local fast=--as-fast-as-possible secs=4
	[ "${2:-}" = real ] && fast= && secs=6
	python3 tests/system/hostile_listen.py "$URL" "$secs" >"$tmp/out" &
	local l=$!
	sleep 0.5
	local t0=$(date +%s.%N)
	timeout 20 "$BIN/mocapd" --foreground --source "replay:$1" --lcm-url "$URL" \
		$fast 2>"$tmp/log"
	rc=$?
	dur=$(awk -v s="$t0" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }')
	wait "$l"
	sed 's/^/#   /' "$tmp/out"
}
val() { sed -n "s/^$1=//p" "$tmp/out"; }

replay "$tmp/take.lcmlog" real
base=$(val skeletons)
echo "# the untouched take: $base skeletons"
check "the untouched take replays (exit $rc, $base skeletons)" \
	[ "$rc" -eq 0 -a "${base:-0}" -ge 50 ]

for z in 200 100; do
	python3 tests/system/hostile_log.py "$tmp/take.lcmlog" "$tmp/z$z.lcmlog" \
		"joint=1:0:0,0,$z" >/dev/null
	replay "$tmp/z$z.lcmlog" real
	n=$(val skeletons); far=$(val far_m)
	check "hip of camera 1 at $z m: the stream goes on from the others ($n of $base skeletons)" \
		[ "$rc" -eq 0 -a "${n:-0}" -ge $((base * 9 / 10)) ]
	check "hip at $z m: no published joint beyond the room (farthest ${far:-?} m)" \
		awk -v f="${far:-999}" 'BEGIN { exit !(f < 10) }'
	msg=$(grep -m1 'gate: refused camera 1: hip_center' "$tmp/log")
	echo "# $msg"
	check "hip at $z m: the refusal is logged, naming camera, joint and value" \
		bash -c '[[ "$1" == *"z = $2.00 m"*"expected 0.2..8.0 m"* ]]' _ "$msg" "$z"
	lines=$(grep -c 'gate: refused' "$tmp/log")
	check "hip at $z m: logged at most once a second ($lines lines over ~3 s)" \
		[ "$lines" -ge 1 -a "$lines" -le 5 ]
	check "hip at $z m: counted per camera and reason in MOCAP_STATUS ($(val refused_1_depth))" \
		[ "$(val refused_1_depth)" -gt 0 ] 2>/dev/null
	check "hip at $z m: only camera 1 is refused" \
		bash -c '! grep -q "^refused_[023]_" "$0"' "$tmp/out"
done

# One frame stamped 10 years ahead, replayed in real time: it costs that
# frame, never a wait.
python3 tests/system/hostile_log.py "$tmp/take.lcmlog" "$tmp/future.lcmlog" \
	"stamp=3:30:315360000" >/dev/null
replay "$tmp/future.lcmlog" real
n=$(val skeletons)
check "a frame 10 years ahead: the real-time replay runs to its end (exit $rc, $n of $base skeletons)" \
	[ "$rc" -eq 0 -a "${n:-0}" -ge $((base - 2)) ]
check "a frame 10 years ahead: the replay takes as long as the take (2..5 s, took $dur s)" \
	awk -v d="$dur" 'BEGIN { exit !(d >= 2 && d <= 5) }'
check "a frame 10 years ahead: refused and counted (time $(val refused_3_time))" \
	[ "$(val refused_3_time)" -eq 1 ] 2>/dev/null
check "a frame 10 years ahead: the log says so, not 'camera 3 lost'" \
	bash -c 'grep -q "gate: refused camera 3: utime" "$0" && ! grep -q "camera 3 lost" "$0"' "$tmp/log"

# Every camera's clock steps back 10 s a third of the way in: at most one
# frameset lost, and what is published never goes back in time.
ncam=$(grep -c . <<<"$(python3 - "$tmp/take.lcmlog" <<'PY'
import struct, sys
with open(sys.argv[1], 'rb') as f:
    while True:
        h = f.read(28)
        if len(h) < 28: break
        _, _, _, cl, dl = struct.unpack('>IqqII', h)
        if f.read(cl) == b'MOCAP_CAMERA': print(1)
        f.read(dl)
PY
)")
python3 tests/system/hostile_log.py "$tmp/take.lcmlog" "$tmp/step.lcmlog" \
	"step=$((ncam / 3)):-10" >/dev/null
replay "$tmp/step.lcmlog" real
n=$(val skeletons)
check "a clock step back of 10 s: the replay takes as long as the take (2..5 s, took $dur s)" \
	awk -v d="$dur" 'BEGIN { exit !(d >= 2 && d <= 5) }'
check "a clock step back of 10 s costs at most one frameset ($n of $base skeletons)" \
	[ "$rc" -eq 0 -a "${n:-0}" -ge $((base - 1 - 2)) ]
check "a clock step back of 10 s: published times never go back ($(val backward))" \
	[ "$(val backward)" = 0 ]
grep -m2 'gate:' "$tmp/log" | sed 's/^/# /'
done_testing
