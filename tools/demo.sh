#!/bin/bash
# demo.sh - mocapd on the simulated four-Kinect rig for about 10 seconds,
# and an independent subscriber process printing what arrives on
# MOCAP_SKELETON. The multicast runs in a private network namespace
# (loopback only), so the demo needs no network set up.
set -eu
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
BIN=$BUILD/bin
SCENARIO=${SCENARIO:-walk}
URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
if [ -z "${MOCAP_DEMO_NETNS:-}" ]; then
	exec unshare -n env MOCAP_DEMO_NETNS=1 BUILD="$BUILD" SCENARIO="$SCENARIO" "$0" "$@"
fi
ip link set lo up
ip route add 224.0.0.0/4 dev lo
echo "== mocapd --source sim:$SCENARIO (four simulated Kinects, 30 fps) for 10 s"
"$BIN/mocapd" --foreground --config etc/mocapd.conf --source "sim:$SCENARIO" \
	--lcm-url "$URL" --duration 11 &
daemon=$!
sleep 0.5
"$BIN/mocap-watch" --lcm-url "$URL" --duration 10
wait "$daemon"
echo "== mocapd exited with status $?"
