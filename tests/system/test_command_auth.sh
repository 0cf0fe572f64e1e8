#!/bin/bash
# test_command_auth.sh - issue 13: with [mocapd] command_key_file set,
# MOCAP_TRIGGER requests must carry an HMAC-SHA256 under that key: an
# unsigned request, one signed with another key, one dated a minute ago and
# a replayed packet never start a take, each refused, logged and counted
# (status_t.commands_refused); requests signed by a second process (Python's
# hmac, and mocapctl --key-file) start and stop takes. Without a key,
# unsigned requests work as before.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
export BUILD=${BUILD:-build}
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/takes"
head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$tmp/key"
head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$tmp/other"
chmod 600 "$tmp/key"
printf '[mocapd]\nrecord_dir = %s/takes\ncommand_key_file = %s/key\n' "$tmp" "$tmp" >"$tmp/m.conf"
printf 'not a key\n' >"$tmp/bad"
printf '[mocapd]\ncommand_key_file = %s/bad\n' "$tmp" >"$tmp/bad.conf"

out=$("$BIN/mocapd" --check-config --config "$tmp/bad.conf" 2>&1); rc=$?
echo "# $out"
check "--check-config refuses a key file that holds no key (exit $rc), naming it" \
	bash -c '[ "$0" -eq 2 ] && [[ "$1" == *command_key_file*bad*"expected 64 hex digits"* ]]' "$rc" "$out"
out=$("$BIN/mocapd" --check-config --config "$tmp/m.conf" 2>&1); rc=$?
check "--check-config passes the good one (exit $rc)" [ "$rc" -eq 0 ]

ntakes() { ls "$tmp/takes" | grep -c 'lcmlog$'; }
# The log lines requests cause are at most one a second of each kind: the
# replay below follows the stop by 0.3 s and must still be logged.
sign() { python3 tests/system/cmd_sign.py "$URL" "$@"; sleep "${GAP:-1.1}"; }

"$BIN/mocapd" --foreground --config "$tmp/m.conf" --lcm-url "$URL" \
	2>"$tmp/log" &
pid=$!
sleep 1.5
sign 1
check "an unsigned start makes no take ($(ntakes))" [ "$(ntakes)" -eq 0 ]
sign 1 key="$tmp/other"
check "a start signed with another key makes no take ($(ntakes))" [ "$(ntakes)" -eq 0 ]
sign 1 key="$tmp/key" age=60
check "a signed start dated a minute ago makes no take ($(ntakes))" [ "$(ntakes)" -eq 0 ]
sign 1 key="$tmp/key" capture="$tmp/start.bin"
check "a start signed by another process (Python's hmac) makes a take ($(ntakes))" [ "$(ntakes)" -eq 1 ]
GAP=0.3 sign 2 key="$tmp/key"
sign 1 replay="$tmp/start.bin"
check "the same signed start, replayed, makes no take ($(ntakes))" [ "$(ntakes)" -eq 1 ]
out=$("$BIN/mocapctl" --lcm-url "$URL" --key-file "$tmp/key" take start 2>&1); rc=$?
echo "# mocapctl: $out"
check "mocapctl --key-file take start makes a take (exit $rc, $(ntakes))" \
	[ "$rc" -eq 0 -a "$(ntakes)" -eq 2 ]
out=$("$BIN/mocapctl" --lcm-url "$URL" --timeout 1 take stop 2>&1); rc=$?
check "mocapctl without the key cannot stop it (exit $rc)" [ "$rc" -ne 0 ]
st=$("$BIN/mocapctl" --lcm-url "$URL" status 2>&1)
out=$("$BIN/mocapctl" --lcm-url "$URL" --key-file "$tmp/key" take stop 2>&1); rc=$?
check "mocapctl --key-file take stop stops it (exit $rc)" [ "$rc" -eq 0 ]
sleep 0.5
python3 - "$URL" >"$tmp/status" <<'PY' &
import os, sys, select, time
sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm
from mocap import status_t
lc = lcm.LCM(sys.argv[1]); got = []
lc.subscribe("MOCAP_STATUS", lambda c, d: got.append(status_t.decode(d)))
end = time.monotonic() + 2
while not got and time.monotonic() < end:
    if select.select([lc.fileno()], [], [], 0.1)[0]: lc.handle()
print(got[-1].commands_refused if got else -1)
PY
spy=$!
wait "$spy"
kill -TERM "$pid"
wait "$pid"
refused=$(cat "$tmp/status")
check "MOCAP_STATUS counts the refused requests (commands_refused $refused >= 5)" [ "${refused:--1}" -ge 5 ]
grep 'refused' "$tmp/log" | head -6 | sed 's/^/# /'
for why in unsigned "bad mac" stale replayed; do
	check "the log says why: $why" grep -q "refused: $why" "$tmp/log"
done

# Without a key, an unsigned request works as before.
printf '[mocapd]\nrecord_dir = %s/takes2\n' "$tmp" >"$tmp/nokey.conf"
mkdir -p "$tmp/takes2"
"$BIN/mocapd" --foreground --config "$tmp/nokey.conf" --lcm-url "$URL" \
	--duration 3 2>"$tmp/log2" &
pid=$!
sleep 1.5
sign 1
wait "$pid"
check "without a key an unsigned start still makes a take" \
	[ "$(ls "$tmp/takes2" | grep -c 'lcmlog$')" -eq 1 ]
done_testing
