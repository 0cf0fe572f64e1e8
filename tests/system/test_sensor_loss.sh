#!/bin/bash
# test_sensor_loss.sh - a sensor that disappears and comes back, and a
# stalled one, driven through the source interface ("faulty:" around the
# simulator): status marks the lost camera within 3 frames, the stream goes
# on with the others, the camera rejoins within 5 s, and a stalled camera
# never holds framesets back past the deadline.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
tmp=$(mktemp -d)
cat >"$tmp/d.conf" <<CONF
[mocapd]
source = faulty:lose_camera=2,lose_at=60,lose_frames=90;sim
lcm_url = $LCM_TEST_URL
record_dir = $tmp/takes
record_at_start = yes
duration = 7
[sim]
width = 160
height = 120
drop_rate = 0
[fusion]
face_detection = 0
CONF
"$BIN/mocapd" --foreground --config "$tmp/d.conf" 2>"$tmp/d.log"
check "mocapd ran 7 s with camera 2 lost for 3 s (exit $?)" [ "$?" -eq 0 ]
out=$(BUILD=$BUILD python3 - "$tmp"/takes/*.lcmlog <<'PY'
import os, sys
sys.path.insert(0, os.path.join(os.environ["BUILD"], "py"))
import lcm
from mocap import camera_frame_t, status_t, skeleton_t
cam2 = []; status = []; skel = []
for ev in lcm.EventLog(sys.argv[1], "r"):
    if ev.channel == "MOCAP_CAMERA":
        f = camera_frame_t.decode(ev.data)
        if f.camera == 2: cam2.append(ev.timestamp)
    elif ev.channel == "MOCAP_STATUS":
        s = status_t.decode(ev.data); status.append((ev.timestamp, s.cameras[2].state))
    elif ev.channel == "MOCAP_SKELETON":
        skel.append(ev.timestamp)
# the gap in camera 2's frames (event times: when mocapd recorded them)
gaps = [(b - a, a, b) for a, b in zip(cam2, cam2[1:])]
gap, last, back = max(gaps)
lost = [t for t, st in status if st == 2 and t >= last]
again = [t for t, st in status if st == 1 and t >= back]
during = [t for t in skel if last < t < back]
print("gap_s=%.2f lost_after_ms=%.1f back_after_ms=%.1f skeletons_during=%d" % (
    gap / 1e6, (lost[0] - last) / 1e3 if lost else -1,
    (again[0] - back) / 1e3 if again else -1, len(during)))
PY
)
echo "# $out"
get() { echo "$out" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
check "camera 2 was gone ~3 s ($(get gap_s) s)" awk -v g="$(get gap_s)" 'BEGIN { exit !(g >= 2.5 && g <= 3.5) }'
check "status marked it lost within 3 frames of its last frame ($(get lost_after_ms) ms)" \
	awk -v t="$(get lost_after_ms)" 'BEGIN { exit !(t >= 0 && t <= 3 * 33.4 + 20) }'
check "the stream went on with the other cameras ($(get skeletons_during) skeletons meanwhile)" \
	test "$(get skeletons_during)" -ge 80
check "status shows it back within 5 s of its return ($(get back_after_ms) ms)" \
	awk -v t="$(get back_after_ms)" 'BEGIN { exit !(t >= 0 && t <= 5000) }'
check "the loss and the return were logged" \
	bash -c "grep -q 'camera 2 lost' '$tmp/d.log' && grep -q 'camera 2 back' '$tmp/d.log'"

# A stalled camera: its frames come 200 ms late for 1 s; framesets wait
# at most the deadline (50 ms), so the stream's latency stays bounded.
sed -i 's/^source = .*/source = faulty:stall_camera=1,stall_at=30,stall_frames=30,stall_ms=200;sim/; s/^duration = 7/duration = 4/' "$tmp/d.conf"
"$BIN/mocapd" --foreground --config "$tmp/d.conf" 2>"$tmp/s.log" &
pid=$!
# (the stream's first framesets come in a burst up to ~250 ms after their
# capture, the daemon's start-up, not the stall: measured from the 10th
# skeleton on; the stall starts at frameset 30)
"$BIN/mocap-watch" --lcm-url "$LCM_TEST_URL" --duration 2 --count 10 --quiet >/dev/null
w=$("$BIN/mocap-watch" --lcm-url "$LCM_TEST_URL" --duration 3 --quiet --summary)
wait "$pid"
echo "# $w"
max=$(echo "$w" | tr ' ' '\n' | sed -n 's/^latency_ms_max=//p')
rate=$(echo "$w" | tr ' ' '\n' | sed -n 's/^rate_hz=//p')
check "with camera 1 stalled, no skeleton came later than deadline + a frame after capture ($max ms <= 50 + 33 + 20)" \
	awk -v m="$max" 'BEGIN { exit !(m != "" && m <= 103) }'
check "and the rate held (~30 Hz: $rate)" awk -v r="$rate" 'BEGIN { exit !(r >= 27 && r <= 33) }'
rm -rf "$tmp"
done_testing
