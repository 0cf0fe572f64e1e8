#!/bin/bash
# test_reload.sh - SIGHUP tells the truth, one key class at a time, on the
# real daemon over UDP multicast: change a key, SIGHUP, observe its effect
# on what mocapd publishes or does, or the refusal naming the key in the
# log; a refused reload applies nothing, not even its live keys.
#   restart keys  [mocapd] source, [sim] cameras, [fusion] face_lookahead
#   log level     log_level = debug: debug lines appear
#   fusion        [fusion] smoothing = 0.95: the unified skeleton lags
#                 the truth (error against MOCAP_TRUTH grows)
#   trigger +     [trigger] chip and record_dir move: an edge on the new
#   recorder      FIFO starts a take in the new directory, the old FIFO is
#                 closed; while a take records, the recorder is not swapped
#   outputs       publish_truth = no: MOCAP_TRUTH stops
#   sync          sync_deadline_ms 30 -> 500 with a camera 150 ms late:
#                 its frames stop being dropped
#   duration      duration = 3 counts from the start: it stops at once
cd "$(dirname "$0")/../.."
. tests/lib.sh
need_python_lcm
in_private_netns "$0"
tmp=$(mktemp -d)
listen() { BUILD=$BUILD python3 tests/system/listen.py "$LCM_TEST_URL" "$1"; }
val() { sed -n "s/^$1=//p" "$2"; }
# wait_log PATTERN [N]: until the log holds N lines matching (default 1)
wait_log() {
	for i in $(seq 80); do
		[ "$(grep -c -E -- "$1" "$tmp/d.log")" -ge "${2:-1}" ] && return 0
		sleep 0.1
	done
	return 1
}
write_conf() {	# write_conf [EXTRA LINES per section, as printf args]
	cat >"$tmp/c.conf" <<EOF
[mocapd]
source = ${SOURCE:-sim}
lcm_url = $LCM_TEST_URL
record_dir = ${RECDIR:-$tmp/takesA}
publish_truth = ${TRUTH:-yes}
sync_deadline_ms = ${DEADLINE:-50}
log_level = ${LEVEL:-info}
duration = ${DURATION:-0}
[sim]
width = 160
height = 120
cameras = ${CAMS:-4}
[fusion]
face_detection = 0
smoothing = ${SMOOTHING:-0}
face_lookahead = ${LOOKAHEAD:-0}
[trigger]
chip = fifo:${FIFO:-$tmp/t1}
[recorder]
fsync_ms = ${FSYNC:-1000}
EOF
}
hup() { kill -HUP "$pid"; }

write_conf
"$BIN/mocapd" --config "$tmp/c.conf" --foreground 2>"$tmp/d.log" &
pid=$!
check "mocapd streams on the first config" wait_log 'streaming|publishing on'
sleep 1

# Restart keys, with a live key beside them: refused, nothing applied.
SOURCE=sim:box CAMS=3 LOOKAHEAD=2 LEVEL=debug write_conf; hup
check "source, [sim] cameras, [fusion] face_lookahead: refused, each named" \
	wait_log 'reload refused: .*\[mocapd\] source.*\[sim\] cameras.*\[fusion\] face_lookahead.*need a restart'
echo "# $(grep -m1 'reload refused' "$tmp/d.log")"
listen 1.5 >"$tmp/l0"
check "... the rig still has 4 cameras (status: $(val ncameras "$tmp/l0"))" [ "$(val ncameras "$tmp/l0")" = 4 ]
check "... and the live key beside them (log_level = debug) was not applied" \
	bash -c '! grep -q "<7>" "$0"' "$tmp/d.log"

# Log level.
LEVEL=debug write_conf; hup
check "log_level = debug: applied, named" wait_log 'reload: applied \[mocapd\] log_level'
check "... and debug lines appear" wait_log '^<7>mocapd: status: '

# A fusion parameter: the effect on the stream.
listen 2 >"$tmp/l1"
e1=$(val err_cm "$tmp/l1")
LEVEL=debug SMOOTHING=0.95 write_conf; hup
check "[fusion] smoothing: applied, named" wait_log 'reload: applied \[fusion\] smoothing'
sleep 1
listen 2 >"$tmp/l2"
e2=$(val err_cm "$tmp/l2")
check "... the unified skeleton now lags the truth: error $e1 cm -> $e2 cm (> 1.5x and 3 cm more)" \
	awk -v a="$e1" -v b="$e2" 'BEGIN { exit !(a > 0 && b > 1.5 * a && b > a + 3) }'

# Trigger line and recorder move together.
LEVEL=debug SMOOTHING=0.95 FIFO=$tmp/t2 RECDIR=$tmp/takesB FSYNC=500 write_conf; hup
check "[trigger] chip, record_dir, [recorder] fsync_ms: applied, named" \
	wait_log 'reload: applied .*\[mocapd\] record_dir.*\[trigger\] chip.*\[recorder\] fsync_ms'
