#!/bin/bash
# test_recorder_enospc.sh - a full disk ends a take cleanly: test_recorder
# --enospc runs on a 1 MiB tmpfs mounted in this test's own mount namespace
# (unshare -m), so nothing outside ever sees it.
cd "$(dirname "$0")/../.." || exit 1
. tests/lib.sh
T=${BUILD:-build}/tests/daemon/test_recorder
if [ ! -x "$T" ]; then
	echo "FAIL - $T is not built"; echo "0 passed, 1 failed"; exit 1
fi
unshare -m true 2>/dev/null || skip "no mount namespaces here (unshare -m needs root)"
out=$(unshare -m sh -c '
	d=$(mktemp -d /tmp/mocap-full-XXXXXX) || exit 1
	mount -t tmpfs -o size=1m,mode=0755 mocap-full "$d" || exit 1
	"$0" --enospc "$d"; rc=$?
	umount "$d"; rmdir "$d"
	exit $rc' "$T" 2>&1)
rc=$?
echo "$out" | grep -vE '^[0-9]+ passed, [0-9]+ failed'
line=$(echo "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -n 1)
p=$(echo "$line" | sed -n 's/^\([0-9]*\) passed.*/\1/p')
f=$(echo "$line" | sed -n 's/.* \([0-9]*\) failed.*/\1/p')
passed=$((passed + ${p:-0})); failed=$((failed + ${f:-0}))
check "the full-disk run on a 1 MiB tmpfs exits 0 (rc $rc)" [ "$rc" -eq 0 ]
check "the tmpfs is gone with the namespace" sh -c '! grep -q mocap-full /proc/mounts'
done_testing
