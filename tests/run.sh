#!/bin/bash
# run.sh - the one test runner. Runs every test program under build/tests
# and every tests/*/test_*.sh, and prints one summary line:
# "N passed, N failed" (", N skipped" when any test could not run here).
# Exits non-zero on any failure, on a test that printed no summary, or
# when nothing ran.
set -u
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
export BUILD BIN=$BUILD/bin
filter=${1:-}
total_p=0; total_f=0; total_s=0; broken=0; ran=0
logdir=$BUILD/test-logs
mkdir -p "$logdir"
tests=$( (find "$BUILD/tests" -type f -name 'test_*' -perm -u+x 2>/dev/null;
	  find tests -type f -name 'test_*.sh' 2>/dev/null) | sort)
for t in $tests; do
	name=${t#"$BUILD/"}; name=${name%.sh}
	[ -n "$filter" ] && case "$name" in *"$filter"*) ;; *) continue ;; esac
	log=$logdir/$(echo "$name" | tr / _).log
	start=$(date +%s)
	if [ "${t%.sh}" != "$t" ]; then
		timeout 600 bash "$t" >"$log" 2>&1; rc=$?
	else
		timeout 600 "$t" >"$log" 2>&1; rc=$?
	fi
	secs=$(( $(date +%s) - start ))
	ran=$((ran + 1))
	line=$(grep -E '^[0-9]+ passed, [0-9]+ failed' "$log" | tail -n 1)
	p=$(echo "$line" | sed -n 's/^\([0-9]*\) passed.*/\1/p'); p=${p:-0}
	f=$(echo "$line" | sed -n 's/.* \([0-9]*\) failed.*/\1/p'); f=${f:-0}
	if [ "$rc" -eq 77 ]; then
		total_s=$((total_s + 1))
		printf '%-44s SKIPPED %s\n' "$name" "$(grep -m1 '^SKIP' "$log")"
		continue
	fi
	total_p=$((total_p + p)); total_f=$((total_f + f))
	if [ -z "$line" ] || { [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; }; then
		broken=$((broken + 1)); total_f=$((total_f + 1))
		printf '%-44s BROKEN (exit %d, no clean summary) %ds\n' "$name" "$rc" "$secs"
		tail -n 20 "$log" | sed 's/^/    /'
	elif [ "$f" -gt 0 ]; then
		printf '%-44s %d passed, %d FAILED %ds\n' "$name" "$p" "$f" "$secs"
		grep -E '^FAIL' "$log" | head -n 20 | sed 's/^/    /'
	else
		printf '%-44s %d passed %ds\n' "$name" "$p" "$secs"
	fi
done
if [ "$ran" -eq 0 ]; then echo "no tests found"; echo "0 passed, 1 failed"; exit 1; fi
if [ "$total_s" -gt 0 ]; then
	echo "$total_p passed, $total_f failed, $total_s skipped"
else
	echo "$total_p passed, $total_f failed"
fi
[ "$total_f" -eq 0 ]