timeout 2 sh -c "echo '- 1' >'$tmp/t2'"
check "an edge on the new FIFO starts a take" wait_log 'take [0-9]+ started'
check "... in the new record_dir" bash -c 'sleep 0.5; ls "$0"/*.lcmlog >/dev/null 2>&1' "$tmp/takesB"
timeout 1 sh -c "echo '- 1' >'$tmp/t1'"; rc=$?
check "the old FIFO is closed: nobody reads it (write timed out: $rc)" [ "$rc" -eq 124 ]
LEVEL=debug SMOOTHING=0.95 FIFO=$tmp/t2 RECDIR=$tmp/takesC FSYNC=500 write_conf; hup
check "record_dir while a take records: refused, saying why" \
	wait_log 'reload refused: record_dir / \[recorder\]: a take is recording'
timeout 2 sh -c "echo '- 0' >'$tmp/t2'"; sleep 0.1
timeout 2 sh -c "echo '- 1' >'$tmp/t2'"
check "the next edge stops the take" wait_log 'take [0-9]+ stopped'

# Outputs.
listen 1 >"$tmp/l3"
LEVEL=debug SMOOTHING=0.95 FIFO=$tmp/t2 RECDIR=$tmp/takesB FSYNC=500 TRUTH=no write_conf; hup
check "publish_truth = no: applied, named" wait_log 'reload: applied \[mocapd\] publish_truth'
sleep 0.5
listen 1.5 >"$tmp/l4"
t3=$(val count_MOCAP_TRUTH "$tmp/l3"); t4=$(val count_MOCAP_TRUTH "$tmp/l4")
check "... MOCAP_TRUTH stops (${t3:-0} in 1 s before, ${t4:-0} in 1.5 s after)" \
	bash -c '[ "$0" -gt 10 ] && [ -z "$1" ]' "$(val count_MOCAP_TRUTH "$tmp/l3")" "$(val count_MOCAP_TRUTH "$tmp/l4")"
check "... while skeletons keep flowing ($(val count_MOCAP_SKELETON "$tmp/l4"))" [ "$(val count_MOCAP_SKELETON "$tmp/l4")" -gt 10 ]

# Duration counts from the start, so a shorter one ends it now.
LEVEL=debug SMOOTHING=0.95 FIFO=$tmp/t2 RECDIR=$tmp/takesB FSYNC=500 TRUTH=no DURATION=3 write_conf; hup
check "duration = 3 (the daemon has run longer): applied, and it stops" \
	wait_log 'duration of 3.0 s reached'
for i in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
kill -KILL "$pid" 2>/dev/null
wait "$pid"; rc=$?
check "... with exit 0 ($rc)" [ "$rc" -eq 0 ]

# The sync deadline, on a rig whose camera 1 is 150 ms late.
DEADLINE=30 SOURCE='faulty:stall_camera=1,stall_at=0,stall_frames=100000000,stall_ms=150;sim' write_conf
cp "$tmp/d.log" "$tmp/d1.log"; : >"$tmp/d.log"
"$BIN/mocapd" --config "$tmp/c.conf" --foreground 2>"$tmp/d.log" &
pid=$!
wait_log 'publishing on'
sleep 2
listen 1.2 >"$tmp/s0"; listen 1.2 >"$tmp/s1"
d0=$(( $(val dropped_1 "$tmp/s1") - $(val dropped_1 "$tmp/s0") ))
DEADLINE=500 SOURCE='faulty:stall_camera=1,stall_at=0,stall_frames=100000000,stall_ms=150;sim' write_conf; hup
check "sync_deadline_ms: applied, named" wait_log 'reload: applied \[mocapd\] sync_deadline_ms'
sleep 1
listen 1.2 >"$tmp/s2"; listen 1.2 >"$tmp/s3"
d1=$(( $(val dropped_1 "$tmp/s3") - $(val dropped_1 "$tmp/s2") ))
check "... camera 1's late frames: $d0 dropped per status second at 30 ms, $d1 at 500 ms" \
	bash -c '[ "$0" -ge 20 ] && [ "$1" -le 3 ]' "$d0" "$d1"
kill -TERM "$pid"
for i in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
kill -KILL "$pid" 2>/dev/null
wait "$pid"
check "the log holds no unexpected error" bash -c '! grep "<3>" "$0" | grep -v "reload refused"' "$tmp/d.log"
grep -v "<7>" "$tmp/d1.log" | sed "s/^/# /"  # what the reloads logged
grep -v "<7>" "$tmp/d.log" | head -40 | sed "s/^/# /"
rm -rf "$tmp"
done_testing
