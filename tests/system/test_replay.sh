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
# ... and none of them with left and right swapped, the first included
# (the actor starts with two cameras behind, two in front: the feet decide)
sw=$("$BIN/mocap-eval" "$tmp/l25.lcmlog" 2>/dev/null | grep 'left/right swapped')
check "the 25-joint recording fused has no swapped frame: $sw" \
	sh -c "echo '$sw' | grep -q 'swapped: 0 of 60'"
printf '[mocapd]\nlayout = 20\n' >"$tmp/m20.conf"
"$BIN/mocapd" --foreground --config "$tmp/m20.conf" --source "replay:$tmp/l25.lcmlog" \
	--lcm-url "$URL" --as-fast-as-possible 2>"$tmp/m20.log"
rc=$?
check "... with [mocapd] layout = 20 it is refused, saying both layouts (exit $rc): $(head -c 200 "$tmp/m20.log")" \
	sh -c "[ $rc -ne 0 ] && grep -q 'have 25 joints, but \[mocapd\] layout = 20' '$tmp/m20.log'"

# The look-ahead flushes at the end of a replay: the recording profile
# (smoother) and the face look-ahead publish every frameset, as live does.
for prof in "smooth_lookahead = 4\nsmoothing = 0" "face_lookahead = 6"; do
	printf "[fusion]\n$prof\n" >"$tmp/prof.conf"
	"$BIN/mocapd" --foreground --config "$tmp/prof.conf" \
		--source "replay:$tmp/l25.lcmlog" --lcm-url "$URL" \
		--as-fast-as-possible 2>"$tmp/prof.log"
	rc=$?
	check "with $(echo -e "$prof" | tr '\n' ' ')the replay's last framesets come out too (exit $rc): $(grep -m1 'stopped' "$tmp/prof.log")" \
		sh -c "[ $rc -eq 0 ] && grep -q 'stopped: 60 framesets, 60 skeletons published' '$tmp/prof.log'"
done

# A log of capture nodes' channels (lcm-logger on the LAN): cameras 0-1 on
# MOCAP_CAMERA/left, 2-3 on MOCAP_CAMERA/right, and camera 0 republished
# on MOCAP_CAMERA after its owner (a fusion node's publish_camera), which
# is skipped: the same skeletons come out as from the plain log.
python3 - "$tmp/take.lcmlog" "$tmp/nodes.lcmlog" <<'PY'
import os, struct, sys
sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
from mocap import camera_frame_t
out = open(sys.argv[2], 'wb'); seq = 0
def put(ch, data):
    global seq
    c = ch.encode()
    out.write(struct.pack('>IqqII', 0xEDA1DA01, seq, ut, len(c), len(data)) + c + data)
    seq += 1
with open(sys.argv[1], 'rb') as f:
    while True:
        h = f.read(28)
        if len(h) < 28: break
        _, _, ut, cl, dl = struct.unpack('>IqqII', h)
        ch = f.read(cl).decode(); data = f.read(dl)
        if ch != 'MOCAP_CAMERA':
            put(ch, data); continue
        cam = camera_frame_t.decode(data).camera
        put('MOCAP_CAMERA/' + ('left' if cam < 2 else 'right'), data)
        if cam == 0:
            put('MOCAP_CAMERA', data)
PY
"$BIN/mocap-watch" --lcm-url "$URL" --duration 6 --summary --quiet >"$tmp/watch2" &
watch=$!
sleep 0.5
"$BIN/mocapd" --foreground --source "replay:$tmp/nodes.lcmlog" --lcm-url "$URL" \
	--as-fast-as-possible 2>"$tmp/nodes.log"
rc=$?
wait "$watch"
got2=$(sed -n 's/^summary.* received=\([0-9]*\).*/\1/p' "$tmp/watch2")
check "a log of capture nodes' channels replays (exit $rc) with the plain log's skeletons ($got2 vs $got)" \
	sh -c "[ $rc -eq 0 ] && [ ${got2:-0} -ge $((got - 2)) ] && [ ${got2:-0} -le $((got + 2)) ]"
check "... and camera 0's copy on another channel is counted, not fused: $(grep -m1 'stopped' "$tmp/nodes.log")" \
	grep -q 'stopped: [0-9]* framesets, [0-9]* skeletons published, [1-9][0-9]* malformed' "$tmp/nodes.log"

# A log whose every camera frame is refused says which field and value.
python3 - "$tmp/take.lcmlog" "$tmp/badlay.lcmlog" <<'PY'
import os, struct, sys
sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
from mocap import camera_frame_t
out = open(sys.argv[2], 'wb')
with open(sys.argv[1], 'rb') as f:
    while True:
        h = f.read(28)
        if len(h) < 28: break
        sync, seq, ut, cl, dl = struct.unpack('>IqqII', h)
        ch = f.read(cl); data = f.read(dl)
        if ch == b'MOCAP_CAMERA':
            m = camera_frame_t.decode(data); m.skeleton.layout = 7; data = m.encode()
        out.write(struct.pack('>IqqII', sync, seq, ut, len(ch), len(data)) + ch + data)
PY
"$BIN/mocapd" --foreground --source "replay:$tmp/badlay.lcmlog" --lcm-url "$URL" \
	--as-fast-as-possible 2>"$tmp/badlay.log"
rc=$?
check "a log of refused camera frames is an error naming the field and value (exit $rc): $(grep -m1 'MOCAP_CAMERA' "$tmp/badlay.log" | head -c 240)" \
	sh -c "[ $rc -ne 0 ] && grep -q 'skeleton.layout = 7, expected' '$tmp/badlay.log'"
rm -rf "$tmp"
done_testing
