#!/bin/bash
# test_eval_plot.sh - mocap-eval --plot DIR on a simulator take and on a
# take recorded while mocapd replayed it: five PNGs each (Debian's
# matplotlib), every one a valid PNG of 1200 x 800 px, not blank, with the
# colours of what it must show (the four cameras', the unified skeleton's
# black), and the CSV series behind them; a bad DIR is refused.
cd "$(dirname "$0")/../.."
. tests/lib.sh
. tests/system/web_lib.sh
$DPY -c 'import matplotlib, PIL' 2>/dev/null ||
	skip "Debian's python3-matplotlib / python3-pil missing (make deps installs them)"
in_private_netns "$0"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
CAMS='#e6194b,#3cb44b,#4363d8,#f58231'
printf '[sim]\nwidth = 160\nheight = 120\n' >"$tmp/sim.conf"
"$BIN/mocap-sim" --config "$tmp/sim.conf" --images --frames 150 -o "$tmp/sim.lcmlog" >/dev/null 2>&1
mkdir -p "$tmp/takes"
printf '[mocapd]\nlcm_url = %s\ncamera_images = yes\n[fusion]\nface_detection = 0\n' \
	"$LCM_TEST_URL" >"$tmp/rep.conf"
"$BIN/mocapd" --config "$tmp/rep.conf" --foreground --source "replay:$tmp/sim.lcmlog" \
	--as-fast-as-possible --record "$tmp/takes" 2>"$tmp/rep.log"
take=$(ls "$tmp"/takes/*.lcmlog 2>/dev/null | head -n 1)
check "mocapd recorded a take while replaying the simulator's ($take)" [ -s "$take" ]
for what in sim replay; do
	log=$tmp/sim.lcmlog; [ $what = replay ] && log=$take
	d=$tmp/plots_$what
	"$BIN/mocap-eval" --plot "$d" "$log" >"$tmp/$what.out" 2>"$tmp/$what.err"; rc=$?
	check "$what: mocap-eval --plot exits 0 (got $rc)" [ "$rc" -eq 0 ]
	[ "$rc" -eq 0 ] || sed 's/^/# /' "$tmp/$what.err"
	for f in bone_series mpjpe_series source_series track cameras; do
		n=$(wc -l <"$d/$f.csv" 2>/dev/null || echo 0)
		check "$what: $f.csv has a header and rows ($n lines)" [ "$n" -ge 5 ]
	done
	pc() { # pc NAME COLOURS
		out=$($DPY tests/system/png_check.py 1200 800 "$2" "$d/$1.png" 2>&1); rc=$?
		echo "# $out"
		check "$what: $1.png: valid, 1200x800, not blank, with its colours" [ "$rc" -eq 0 ]
	}
	pc plot_bones "$CAMS,#000000"
	pc plot_sources "$CAMS"
	pc plot_rig "$CAMS,#000000"
	pc plot_xi "$CAMS,#000000"
	if [ $what = sim ]; then
		pc plot_mpjpe "$CAMS,#000000"
	else
		# the replay's take holds no truth: the figure says so
		pc plot_mpjpe -
	fi
done
out=$("$BIN/mocap-eval" --plot /proc/nonexistent/x "$tmp/sim.lcmlog" 2>&1); rc=$?
check "a DIR that cannot be made: exit 1 and the reason ($(grep -m1 /proc/nonexistent <<<"$out"))" \
	bash -c '[ "$1" -eq 1 ] && grep -q "/proc/nonexistent/x:" <<<"$2"' _ "$rc" "$out"
out=$("$BIN/mocap-eval" --plot 2>&1); rc=$?
check "--plot without DIR: exit 2 ($out)" [ "$rc" -eq 2 ]
[ -z "${PLOT_KEEP:-}" ] || cp -r "$tmp"/plots_* "$PLOT_KEEP"/
done_testing
