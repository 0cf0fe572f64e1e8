#!/bin/bash
# test_tracker_nodes.sh - capture nodes run the tracker, a fusion node fuses
# what they send, over real udpm multicast in a private network namespace.
# Two capture processes (role = capture, two simulated depth-only cameras
# each: [sim] sensor_skeleton = no, started in lockstep on a common start
# instant) track their cameras and publish the tracker's skeletons with
# depth patches (the network default) on MOCAP_CAMERA/<node>; the fusion
# node (source = lcm, the rig's true extrinsics from a calibration file)
# does not track again (its frames bring skeletons) and fuses them (160 x
# 120 images and a 2 s stale limit: each capture node renders all four
# cameras, and this 2-core machine is shared). Read
# with LCM's Python bindings: the fusion node's take holds tracker
# skeletons (convention 1) near the truth, and fused skeletons with tracked
# joints near the truth; the capture nodes' status says their trackers
# track, the fusion node's that its trackers do not run.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
get() { echo "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"; }

simconf() {
	cat <<EOF
[sim]
seed = 5
width = 160
height = 120
sensor_skeleton = no
surface_detail = yes
frames = 150
start_utime = $1
EOF
}
# The rig's true extrinsics into the file the fusion node reads, from an
# all-in-one run of the same rig (no images: only the calibration counts),
# and the truth of the take (mocap-sim, same seed and start).
printf '[mocapd]\nlcm_url = udpm://239.255.76.67:7669?ttl=0\nrealtime = no\ncalibration_file = %s/calib.txt\n%s\nrender_depth = no\nrender_colour = no\n[fusion]\ncalibration = fixed\n' \
	"$tmp" "$(simconf 1767225600000000)" >"$tmp/all.conf"
"$BIN/mocapd" --foreground --config "$tmp/all.conf" 2>"$tmp/all.log"
check "the rig's calibration saved ($?)" [ -s "$tmp/calib.txt" ]
# A common start instant, far enough ahead for every process to be up.
start=$(( $(date +%s%6N) + 3000000 ))
sim=$(simconf "$start")
printf '%s\nrender_depth = no\nrender_colour = no\n' "$sim" >"$tmp/truth.conf"
"$BIN/mocap-sim" --config "$tmp/truth.conf" -o "$tmp/truth.lcmlog" 2>/dev/null
check "the take's truth written by mocap-sim" [ -s "$tmp/truth.lcmlog" ]

printf '[mocapd]\nrole = fuse\nsource = lcm#cameras=4,stale_ms=2000\nlcm_url = %s\nrecord_dir = %s/fuse\nrecord_at_start = yes\nduration = 30\ncalibration_file = %s/calib.txt\n[fusion]\ncalibration = fixed\n' \
	"$URL" "$tmp" "$tmp" >"$tmp/fuse.conf"
"$BIN/mocapd" --foreground --config "$tmp/fuse.conf" 2>"$tmp/fuse.log" &
fuse=$!
caps=
for n in A B; do
	cams=$([ $n = A ] && echo 0,1 || echo 2,3)
	printf '[mocapd]\nrole = capture\nnode = cap%s\ncapture_cameras = %s\nlcm_url = %s\n%s\n' \
		"$n" "$cams" "$URL" "$sim" >"$tmp/cap$n.conf"
	"$BIN/mocapd" --foreground --config "$tmp/cap$n.conf" 2>"$tmp/cap$n.log" &
	caps="$caps $!"
done
sleep $(( (start - $(date +%s%6N)) / 1000000 + 3 ))
st_cap=$("$BIN/mocapctl" --lcm-url "$URL" --node capB status 2>&1)
st_fuse=$("$BIN/mocapctl" --lcm-url "$URL" --node "" status 2>&1)
echo "$st_cap" | sed 's/^/# capB: /'
echo "$st_fuse" | sed 's/^/# fuse: /'
rc_caps=0
for p in $caps; do wait "$p" || rc_caps=1; done
check "both capture nodes ran their 150 frames and exited 0" [ "$rc_caps" -eq 0 ]
sleep 0.5
kill -TERM "$fuse"; wait "$fuse"; rc=$?
check "the fusion node stopped cleanly ($rc)" [ "$rc" -eq 0 ]
sed 's/^/# capA: /' "$tmp/capA.log"
sed 's/^/# fuse: /' "$tmp/fuse.log"
check "capture node capB's status: its cameras' trackers track" \
	sh -c "[ \$(echo '$st_cap' | grep -c 'tracker: tracking') -ge 2 ]"
check "each capture node's log: its tracker acquired a person on its two cameras" \
	sh -c "[ \$(grep -c 'tracker acquired a person' '$tmp/capA.log') -eq 2 ] && [ \$(grep -c 'tracker acquired a person' '$tmp/capB.log') -eq 2 ]"
check "... and only on the cameras it publishes" \
	sh -c "grep -q 'camera 2: its frames bring no' '$tmp/capB.log' && ! grep -q 'camera 0: its frames' '$tmp/capB.log'"
check "the fusion node does not track again: its frames bring skeletons" \
	sh -c "! grep -q 'tracker' '$tmp/fuse.log' && [ \$(echo '$st_fuse' | grep -c 'tracker: off') -eq 4 ]"
out=$(BUILD=$BUILD python3 tests/system/tracker_summary.py --log "$tmp"/fuse/*.lcmlog --truth "$tmp/truth.lcmlog" | tr '\n' ' ')
echo "# fusion node's take: $out"
n=$(get "$out" cam_frames)
check "the fusion node received the capture nodes' tracker skeletons: $(get "$out" cam_conv1) of $n convention 1" \
	sh -c "[ $n -ge 540 ] && [ $(get "$out" cam_conv1) -eq $n ]"
check "... $(get "$out" cam_tracked) with 10 or more joints TRACKED, $(get "$out" cam_err_cm) cm from the truth (<= 6)" \
	sh -c "[ $(get "$out" cam_tracked) -ge $((n * 8 / 10)) ] && awk 'BEGIN { exit !($(get "$out" cam_err_cm) <= 6) }'"
# (nothing is published until the trackers have acquired the actor: the
# acquisition takes 15 frames, half a second)
check "it fused them: $(get "$out" fused) skeletons, $(get "$out" fused_tracked) with 15 or more joints TRACKED, $(get "$out" fused_err_cm) cm from the truth (<= 6)" \
	sh -c "[ $(get "$out" fused) -ge 125 ] && [ $(get "$out" fused_tracked) -ge 115 ] && awk 'BEGIN { exit !($(get "$out" fused_err_cm) >= 0 && $(get "$out" fused_err_cm) <= 6) }'"
check "no camera frame was dropped as malformed at the fusion node" \
	grep -q 'stopped: .* 0 malformed' "$tmp/fuse.log"
done_testing
