#!/bin/bash
# fuzz.sh - make fuzz: every libFuzzer target under $BUILD/fuzz, one at a
# time at nice 19 (the machine is shared), FUZZ_EXECS executions each
# (default 10^7), ASan+UBSan on, seeded with tests/fuzz/corpus/<target> and
# tests/data/bad-inputs. New inputs go to $BUILD/fuzz-out/<target> (not the
# committed corpus: `-merge=1` them in by hand when worth keeping); a crash
# leaves its reproducer there (crash-*) and fails the run. The last line
# per target: executions, execs/s, edges (cov) and features (ft).
# FUZZ_SECS=N caps each target's time as well (-max_total_time): the run
# then says how many executions it reached, short of FUZZ_EXECS. The whole
# tracker step (fuzz_tracker: a body fit per input, tens of executions a
# second) is capped at FUZZ_TRACKER_SECS (1800) unless FUZZ_SECS is set;
# its depth input alone (fuzz_tracker_input) goes to FUZZ_EXECS.
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build/libfuzzer}
EXECS=${FUZZ_EXECS:-10000000}
BAD=${SHARED_BAD:-/work/shared/bad-inputs}
[ -d "$BAD" ] || BAD=tests/data/bad-inputs
fail=0
for f in "$BUILD"/fuzz/fuzz_*; do
	[ -x "$f" ] || continue
	name=$(basename "$f"); t=${name#fuzz_}
	[ -n "$FUZZ_ONLY" ] && [ "$FUZZ_ONLY" != "$t" ] && continue
	out=$BUILD/fuzz-out/$t; mkdir -p "$out"
	seeds=tests/fuzz/corpus/$t
	start=$(date +%s)
	cap=$FUZZ_SECS
	[ "$name" = fuzz_tracker ] && cap=${FUZZ_SECS:-${FUZZ_TRACKER_SECS:-1800}}
	nice -n 19 "$f" -runs="$EXECS" ${cap:+-max_total_time=$cap} \
		-print_final_stats=1 \
		-rss_limit_mb=4096 -artifact_prefix="$out/" "$out" \
		$( [ -d "$seeds" ] && echo "$seeds" ) \
		$( [ -d "$BAD" ] && echo "$BAD" ) >"$out.log" 2>&1
	rc=$?
	secs=$(( $(date +%s) - start ))
	execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out.log")
	speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$out.log")
	cov=$(grep -o 'cov: [0-9]*' "$out.log" | tail -n 1)
	ft=$(grep -o 'ft: [0-9]*' "$out.log" | tail -n 1)
	short=""
	[ "$rc" -eq 0 ] && [ "${execs:-0}" -lt "$EXECS" ] && short=" (SHORT of $EXECS: time cap)"
	echo "$name: exit $rc, ${execs:-?} executions$short in ${secs} s (${speed:-?} execs/s), $cov, $ft"
	[ "$rc" -eq 0 ] || { fail=1; ls "$out"/crash-* "$out"/leak-* "$out"/timeout-* 2>/dev/null; }
done
exit $fail
