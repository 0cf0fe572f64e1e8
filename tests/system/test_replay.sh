#!/bin/bash
# test_replay.sh - a log written by lcm-logger replays through the same
# loop; tests/data/bad-inputs/ and a truncated log give a clear error
# naming the file and byte offset, and never a crash.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
printf '[mocapd]\npublish_camera = yes\ncamera_images = yes\n[sim]\nwidth = 160\nheight = 120\n' >"$tmp/rec.conf"
"$LCM_LOGGER" -q -f --lcm-url="$URL" "$tmp/take.lcmlog" &
logger=$!
sleep 0.5
"$BIN/mocapd" --foreground --config "$tmp/rec.conf" --lcm-url "$URL" --duration 3 2>"$tmp/rec.log"
rc=$?
sleep 0.5
kill -INT "$logger"; wait "$logger"
check "mocapd ran 3 s while lcm-logger recorded (exit $rc)" [ "$rc" -eq 0 ]
ncam=$(python3 - "$tmp/take.lcmlog" <<'PY' 2>/dev/null || echo 0
import struct, sys
n = 0
with open(sys.argv[1], 'rb') as f:
    while True:
        h = f.read(28)
        if len(h) < 28: break
        _, _, _, cl, dl = struct.unpack('>IqqII', h)
        ch = f.read(cl).decode(); f.read(dl)
        n += ch == 'MOCAP_CAMERA'
print(n)
PY
)
check "the lcm-logger log holds camera frames ($ncam)" [ "$ncam" -ge 200 ]

# Replay it as fast as possible, and count what comes out.
"$BIN/mocap-watch" --lcm-url "$URL" --duration 6 --summary --quiet >"$tmp/watch" &
watch=$!
sleep 0.5
"$BIN/mocapd" --foreground --source "replay:$tmp/take.lcmlog" --lcm-url "$URL" \
	--as-fast-as-possible 2>"$tmp/replay.log"
rc=$?
wait "$watch"
line=$(grep '^summary' "$tmp/watch")
echo "# replay: $line"
got=$(echo "$line" | tr ' ' '\n' | sed -n 's/^received=//p')
check "replay of the lcm-logger log exits 0 (got $rc)" [ "$rc" -eq 0 ]
# (at 160x120 no face can be found, and sensor skeletons alone do not say
# which cameras the actor faces: nothing is published until fusion decides,
# under half a second in; the log says when it starts)
first=$(echo "$line" | tr ' ' '\n' | sed -n 's/^first_frame=//p')
check "replay publishes one unified skeleton per frameset from frameset $first on (~$((ncam / 4)), got $got, no gap)" \
	sh -c "[ ${got:-0} -ge $((ncam / 4 - 20)) ] && [ ${first:-99} -le 15 ] && [ ${got:-0} -ge $((ncam / 4 - first - 5)) ] && echo '$line' | grep -q 'frame_gaps=0'"
check "... and the log says when the stream started" \
	sh -c "[ ${first:-99} -eq 0 ] || grep -q 'fused again after $first framesets with nobody tracked' '$tmp/replay.log'"
grep -v "<7>" "$tmp/replay.log" | sed "s/^/# /" | head -20
check "replay says how many framesets it read" grep -q 'ended after' "$tmp/replay.log"

# Real-time replay paces at the recorded speed (~3 s of take).
start=$(date +%s.%N)
"$BIN/mocapd" --foreground --source "replay:$tmp/take.lcmlog" --lcm-url "$URL" 2>/dev/null
end=$(date +%s.%N)
check "real-time replay takes about as long as the take (2..5 s)" \
	awk -v s="$start" -v e="$end" 'BEGIN { d = e - s; exit !(d >= 2 && d <= 5) }'

