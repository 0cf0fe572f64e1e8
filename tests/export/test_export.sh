#!/bin/bash
# test_export.sh - mocap-export on takes of every simulator scenario (600
# framesets each, fused, as mocapd records MOCAP_SKELETON and MOCAP_POSE),
# the BVH imported by real Blender headless (its bundled importer) and
# every bone's world position compared with the take's unified skeleton
# on every frame (tests/export/blender_check.py reads the take itself);
# the CSV checked against the take; then bad takes: empty, no skeleton,
# cut short, corrupt, with gaps, not-tracked joints and a malformed
# skeleton, and bad usage.
cd "$(dirname "$0")/../.."
. tests/lib.sh
BUILD=${BUILD:-build}
command -v blender >/dev/null || skip "blender missing (make deps installs it)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
PY=$BUILD/py
scen="walk turn box idle crouch leave spin figure8 dance reach"

"$BUILD/tests/pose/test_pose" --write-takes "$tmp" 600 >"$tmp/takes.log" 2>&1
check "takes of the ten scenarios written (600 framesets each)" \
	[ "$(grep -c '600 framesets' "$tmp/takes.log")" -eq 10 ]
ok=0
for s in $scen; do
	"$BIN/mocap-export" "$tmp/$s.lcmlog" --bvh "$tmp/$s.bvh" --csv "$tmp/$s.csv" 2>"$tmp/$s.err" &&
		grep -q "600 framesets" "$tmp/$s.err" && ok=$((ok + 1))
done
check "mocap-export writes BVH and CSV of 600 framesets for each ($ok of 10)" [ "$ok" -eq 10 ]
sed 's/^/# /' "$tmp/leave.err"
check "the BVH has the layout's joints by name, centimetres, the take's rate" \
	sh -c "grep -q '^ROOT hip_center' '$tmp/walk.bvh' && grep -q 'JOINT foot_right' '$tmp/walk.bvh' &&
	       grep -q '^Frame Time: 0.03333' '$tmp/walk.bvh' && grep -q '^Frames: 600' '$tmp/walk.bvh' &&
	       awk '/^OFFSET|OFFSET/ && \$1==\"OFFSET\" && \$3 > 30 && \$3 < 40 {f=1} END {exit !f}' '$tmp/walk.bvh'"

# Real Blender, headless.
args=""
for s in $scen; do args="$args $tmp/$s.lcmlog $tmp/$s.bvh"; done
start=$(date +%s)
# shellcheck disable=SC2086
timeout 300 blender -b --factory-startup --python tests/export/blender_check.py -- "$PY" $args \
	>"$tmp/blender.log" 2>&1
echo "# blender: $(( $(date +%s) - start )) s, $(blender -v 2>/dev/null | head -1)"
grep '^RESULT' "$tmp/blender.log" | sed 's/^/# /'
for s in $scen; do
	line=$(grep "^RESULT $s.bvh " "$tmp/blender.log")
	n=$(grep -c . <(python3 - "$PY" "$tmp/$s.lcmlog" <<'PY'
import struct, sys
sys.path.insert(0, sys.argv[1])
with open(sys.argv[2], 'rb') as f:
    while True:
        h = f.read(28)
        if len(h) < 28: break
        _, _, _, cl, dl = struct.unpack('>IqqII', h)
        ch = f.read(cl).decode(); f.read(dl)
        if ch == 'MOCAP_SKELETON': print(1)
PY
))
	check "Blender: $s: every bone within 1 cm of the unified skeleton on each of the take's $n framesets ($line)" \
		python3 -c "
import sys
kv = dict(x.split('=') for x in sys.argv[1].split()[2:])
sys.exit(not (kv and int(kv['frames']) == 600 and int(kv['checked']) == $n and $n > 0
              and int(kv['joints']) > 10 * $n and float(kv['max_cm']) < 1.0 and abs(float(kv['fps']) - 30) < 0.01))" "$line"
done
grep -E 'Error|Traceback' "$tmp/blender.log" | head -5 | sed 's/^/# /'

# CSV: the take's tracked joints, never NaN, gaps held and flagged.
check "CSV: tracked joints at the take's positions (1e-4 m), 600 rows, no NaN; gaps flagged and held" \
	python3 - "$PY" "$tmp" $scen <<'PY'
