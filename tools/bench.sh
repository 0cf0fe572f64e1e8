#!/bin/bash
# bench.sh - run every benchmark program (build/bench/bench_*) inside a
# private network namespace (loopback multicast, as in the tests). Each
# prints its own medians, p99 and ratios against a baseline measured in the
# same run.
set -u
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
export BUILD BIN=$BUILD/bin
if [ -z "${IN_NETNS:-}" ]; then
	IN_NETNS=1 exec unshare -n bash -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec bash "$0"' "$0"
fi
rc=0
for b in "$BUILD"/bench/bench_*; do
	[ -x "$b" ] || continue
	echo "== $(basename "$b")"
	"$b" || rc=1
done
exit $rc
