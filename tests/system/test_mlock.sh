#!/bin/bash
# test_mlock.sh - after start-up mocapd locks its memory (mlockall
# MCL_CURRENT | MCL_FUTURE): VmLck covers what it allocated. Where the
# memlock limit forbids it (no CAP_IPC_LOCK, RLIMIT_MEMLOCK 0) it warns
# and runs on, unlocked.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
tmp=$(mktemp -d)
"$BIN/mocapd" --source sim --foreground --duration 4 --lcm-url "$LCM_TEST_URL" \
	-v 2>"$tmp/a.log" &
pid=$!
sleep 2.5
lck=$(awk '/^VmLck:/ { print $2 }' "/proc/$pid/status")
rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status")
wait "$pid"; rc=$?
check "mocapd ran (exit $rc)" [ "$rc" -eq 0 ]
check "its memory is locked: VmLck ${lck} kB of VmRSS ${rss} kB" \
	bash -c '[ "${0:-0}" -gt 50000 ] && [ "$0" -ge $(( $1 / 2 )) ]' "$lck" "$rss"
check "it says so at debug level" grep -q 'mlockall: memory locked' "$tmp/a.log"
if setpriv --bounding-set=-ipc_lock true 2>/dev/null; then
	setpriv --bounding-set=-ipc_lock prlimit --memlock=0:0 \
		"$BIN/mocapd" --source sim --foreground --duration 2 \
		--lcm-url "$LCM_TEST_URL" 2>"$tmp/b.log"; rc=$?
	check "without CAP_IPC_LOCK and a memlock limit of 0 it warns: $(grep -m1 mlockall "$tmp/b.log")" \
		grep -q '^<4>mocapd: mlockall: .*memory may be paged out' "$tmp/b.log"
	check "... and runs on to the end (exit $rc, $(grep -c . "$tmp/b.log") log lines)" \
		bash -c '[ "$0" -eq 0 ] && grep -q "duration of 2.0 s reached" "$1"' "$rc" "$tmp/b.log"
else
	skip "setpriv cannot drop CAP_IPC_LOCK here"
fi
rm -rf "$tmp"
done_testing
