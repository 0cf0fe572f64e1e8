#!/bin/bash
# test_mocapctl_calibrate.sh - issue 12 item 5: `mocapctl calibrate FILE`
# follows a running mocapd's self-calibration (a recording of someone
# walking, replayed in real time with its extrinsics taken out, as a new
# rig) until every camera is calibrated, writes FILE and prints each
# camera's residual; the poses are those of the truth (relative to camera
# 0: the world frame's origin is a convention) within 3 cm / 2 deg; mocapd
# starts from FILE (calibration_file) and publishes from the first
# frameset; before every camera is calibrated, or with no mocapd, nothing
# is written and the exit status is 1, saying why.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
export BUILD=${BUILD:-build}
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '[sim]\nframes = 450\nwidth = 160\nheight = 120\nrender_colour = no\nrender_depth = no\n' >"$tmp/sim.conf"
"$BIN/mocap-sim" --config "$tmp/sim.conf" -o "$tmp/truth.lcmlog" 2>/dev/null
# the same log without its MOCAP_CALIBRATION: a rig nobody measured
python3 tests/system/strip_channel.py "$tmp/truth.lcmlog" "$tmp/new.lcmlog" MOCAP_CALIBRATION
check "a recording with its extrinsics taken out" [ -s "$tmp/new.lcmlog" ]

# No mocapd: nothing solved, nothing written.
out=$("$BIN/mocapctl" --lcm-url "$URL" --timeout 1 calibrate "$tmp/none.calib" 2>&1); rc=$?
check "with no mocapd it exits 1 and writes nothing: $out" \
	bash -c '[ "$0" -eq 1 ] && [ ! -e "$1" ] && [[ "$2" == *"no calibration solved"*"not written"* ]]' "$rc" "$tmp/none.calib" "$out"

# mocapd replaying the new rig's walk in real time while mocapctl calibrate
# waits up to $1 s for FILE $2: its output in $out, its exit status in $rc.
calibrate_during_walk() {
	"$BIN/mocapd" --foreground --source "replay:$tmp/new.lcmlog" --lcm-url "$URL" 2>>"$tmp/d.log" &
	local pid=$!
	out=$("$BIN/mocapctl" --lcm-url "$URL" --timeout "$1" calibrate "$2" 2>&1); rc=$?
	kill -TERM $pid; wait $pid
	echo "$out" | sed 's/^/# /'
}

# Not yet every camera: at 1.5 s into the walk.
calibrate_during_walk 1.5 "$tmp/early.calib"
check "before every camera is calibrated it exits 1, names their states and writes nothing" \
	bash -c '[ "$0" -eq 1 ] && [ ! -e "$1" ] && [[ "$2" == *"not every camera calibrated"*"uncalibrated"* ]]' "$rc" "$tmp/early.calib" "$out"

# The whole walk: every camera calibrated, the file written.
calibrate_during_walk 14 "$tmp/rig.calib"
check "calibrate exits 0 once every camera is calibrated (exit $rc)" [ "$rc" -eq 0 ]
check "... prints each camera's residual" \
	bash -c '[ $(echo "$0" | grep -c "^camera [1-3]: residual [0-9.]* cm over [0-9]* joints") -eq 3 ] && echo "$0" | grep -q "^camera 0: the reference camera"' "$out"
check "... and wrote the file, one line per camera" \
	bash -c '[ $(grep -c "^camera " "$0") -eq 4 ]' "$tmp/rig.calib"
# Against the truth: each camera relative to camera 0.
cmp=$(python3 - "$tmp/truth.lcmlog" "$tmp/rig.calib" <<'PY'
import math, os, struct, sys
sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
from mocap import calibration_t
truth = None
with open(sys.argv[1], 'rb') as f:
    while truth is None:
        h = f.read(28)
        if len(h) < 28: break
        cl, dl = struct.unpack('>II', h[20:28])
        ch = f.read(cl); data = f.read(dl)
        if ch == b'MOCAP_CALIBRATION':
            m = calibration_t.decode(data)
            truth = {p.camera: (list(p.rotation), list(p.translation)) for p in m.cameras[:m.ncameras]}
got = {}
for line in open(sys.argv[2]):
    w = line.split()
    if w and w[0] == 'camera':
        v = list(map(float, w[2:14])); got[int(w[1])] = (v[:9], v[9:12])
def rel(a, b):  # b in a's frame: R = Ra^T Rb, t = Ra^T (tb - ta)
    ra, ta = a; rb, tb = b
    R = [[sum(ra[3*m+i] * rb[3*m+k] for m in range(3)) for k in range(3)] for i in range(3)]
    t = [sum(ra[3*m+i] * (tb[m] - ta[m]) for m in range(3)) for i in range(3)]
    return R, t
worst_t = worst_a = 0
for c in sorted(got):
    if c == 0: continue
    Rt, tt = rel(truth[0], truth[c]); Rg, tg = rel(got[0], got[c])
    dt = math.dist(tt, tg)
    tr = sum(Rt[i][k] * Rg[i][k] for i in range(3) for k in range(3))
    da = math.degrees(math.acos(max(-1, min(1, (tr - 1) / 2))))
    worst_t = max(worst_t, dt); worst_a = max(worst_a, da)
print("%.2f %.2f %d" % (100 * worst_t, worst_a, len(got)))
PY
)
read wt wa ng <<<"$cmp"
check "the written poses match the truth's relative to camera 0 (worst ${wt:-?} cm, ${wa:-?} deg; <= 3 cm, 2 deg)" \
	awk -v t="${wt:-99}" -v a="${wa:-99}" -v n="${ng:-0}" 'BEGIN { exit !(n == 4 && t <= 3 && a <= 2) }'
# mocapd starts from it: every frameset published from the first.
printf '[mocapd]\ncalibration_file = %s/rig.calib\n[fusion]\ncalibration = fixed\n' "$tmp" >"$tmp/fixed.conf"
"$BIN/mocapd" --foreground --config "$tmp/fixed.conf" --source "replay:$tmp/new.lcmlog" \
	--lcm-url "$URL" --as-fast-as-possible 2>"$tmp/d3.log"
rc=$?
st=$(grep -m1 'stopped:' "$tmp/d3.log")
pub=$(echo "$st" | sed -n 's/.* \([0-9]*\) skeletons published.*/\1/p')
check "mocapd starts from the file (calibration_file) and publishes ${pub:-0} of 450 framesets (>= 440): $st" \
	sh -c "[ $rc -eq 0 ] && grep -q 'extrinsics from $tmp/rig.calib' '$tmp/d3.log' && [ ${pub:-0} -ge 440 ]"
done_testing