# Known-bad inputs and a truncated log.
for bad in "$SHARED_BAD"/*.lcmlog; do
	[ -f "$bad" ] || continue
	"$BIN/mocapd" --foreground --source "replay:$bad" --lcm-url "$URL" 2>"$tmp/bad.log"
	rc=$?
	msg=$(grep -m1 -E 'byte offset|MOCAP_CAMERA' "$tmp/bad.log")
	check "$(basename "$bad"): clear error, exit $rc (no crash): $msg" \
		bash -c '[ "$0" -ge 1 ] && [ "$0" -lt 128 ] && [ -n "$1" ]' "$rc" "$msg"
done
size=$(stat -c %s "$tmp/take.lcmlog")
head -c $((size - 777)) "$tmp/take.lcmlog" >"$tmp/cut.lcmlog"
"$BIN/mocapd" --foreground --source "replay:$tmp/cut.lcmlog" --lcm-url "$URL" \
	--as-fast-as-possible 2>"$tmp/cut.log"
rc=$?
msg=$(grep -m1 'byte offset' "$tmp/cut.log")
check "a log cut short (as after kill -9) replays to its last whole event, then says where it was cut: $msg" \
	bash -c '[ "$0" -eq 0 ] && [[ "$1" == "<4>"*cut.lcmlog*"byte offset"*"cut short"* ]]' "$rc" "$msg"
check "the frames before the cut were processed" grep -q 'stopped: [1-9]' "$tmp/cut.log"
# A record whose length fields lie in the middle of a log is an error.
python3 - "$tmp/take.lcmlog" "$tmp/corrupt.lcmlog" <<'PY'
import sys
b = bytearray(open(sys.argv[1], 'rb').read())
# find the 3rd record and make its data length huge
off = 0
for _ in range(2):
    cl = int.from_bytes(b[off+20:off+24], 'big'); dl = int.from_bytes(b[off+24:off+28], 'big')
    off += 28 + cl + dl
b[off+24:off+28] = (0x7ffffff0).to_bytes(4, 'big')
open(sys.argv[2], 'wb').write(b)
PY
"$BIN/mocapd" --foreground --source "replay:$tmp/corrupt.lcmlog" --lcm-url "$URL" \
	--as-fast-as-possible 2>"$tmp/corrupt.log"
rc=$?
msg=$(grep -m1 'byte offset' "$tmp/corrupt.log")
check "a lying length field mid-log is an error naming file and offset (exit $rc): $msg" \
	bash -c '[ "$0" -eq 1 ] && [[ "$1" == *corrupt.lcmlog*"byte offset"*"data length"* ]]' "$rc" "$msg"

# The layout comes from the recording: a Kinect v2 (25-joint) log replays
# with no [sim] or [mocapd] layout; a [mocapd] layout that disagrees is a
# clear error.
printf '[sim]\nlayout = 25\nframes = 60\n' >"$tmp/l25.conf"
"$BIN/mocap-sim" --config "$tmp/l25.conf" -o "$tmp/l25.lcmlog" 2>/dev/null
"$BIN/mocapd" --foreground --source "replay:$tmp/l25.lcmlog" --lcm-url "$URL" \
	--as-fast-as-possible 2>"$tmp/l25.log"
rc=$?
check "a 25-joint recording replays without any layout key (exit $rc): $(grep -m1 'recording' "$tmp/l25.log")" \
	sh -c "[ $rc -eq 0 ] && grep -q 'skeletons of 25 joints' '$tmp/l25.log' && grep -q 'stopped: 60 framesets, 60 skeletons published' '$tmp/l25.log'"
printf '[mocapd]\nlayout = 20\n' >"$tmp/m20.conf"
"$BIN/mocapd" --foreground --config "$tmp/m20.conf" --source "replay:$tmp/l25.lcmlog" \
	--lcm-url "$URL" --as-fast-as-possible 2>"$tmp/m20.log"
rc=$?
check "... with [mocapd] layout = 20 it is refused, saying both layouts (exit $rc): $(head -c 200 "$tmp/m20.log")" \
	sh -c "[ $rc -ne 0 ] && grep -q 'have 25 joints, but \[mocapd\] layout = 20' '$tmp/m20.log'"
rm -rf "$tmp"
done_testing
