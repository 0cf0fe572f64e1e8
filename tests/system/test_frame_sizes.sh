#!/bin/bash
# test_frame_sizes.sh - recordings of other sensors' frame sizes play: a
# depth-and-colour recording (mocap-sim --images, sensor_skeleton = no: no
# skeleton in the frames, as any depth camera on Linux) at Kinect v2's depth
# size (512x424), Azure Kinect's NFOV (640x576) and the bound (1024x1024),
# replayed by mocapd (buffers sized once at start-up for the largest):
# every frame is read (none refused as malformed), the tracker makes each
# camera's skeleton and fusion publishes tracked skeletons near the truth.
# One pixel beyond the bound is refused by the simulator's configuration
# check with the bound in its message.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
get() { echo "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"; }

for size in 512x424 640x576 1024x1024; do
	printf '[sim]\nsensor_skeleton = no\nresolution = %s\nframes = 60\nseed = 5\n' \
		"$size" >"$tmp/rec.conf"
	"$BIN/mocap-sim" --config "$tmp/rec.conf" --images -o "$tmp/rec-$size.lcmlog" \
		2>"$tmp/sim.log"
	check "$size: mocap-sim wrote a depth-only recording ($(cat "$tmp/sim.log"))" \
		[ -s "$tmp/rec-$size.lcmlog" ]
	printf '[mocapd]\nlcm_url = %s\n' "$URL" >"$tmp/replay.conf"
	"$BIN/mocapd" --foreground --config "$tmp/replay.conf" --as-fast-as-possible \
		--source "replay:$tmp/rec-$size.lcmlog" --record "$tmp/take-$size" \
		2>"$tmp/replay-$size.log"
	rc=$?
	check "$size: the replay ran to its end and exited 0 ($rc)" [ "$rc" -eq 0 ]
	check "$size: no frame refused as malformed ($(grep 'stopped:' "$tmp/replay-$size.log"))" \
		grep -q 'stopped: 60 framesets, .* 0 malformed' "$tmp/replay-$size.log"
	out=$(BUILD=$BUILD python3 tests/system/tracker_summary.py \
		--log "$tmp"/take-$size/*.lcmlog --truth "$tmp/rec-$size.lcmlog" | tr '\n' ' ')
	echo "# $size: $out"
	check "$size: the take's $(get "$out" cam_frames) camera frames carry the tracker's skeletons ($(get "$out" cam_conv1))" \
		sh -c "[ $(get "$out" cam_frames) -ge 236 ] && [ $(get "$out" cam_conv1) -eq $(get "$out" cam_frames) ]"
	check "$size: fused skeletons with tracked joints: $(get "$out" fused) ($(get "$out" fused_tracked) tracked), $(get "$out" fused_err_cm) cm from the truth (<= 6)" \
		sh -c "[ $(get "$out" fused) -ge 30 ] && [ $(get "$out" fused_tracked) -eq $(get "$out" fused) ] && awk 'BEGIN { exit !($(get "$out" fused_err_cm) <= 6) }'"
done

printf '[sim]\nresolution = 1025x1024\n' >"$tmp/big.conf"
"$BIN/mocap-sim" --config "$tmp/big.conf" -o "$tmp/big.lcmlog" 2>"$tmp/big.log"
rc=$?
check "1025x1024: refused ($rc), saying the bound: $(head -c 200 "$tmp/big.log")" \
	sh -c "[ $rc -ne 0 ] && grep -q '1024x1024' '$tmp/big.log'"
done_testing
