#!/bin/bash
# soak_web.sh - mocap-web's RSS over a long run (make soak-web; not part of
# make test): mocapd on the light simulated rig, mocap-web, chromium on the
# page, and WebSocket clients that come and go (10 at a time, each for
# 20 s, plus one bad-input battery a minute); VmRSS sampled every 10 s.
# Prints the samples, the first and last, the least-squares slope (kB per
# hour) and the growth after the first five minutes (warm-up). Exit 1 when
# the slope after warm-up exceeds 500 kB/h or anything died.
#   SOAK_S=1800 (default) seconds
cd "$(dirname "$0")/.."
. tests/lib.sh
. tests/system/web_lib.sh
BUILD=${BUILD:-build}
BIN=${BIN:-$BUILD/bin}
SOAK_S=${SOAK_S:-1800}
in_private_netns "$0"
tmp=$(mktemp -d)
trap 'kill $chrome_pid $web $mocapd $churn 2>/dev/null; wait 2>/dev/null; rm -rf "$tmp"' EXIT
web_sim_conf "$tmp/sim.conf"
"$BIN/mocapd" --config "$tmp/sim.conf" --foreground 2>"$tmp/d.log" & mocapd=$!
"$BIN/mocap-web" --lcm-url "$LCM_TEST_URL" --root web/page --port $WEB_PORT 2>"$tmp/w.log" & web=$!
wait_http "http://127.0.0.1:$WEB_PORT/" || { echo "soak: mocap-web did not start"; exit 1; }
start_chromium "http://127.0.0.1:$WEB_PORT/" "$tmp/chrome"
( while :; do
	$DPY tests/system/web_client.py clients 127.0.0.1:$WEB_PORT 10 20 >/dev/null 2>&1
	$DPY tests/system/web_client.py bad 127.0.0.1:$WEB_PORT >/dev/null 2>&1
	$DPY tests/system/web_client.py clients 127.0.0.1:$WEB_PORT 10 20 >/dev/null 2>&1
	$DPY tests/system/web_client.py clients 127.0.0.1:$WEB_PORT 10 20 >/dev/null 2>&1
  done ) & churn=$!
start=$(date +%s)
: >"$tmp/rss"
while [ $(( $(date +%s) - start )) -lt "$SOAK_S" ]; do
	kill -0 $web 2>/dev/null || { echo "soak: mocap-web died"; tail "$tmp/w.log"; exit 1; }
	echo "$(( $(date +%s) - start )) $(awk '/VmRSS/ { print $2 }' /proc/$web/status)" | tee -a "$tmp/rss"
	sleep 10
done
awk -v warm=300 '
	{ t[NR] = $1; r[NR] = $2 }
	END {
		for (i = 1; i <= NR; i++) if (t[i] >= warm) { n++; sx += t[i]; sy += r[i]; sxx += t[i] * t[i]; sxy += t[i] * r[i]; if (!f) f = r[i]; l = r[i] }
		slope = n > 1 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) * 3600 : 0
		printf "soak: %d s, RSS %d kB at start, %d kB at the end; after %d s of warm-up: %d -> %d kB, slope %.1f kB/h\n", t[NR], r[1], r[NR], warm, f, l, slope
		exit slope > 500
	}' "$tmp/rss"
