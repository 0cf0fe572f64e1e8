#!/bin/bash
# test_appliance.sh - the daemon as an appliance: a bouncing button (the
# trigger's FIFO edge source) gives exactly the expected takes with their
# trigger events inside; mocapctl starts and stops takes; SIGTERM mid-take
# keeps every frameset published before it; kill -9 leaves a readable
# take; SIGHUP reloads a good config and refuses a bad one.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
summary() { BUILD=$BUILD python3 tests/system/take_summary.py "$1"; }
val() { echo "$1" | sed -n "s/^$2=//p"; }
cat >"$tmp/box.conf" <<CONF
[mocapd]
lcm_url = $URL
record_dir = $tmp/takes
publish_camera = no
[sim]
width = 160
height = 120
[fusion]
face_detection = 0
[trigger]
chip = fifo:$tmp/button
edge = rising
action = toggle
debounce_ms = 30
CONF
"$BIN/mocapd" --foreground --config "$tmp/box.conf" 2>"$tmp/d.log" &
pid=$!
for _ in $(seq 50); do [ -p "$tmp/button" ] && break; sleep 0.1; done
sleep 1
# Press with contact bounce, release with bounce, hold 1.5 s, press again.
# (timeout: opening a FIFO blocks while nobody reads it, as when mocapd died)
edges() { timeout 2 sh -c 'printf -- "$1" >"$2"' sh "$1" "$tmp/button"; }
press() { edges '- 1\n- 0\n- 1\n'; sleep 0.2; edges '- 0\n- 1\n- 0\n'; }
press; sleep 1.5; press; sleep 0.5
n=$(ls "$tmp/takes" 2>/dev/null | wc -l)
check "a bouncing press, a hold, a bouncing press: exactly one take ($n)" [ "$n" -eq 1 ]
take=$(ls "$tmp/takes"/*.lcmlog | head -n1)
s=$(summary "$take")
echo "$s" | sed 's/^/# /'
check "the take starts with a GPIO start event and ends with a GPIO stop event" \
	[ "$(val "$s" triggers)" = "1:1:0:1,1:2:0:1" ]
check "the take holds ~1.7 s of unified skeletons ($(val "$s" count_MOCAP_SKELETON))" \
	[ "$(val "$s" count_MOCAP_SKELETON)" -ge 30 ]
check "its frames are contiguous" [ "$(val "$s" frames_contiguous)" -eq 1 ]
check "it holds camera frames of all 4 cameras" [ "$(val "$s" cameras)" -eq 4 ]
check "it holds ground truth" [ "$(val "$s" count_MOCAP_TRUTH)" -ge 30 ]
check "lcm-logplayer reads the take" bash -c "timeout 10 $LCM_LOGPLAYER --lcm-url='udpm://239.255.76.67:7668?ttl=0' -s 100 '$take' >/dev/null 2>&1"

# mocapctl: take start / take stop over LCM.
out=$("$BIN/mocapctl" --lcm-url "$URL" take start 2>&1); rc=$?
check "mocapctl take start: $out" [ "$rc" -eq 0 ]
t0=$(date +%s%N)
out=$("$BIN/mocapctl" --lcm-url "$URL" take start 2>&1); rc=$?
ms=$(( ($(date +%s%N) - t0) / 1000000 ))
check "take start during a take: a clear answer, exit 3, in $ms ms: $out" \
	bash -c '[ "$1" -eq 3 ] && [ "$2" -lt 2500 ] && [[ "$0" == *"take 2 is already recording"*"nothing to start"* ]]' "$out" "$rc" "$ms"
out=$("$BIN/mocapctl" --lcm-url "$URL" take stop 2>&1); rc=$?
check "mocapctl take stop: $out" [ "$rc" -eq 0 ]
out=$("$BIN/mocapctl" --lcm-url "$URL" take stop 2>&1); rc=$?
check "take stop with none recording: exit 3: $out" \
	bash -c '[ "$1" -eq 3 ] && [[ "$0" == *"no take is recording: nothing to stop"* ]]' "$out" "$rc"
take2=$(ls "$tmp/takes"/*take0002.lcmlog 2>/dev/null)
s=$(summary "$take2")
check "take 2 starts and stops with CLI events" [ "$(val "$s" triggers)" = "1:1:2:2,1:2:2:2" ]
out=$("$BIN/mocapctl" --lcm-url "$URL" status 2>&1)
check "mocapctl status shows the last take" bash -c '[[ "$0" == *take0002* ]]' "$out"
check "... and which mocapd it is: $(echo "$out" | grep node:)" \
	bash -c '[[ "$0" == *"node:       (unnamed) (role all)"* ]]' "$out"

# SIGHUP: a good config is taken, a bad one refused while running on.
sed -i 's/^debounce_ms = 30/debounce_ms = 30\n/' "$tmp/box.conf"
kill -HUP "$pid"; sleep 0.5
check "SIGHUP with a good config reloads" grep -q 'configuration reloaded' "$tmp/d.log"
cp "$tmp/box.conf" "$tmp/good.conf"
printf '[mocapd]\nrealtime = sometimes\n' >>"$tmp/box.conf"
kill -HUP "$pid"; sleep 0.5
check "SIGHUP with a bad config is refused, naming the error" \
	grep -q "reload refused: .*box.conf:.*realtime = 'sometimes'" "$tmp/d.log"
out=$("$BIN/mocap-watch" --lcm-url "$URL" --duration 1 --quiet --summary)
check "after the refused reload mocapd still streams" \
	bash -c '[[ "$0" == *received=[1-9]* ]]' "$out"
cp "$tmp/good.conf" "$tmp/box.conf"

# SIGTERM mid-take: every frameset published before it is in the take.
"$BIN/mocapctl" --lcm-url "$URL" take start >/dev/null 2>&1
"$BIN/mocap-watch" --lcm-url "$URL" --duration 1.5 --quiet --summary >"$tmp/w" 
kill -TERM "$pid"; wait "$pid"; rc=$?
seen=$(sed -n 's/.*last_frame=\([0-9]*\).*/\1/p' "$tmp/w")
take3=$(ls "$tmp/takes"/*take0003.lcmlog 2>/dev/null)
s=$(summary "$take3")
check "SIGTERM mid-take: exit 0 ($rc)" [ "$rc" -eq 0 ]
check "every frameset a subscriber saw (up to $seen) is in the take (max $(val "$s" frames_max))" \
	[ "$(val "$s" frames_max)" -ge "${seen:-999999}" ]
check "the take's frames are contiguous" [ "$(val "$s" frames_contiguous)" -eq 1 ]
check "the take ends with a stop event from the signal" \
	bash -c '[[ "$0" == *",1:2:4:3" ]]' "$(val "$s" triggers)"

# kill -9 mid-take: the file reads back cleanly to its last whole event.
printf '[mocapd]\nrecord_at_start = yes\n' >"$tmp/k9.conf"
sed -n '/^\[mocapd\]/,$p' "$tmp/box.conf" | sed '1d' | grep -v '^\[trigger\]\|^chip\|^edge\|^action\|^debounce' >>"$tmp/k9.conf"
"$BIN/mocapd" --foreground --config "$tmp/k9.conf" 2>"$tmp/k9.log" &
pid=$!
sleep 2.5
kill -9 "$pid"; wait "$pid" 2>/dev/null
take4=$(ls "$tmp/takes"/*take0004.lcmlog 2>/dev/null)
s=$(summary "$take4" 2>&1); rc=$?
check "kill -9 mid-take: Python's EventLog reads the take to its end (rc $rc)" [ "$rc" -eq 0 ]
check "  and it holds the frames written before the kill ($(val "$s" count_MOCAP_SKELETON))" \
	[ "$(val "$s" count_MOCAP_SKELETON)" -ge 20 ]
check "  starting with the start-up trigger event" bash -c '[[ "$0" == "1:1:3:4"* ]]' "$(val "$s" triggers)"
rm -rf "$tmp"
done_testing
