#!/bin/bash
# test_tracker.sh - the built-in tracker in the real daemon, over real LCM
# (udpm multicast in a private network namespace), read with LCM's Python
# bindings as any client would:
#  1. mocapd --source sim with [sim] sensor_skeleton = no (a Kinect on
#     Linux: depth and colour, no skeleton) and surface_detail = yes, the
#     simulator's true extrinsics: fused skeletons flow on MOCAP_SKELETON
#     with tracked joints, near the truth; MOCAP_CAMERA frames carry the
#     tracker's skeletons (layout 20, convention 1, confidences 0..1),
#     near the truth through the published true extrinsics; the log says
#     the tracker runs and what it acquired; MOCAP_STATUS has each
#     camera's tracker tracking.
#  2. A depth-only recording (mocap-sim --images, sensor_skeleton = no:
#     camera frames of layout 0 with depth) replayed with --source
#     replay:FILE into a take: the take's camera frames carry tracker
#     skeletons and its fused skeletons are tracked and near the truth.
#  3. [tracker] enable = no on the same recording: frames stay layout 0,
#     fusion takes them without complaint (no dropped framesets) and,
#     with nobody tracked, publishes nothing, and the log says so.
#  4. Reload (SIGHUP): the per-frame keys (iterations, learn_s) are applied
#     and named, each camera's tracker starts over and acquires its person
#     again (status: 2 acquisitions each); work_width and enable need a
#     restart: refused by name, and the live key beside them not applied.
#  5. A new rig (the recording's extrinsics taken out) where the actor
#     stands still facing camera 0: the side cameras stay uncalibrated,
#     and the log says why, once each, naming them and no other camera.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
get() { echo "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"; }
le() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 <= b + 0) }'; }
ge() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }'; }

sim="[sim]
sensor_skeleton = no
surface_detail = yes
width = 320
height = 240
seed = 3"

# 1. live
printf '[mocapd]\nlcm_url = %s\npublish_camera = yes\n%s\n' "$URL" "$sim" \
	>"$tmp/live.conf"
"$BIN/mocapd" --foreground --config "$tmp/live.conf" --duration 10 \
	2>"$tmp/live.log" &
pid=$!
sleep 1.5
out=$(BUILD=$BUILD python3 tests/system/tracker_summary.py --live "$URL" 7 | tr '\n' ' ')
wait "$pid"; rc=$?
echo "# $out"
sed 's/^/# /' "$tmp/live.log" | head -20
check "the daemon ran and stopped cleanly ($rc)" [ "$rc" -eq 0 ]
check "fused skeletons flow on MOCAP_SKELETON: $(get "$out" fused) in 7 s" \
	ge "$(get "$out" fused)" 150
check "... with tracked joints: $(get "$out" fused_tracked) of them have 15 or more" \
	ge "$(get "$out" fused_tracked)" "$(( $(get "$out" fused) * 9 / 10 ))"
check "... $(get "$out" fused_err_cm) cm from the truth (mean joint, <= 6)" \
	le "$(get "$out" fused_err_cm)" 6
check "MOCAP_CAMERA frames carry tracker skeletons: $(get "$out" cam_conv1) of $(get "$out" cam_frames) convention 1, $(get "$out" cam_layout0) without one" \
	sh -c "[ $(get "$out" cam_frames) -ge 600 ] && [ $(get "$out" cam_conv1) -eq $(get "$out" cam_frames) ]"
check "... $(get "$out" cam_tracked) of them with 10 or more joints TRACKED" \
	ge "$(get "$out" cam_tracked)" "$(( $(get "$out" cam_frames) * 8 / 10 ))"
check "... every confidence and tracked joint's score within 0..1" \
	[ "$(get "$out" cam_scores_ok)" = 1 ]
check "... $(get "$out" cam_err_cm) cm from the truth through the true extrinsics ($(get "$out" cam_err_n) joints, <= 6)" \
	sh -c "[ $(get "$out" cam_err_n) -ge 8000 ] && awk 'BEGIN { exit !($(get "$out" cam_err_cm) <= 6) }'"
check "MOCAP_STATUS: every camera's tracker is tracking ($(get "$out" status_message))" \
	sh -c "[ '$(get "$out" trk_state_0)$(get "$out" trk_state_1)$(get "$out" trk_state_2)$(get "$out" trk_state_3)' = 2222 ]"
