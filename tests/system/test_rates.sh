#!/bin/bash
# test_rates.sh - the rates docs/lcm.md promises, counted over 4 s by an
# independent subscriber: MOCAP_STATUS at 1 Hz; MOCAP_CALIBRATION at 1 Hz
# per source: what fusion works with, and with the simulator its truth;
# a replay of a recording publishes no truth extrinsics; MOCAP_SKELETON at
# the rig's 30 Hz.
cd "$(dirname "$0")/../.."
. tests/lib.sh
need_python_lcm
in_private_netns "$0"
tmp=$(mktemp -d)
listen() { BUILD=$BUILD python3 tests/system/listen.py "$LCM_TEST_URL" "$1"; }
val() { sed -n "s/^$1=//p" "$2"; }
in_range() { [ -n "$1" ] && [ "$1" -ge "$2" ] && [ "$1" -le "$3" ]; }
printf '[mocapd]\nsource = sim\nlcm_url = %s\n[sim]\nwidth = 160\nheight = 120\n[fusion]\nface_detection = 0\n' \
	"$LCM_TEST_URL" >"$tmp/sim.conf"
"$BIN/mocapd" --config "$tmp/sim.conf" --foreground --duration 7 2>"$tmp/d.log" &
pid=$!
sleep 2
listen 4 >"$tmp/l"
wait "$pid"
check "MOCAP_STATUS at 1 Hz: $(val count_MOCAP_STATUS "$tmp/l") in 4 s" \
	in_range "$(val count_MOCAP_STATUS "$tmp/l")" 3 5
check "MOCAP_CALIBRATION, fusion's (source 2) at 1 Hz: $(val calib_source_2 "$tmp/l") in 4 s" \
	in_range "$(val calib_source_2 "$tmp/l")" 3 5
check "... and the simulator's truth (source 0) at 1 Hz: $(val calib_source_0 "$tmp/l") in 4 s" \
	in_range "$(val calib_source_0 "$tmp/l")" 3 5
check "MOCAP_SKELETON at 30 Hz: $(val count_MOCAP_SKELETON "$tmp/l") in 4 s" \
	in_range "$(val count_MOCAP_SKELETON "$tmp/l")" 105 125
# A recording carries calibration but is no ground truth of a rig.
"$BIN/mocap-sim" --frames 300 -o "$tmp/take.lcmlog" >/dev/null 2>&1
"$BIN/mocapd" --source "replay:$tmp/take.lcmlog" --lcm-url "$LCM_TEST_URL" \
	--foreground --duration 7 2>"$tmp/r.log" &
pid=$!
sleep 2
listen 4 >"$tmp/r"
wait "$pid"
check "a replay: fusion's calibration at 1 Hz ($(val calib_source_1 "$tmp/r")$(val calib_source_2 "$tmp/r") in 4 s), no truth source ($(val calib_source_0 "$tmp/r"))" \
	bash -c '[ -z "$2" ] && [ $(( ${0:-0} + ${1:-0} )) -ge 3 ] && [ $(( ${0:-0} + ${1:-0} )) -le 5 ]' \
	"$(val calib_source_1 "$tmp/r")" "$(val calib_source_2 "$tmp/r")" "$(val calib_source_0 "$tmp/r")"
rm -rf "$tmp"
done_testing
