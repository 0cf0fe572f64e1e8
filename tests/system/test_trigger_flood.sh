#!/bin/bash
# test_trigger_flood.sh - issue 13: a toggle flood on MOCAP_TRIGGER (5000
# requests in about 1 s from another process) cannot make hundreds of takes
# (a request starts a take at most once a second) nor hundreds of log lines
# (lines caused by requests: at most one a second); a single request still
# starts and stops a take.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
export BUILD=${BUILD:-build}
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/takes"
printf '[mocapd]\nrecord_dir = %s/takes\n' "$tmp" >"$tmp/m.conf"
"$BIN/mocapd" --foreground --config "$tmp/m.conf" --lcm-url "$URL" \
	--duration 6 2>"$tmp/log" &
pid=$!
sleep 1.5
# send N ACTION [SECS]: N trigger_t requests spread over SECS
send() {
	python3 - "$URL" "$@" <<'PY'
import os, sys, time
sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm
from mocap import trigger_t
lc = lcm.LCM(sys.argv[1])
n, action = int(sys.argv[2]), int(sys.argv[3])
secs = float(sys.argv[4]) if len(sys.argv) > 4 else 0
t0 = time.monotonic()
for i in range(n):
    m = trigger_t()
    m.utime = int(time.time() * 1e6)
    m.kind, m.source, m.action = trigger_t.KIND_REQUEST, trigger_t.SOURCE_LCM, action
    m.counter, m.mac = i + 1, bytes(32)  # unsigned: no key configured
    lc.publish("MOCAP_TRIGGER", m.encode())
    if secs:
        while time.monotonic() < t0 + secs * (i + 1) / n:
            pass
print("%d" % int((time.monotonic() - t0) * 1000))
PY
}
# how long the flood really took (a loaded machine stretches it): at most
# one start a second means at most 1 + that many whole seconds of takes
flood_ms=$(send 5000 3 1.0)
max_takes=$(( 1 + flood_ms / 1000 ))
sleep 1.2
send 1 2 >/dev/null	# whatever the flood left, stopped
sleep 0.3
takes=$(ls "$tmp/takes" | grep -c 'lcmlog$')
send 1 1 >/dev/null
sleep 0.5
send 1 2 >/dev/null
sleep 0.3
wait "$pid"
rc=$?
after=$(ls "$tmp/takes" | grep -c 'lcmlog$')
lines=$(grep -c 'take' "$tmp/log")
grep 'take' "$tmp/log" | head -8 | sed 's/^/# /'
check "mocapd ran through the flood (exit $rc)" [ "$rc" -eq 0 ]
check "5000 toggles in ${flood_ms} ms made at most $max_takes takes, one a second ($takes)" \
	[ "$takes" -ge 1 -a "$takes" -le "$max_takes" ]
check "and at most ~one log line a second about takes ($lines lines over 6 s)" [ "$lines" -le 10 ]
check "the refusals are said, with how many lines were held back" \
	grep -q 'refused.*at most one start per 1000 ms\|held back' "$tmp/log"
check "a single start after the flood still makes a take ($after takes in all)" \
	[ "$after" -eq $((takes + 1)) ]
done_testing
