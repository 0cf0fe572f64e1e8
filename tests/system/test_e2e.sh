#!/bin/bash
# test_e2e.sh - mocapd and a separate subscriber process over real udpm
# multicast in a private network namespace: skeletons at ~30 Hz, frame
# numbers +1, utime monotonic, positions finite; SIGTERM ends mocapd with
# exit 0; the same with cameras sampling a quarter period apart.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
URL=$LCM_TEST_URL
out=$(mktemp); log=$(mktemp)
# mocapd on the simulated rig (options "$@") for 4 s of a subscriber's
# summary: sets line and rc (mocapd's exit after SIGTERM)
stream() {
	"$BIN/mocapd" --foreground "$@" --source sim:walk --lcm-url "$URL" 2>"$log" &
	local pid=$!
	sleep 1
	"$BIN/mocap-watch" --lcm-url "$URL" --duration 4 --summary --quiet >"$out"
	kill -TERM "$pid"
	wait "$pid"; rc=$?
	line=$(grep '^summary' "$out")
}
stream
echo "# $line"
get() { echo "$line" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
if [ -z "${SAN:-}" ]; then
	check "subscriber received skeletons (>= 100 in 4 s)" [ "$(get received)" -ge 100 ]
	check "rate is ~30 Hz (27..33): $(get rate_hz)" \
		awk -v r="$(get rate_hz)" 'BEGIN { exit !(r >= 27 && r <= 33) }'
else
	# ASan+UBSan make the 640x480 rig several times slower: the stream
	# must still flow, but real time is the normal build's claim.
	check "sanitizer build: subscriber received skeletons (>= 20 in 4 s)" [ "$(get received)" -ge 20 ]
	check "sanitizer build: rate >= 4 Hz: $(get rate_hz)" \
		awk -v r="$(get rate_hz)" 'BEGIN { exit !(r >= 4) }'
fi
check "frame numbers increase by one (gaps: $(get frame_gaps))" [ "$(get frame_gaps)" -eq 0 ]
check "utime is monotonic" [ "$(get nonmonotonic)" -eq 0 ]
check "every position is finite" [ "$(get nonfinite)" -eq 0 ]
check "no malformed messages" [ "$(get malformed)" -eq 0 ]
check "SIGTERM ends mocapd with exit 0 (got $rc)" [ "$rc" -eq 0 ]
check "mocapd logged with journald priorities" grep -q '^<6>mocapd: ' "$log"
check "mocapd logged its clean stop" grep -q 'stopped:' "$log"

# Free-running Kinects sample anywhere in the period: four cameras a
# quarter period apart (no window from one camera's stamp holds them all;
# the simulator's clock offsets and 1 ms of jitter on top). Sync must still
# give one frameset per instant with every camera (daemon/sync.c).
conf=$(mktemp)
printf '[sim]\nscenario = walk\nsample_offsets_us = 0,8333,16600,-8333\n' >"$conf"
stream -f "$conf"
echo "# phases a quarter period apart: $line"
if [ -z "${SAN:-}" ]; then
	check "cameras a quarter period apart: rate is ~30 Hz (27..33): $(get rate_hz)" \
		awk -v r="$(get rate_hz)" 'BEGIN { exit !(r >= 27 && r <= 33) }'
fi
check "cameras a quarter period apart: no frameset split or lost (gaps: $(get frame_gaps))" \
	[ "$(get frame_gaps)" -eq 0 -a "$(get received)" -ge 20 ]
check "... and mocapd stops with exit 0 (got $rc)" [ "$rc" -eq 0 ]
rm -f "$out" "$log" "$conf"
done_testing
