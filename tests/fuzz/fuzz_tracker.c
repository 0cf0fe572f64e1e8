/*
 * fuzz_tracker.c - the tracker's input (tracker/tracker.h) through the
 * whole step, fit included: arbitrary depth and colour bytes, image sizes
 * within and beyond its bounds, and any bit pattern for the intrinsics
 * (NaN, infinities, 0, negative), into one tracker kept across inputs (so
 * its room, person and fit carry over, as in the daemon). The input format
 * is tracker_frames.h's. Seeded with tests/fuzz/corpus/tracker (made by
 * mkcorpus.c: person-shaped scenes at the sensors' sizes, raw depth, sizes
 * beyond the bounds, NaN focal lengths) and tests/data/bad-inputs.
 * A fit costs ~10 ms under ASan even on small frames, so this target runs
 * far fewer than 10^7 executions in make fuzz (a time cap; said in its
 * line); fuzz_tracker_input.c takes the depth input alone to 10^7.
 * What must hold, else abort(): tracker_step() returns 0, -EINVAL or
 * -ENOMEM; its skeleton has the configured layout and the body's
 * convention, a confidence in 0..1, joint states 0..2, finite positions
 * for every joint not NOT_TRACKED; its report's state is 0..2.
 */
#include <errno.h>
#include <math.h>

#include "fuzz.h"
#include "tracker_frames.h"

static void check(int rc, const struct skeleton *s,
		  const struct tracker_report *rep, int layout)
{
	if (rc != 0 && rc != -EINVAL && rc != -ENOMEM)
		abort();
	if (s->layout != layout || s->convention != SKELETON_BODY ||
	    !(s->confidence >= 0.0f && s->confidence <= 1.0f))
		abort();
	for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
		const struct joint_sample *js = &s->joint[j];

		if (js->state < JOINT_NOT_TRACKED || js->state > JOINT_TRACKED)
			abort();
		if (js->state != JOINT_NOT_TRACKED &&
		    (!isfinite(js->pos[0]) || !isfinite(js->pos[1]) ||
		     !isfinite(js->pos[2]) || !(js->conf >= 0.0f &&
						js->conf <= 1.0f)))
			abort();
	}
	if (rep->state < TRACKER_SEARCHING || rep->state > TRACKER_TRACKING)
		abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct tracker_config c;
	struct fuzz_frames ff;
	struct tracker *t;

	if (fuzz_frames_decode(data, size, 160, 120, &ff) < 0)
		return 0;
	t = fuzz_tracker(&ff, 0, &c);
	for (int i = 0; i < ff.frames; i++) {
		struct skeleton out;
		struct tracker_report rep;
		int rc;

		fuzz_frames_fill(&ff, i);
		memset(&out, 0x5a, sizeof(out));
		rc = tracker_step(t, &ff.f, &out, &rep);
		check(rc, &out, &rep, c.layout);
	}
	return 0;
}
