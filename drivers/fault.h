/*
 * fault.h - the "faulty:" source: any other source with injected sensor
 * faults, so tests (and demos) can drive "a sensor that disappears and comes
 * back" and "a stalled camera" through the ordinary source interface.
 *
 * URL form:  faulty:KEY=VALUE[,KEY=VALUE...][;INNER_URL]
 * INNER_URL defaults to "sim". Examples:
 *   faulty:lose_camera=2,lose_at=100,lose_frames=60;sim:walk
 *   faulty:stall_camera=1,stall_at=30,stall_frames=30,stall_ms=200;sim
 *
 * Keys (frame numbers count that camera's own frames from the inner source,
 * starting at 0):
 *   lose_camera   camera that disappears, -1 none (default)
 *   lose_at       its first frame that is swallowed (default 100)
 *   lose_frames   frames swallowed; then it comes back (default 60)
 *   stall_camera  camera whose frames arrive late, -1 none (default)
 *   stall_at      its first late frame (default 100)
 *   stall_frames  frames that are late (default 30)
 *   stall_ms      how late, ms of CLOCK_MONOTONIC after they were read from
 *                 the inner source (default 200); at most FAULT_HOLD frames
 *                 are held at once, the rest are dropped and counted
 *
 * While the camera is lost, error() says so; it returns "" again once the
 * camera is back (what a driver does when a sensor is unplugged and
 * replugged). Memory: FAULT_HOLD frame buffers, allocated at open.
 * Error convention: 0 or a negative errno value; `why` names key and value.
 */
#ifndef MOCAP_FAULT_H
#define MOCAP_FAULT_H

#include <stddef.h>
#include <stdint.h>

#include "source.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FAULT_HOLD 8
#define FAULT_INNER_LEN 512

struct fault_options {
	int lose_camera;
	int64_t lose_at, lose_frames;
	int stall_camera;
	int64_t stall_at, stall_frames;
	int64_t stall_ms;
	char inner[FAULT_INNER_LEN];	/* the wrapped source's URL */
};

/* Defaults: no fault, inner "sim". Never fails. */
void fault_options_default(struct fault_options *o);

/*
 * Set one key from text. Returns 0, -ENOENT for an unknown key or -EINVAL
 * with `why` naming key, value and what was expected.
 */
int fault_options_set(struct fault_options *o, const char *key,
		      const char *value, char *why, size_t whylen);

/* Parse the argument of a "faulty:" URL into *o. 0 or -EINVAL with why. */
int fault_options_parse(struct fault_options *o, const char *arg, char *why,
			size_t whylen);

/* Counters of the injected faults, for tests and status. */
struct fault_stats {
	int64_t lost;		/* frames swallowed by lose_* */
	int64_t delayed;	/* frames handed out late by stall_* */
	int64_t hold_dropped;	/* stalled frames dropped: hold ring full */
};

extern const struct source_ops fault_source_ops;

/* impl: the object a fault source's ops receive. Never fails. */
void fault_source_stats(void *impl, struct fault_stats *out);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_FAULT_H */
