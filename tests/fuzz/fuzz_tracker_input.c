/*
 * fuzz_tracker_input.c - the tracker's depth input alone (tracker/debug.h
 * tracker_debug_input: everything tracker_step() does before the fit: the
 * frame checked, the working image, floor, background, the people's
 * regions, the actor's chosen and its points collected), with the input of
 * tracker_frames.h, into one tracker kept across inputs (its room and
 * background carry over). The parser of the outside bytes, at 10^7
 * executions in make fuzz (fuzz_tracker.c goes on through the fit, much
 * slower). Seeded with tests/fuzz/corpus/tracker_input (the tracker's
 * seeds) and tests/data/bad-inputs. Under libFuzzer images are binned
 * to 16 x 12 at most (the working image is then the input itself; the
 * per-pixel passes cost ~0.5 ms an input at 160 x 120 under ASan, and
 * 10^7 executions need ~0.4), and the tracker works at its smallest
 * working width (80); make test's replay (gcc) keeps the seeds' sizes,
 * 640 x 480 among them, so the reduction to the working image is
 * replayed there.
 * What must hold, else abort(): the call returns -EINVAL, -ENOMEM or a
 * region -1..15; the actor's points number 0..max_points, every one finite.
 */
#include <errno.h>
#include <math.h>

#include "fuzz.h"
#include "tracker/debug.h"
#include "tracker_frames.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct tracker_config c;
	struct fuzz_frames ff;
	struct tracker *t;

	if (fuzz_frames_decode(data, size, 16, 12, &ff) < 0)
		return 0;
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
	t = fuzz_tracker(&ff, 80, &c);
#else
	t = fuzz_tracker(&ff, 0, &c);
#endif
	for (int i = 0; i < ff.frames; i++) {
		int points = -1, rc;
		float max_abs = NAN;

		fuzz_frames_fill(&ff, i);
		rc = tracker_debug_input(t, &ff.f, &points, &max_abs);
		if (rc != -EINVAL && rc != -ENOMEM && (rc < -1 || rc > 15))
			abort();
		if (rc == -ENOMEM)
			continue;
		if (points < 0 || points > c.max_points || !isfinite(max_abs))
			abort();
	}
	return 0;
}
