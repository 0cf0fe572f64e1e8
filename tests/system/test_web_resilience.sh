#!/bin/bash
# test_web_resilience.sh - the page in headless chromium recovers by itself
# and mocapd does not notice it: 20 more WebSocket clients at once (each
# fed >= 25 skeletons/s; mocapd's rate and latency, measured by mocap-watch
# in the same run, within 10 % / 5 ms of the phase before), 10 s of LCM
# silence (mocapd stopped: the page stays connected and says the skeleton
# is stale, then counts >= 25/s again), a daemon restart and a mocap-web
# restart (the page reconnects, >= 25/s again); mocap-web's RSS over it all.
cd "$(dirname "$0")/../.."
. tests/lib.sh
. tests/system/web_lib.sh
need_chromium
in_private_netns "$0"
tmp=$(mktemp -d)
trap 'kill $chrome_pid $web $mocapd 2>/dev/null; kill -CONT $mocapd 2>/dev/null; wait 2>/dev/null; rm -rf "$tmp"' EXIT
web_sim_conf "$tmp/sim.conf"
start_mocapd() { "$BIN/mocapd" --config "$tmp/sim.conf" --foreground 2>>"$tmp/d.log" & mocapd=$!; }
start_web() { "$BIN/mocap-web" --lcm-url "$LCM_TEST_URL" --root web/page --port $WEB_PORT 2>>"$tmp/w.log" & web=$!; }
rss() { awk '/VmRSS/ { print $2 }' /proc/$web/status; }
look() { $DPY tests/system/web_client.py sample $CDP_PORT; }
# page_rate SECONDS: skeletons per second the page counted over SECONDS
page_rate() {
	local a b
	a=$(look); sleep "$1"; b=$(look)
	echo "$a $b" | awk '{ printf "%.2f\n", ($7 - $2) * 1000 / ($6 - $1) }'
}
watch_run() { # watch_run SECONDS OUT
	"$BIN/mocap-watch" --lcm-url "$LCM_TEST_URL" --duration "$1" --summary --quiet >"$2"
}
get() { tr ' ' '\n' <"$2" | sed -n "s/^$1=//p"; }
ge() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a >= b) }'; }

start_mocapd
start_web
wait_http "http://127.0.0.1:$WEB_PORT/"
start_chromium "http://127.0.0.1:$WEB_PORT/" "$tmp/chrome"
for _ in $(seq 1 50); do look 2>/dev/null | awk '{ exit !($2 > 30) }' && break; sleep 0.3; done
rss0=$(rss)

# 1. 20 clients at once, against the phase before
watch_run 6 "$tmp/base" &
wp=$!
r=$(page_rate 6); wait $wp
echo "# before: page $r/s, mocapd $(get rate_hz "$tmp/base") Hz, latency p50 $(get latency_ms_p50 "$tmp/base") ms"
$DPY tests/system/web_client.py clients 127.0.0.1:$WEB_PORT 20 8 >"$tmp/cl" &
cl=$!
sleep 1
watch_run 6 "$tmp/load" &
wp=$!
r20=$(page_rate 6); wait $cl; wait $wp
base_hz=$(get rate_hz "$tmp/base"); load_hz=$(get rate_hz "$tmp/load")
base_ms=$(get latency_ms_p50 "$tmp/base"); load_ms=$(get latency_ms_p50 "$tmp/load")
echo "# with 20 clients: page $r20/s, clients $(rval min_rate "$tmp/cl")..$(rval max_rate "$tmp/cl")/s, mocapd $load_hz Hz, latency p50 $load_ms ms"
check "20 clients at once, each fed >= $MIN_RATE skeletons/s (slowest $(rval min_rate "$tmp/cl"))" ge "$(rval min_rate "$tmp/cl")" $MIN_RATE
check "... and the page still >= $MIN_RATE/s ($r20)" ge "$r20" $MIN_RATE
check "mocapd's rate unchanged with them: $load_hz Hz vs $base_hz Hz before (>= 90 %)" \
	awk -v a="$load_hz" -v b="$base_hz" -v m=$MIN_RATE 'BEGIN { exit !(a >= 0.9 * b && b > m) }'
check "mocapd's latency unchanged with them: p50 $load_ms ms vs $base_ms ms before (+5 ms at most)" \
	awk -v a="$load_ms" -v b="$base_ms" 'BEGIN { exit !(a <= b + 5) }'

# 2. ten seconds of LCM silence
kill -STOP $mocapd
sleep 10
s=$(look)
echo "# after 10 s of silence: $s"
check "silent for 10 s: the page stays connected ($(echo "$s" | cut -d' ' -f4)) and shows the skeleton stale" \
	bash -c '[ "$(echo "$1" | cut -d" " -f4)" = live ] && [ "$(echo "$1" | cut -d" " -f5)" = 1 ]' _ "$s"
kill -CONT $mocapd
sleep 2
r=$(page_rate 5)
check "after the silence the page counts >= $MIN_RATE/s again by itself ($r)" ge "$r" $MIN_RATE

# 3. mocapd restarts
kill -TERM $mocapd; wait $mocapd
start_mocapd
sleep 3
r=$(page_rate 5)
check "after mocapd restarted the page counts >= $MIN_RATE/s again by itself ($r)" ge "$r" $MIN_RATE

# 4. mocap-web restarts
rss1=$(rss)
kill -TERM $web; wait $web
start_web
wait_http "http://127.0.0.1:$WEB_PORT/"
sleep 4
s=$(look)
check "after mocap-web restarted the page reconnected by itself (connections: $(echo "$s" | cut -d' ' -f3))" \
	[ "$(echo "$s" | cut -d' ' -f3)" -ge 2 ]
r=$(page_rate 5)
check "... and counts >= $MIN_RATE/s again ($r)" ge "$r" $MIN_RATE
echo "# mocap-web RSS: $rss0 kB at start, $rss1 kB after 20 clients, silence and a daemon restart"
check "mocap-web's RSS grew less than 2 MB over it ($rss0 -> $rss1 kB)" [ $((rss1 - rss0)) -lt 2048 ]
check "mocap-web logged no error" bash -c "! grep -q '] E:' '$tmp/w.log'"
[ "$failed" -eq 0 ] || { tail -20 "$tmp/w.log"; tail -5 "$tmp/d.log"; }
done_testing
