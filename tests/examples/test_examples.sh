#!/bin/bash
# test_examples.sh - the examples/ run against a real mocapd on the
# simulated rig (private multicast namespace):
#  - examples/python/listen_pose.py (LCM's Python client): 30 poses, the
#    pose's own forward kinematics on the skeleton's tracked left hand;
#  - examples/blender/vmc_live.py in headless Blender, fed by one mocap-vmc:
#    60 VMC bundles drive its armature; every bone's evaluated world
#    rotation read back from Blender equals pose_t's (1e-3);
#  - examples/godot/headless_check.gd in Godot 3 headless (godot3-server),
#    fed by a second mocap-vmc: 60 bundles decoded by the GDScript
#    receiver, its local rotations equal to pose_t's (1e-4).
#  - examples/unity/: Unity itself cannot run here (not packaged for Debian,
#    and nothing may be downloaded), so its receiver's parser, plain C#
#    (VmcParser.cs), is compiled with Mono's mcs and run (VmcCheck.cs) on a
#    third mocap-vmc's stream: 60 bundles, rotations = pose_t's (1e-4);
#    MocapVmcReceiver.cs (the MonoBehaviour) is documented, not run.
cd "$(dirname "$0")/../.."
. tests/lib.sh
need_python_lcm
in_private_netns "$0"
URL=$LCM_TEST_URL
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$tmp"' EXIT

# Python over LCM.
"$BIN/mocapd" --foreground --source sim:walk --lcm-url "$URL" --duration 20 2>"$tmp/d1.log" &
d1=$!
timeout 20 python3 examples/python/listen_pose.py --url "$URL" --count 30 >"$tmp/py.out" 2>&1
prc=$?
kill -TERM $d1; wait $d1
head -3 "$tmp/py.out" | sed 's/^/# /'
check "python example: 30 poses over LCM, the hand's FK equal to the skeleton where tracked (exit $prc)" \
	awk -v rc=$prc '/^frame/ { n++; if ($17 == 2) { t++; for (i = 0; i < 3; i++) { d = $(9 + i) - $(13 + i); if (d > 0.002 || d < -0.002) bad++ } } }
	     END { exit !(rc == 0 && n == 30 && t > 0 && !bad) }' "$tmp/py.out"

have_blender=1; have_godot=1
command -v blender >/dev/null || have_blender=0
command -v godot3-server >/dev/null || have_godot=0
if [ $have_blender = 1 ]; then
	blender -b --factory-startup --python examples/blender/vmc_live.py -- --port 39541 \
		--frames 60 --out "$tmp/blender.txt" >"$tmp/blender.log" 2>&1 &
	bl=$!
	for _ in $(seq 120); do grep -q 'vmc_live: listening' "$tmp/blender.log" && break; sleep 0.25; done
fi
if [ $have_godot = 1 ]; then
	# (stderr apart: Godot's locale complaints could split a FRAME line)
	# (run from $tmp: with no project Godot writes logs/ into its working
	# directory)
	(cd "$tmp" && LC_ALL=C.UTF-8 VMC_PORT=39542 VMC_FRAMES=60 VMC_TIMEOUT_S=25 exec timeout 60 \
		godot3-server --no-window -s "$OLDPWD/examples/godot/headless_check.gd" \
		>"$tmp/godot.txt" 2>"$tmp/godot.err") &
	gd=$!
fi
have_mono=1
command -v mcs >/dev/null && command -v mono >/dev/null || have_mono=0
if [ $have_mono = 1 ]; then
	mcs -warnaserror -out:"$tmp/vmccheck.exe" examples/unity/VmcParser.cs examples/unity/VmcCheck.cs \
		>"$tmp/mcs.log" 2>&1; mcsrc=$?
	timeout 60 mono "$tmp/vmccheck.exe" 39543 60 >"$tmp/mono.txt" 2>"$tmp/mono.err" &
	mo=$!
fi
# (paced by the clients: each ends after its 60 bundles; a loaded machine
# only makes the stream slower)
python3 tests/examples/pose_listen.py "$URL" 40 "$tmp/poses.jsonl" "$tmp/stop" &
pl=$!
"$BIN/mocap-vmc" --lcm-url "$URL" --to 127.0.0.1:39541 --quiet 2>"$tmp/v1.log" &
v1=$!
"$BIN/mocap-vmc" --lcm-url "$URL" --to 127.0.0.1:39542 --quiet 2>"$tmp/v2.log" &
v2=$!
"$BIN/mocap-vmc" --lcm-url "$URL" --to 127.0.0.1:39543 --quiet 2>"$tmp/v3.log" &
v3=$!
sleep 1.5
"$BIN/mocapd" --foreground --source sim:walk --lcm-url "$URL" --duration 40 2>"$tmp/d2.log" &
d2=$!
[ $have_blender = 1 ] && { wait $bl; brc=$?; }
[ $have_godot = 1 ] && { wait $gd; grc=$?; }
[ $have_mono = 1 ] && { wait $mo; morc=$?; }
sleep 0.3
touch "$tmp/stop"
wait $pl
kill -TERM $v1 $v2 $v3 $d2
wait $v1 $v2 $v3 $d2
if [ $have_blender = 1 ]; then
	grep 'vmc_live:' "$tmp/blender.log" | sed 's/^/# /'
	m=$(python3 tests/examples/match.py "$tmp/poses.jsonl" "$tmp/blender.txt" global 1e-3); mrc=$?
	check "Blender example: 60 VMC frames drive the armature, each bone's world rotation equal to pose_t's (exit $brc; $m)" \
		sh -c "[ $brc -eq 0 ] && [ $mrc -eq 0 ] && echo '$m' | grep -q 'frames=60 '"
else
	echo "# blender missing: the Blender example not run (make deps installs it)"
	check "Blender example: blender installed (make deps)" false
fi
if [ $have_godot = 1 ]; then
	grep -E 'DONE' "$tmp/godot.txt" | sed 's/^/# /'
	grep -E 'ERROR' "$tmp/godot.err" | grep -v locale | head -3 | sed 's/^/# /'
	m=$(python3 tests/examples/match.py "$tmp/poses.jsonl" "$tmp/godot.txt" local 1e-4); mrc=$?
	check "Godot 3 example (headless): 60 bundles decoded by GDScript, local rotations equal to pose_t's (exit $grc; $m)" \
		sh -c "[ $grc -eq 0 ] && [ $mrc -eq 0 ] && grep -q 'DONE bundles=60 errors=0' '$tmp/godot.txt' && echo '$m' | grep -q 'frames=60 '"
else
	echo "# godot3-server missing: the Godot example not run (make deps installs it)"
	check "Godot example: godot3-server installed (make deps)" false
fi
if [ $have_mono = 1 ]; then
	m=$(python3 tests/examples/match.py "$tmp/poses.jsonl" "$tmp/mono.txt" local 1e-4); mrc=$?
	check "Unity example's C# parser (Mono, mcs -warnaserror $mcsrc): 60 bundles, local rotations equal to pose_t's (exit $morc; $m)" \
		sh -c "[ $mcsrc -eq 0 ] && [ $morc -eq 0 ] && [ $mrc -eq 0 ] && grep -q 'DONE bundles=60 errors=0' '$tmp/mono.txt'"
else
	check "Unity example's C# parser: mono-mcs installed (make deps)" false
fi
done_testing
