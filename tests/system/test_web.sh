#!/bin/bash
# test_web.sh - mocap-web in a real browser: headless chromium (Debian's)
# opens the page while mocapd runs the simulated rig; inside the page the
# skeleton texts arriving are counted over 10 s (>= 25 a second), and a
# screenshot is checked by pixels against what the page says it drew:
# four cameras in their colours where the calibration puts them, and
# the skeleton's joints in the colour of their source camera. mocap-watch
# measures the daemon's own rate in the same run.
cd "$(dirname "$0")/../.."
. tests/lib.sh
. tests/system/web_lib.sh
need_chromium
in_private_netns "$0"
tmp=$(mktemp -d)
trap 'kill $chrome_pid $web $mocapd 2>/dev/null; wait 2>/dev/null; rm -rf "$tmp"' EXIT
web_sim_conf "$tmp/sim.conf"
"$BIN/mocapd" --config "$tmp/sim.conf" --foreground 2>"$tmp/d.log" &
mocapd=$!
"$BIN/mocap-web" --lcm-url "$LCM_TEST_URL" --root web/page --port $WEB_PORT 2>"$tmp/w.log" &
web=$!
check "mocap-web serves the page on loopback" wait_http "http://127.0.0.1:$WEB_PORT/"
code=$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$WEB_PORT/app.js")
check "the page's script is served (HTTP $code)" [ "$code" = 200 ]
code=$(curl -s -o /dev/null -w '%{http_code}' --path-as-is "http://127.0.0.1:$WEB_PORT/../../../etc/passwd")
check "nothing outside the page's directory (HTTP $code)" [ "$code" = 404 -o "$code" = 403 -o "$code" = 400 ]
start_chromium "http://127.0.0.1:$WEB_PORT/" "$tmp/chrome"
"$BIN/mocap-watch" --lcm-url "$LCM_TEST_URL" --duration 14 --summary --quiet >"$tmp/watch" &
watch=$!
$DPY tests/system/web_client.py browser $CDP_PORT 10 "$tmp/shot.png" >"$tmp/r"; rc=$?
[ -z "${WEB_SHOT:-}" ] || cp "$tmp/shot.png" "$WEB_SHOT"
wait $watch
sed 's/^/# /' "$tmp/r"
daemon=$(sed -n 's/.*rate_hz=\([0-9.]*\).*/\1/p' "$tmp/watch")
echo "# daemon's rate in the same run (mocap-watch): $daemon Hz, latency p50 $(sed -n 's/.*latency_ms_p50=\([0-9.]*\).*/\1/p' "$tmp/watch") ms; in the page p50 $(rval page_latency_ms_p50 "$tmp/r") ms"
check "chromium opened the page and the check ran (exit $rc)" [ "$rc" -eq 0 ]
r=$(rval page_rate "$tmp/r")
check "the page counted >= $MIN_RATE skeletons/s over 10 s: $r (daemon $daemon Hz)" \
	awk -v r="${r:-0}" -v m=$MIN_RATE 'BEGIN { exit !(r >= m) }'
check "no malformed text reached the page ($(rval page_malformed "$tmp/r"))" [ "$(rval page_malformed "$tmp/r")" = 0 ]
check "the page has the status: 4 cameras streaming > $MIN_FPS fps ($(rval page_status_cams "$tmp/r"))" [ "$(rval page_status_cams "$tmp/r")" = 4 ]
check "... and the take ($(rval page_take "$tmp/r"))" [ "$(rval page_take "$tmp/r")" = idle ]
check "screenshot is 1280x800 ($(rval shot_width "$tmp/r")x$(rval shot_height "$tmp/r"))" \
	[ "$(rval shot_width "$tmp/r")x$(rval shot_height "$tmp/r")" = 1280x800 ]
check "four cameras drawn, each in its colour at its place ($(rval cams_pixels_ok "$tmp/r") of $(rval cams_drawn "$tmp/r"))" \
	[ "$(rval cams_pixels_ok "$tmp/r")" = 4 ]
j=$(rval joints_pixels_ok "$tmp/r"); n=$(rval joints_drawn "$tmp/r")
check "the skeleton: >= 15 joints in their source camera's colour ($j of $n drawn)" [ "${j:-0}" -ge 15 ]
check "mocap-web logged no error" bash -c "! grep -q '] E:' '$tmp/w.log'"
kill -TERM $web; wait $web; rc=$?
check "SIGTERM ends mocap-web with exit 0 (got $rc)" [ "$rc" -eq 0 ]
[ "$failed" -eq 0 ] || { cat "$tmp/w.log"; tail -5 "$tmp/d.log"; }
done_testing
