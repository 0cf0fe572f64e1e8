#!/bin/bash
# test_lcm_tamed.sh - issue 13: liblcm's own failure modes never reach the
# daemon. --check-config creates the LCM instances and refuses a URL liblcm
# cannot open (tcpq://nowhere passed, then aborted mocapd in 0.4 s inside
# lcm_handle_timeout's select()); the loop waits on LCM's fd with ppoll and
# handles it only when readable, so an fd past FD_SETSIZE (1024) is fine.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

printf '[mocapd]\nlcm_url = tcpq://nowhere\n' >"$tmp/tcpq.conf"
out=$("$BIN/mocapd" --check-config --config "$tmp/tcpq.conf" 2>&1); rc=$?
msg=$(grep -m1 "mocapd:.*tcpq://nowhere" <<<"$out")
echo "# $msg"
check "--check-config refuses lcm_url = tcpq://nowhere (exit $rc)" [ "$rc" -eq 2 ]
check "--check-config names the file, the key and the URL and says why" \
	bash -c '[[ "$1" == *tcpq.conf*"lcm_url '"'"'tcpq://nowhere'"'"'"*"no file descriptor"* ]]' _ "$msg"
check "--check-config does not say OK" bash -c '! grep -q "configuration OK" <<<"$0"' "$out"

"$BIN/mocapd" --foreground --config "$tmp/tcpq.conf" --duration 2 2>"$tmp/run.log"; rc=$?
check "running with it: a clear error and exit 1, not an abort (exit $rc)" \
	bash -c '[ "$0" -eq 1 ] && grep -q "tcpq://nowhere" "$1" && ! grep -q FD_SETSIZE "$1"' "$rc" "$tmp/run.log"

printf '[mocapd]\nsource = lcm:tcpq://nowhere#cameras=2\nlcm_url = %s\n' "$URL" >"$tmp/src.conf"
out=$("$BIN/mocapd" --check-config --config "$tmp/src.conf" 2>&1); rc=$?
check "--check-config refuses an lcm source's own URL it cannot open (exit $rc)" \
	bash -c '[ "$0" -eq 2 ] && grep -q "tcpq://nowhere" <<<"$1"' "$rc" "$out"
printf '[mocapd]\nsource = lcm#cameras=2\nlcm_url = %s\n' "$URL" >"$tmp/ok.conf"
out=$("$BIN/mocapd" --check-config --config "$tmp/ok.conf" 2>&1); rc=$?
check "--check-config passes a URL it can open (exit $rc: $out)" [ "$rc" -eq 0 ]

# liblcm's lcm_handle_timeout() is never called: the shim makes it exit 99.
for src in sim "lcm#cameras=2"; do
	LD_PRELOAD=$PWD/${BUILD:-build}/lib/no_lcm_select.so "$BIN/mocapd" --foreground \
		--source "$src" --lcm-url "$URL" --duration 1.5 2>"$tmp/shim.log"; rc=$?
	grep -m1 no_lcm_select "$tmp/shim.log" | sed 's/^/# /'
	check "source $src: the loop never calls lcm_handle_timeout() (exit $rc)" [ "$rc" -eq 0 ]
done

# 1100 descriptors open when mocapd starts: liblcm's own receive thread
# select()s its sockets, which must stay below FD_SETSIZE (1024), so
# mocapd closes what it inherits.
ulimit -n 4096
python3 - "$BIN/mocapd" "$URL" "$tmp/fd.log" <<'PY'
import os, sys
fds = [os.open("/dev/null", os.O_RDONLY) for _ in range(1100)]
for fd in fds:
    os.set_inheritable(fd, True)
err = os.open(sys.argv[3], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
os.dup2(err, 2)
os.execv(sys.argv[1], [sys.argv[1], "--foreground", "--lcm-url", sys.argv[2],
                       "--duration", "2"])
PY
rc=$?
line=$(grep -m1 'stopped:' "$tmp/fd.log")
echo "# $line"
grep -m2 -E 'FD_SETSIZE|terminated' "$tmp/fd.log" | sed 's/^/# /'
check "with LCM's fd past 1024, mocapd runs its 2 s and exits 0 (exit $rc)" [ "$rc" -eq 0 ]
check "and publishes skeletons meanwhile" \
	bash -c '[[ "$0" =~ framesets,\ [1-9][0-9]*\ skeletons\ published ]]' "$line"
done_testing
