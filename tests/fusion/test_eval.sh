#!/bin/bash
# test_eval.sh - mocap-eval on logs written by mocap-sim: a 640x480 walk with
# images (fusion is re-run over the camera frames with the real face test)
# and a skeleton-only log. The report's key figures must be there, the
# files must be written, and on the images log the unified MPJPE must be
# below every camera's (all frames), with no left/right swap.
set -u
cd "$(dirname "$0")/../.."
. tests/lib.sh
BUILD=${BUILD:-build}
export BUILD
BIN=$BUILD/bin
tmp=$(mktemp -d /tmp/mocap-eval.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

check "mocap-sim writes a 640x480 log with images" \
	"$BIN/mocap-sim" --frames 90 --images -o "$tmp/walk.lcmlog"
"$BIN/mocap-eval" --progress --out "$tmp/out" "$tmp/walk.lcmlog" \
	>"$tmp/report.txt" 2>"$tmp/stderr.txt"
rc=$?
check "mocap-eval exits 0 ($(tail -n 1 "$tmp/stderr.txt"))" [ "$rc" -eq 0 ]
check "it re-ran fusion (no MOCAP_SKELETON in the log)" \
	grep -q "running fusion over the camera frames" "$tmp/stderr.txt"
check "a progress bar on stderr" grep -q "100% (90/90 framesets)" "$tmp/stderr.txt"
for key in "Bone-length variation (Table 1 style)" "left upper arm" \
	"Mean absolute bone-length deviation" "mean xi_t (unified)" \
	"MPJPE, m" "left/right swapped" "Front/back judgement"; do
	check "report has '$key'" grep -q "$key" "$tmp/report.txt"
done
for f in report.txt bones.csv xi.csv mpjpe.csv front.csv bones.png; do
	check "$f written" test -s "$tmp/out/$f"
done
check "bones.png is a PNG" sh -c "head -c 8 '$tmp/out/bones.png' | od -An -c | grep -q 'P   N   G'"
check "xi.csv has a row per frame" [ "$(grep -c '^[0-9]' "$tmp/out/xi.csv")" -ge 80 ]
# MPJPE lines: "  camN  all / front" and "  unified  all / front".
uni=$(awk '$1 == "unified" && $3 == "/" {print $2}' "$tmp/report.txt")
check "unified MPJPE reported ($uni)" [ -n "$uni" ]
while read -r name all _; do
	check "unified MPJPE $uni m below $name's $all m" \
		awk -v u="$uni" -v c="$all" 'BEGIN { exit !(u + 0 < c + 0) }'
done < <(awk '$1 ~ /^cam[0-9]$/ && $3 == "/" {print $1, $2}' "$tmp/report.txt")
check "no unified frame with left/right swapped" \
	grep -q "left/right swapped: 0 of" "$tmp/report.txt"
check "back-facing cameras judged back (100 % on this log)" \
	sh -c "! grep -E 'back [0-9]+/[0-9]+ \(([0-9]|[1-8][0-9]|9[0-7])\.' '$tmp/report.txt'"

# With look-ahead the unified skeletons come out 4 framesets late: each
# must be evaluated against its own frameset (truth, cloud), or a walking
# actor's 4-frameset offset (about 11 cm) would swamp the MPJPE.
"$BIN/mocap-eval" --fusion smooth_lookahead=4 "$tmp/walk.lcmlog" \
	>"$tmp/report_la.txt" 2>/dev/null
uni_la=$(awk '$1 == "unified" && $3 == "/" {print $2}' "$tmp/report_la.txt")
check "smooth_lookahead = 4: unified MPJPE $uni_la m below the live run's $uni m" \
	awk -v a="$uni_la" -v b="$uni" 'BEGIN { exit !(a + 0 > 0 && a + 0 < b + 0) }'
check "smooth_lookahead = 4: no frame left/right swapped" \
	grep -q "left/right swapped: 0 of" "$tmp/report_la.txt"
# face_lookahead = 4: the camera reports describe the frameset 4 back
# (report.frame), so the judgement and the cloud must go to that one.
"$BIN/mocap-eval" --fusion face_lookahead=4 "$tmp/walk.lcmlog" \
	>"$tmp/report_fla.txt" 2>/dev/null
uni_fla=$(awk '$1 == "unified" && $3 == "/" {print $2}' "$tmp/report_fla.txt")
check "face_lookahead = 4: unified MPJPE $uni_fla m within 5 mm of the live run's $uni m" \
	awk -v a="$uni_fla" -v b="$uni" 'BEGIN { d = a - b; exit !(a + 0 > 0 && d < 0.005 && d > -0.005) }'
check "face_lookahead = 4: back-facing cameras judged back (100 %)" \
	sh -c "! grep -E 'back [0-9]+/[0-9]+ \(([0-9]|[1-8][0-9]|9[0-7])\.' '$tmp/report_fla.txt'"

# A skeleton-only log: no depth, no colour (cross-view front decision).
check "mocap-sim writes a skeleton-only log" \
	"$BIN/mocap-sim" --frames 60 -o "$tmp/skel.lcmlog"
check "mocap-eval reads it" sh -c "'$BIN/mocap-eval' '$tmp/skel.lcmlog' >'$tmp/r2.txt' 2>/dev/null"
check "its report has the MPJPE table" grep -q "unified" "$tmp/r2.txt"
check "... and says xi is not measurable without depth, no 0.000: $(grep -m1 'overlap' "$tmp/r2.txt" | cut -c1-90)" \
	sh -c "grep -q 'overlap (xi_t, xi_r): not measurable: the log has no depth' '$tmp/r2.txt' && ! grep -q 'xi_t (unified) 0.0000' '$tmp/r2.txt'"
# A log without truth (a real rig's, or recorded with publish_truth = no).
python3 - "$tmp/skel.lcmlog" "$tmp/notruth.lcmlog" <<'PY'
import struct, sys
src = open(sys.argv[1], 'rb').read(); out = bytearray(); off = 0; n = 0
while off + 28 <= len(src):
    sync, num, ut, cl, dl = struct.unpack('>IqqII', src[off:off + 28])
    ch = src[off + 28:off + 28 + cl]; data = src[off + 28 + cl:off + 28 + cl + dl]
    if ch != b'MOCAP_TRUTH':
        out += struct.pack('>IqqII', sync, n, ut, cl, dl) + ch + data; n += 1
    off += 28 + cl + dl
open(sys.argv[2], 'wb').write(out)
PY
"$BIN/mocap-eval" "$tmp/notruth.lcmlog" >"$tmp/r3.txt" 2>/dev/null
check "without truth: MPJPE, swaps and front/back said not measurable, no nan" \
	sh -c "[ \$(grep -c 'not measurable: the log has no truth' '$tmp/r3.txt') -eq 3 ] && ! grep -q -i nan '$tmp/r3.txt'"
# Bad input: a clear error naming the file, exit 1, no crash.
head -c 1000 "$tmp/walk.lcmlog" >"$tmp/cut.lcmlog"
"$BIN/mocap-eval" "$tmp/cut.lcmlog" >/dev/null 2>"$tmp/e.txt"
rc=$?
check "a truncated log: exit 1 with the file named (rc $rc)" \
	sh -c "[ $rc -eq 1 ] && grep -q cut.lcmlog '$tmp/e.txt'"
"$BIN/mocap-eval" --fusion nonsense "$tmp/skel.lcmlog" >/dev/null 2>&1
check "bad usage exits 2" [ $? -eq 2 ]
done_testing