check "the log says the tracker runs on each camera" \
	[ "$(grep -c 'its frames bring no skeleton: the tracker fits one' "$tmp/live.log")" -eq 4 ]
check "... and when it acquired a person, once per camera" \
	[ "$(grep -c 'tracker acquired a person' "$tmp/live.log")" -eq 4 ]
check "no frameset dropped" grep -q 'stopped: .* 0 malformed' "$tmp/live.log"

# 2. a depth-only recording, replayed
printf '%s\nframes = 150\n' "$sim" >"$tmp/rec.conf"
"$BIN/mocap-sim" --config "$tmp/rec.conf" --images -o "$tmp/rec.lcmlog" 2>"$tmp/sim.log"
check "mocap-sim wrote a depth-only recording ($(cat "$tmp/sim.log"))" [ -s "$tmp/rec.lcmlog" ]
rec=$(BUILD=$BUILD python3 tests/system/tracker_summary.py --log "$tmp/rec.lcmlog" | tr '\n' ' ')
n=$(get "$rec" cam_frames)
check "its camera frames carry no skeleton: $(get "$rec" cam_layout0) of $n layout 0" \
	sh -c "[ $n -ge 590 ] && [ $(get "$rec" cam_layout0) -eq $n ]"
printf '[mocapd]\nlcm_url = %s\n' "$URL" >"$tmp/replay.conf"
"$BIN/mocapd" --foreground --config "$tmp/replay.conf" --as-fast-as-possible \
	--source "replay:$tmp/rec.lcmlog" --record "$tmp/take" 2>"$tmp/replay.log"
