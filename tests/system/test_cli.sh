#!/bin/bash
# test_cli.sh - mocapd's command line: --check-config, exit codes, errors
# that name the file, line, key and value.
cd "$(dirname "$0")/../.."
. tests/lib.sh
tmp=$(mktemp -d)
out=$("$BIN/mocapd" --check-config --config etc/mocapd.conf 2>&1); rc=$?
check "--check-config on the shipped config prints 'configuration OK'" \
	[ "$rc" -eq 0 -a "$out" = "configuration OK" ]
printf '[mocapd]\nsource = sim\nrealtime = perhaps\n' >"$tmp/bad.conf"
out=$("$BIN/mocapd" --check-config --config "$tmp/bad.conf" 2>&1); rc=$?
check "a bad config exits 2" [ "$rc" -eq 2 ]
check "the error names file, line, key, value, expectation: $out" \
	bash -c '[[ "$0" == *"bad.conf:3:"*"realtime = '"'"'perhaps'"'"'"*"expected yes or no"* ]]' "$out"
out=$("$BIN/mocapd" --config "$tmp/bad.conf" --foreground 2>&1); rc=$?
check "starting with a bad config exits 2 too" [ "$rc" -eq 2 ]
out=$("$BIN/mocapd" --check-config --config "$tmp/missing.conf" 2>&1); rc=$?
check "a missing --config file exits 2 naming it" \
	bash -c '[ "$1" -eq 2 ] && [[ "$0" == *missing.conf* ]]' "$out" "$rc"
out=$("$BIN/mocapd" --check-config --config etc/mocapd.conf --duration never 2>&1); rc=$?
check "a bad --duration exits 2 naming the flag: $out" \
	bash -c '[ "$1" -eq 2 ] && [[ "$0" == *"--duration"*never* ]]' "$out" "$rc"
out=$("$BIN/mocapd" --check-config --config etc/mocapd.conf --source tape:x 2>&1); rc=$?
check "an unknown source scheme exits 2: $out" [ "$rc" -eq 2 ]
"$BIN/mocapd" --no-such-flag >/dev/null 2>&1; rc=$?
check "an unknown flag exits 2" [ "$rc" -eq 2 ]
"$BIN/mocapd" --help | grep -q -- '--check-config'
check "--help lists the flags" [ "$?" -eq 0 ]
# The tools' own command lines.
"$BIN/mocap-watch" --help >"$tmp/w.txt" 2>&1; rc=$?
check "mocap-watch --help: usage on stdout, exit 0 ($rc)" \
	bash -c '[ "$0" -eq 0 ] && grep -q -- "--duration" "$1"' "$rc" "$tmp/w.txt"
"$BIN/mocap-watch" --no-such-flag >/dev/null 2>&1; rc=$?
check "mocap-watch with an unknown flag exits 2 ($rc)" [ "$rc" -eq 2 ]
"$BIN/mocap-watch" --duration soon >/dev/null 2>"$tmp/w.txt"; rc=$?
check "mocap-watch --duration soon: exit 2 naming it ($rc)" \
	bash -c '[ "$0" -eq 2 ] && grep -q "duration .soon" "$1"' "$rc" "$tmp/w.txt"
# An exception inside the C++ core (OpenCV cannot parse a cascade) stops
# at fusion.h: the daemon logs it and exits 1, it does not abort.
mkdir "$tmp/cascades"
head -c 3000 /usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml \
	>"$tmp/cascades/haarcascade_frontalface_alt2.xml"
cp /usr/share/opencv4/haarcascades/haarcascade_profileface.xml "$tmp/cascades/"
printf '[mocapd]\nsource = sim\nlcm_url = memq://\n[fusion]\ncascade_dir = %s\n' \
	"$tmp/cascades" >"$tmp/cascade.conf"
out=$("$BIN/mocapd" --config "$tmp/cascade.conf" --foreground --duration 1 2>&1); rc=$?
check "a corrupt cascade file: exit 1 with OpenCV's error logged, no abort (rc $rc): $(echo "$out" | grep -m1 OpenCV)" \
	bash -c '[ "$1" -eq 1 ] && [[ "$0" == *"fusion_create: OpenCV"*"Parsing error"*"frontalface_alt2.xml"* ]]' "$out" "$rc"
rm -rf "$tmp"
done_testing