import csv, math, struct, sys
sys.path.insert(0, sys.argv[1])
from mocap import skeleton_t
ok = True
for s in sys.argv[3:]:
    take = {}
    with open('%s/%s.lcmlog' % (sys.argv[2], s), 'rb') as f:
        while True:
            h = f.read(28)
            if len(h) < 28: break
            _, _, _, cl, dl = struct.unpack('>IqqII', h)
            ch = f.read(cl).decode(); d = f.read(dl)
            if ch == 'MOCAP_SKELETON':
                m = skeleton_t.decode(d); take[m.frame] = m
    rows = list(csv.DictReader(open('%s/%s.csv' % (sys.argv[2], s))))
    worst = 0; prev = None
    for r in rows:
        vals = [float(v) for v in r.values()]
        if any(math.isnan(v) or math.isinf(v) for v in vals):
            print('# %s: NaN in frame %s' % (s, r['frame'])); ok = False
        fr = int(r['frame'])
        if fr in take:
            if r['gap'] != '0': ok = False
            for j in take[fr].joints[:20]:
                pass
            m = take[fr]
            names = [k[:-2] for k in r if k.endswith('_x')]
            for i, n in enumerate(names):
                if m.joints[i].state == 2:
                    for a, k in enumerate('xyz'):
                        worst = max(worst, abs(float(r[n + '_' + k]) - m.joints[i].position[a]))
        else:
            if r['gap'] != '1' or prev is None: ok = False
            elif any(abs(float(r[k]) - float(prev[k])) > 1e-6 for k in r if k.endswith(('_x', '_y', '_z'))):
                print('# %s: gap frame %s not holding the last pose' % (s, r['frame'])); ok = False
        if fr in take: prev = r
        elif prev is not None: prev = r
    if len(rows) != 600 or worst > 1e-4:
        print('# %s: %d rows, worst %.2e m' % (s, len(rows), worst)); ok = False
sys.exit(not ok)
PY

# Bad takes.
: >"$tmp/empty.lcmlog"
"$BIN/mocap-export" "$tmp/empty.lcmlog" --bvh "$tmp/e.bvh" 2>"$tmp/e.err"; rc=$?
check "an empty take: exit 1, no BVH left, says so: $(cat "$tmp/e.err")" \
	sh -c "[ $rc -eq 1 ] && [ ! -e '$tmp/e.bvh' ] && grep -q 'empty.lcmlog: no MOCAP_SKELETON message' '$tmp/e.err'"
"$BIN/mocap-sim" --frames 10 -o "$tmp/noskel.lcmlog" 2>/dev/null
"$BIN/mocap-export" "$tmp/noskel.lcmlog" --csv "$tmp/n.csv" 2>"$tmp/n.err"; rc=$?
check "a take with camera frames but no skeleton: exit 1: $(cat "$tmp/n.err")" \
	sh -c "[ $rc -eq 1 ] && grep -Eq 'no MOCAP_SKELETON message \([1-9][0-9]* on other channels' '$tmp/n.err'"
size=$(stat -c %s "$tmp/walk.lcmlog")
head -c $((size / 2 + 100)) "$tmp/walk.lcmlog" >"$tmp/cut.lcmlog"
"$BIN/mocap-export" "$tmp/cut.lcmlog" --bvh "$tmp/cut.bvh" 2>"$tmp/cut.err"; rc=$?
frames=$(sed -n 's/^Frames: //p' "$tmp/cut.bvh" 2>/dev/null)
rows=$(awk 'm {n++} /^Frame Time/ {m=1} END {print n+0}' "$tmp/cut.bvh" 2>/dev/null)
check "a take cut short: exit 0, the whole skeletons before the cut ($frames frames, $rows rows), the cut named: $(head -1 "$tmp/cut.err")" \
	sh -c "[ $rc -eq 0 ] && [ '${frames:-0}' -gt 200 ] && [ '${frames:-0}' -lt 400 ] && [ '$rows' = '$frames' ] &&
	       grep -q 'cut.lcmlog: byte offset' '$tmp/cut.err' && grep -q 'cut short' '$tmp/cut.err' && ! grep -qi nan '$tmp/cut.bvh'"
