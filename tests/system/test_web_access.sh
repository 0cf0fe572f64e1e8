#!/bin/bash
# test_web_access.sh - who may do what on mocap-web, and bad input:
# configurations refused by name (controls beyond loopback without a
# token, a bad port, a short token, an unknown key); the default page is
# read-only; with controls and a token, a wrong or missing token, a
# malformed, binary or oversized WebSocket message, a long URI, oversized
# headers and a cross-site WebSocket are refused with a reason, a client
# that keeps sending garbage is closed (1008), and mocap-web keeps serving;
# the right token starts and stops a real take in mocapd.
cd "$(dirname "$0")/../.."
. tests/lib.sh
. tests/system/web_lib.sh
$DPY -c 'import json' 2>/dev/null || skip "no $DPY"
in_private_netns "$0"
tmp=$(mktemp -d)
trap 'kill $web $web2 $mocapd 2>/dev/null; wait 2>/dev/null; rm -rf "$tmp"' EXIT
TOKEN=s3cret-token-0123456789

# bad configurations: exit 2 and a message naming what is wrong
conf_refused() { # conf_refused "what" "expected text" lines...
	local what=$1 want=$2; shift 2
	printf '%s\n' "[web]" "$@" >"$tmp/bad.conf"
	out=$("$BIN/mocap-web" --config "$tmp/bad.conf" --check-config 2>&1); rc=$?
	echo "# $out"
	check "$what: exit 2 and '$want' (exit $rc)" \
		bash -c '[ "$1" -eq 2 ] && grep -qF -- "$2" <<<"$3"' _ "$rc" "$want" "$out"
}
conf_refused "controls beyond loopback without a token" "needs a token" \
	"controls = yes" "listen = 0.0.0.0"
conf_refused "a bad port" "bad.conf: [web] port = '99999': expected a TCP port" "port = 99999"
conf_refused "a short token" "token = '(hidden)': expected a token of 16..128" "token = short"
conf_refused "an unknown key" "unknown key" "colour = red"
conf_refused "another section" "unknown section" "[mocapd]" "source = sim"
out=$("$BIN/mocap-web" --config etc/mocap-web.conf --check-config 2>&1); rc=$?
check "the shipped etc/mocap-web.conf is valid ($out)" [ "$rc" -eq 0 ]
out=$("$BIN/mocap-web" --port 0 2>&1); rc=$?
check "a bad --port: exit 2 ($out)" [ "$rc" -eq 2 ]
printf '[web]\ncontrols = yes\nlisten = 0.0.0.0\ntoken = %s\n' "$TOKEN" >"$tmp/lan.conf"
out=$("$BIN/mocap-web" --config "$tmp/lan.conf" --check-config 2>&1); rc=$?
check "controls on the LAN with a token: accepted ($out)" [ "$rc" -eq 0 ]

mkdir -p "$tmp/takes"
printf '[mocapd]\nsource = sim\nlcm_url = %s\nrecord_dir = %s\n[sim]\nwidth = 160\nheight = 120\n[fusion]\nface_detection = 0\n' \
	"$LCM_TEST_URL" "$tmp/takes" >"$tmp/sim.conf"
"$BIN/mocapd" --config "$tmp/sim.conf" --foreground 2>"$tmp/d.log" &
mocapd=$!
# the default: read-only
"$BIN/mocap-web" --lcm-url "$LCM_TEST_URL" --root web/page --port $((WEB_PORT + 1)) 2>"$tmp/w2.log" &
web2=$!
printf '[web]\ncontrols = yes\ntoken = %s\nport = %d\nroot = web/page\nlcm_url = %s\n' \
	"$TOKEN" $WEB_PORT "$LCM_TEST_URL" >"$tmp/web.conf"
