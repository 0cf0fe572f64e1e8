#!/bin/bash
# test_fuzz.sh - every fuzz target for a short, fixed number of runs over
# its corpus and tests/data/bad-inputs (make fuzz runs them longer).
cd "$(dirname "$0")/../.."
. tests/lib.sh
for f in "$BUILD"/fuzz/fuzz_*; do
	[ -x "$f" ] || continue
	name=$(basename "$f"); corpus=tests/fuzz/corpus/${name#fuzz_}
	out=$(FUZZ_RUNS=${FUZZ_RUNS:-3000} "$f" "$corpus" "$SHARED_BAD" 2>&1); rc=$?
	check "$name: $(echo "$out" | tail -n 1) (exit $rc)" [ "$rc" -eq 0 ]
done
done_testing
