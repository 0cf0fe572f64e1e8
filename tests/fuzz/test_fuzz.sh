#!/bin/bash
# test_fuzz.sh - every fuzz target for a short, fixed number of runs over
# its corpus and tests/data/bad-inputs (make fuzz runs them longer).
cd "$(dirname "$0")/../.."
. tests/lib.sh
# Seeds with a stale fingerprint would stop every input at its first 8
# bytes: the committed camera-frame seeds are what our encoder makes now.
out=$("$BUILD/fuzz/mkcorpus" --check tests/fuzz/corpus 2>&1); rc=$?
check "the camera-frame seed corpora are current: $(echo "$out" | tail -n 1)" [ "$rc" -eq 0 ]
for f in "$BUILD"/fuzz/fuzz_*; do
	[ -x "$f" ] || continue
	name=$(basename "$f"); corpus=tests/fuzz/corpus/${name#fuzz_}
	runs=${FUZZ_RUNS:-3000}
	# the tracker's inputs are whole images (about 10 ms each)
	case $name in fuzz_tracker*) runs=${FUZZ_RUNS:-1000} ;; esac
	out=$(FUZZ_RUNS=$runs "$f" "$corpus" "$SHARED_BAD" 2>&1); rc=$?
	check "$name: $(echo "$out" | tail -n 1) (exit $rc)" [ "$rc" -eq 0 ]
done
done_testing
