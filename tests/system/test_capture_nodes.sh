#!/bin/bash
# test_capture_nodes.sh - more than one PC: four capture processes (one
# simulated camera each, started in lockstep on a common start instant)
# and one fusion process, over real udpm multicast in a private network
# namespace. The fused stream equals, within float tolerance, what the
# all-in-one mode produces on the same seed. Then capture nodes that send
# only skeletons and depth patches (the default on the network) still
# feed a fusion node that streams, while a hostile sender on its own
# channel is dropped and counted against that sender alone. Each capture
# node publishes on MOCAP_CAMERA/<node>.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
# A common start instant far enough ahead for the all-in-one run first.
start=$(( $(date +%s%6N) + 8000000 ))
sim="[sim]
seed = 5
width = 160
height = 120
frames = 120
start_utime = $start"
images=${1:-yes}
for k in 0 1 2 3; do
	printf '[mocapd]\nrole = capture\nnode = cam%d\ncapture_cameras = %d\ncamera_images = %s\nlcm_url = %s\n%s\n' \
		"$k" "$k" "$images" "$URL" "$sim" >"$tmp/cap$k.conf"
done
# The fusion node knows the rig from the calibration file the all-in-one
# run saves (the simulator's true extrinsics, kept fixed in both).
printf '[mocapd]\nrole = fuse\nsource = lcm#cameras=4\nlcm_url = %s\nrecord_dir = %s/fuse\nrecord_at_start = yes\nduration = 40\ncalibration_file = %s/calib.txt\n[fusion]\ncalibration = fixed\n' \
	"$URL" "$tmp" "$tmp" >"$tmp/fuse.conf"
printf '[mocapd]\nlcm_url = %s\nrecord_dir = %s/all\nrecord_at_start = yes\nrealtime = no\ncalibration_file = %s/calib.txt\n%s\n[fusion]\ncalibration = fixed\n' \
	"udpm://239.255.76.67:7669?ttl=0" "$tmp" "$tmp" "$sim" >"$tmp/all.conf"
"$BIN/mocapd" --foreground --config "$tmp/all.conf" 2>"$tmp/all.log"
check "the all-in-one run on the same seed exited 0" [ "$?" -eq 0 ]
check "it saved the rig's calibration" [ -s "$tmp/calib.txt" ]
"$BIN/mocapd" --foreground --config "$tmp/fuse.conf" 2>"$tmp/fuse.log" &
fuse=$!
for k in 0 1 2 3; do
	"$BIN/mocapd" --foreground --config "$tmp/cap$k.conf" 2>"$tmp/cap$k.log" &
	caps="$caps $!"
done
# Five mocapd on one MOCAP_STATUS: each says which it is.
sleep 1.5
st_cap=$("$BIN/mocapctl" --lcm-url "$URL" --node cam2 status 2>&1)
st_fuse=$("$BIN/mocapctl" --lcm-url "$URL" --node "" status 2>&1)
check "status of capture node cam2, by name: $(echo "$st_cap" | grep node:)" \
	bash -c '[[ "$0" == *"node:       cam2 (role capture)"* ]]' "$st_cap"
check "status of the fusion node (unnamed): $(echo "$st_fuse" | grep node:)" \
	bash -c '[[ "$0" == *"node:       (unnamed) (role fuse)"* ]]' "$st_fuse"
