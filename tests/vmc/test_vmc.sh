#!/bin/bash
# test_vmc.sh - mocapd on the simulated rig publishes MOCAP_POSE; mocap-vmc
# (a separate process) sends it as VMC over OSC/UDP to an independent
# receiver (tests/vmc/vmc_receive.py: python-osc decodes every datagram,
# LCM's Python client hears pose_t meanwhile): every datagram decoded, each
# bundle with OK, T, Root and the 16 bones, the rotations equal to pose_t
# in Unity's axes within 1e-4, one bundle per pose at the fused rate, T
# following utime, Hips at the root; malformed MOCAP_POSE dropped and
# counted; the whole mocap-vmc process makes no heap allocation while 45
# bundles go out (the preload counter, armed from outside by signal, with
# a positive control); bad arguments refused. Paced by what the receiver
# has seen, not by the clock, so a loaded machine only makes it slower.
cd "$(dirname "$0")/../.."
. tests/lib.sh
need_python_lcm
python3 -c 'import pythonosc' 2>/dev/null || skip "python-osc missing (make deps installs it)"
in_private_netns "$0"
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
PORT=39539
SHIM=${BUILD:-build}/lib/malloc_count.so
python3 tests/vmc/vmc_receive.py "$URL" "$PORT" 25 "$tmp" >"$tmp/rx" 2>&1 &
rx=$!
# mocap-vmc under the malloc-counting preload shim, counted from outside:
# SIGUSR1 arms it once 75 bundles came (the first pose, which opens the
# sender, and 2.5 s of mocapd's channels: LCM's C library allocates a
# handler list the first time it sees a channel's name, MOCAP_STATUS once a
# second among them, and never again for it), SIGUSR2 writes the count 45
# bundles later. (ASan builds cannot preload it.)
pre=""
[ -z "${SAN:-}" ] && pre="env LD_PRELOAD=$SHIM MALLOC_COUNT_SIGNALS=$tmp/allocs"
$pre "$BIN/mocap-vmc" --lcm-url "$URL" --to 127.0.0.1:$PORT 2>"$tmp/vmc.log" &
vmc=$!
sleep 0.3
"$BIN/mocapd" --foreground --source sim:walk --lcm-url "$URL" --duration 24 2>"$tmp/d.log" &
d=$!
count() { cat "$tmp/count" 2>/dev/null || echo 0; }
wait_count() { # N: until the receiver has N bundles (at most 20 s)
	for _ in $(seq 200); do [ "$(count)" -ge "$1" ] && return 0; sleep 0.1; done
	return 1
}
wait_count 75 && kill -USR1 $vmc && touch "$tmp/armed"
n0=$(count)
wait_count $((n0 + 45)) && kill -USR2 $vmc && touch "$tmp/disarmed"
wait "$rx"
kill -TERM $vmc $d
wait "$d"
wait "$vmc"; vrc=$?
wait "$rx"
sed 's/^/# /' "$tmp/rx" "$tmp/vmc.log"
get() { sed -n "s/^$1=//p" "$tmp/rx"; }
check "python-osc decoded every datagram ($(get decoded) of $(get datagrams), $(get decode_errors) errors)" \
	sh -c "[ '$(get datagrams)' -ge 100 ] && [ '$(get decoded)' = '$(get datagrams)' ] && [ '$(get decode_errors)' = 0 ]"
check "every bundle holds /VMC/Ext/OK 1, /VMC/Ext/T, /VMC/Ext/Root/Pos and the 16 Bone/Pos ($(get well_formed))" \
	[ "$(get well_formed)" = "$(get decoded)" ]
check "every bundle's rotations equal a pose_t's in Unity axes within 1e-4 ($(get matched) matched, max err $(get max_rot_err))" \
	[ "$(get matched)" = "$(get decoded)" ]
# (the fused rate is mocapd's: ~30 Hz, less on a loaded machine; the
# bundles must come at the rate the poses do, whatever it is)
check "one bundle per pose: $(get decoded) bundles for the $(get poses_in_window) poses heard meanwhile, at $(get rate_hz) Hz (poses $(get pose_rate_hz) Hz)" \
	awk -v b="$(get decoded)" -v p="$(get poses_in_window)" -v r="$(get rate_hz)" -v pr="$(get pose_rate_hz)" \
	'BEGIN { exit !(b >= 0.97 * p && b <= p + 1 && r > 5 && r >= 0.95 * pr && r <= 1.05 * pr) }'
check "T follows the poses' utime (bad steps: $(get t_bad)); Hips at the root in Unity axes (bad: $(get hips_bad))" \
	sh -c "[ '$(get t_bad)' = 0 ] && [ '$(get hips_bad)' = 0 ]"
check "malformed MOCAP_POSE (random bytes, a NaN rotation) dropped, counted and named; exit 0 ($vrc)" \
	sh -c "[ $vrc -eq 0 ] && grep -q ' 2 malformed dropped' '$tmp/vmc.log' && grep -q 'rotation\[3\]' '$tmp/vmc.log'"
if [ -z "${SAN:-}" ]; then
	check "mocap-vmc, the whole process under the preload counter: $(cat "$tmp/allocs" 2>/dev/null) heap allocations while $(get window_bundles) bundles went out" \
		sh -c "[ '$(cat "$tmp/allocs" 2>/dev/null)' = 0 ] && [ '$(get window_bundles)' -ge 45 ]"
	# positive control: armed before the first pose, whose sender opens
	env LD_PRELOAD=$SHIM MALLOC_COUNT_SIGNALS=$tmp/allocs2 "$BIN/mocap-vmc" --lcm-url "$URL" \
		--to 127.0.0.1:$PORT --quiet 2>/dev/null &
	v2=$!
	for _ in $(seq 100); do [ -e "$tmp/allocs2" ] && break; sleep 0.1; done
	kill -USR1 $v2
	python3 - "$URL" <<'PY'
import os, sys, time
sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm
from mocap import pose_t
p = pose_t(); p.layout = 20
p.parent = [-1, 0, 1, 2, 2, 4, 5, 6, 2, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18] + [-1] * 5
p.rest_offset = [[0.0] * 3 for _ in range(25)]; p.offset = [[0.0] * 3 for _ in range(25)]
p.rotation = [[1.0, 0.0, 0.0, 0.0] for _ in range(25)]; p.state = [2] * 20 + [0] * 5
lc = lcm.LCM(sys.argv[1])
for _ in range(3):
    lc.publish("MOCAP_POSE", p.encode()); time.sleep(0.1)
PY
	sleep 0.3; kill -USR2 $v2; sleep 0.1; kill -TERM $v2; wait $v2
	check "... positive control: armed before the first pose, the counter sees the sender open ($(cat "$tmp/allocs2" 2>/dev/null) allocations)" \
		sh -c "[ '$(cat "$tmp/allocs2" 2>/dev/null)' -gt 0 ]"
fi
"$BIN/mocap-vmc" --to nowhere.invalid:39539 --duration 1 2>"$tmp/e1"; r1=$?
"$BIN/mocap-vmc" --to 127.0.0.1:70000 2>"$tmp/e2"; r2=$?
"$BIN/mocap-vmc" --bogus 2>"$tmp/e3"; r3=$?
check "bad --to and arguments: exit 2 with the value named ($(head -1 "$tmp/e1"))" \
	sh -c "[ $r1 -eq 2 ] && [ $r2 -eq 2 ] && [ $r3 -eq 2 ] && grep -q nowhere.invalid '$tmp/e1' && grep -q 70000 '$tmp/e2'"
done_testing
