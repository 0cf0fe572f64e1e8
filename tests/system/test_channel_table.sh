#!/bin/bash
# test_channel_table.sh - issue 13: liblcm keeps a record (strdup + array
# entry) of every channel name an instance hears; mocapd reads its udpm
# input itself (drivers/lcm_rx.h) and its publisher never receives, so a
# stream of fresh channel names leaves its memory flat: a fusion node's
# RSS (source = lcm, with takes listening on MOCAP_TRIGGER) moves by less
# than 1 MB over 10^6 fresh names from another process, half of them on
# the camera channels the node subscribes to (MOCAP_CAMERA/<n>), half on
# names nobody wants, from 64 sockets in turn (so that many of the camera
# names get past the kernel filter, which blocks at most 16 senders at a
# time, and into mocapd's own matching: that is the path under test). The control:
# a liblcm listener (Python's lcm, subscribed to one channel) on the same
# group grows by tens of MB, so the names did arrive.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
need_python_lcm
export BUILD=${BUILD:-build}
URL=$LCM_TEST_URL
N=${CHANNELS:-1000000}
tmp=$(mktemp -d)
trap 'kill $pid $ctl 2>/dev/null; rm -rf "$tmp"' EXIT
mkdir -p "$tmp/takes"
printf '[mocapd]\nsource = lcm#cameras=4\nrecord_dir = %s/takes\nlog_level = info\n' \
	"$tmp" >"$tmp/m.conf"
"$BIN/mocapd" --foreground --config "$tmp/m.conf" --lcm-url "$URL" 2>"$tmp/log" &
pid=$!
python3 -c '
import sys, time, lcm
lc = lcm.LCM(sys.argv[1]); lc.subscribe("NOBODY", lambda c, d: None)
time.sleep(600)' "$URL" &
ctl=$!
sleep 1.5
rss() { awk '/^VmRSS/ {print $2}' /proc/$1/status; }
# send FIRST COUNT: raw LCM short packets ("LC02", seqno, name, NUL, 8
# bytes), paced at 100 000 a second so that the receivers keep up
send() {
	python3 - "$1" "$2" <<'PY'
import socket, struct, sys, time
first, n = int(sys.argv[1]), int(sys.argv[2])
socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(64)]
for s in socks:
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
dst = ("239.255.76.67", 7667)
t0 = time.monotonic()
for i in range(first, first + n):
    name = (b"MOCAP_CAMERA/%d" if i & 1 else b"FRESH_%d") % i
    socks[i % 64].sendto(struct.pack(">II", 0x4c433032, i) + name + b"\0" + b"12345678", dst)
    if i % 1000 == 999:
        late = t0 + (i - first + 1) / 100000.0 - time.monotonic()
        if late > 0:
            time.sleep(late)
PY
}
send 0 $((N / 10))	# warm-up: sockets, tables, buffers at their size
sleep 1.5
before=$(rss $pid); ctl_before=$(rss $ctl)
send $((N / 10)) $N
sleep 2.5	# two status ticks: the sender lines are logged
after=$(rss $pid); ctl_after=$(rss $ctl)
kill -TERM $pid; wait $pid; rc=$?
echo "# mocapd RSS $before -> $after kB; liblcm listener $ctl_before -> $ctl_after kB over $N names"
udpm=$(grep 'sender (udpm)' "$tmp/log" | tail -n 1)
echo "# ${udpm#*: }"
heard=$(echo "$udpm" | sed -n 's/.* of \([0-9]*\) frames dropped.*/\1/p')
check "mocapd ran and stopped cleanly (exit $rc)" [ "$rc" -eq 0 ]
check "its receiver read at least $((N / 10)) of the $(( (N + N / 10) / 2 )) camera names itself, past the kernel filter (${heard:-none})" \
	[ "${heard:-0}" -ge $((N / 10)) ]
check "mocapd's RSS moved by less than 1 MB over $N fresh names ($((after - before)) kB)" \
	[ $((after - before)) -lt 1024 -a $((before - after)) -lt 1024 ]
check "the control, a liblcm listener, grew by more than 50 MB ($(( (ctl_after - ctl_before) / 1024 )) MB): the names arrived" \
	[ $((ctl_after - ctl_before)) -gt 51200 ]
done_testing