for bad in "$SHARED_BAD"/*.lcmlog; do
	"$BIN/mocap-export" "$bad" --bvh "$tmp/b.bvh" 2>"$tmp/b.err"; rc=$?
	check "$(basename "$bad"): exit 1 with the byte offset: $(head -1 "$tmp/b.err")" \
		sh -c "[ $rc -eq 1 ] && grep -q 'byte offset' '$tmp/b.err'"
done
# Gaps: framesets 100-149 dropped, frameset 200 with nobody tracked, the
# left arm not tracked in 300-319, a skeleton of layout 7 at 400.
python3 - "$PY" "$tmp/walk.lcmlog" "$tmp/gaps.lcmlog" <<'PY'
import struct, sys
sys.path.insert(0, sys.argv[1])
from mocap import skeleton_t
out = open(sys.argv[3], 'wb'); n = 0
with open(sys.argv[2], 'rb') as f:
    while True:
        h = f.read(28)
        if len(h) < 28: break
        sync, ev, ut, cl, dl = struct.unpack('>IqqII', h)
        ch = f.read(cl); d = f.read(dl)
        if ch != b'MOCAP_SKELETON': continue
        m = skeleton_t.decode(d)
        if 100 <= m.frame < 150: continue
        if m.frame == 200:
            for j in m.joints: j.state = 0; j.position = [0.0, 0.0, 0.0]
        if 300 <= m.frame < 320:
            for j in (4, 5, 6, 7): m.joints[j].state = 0; m.joints[j].position = [0.0, 0.0, 0.0]
        d = m.encode()
        if m.frame == 400:
            d = d[:24] + bytes([7]) + d[25:]
        out.write(struct.pack('>IqqII', sync, n, ut, len(ch), len(d)) + ch + d); n += 1
PY
"$BIN/mocap-export" "$tmp/gaps.lcmlog" --bvh "$tmp/gaps.bvh" --csv "$tmp/gaps.csv" 2>"$tmp/gaps.err"; rc=$?
sed 's/^/# /' "$tmp/gaps.err"
check "gaps, not-tracked joints, a malformed skeleton: exit 0, 600 frames, the bad one named and skipped, no NaN" \
	sh -c "[ $rc -eq 0 ] && grep -q '^Frames: 600' '$tmp/gaps.bvh' && grep -q 'skeleton.layout = 7' '$tmp/gaps.err' &&
	       grep -q '1 malformed skipped' '$tmp/gaps.err' && ! grep -qi nan '$tmp/gaps.bvh' '$tmp/gaps.csv'"
check "... the dropped framesets and the empty one hold the last good pose in the BVH (frames 100-149 = 99, 200 = 199, 400 = 399)" \
	python3 - "$tmp/gaps.bvh" <<'PY'
import sys
lines = open(sys.argv[1]).read().split('\n')
m = lines.index('MOTION') + 3
fr = lines[m:m + 600]
ok = all(fr[i] == fr[99] for i in range(100, 150)) and fr[200] == fr[199] and fr[400] == fr[399]
ok = ok and fr[150] != fr[99] and fr[201] != fr[200]
sys.exit(not ok)
PY
check "... the CSV flags them (gap = 1 on 52 rows) and gives the untracked arm state 0, held" \
	python3 - "$tmp/gaps.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
gaps = sum(r['gap'] == '1' for r in rows)
arm = all(rows[i]['elbow_left_state'] == '0' for i in range(300, 320)) and rows[320]['elbow_left_state'] != '0'
def fore(r):
    return sum((float(r['wrist_left_' + k]) - float(r['elbow_left_' + k])) ** 2 for k in 'xyz') ** 0.5
# the held forearm keeps its length (the last tracked offset), not collapsed
held = fore(rows[305]) > 0.15 and abs(fore(rows[305]) - fore(rows[299])) < 0.02
sys.exit(not (gaps == 52 and arm and held and len(rows) == 600))
PY

"$BIN/mocap-export" >/dev/null 2>&1; rc1=$?
"$BIN/mocap-export" "$tmp/walk.lcmlog" >/dev/null 2>"$tmp/u.err"; rc2=$?
"$BIN/mocap-export" "$tmp/missing.lcmlog" --bvh "$tmp/m.bvh" 2>"$tmp/m.err"; rc3=$?
check "bad usage exits 2 (no take $rc1, no output asked $rc2); a missing take exits 1 naming it" \
	sh -c "[ $rc1 -eq 2 ] && [ $rc2 -eq 2 ] && grep -q 'give --bvh' '$tmp/u.err' && [ $rc3 -eq 1 ] && grep -q 'missing.lcmlog' '$tmp/m.err'"
done_testing
