# lib.sh - the harness for shell tests (sourced). Same output as harness.h.
passed=0
failed=0
BIN=${BIN:-build/bin}
check() { # check "description" command...
	local what=$1; shift
	if "$@"; then echo "ok - $what"; passed=$((passed + 1));
	else echo "FAIL - $what"; failed=$((failed + 1)); fi
}
skip() { echo "SKIP - $1"; echo "0 passed, 0 failed, 1 skipped"; exit 77; }
done_testing() { echo "$passed passed, $failed failed"; [ "$failed" -eq 0 ]; }
# Run "$@" with private loopback multicast in a namespace of its own.
in_netns() {
	unshare -n sh -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$@"' sh "$@"
}
# Skip (never pass) a test that reads LCM through Python when pip's lcm
# is missing.
need_python_lcm() {
	python3 -c 'import lcm' 2>/dev/null ||
		skip "Python lcm module missing (make deps installs it)"
}
# Re-run the calling test script ($1) in a network namespace of its own,
# lo up, a route for 224.0.0.0/4: private loopback multicast (docs/facts.md),
# and tests that cannot hear each other. Returns at once inside it.
in_private_netns() {
	[ -n "${IN_NETNS:-}" ] && return 0
	IN_NETNS=1 exec unshare -n bash -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec bash "$0"' "$1"
}
LCM_TEST_URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
# Inputs known to crash LCM's own readers (tests/data/bad-inputs/README.md).
SHARED_BAD=$(cd "$(dirname "${BASH_SOURCE[0]}")/data/bad-inputs" && pwd)
# LCM's own tools from Debian (liblcm-bin), the release we link against:
# pip's lcm puts wrappers of the same names earlier on PATH, and those pass
# no signal on to the program they start.
LCM_LOGGER=/usr/bin/lcm-logger
LCM_LOGPLAYER=/usr/bin/lcm-logplayer