rc=$?
sed 's/^/# /' "$tmp/replay.log" | head -12
check "the replay ran to its end and exited 0 ($rc)" [ "$rc" -eq 0 ]
out=$(BUILD=$BUILD python3 tests/system/tracker_summary.py --log "$tmp"/take/*.lcmlog --truth "$tmp/rec.lcmlog" | tr '\n' ' ')
echo "# take: $out"
check "the take's camera frames carry tracker skeletons: $(get "$out" cam_conv1) of $(get "$out" cam_frames) ($n replayed)" \
	sh -c "[ $(get "$out" cam_frames) -ge $((n - 4)) ] && [ $(get "$out" cam_conv1) -eq $(get "$out" cam_frames) ]"
check "... $(get "$out" cam_tracked) with 10 or more joints TRACKED, $(get "$out" cam_err_cm) cm from the truth" \
	sh -c "[ $(get "$out" cam_tracked) -ge $((n * 8 / 10)) ] && [ $(get "$out" cam_err_n) -ge 8000 ] && awk 'BEGIN { exit !($(get "$out" cam_err_cm) <= 6) }'"
# (nothing is published until a tracker has acquired the actor: within 1 s)
check "fused skeletons from the replay: $(get "$out" fused) ($(get "$out" fused_tracked) tracked), $(get "$out" fused_err_cm) cm from the truth" \
	sh -c "[ $(get "$out" fused) -ge 120 ] && [ $(get "$out" fused_tracked) -eq $(get "$out" fused) ] && awk 'BEGIN { exit !($(get "$out" fused_err_cm) <= 6) }'"

# 3. the tracker off: layout-0 frames reach fusion, which takes them
printf '[mocapd]\nlcm_url = %s\n[tracker]\nenable = no\n' "$URL" >"$tmp/off.conf"
"$BIN/mocapd" --foreground --config "$tmp/off.conf" --as-fast-as-possible \
	--source "replay:$tmp/rec.lcmlog" --record "$tmp/off" 2>"$tmp/off.log"
rc=$?
out=$(BUILD=$BUILD python3 tests/system/tracker_summary.py --log "$tmp"/off/*.lcmlog | tr '\n' ' ')
echo "# enable = no: $out"
check "enable = no: the replay exits 0 ($rc), no tracker line in the log" \
	sh -c "[ $rc -eq 0 ] && ! grep -q 'tracker' '$tmp/off.log'"
check "... its frames stay without a skeleton ($(get "$out" cam_layout0) of $(get "$out" cam_frames) layout 0)" \
	sh -c "[ $(get "$out" cam_frames) -ge $((n - 4)) ] && [ $(get "$out" cam_layout0) -eq $(get "$out" cam_frames) ]"
check "... fusion takes them without complaint, and publishes no skeleton of nothing: $(get "$out" fused) skeletons, no frameset dropped, the log says why" \
	sh -c "[ $(get "$out" fused) -eq 0 ] && ! grep -q 'frameset .* dropped' '$tmp/off.log' && grep -q 'no camera tracks anyone; nothing published' '$tmp/off.log'"

# 4. reload
wait_log() {	# wait_log PATTERN N: until the log holds N matching lines
	for i in $(seq 100); do
		[ "$(grep -c -E -- "$1" "$tmp/r.log")" -ge "$2" ] && return 0
		sleep 0.1
	done
	return 1
}
printf '[mocapd]\nlcm_url = %s\n%s\n[tracker]\n%s\n' "$URL" "$sim" "" >"$tmp/r.conf"
"$BIN/mocapd" --foreground --config "$tmp/r.conf" 2>"$tmp/r.log" &
pid=$!
check "reload: the daemon's trackers acquired their people" wait_log 'tracker acquired a person' 4
sleep 5.2	# past the log's rate limit
printf '[mocapd]\nlcm_url = %s\n%s\n[tracker]\niterations = 5\nlearn_s = 1\n' "$URL" "$sim" >"$tmp/r.conf"
kill -HUP "$pid"
check "[tracker] iterations, learn_s: applied, named" \
	wait_log 'reload: applied \[tracker\] iterations, \[tracker\] learn_s' 1
check "... each camera's tracker started over and acquired its person again" \
	wait_log 'tracker acquired a person' 8
st=$("$BIN/mocapctl" --lcm-url "$URL" status 2>&1)
echo "$st" | grep tracker: | sed 's/^/# /'
check "... status counts 2 acquisitions on each camera, across the reload" \
	[ "$(echo "$st" | grep -c 'tracker: tracking.* 2 acquired, 0 lost')" -eq 4 ]
printf '[mocapd]\nlcm_url = %s\n%s\n[tracker]\nenable = no\nwork_width = 200\niterations = 9\nlearn_s = 1\n' "$URL" "$sim" >"$tmp/r.conf"
kill -HUP "$pid"
check "[tracker] enable, work_width: refused, each named" \
	wait_log 'reload refused: .*\[tracker\] enable, \[tracker\] work_width: need a restart' 1
check "... and the live key beside them (iterations) was not applied" \
	[ "$(grep -c 'reload: applied' "$tmp/r.log")" -eq 1 ]
kill -TERM "$pid"; wait "$pid"; rc=$?
check "... the daemon goes on and stops cleanly ($rc)" [ "$rc" -eq 0 ]
grep -v '<7>' "$tmp/r.log" | sed 's/^/# /'

# 5. self-calibrating on a still actor: why the side cameras wait
printf '%s\nscenario = idle\nframes = 240\n' "$sim" >"$tmp/idle.conf"
"$BIN/mocap-sim" --config "$tmp/idle.conf" --images -o "$tmp/idle.lcmlog" 2>/dev/null
python3 tests/system/strip_channel.py "$tmp/idle.lcmlog" "$tmp/idle-new.lcmlog" MOCAP_CALIBRATION
"$BIN/mocapd" --foreground --config "$tmp/replay.conf" \
	--source "replay:$tmp/idle-new.lcmlog" 2>"$tmp/idle.log" &
pid=$!
sleep 6.5	# of the 8 s replay: the side cameras have waited 3 s
st=$("$BIN/mocapctl" --lcm-url "$URL" status 2>&1 | grep -m1 -i 'streaming')
wait "$pid"; rc=$?
grep -E 'calibrat' "$tmp/idle.log" | sed 's/^/# /'
echo "# status: $st"
said=$(sed -n 's/.*camera \([0-9]\) not calibrating: it sees the actor only side-on.*/\1/p' "$tmp/idle.log" | sort -n | tr -d '\n')
check "a still actor, a new rig: the replay exits 0 ($rc); the log says cameras 1 and 3 wait, seen only side-on, once each, and no other ('$said')" \
	sh -c "[ $rc -eq 0 ] && [ '$said' = 13 ]"
check "... and so does the status message" \
	bash -c '[[ "$0" == *"calibrated 2 of 4 (side-on, the actor still: camera 1, 3)"* ]]' "$st"
done_testing