rc_caps=0
for p in $caps; do wait "$p" || rc_caps=1; done
check "four capture nodes ran their 120 frames and exited 0" [ "$rc_caps" -eq 0 ]
sleep 0.5
kill -TERM "$fuse"; wait "$fuse"; rc=$?
check "the fusion node stopped cleanly ($rc)" [ "$rc" -eq 0 ]
out=$(BUILD=$BUILD python3 - "$tmp/fuse"/*.lcmlog "$tmp/all"/*.lcmlog <<'PY'
import os, sys
sys.path.insert(0, os.path.join(os.environ["BUILD"], "py"))
import lcm
from mocap import skeleton_t
def load(path):
    out = {}
    for ev in lcm.EventLog(path, "r"):
        if ev.channel == "MOCAP_SKELETON":
            s = skeleton_t.decode(ev.data)
            out[s.utime] = [(j.position, j.camera, j.state) for j in s.joints[:s.layout]]
    return out
a, b = load(sys.argv[1]), load(sys.argv[2])
common = sorted(set(a) & set(b))
worst = 0.0; cam_diff = 0
# From the 6th frameset on: the capture nodes' first frames reach the
# fusion node in any order, and sync places each camera on its grid from
# its first frames (daemon/sync.c); measured over seven runs, the streams
# differ by up to 0.23 mm in framesets 0-3, by at most 0.02 mm after (not
# traced further).
for t in common[5:]:
    for (pa, ca, sa), (pb, cb, sb) in zip(a[t], b[t]):
        worst = max(worst, max(abs(x - y) for x, y in zip(pa, pb)))
        cam_diff += ca != cb or sa != sb
# The framesets' instants: sync places its grid from the first frame to
# arrive and walks it toward the cameras' phases while they settle, so the
# first framesets' instants differ between the two (0-6 of them, measured
# over seven runs); from the 10th on they must be the same.
sa, sb = sorted(a), sorted(b)
late_unmatched = len([t for t in sa[10:] if t not in b]) + len([t for t in sb[10:] if t not in a])
print("fused=%d allinone=%d common=%d late_unmatched=%d worst_m=%.7f camera_or_state_diffs=%d" % (len(a), len(b), len(common), late_unmatched, worst, cam_diff))
PY
)
echo "# $out"
get() { echo "$out" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
check "the fusion node fused (nearly) every frameset: $(get fused) of $(get allinone), at the same instants from the 10th on ($(get late_unmatched) not)" \
	sh -c "[ $(get fused) -ge 115 ] && [ $(get allinone) -ge 115 ] && [ $(get late_unmatched) -eq 0 ]"
check "fused stream equals all-in-one within 1e-4 m from the 6th frameset on (worst $(get worst_m) m)" \
	awk -v w="$(get worst_m)" 'BEGIN { exit !(w != "" && w <= 1e-4) }'
check "and every joint comes from the same camera with the same state" [ "$(get camera_or_state_diffs)" = 0 ]
check "no camera frame was dropped as malformed at the fusion node" grep -q 'stopped: .* 0 malformed' "$tmp/fuse.log"

# The network default: skeletons, face decisions and depth patches only.
start=$(( $(date +%s%6N) + 2500000 ))
for k in 0 1 2 3; do
	sed -i -e 's/^camera_images = yes/camera_images = no/' \
		-e "s/^start_utime = .*/start_utime = $start/" "$tmp/cap$k.conf"
done
sed -i "s|/fuse$|/fuse2|; s|record_dir = .*|record_dir = $tmp/fuse2|" "$tmp/fuse.conf"
"$LCM_LOGGER" -q -f --lcm-url="$URL" -c 'MOCAP_CAMERA/cam.*' "$tmp/net.lcmlog" &
logger=$!
"$BIN/mocapd" --foreground --config "$tmp/fuse.conf" 2>"$tmp/fuse2.log" &
fuse=$!
# The hostile sender: truncated and garbage camera frames, 30 a second,
# once the fusion node has subscribed (it logs its source after that).
for i in $(seq 100); do
	grep -q 'source lcm' "$tmp/fuse2.log" 2>/dev/null && break
	sleep 0.1
done
python3 - "$URL" <<'PY' &
import sys, time, lcm
lc = lcm.LCM(sys.argv[1])
bad = [b"", b"\x00" * 7, b"\xff" * 200, bytes(range(256)) * 4]
for i in range(150):
    lc.publish("MOCAP_CAMERA/evil", bad[i % len(bad)])
    time.sleep(1 / 30)
PY
evil=$!
caps=
for k in 0 1 2 3; do
	"$BIN/mocapd" --foreground --config "$tmp/cap$k.conf" 2>/dev/null &
	caps="$caps $!"
done
for p in $caps; do wait "$p"; done
wait "$evil"
sleep 1.2
kill -TERM "$fuse" "$logger"; wait "$fuse"; wait "$logger" 2>/dev/null
n=$(BUILD=$BUILD python3 tests/system/take_summary.py "$tmp"/fuse2/*.lcmlog | sed -n 's/^count_MOCAP_SKELETON=//p')
check "capture nodes sending depth patches feed a fusion node that fuses ($n of 120)" \
	test "${n:-0}" -ge 115
last=$(grep 'sender MOCAP_CAMERA/evil:' "$tmp/fuse2.log" | tail -1)
echo "# $last"
check "the hostile sender's frames are dropped and counted against it: $last" \
	grep -q 'sender MOCAP_CAMERA/evil: 150 of 150 frames dropped (malformed ' "$tmp/fuse2.log"
check "and no capture node's frames were dropped" \
	bash -c "! grep -q 'sender MOCAP_CAMERA/cam' '$tmp/fuse2.log'"
bytes=$(stat -c %s "$tmp/net.lcmlog")
check "on the network they send < 20 kB per camera frame ($((bytes / 480)) B incl. log overhead)" \
	test "$bytes" -lt $((480 * 20000))
rm -rf "$tmp"
done_testing