"$BIN/mocap-web" --config "$tmp/web.conf" 2>"$tmp/w.log" &
web=$!
wait_http "http://127.0.0.1:$WEB_PORT/" && wait_http "http://127.0.0.1:$((WEB_PORT + 1))/"
sleep 1
$DPY tests/system/web_client.py bad 127.0.0.1:$((WEB_PORT + 1)) >"$tmp/ro"
r=$(rval no_token_reply "$tmp/ro")
check "read-only by default: start refused ($r)" grep -q 'read-only' <<<"$r"
$DPY tests/system/web_client.py bad 127.0.0.1:$WEB_PORT $TOKEN >"$tmp/r"; rc=$?
sed 's/^/# /' "$tmp/r"
check "the bad-input client ran (exit $rc)" [ "$rc" -eq 0 ]
has() { grep -q -- "$2" <<<"$(rval "$1" "$tmp/r")"; }
check "malformed message: refused with where and why" has malformed_reply 'malformed_message_at_byte_1'
check "binary message: refused" has binary_reply 'binary_message'
check "wrong token: refused" has wrong_token_reply 'wrong_token'
check "no token: refused" has no_token_reply 'need_the_token'
check "oversized message (2.8 kB): refused" has oversized_message 'longer_than_512_bytes'
check "a 100 kB frame: refused" has huge_frame 'longer_than_512_bytes'
check "the stream goes on after refusals ($(rval after_bad_stream_texts "$tmp/r") texts in 1.5 s)" \
	[ "$(rval after_bad_stream_texts "$tmp/r")" -ge 20 ]
check "a client that keeps sending garbage is closed with 1008" [ "$(rval garbage_close_code "$tmp/r")" = 1008 ]
check "a 2 kB URI: HTTP 414" has long_uri '414'
check "64 kB of headers: the connection closed, nothing served" has oversized_request 'closed'
check "a cross-site WebSocket: HTTP 403" has cross_origin '403'
check "the right token starts a take in mocapd (take $(rval take_recording "$tmp/r"))" \
	[ "$(rval take_recording "$tmp/r")" -ge 1 ]
l=$(rval take_stopped_length_s "$tmp/r")
check "... and stops it: the page is told its length ($l s, ~2)" \
	awk -v l="${l:-0}" 'BEGIN { exit !(l >= 1.5 && l <= 4) }'
check "mocapd logged the take started and stopped" \
	bash -c "grep -q 'take 1 started' '$tmp/d.log' && grep -q 'take 1 stopped' '$tmp/d.log'"
check "the take file exists" bash -c "ls '$tmp'/takes/*.lcmlog >/dev/null"
check "still serving after all that ($(rval still_serving "$tmp/r") texts)" [ "$(rval still_serving "$tmp/r")" -ge 20 ]
check "refusals were logged (wrong token)" grep -q 'wrong token' "$tmp/w.log"
# a full house: max_clients = 3 on the read-only instance's twin
kill -TERM $web2; wait $web2
printf '[web]\nmax_clients = 3\nport = %d\nroot = web/page\nlcm_url = %s\n' \
	$((WEB_PORT + 1)) "$LCM_TEST_URL" >"$tmp/full.conf"
"$BIN/mocap-web" --config "$tmp/full.conf" 2>"$tmp/w3.log" &
web2=$!
wait_http "http://127.0.0.1:$((WEB_PORT + 1))/"
$DPY tests/system/web_client.py full 127.0.0.1:$((WEB_PORT + 1)) 5 >"$tmp/full"
sed 's/^/# /' "$tmp/full"
check "max_clients = 3: 3 of 5 accepted ($(rval accepted "$tmp/full"))" [ "$(rval accepted "$tmp/full")" = 3 ]
check "... the others told 503 ($(rval refused "$tmp/full"))" grep -q 503 <<<"$(rval refused "$tmp/full")"
check "... and once they left, a new viewer is accepted ($(rval after_close "$tmp/full"))" \
	[ "$(rval after_close "$tmp/full")" = accepted ]
kill -TERM $web; wait $web; rc=$?
check "mocap-web stops cleanly after the bad input (exit $rc)" [ "$rc" -eq 0 ]
check "its last line counts the refusals" grep -q 'client messages refused' "$tmp/w.log"
[ "$failed" -eq 0 ] || { cat "$tmp/w.log"; tail -5 "$tmp/d.log"; }
done_testing
