/*
 * tracking.h - the tracker stage of the frame loop: one skeleton tracker
 * (tracker/tracker.h) per camera, run on each camera frame right after the
 * source read and before sync, into the frame in place, so that every
 * later stage — the MOCAP_CAMERA frames published, takes, fusion — sees
 * the tracker's skeleton. On a capture node it runs before the frame is
 * published, so several PCs share the cost.
 *
 * Which frames ([tracker] enable, daemon/conf.h):
 *   auto  every frame that brings no skeleton (skel.layout 0);
 *   yes   every frame, replacing the sensor's skeleton;
 *   (no: the loop makes no tracking object at all.)
 * A frame without depth is left as it came (nothing to track) and counted.
 * On a capture node only the cameras it publishes (capture_cameras) are
 * tracked. The skeleton it writes has the rig's layout, convention
 * SKELETON_BODY, the tracker's confidence and per-joint conf; every joint
 * NOT_TRACKED while nobody is tracked.
 *
 * Log lines (daemon/log.h): once per camera when the tracker first runs on
 * it; when a camera's tracker acquires a person and when it loses one, at
 * most one line per camera every TRACKING_LOG_US (what was not said is
 * counted in the next line, or in a line of its own from tracking_tick()
 * once the camera is quiet).
 *
 * Memory: tracking_create() makes every tracker (one per camera in the
 * rig) and everything the stage uses; tracking_frame() allocates nothing.
 * A reload makes new trackers (tracking_prepare(), may allocate; not on
 * the frame path) and swaps them in (tracking_commit()).
 *
 * Ownership: the caller owns the object (tracking_destroy()). `conf` is
 * borrowed: the loop's running configuration, read on every frame (role,
 * capture_cameras, enable) and so valid for the object's lifetime. One
 * thread (the loop's).
 */
#ifndef MOCAP_TRACKING_H
#define MOCAP_TRACKING_H

#include <stddef.h>
#include <stdint.h>

#include "conf.h"

#define TRACKING_LOG_US 5000000	/* a camera's acquired/lost lines, at most */

struct tracking;

/* What one camera's tracker did, for status. */
struct tracking_camera {
	int state;		/* enum tracker_state of its last frame; -1
				   while it has run on none */
	float confidence;	/* its last skeleton's, 0..1 */
	float cost_ms;		/* mean CPU time per frame since the last
				   read with `reset` (0 if none) */
	float cost_max_ms;	/* ... and the largest */
	int64_t frames;		/* frames tracked since start */
	int64_t no_depth;	/* frames it could not track: no depth */
	int64_t errors;		/* frames the tracker refused or failed */
	int acquisitions;	/* people acquired since start */
	int losses;		/* tracks lost since start */
};

/*
 * Make one tracker per camera (ncameras, the rig's) with c->tracker.
 * NULL with err on failure (out of memory, a bad configuration).
 */
struct tracking *tracking_create(const struct conf *c, int ncameras,
				 char *err, size_t errlen);
void tracking_destroy(struct tracking *t);	/* accepts NULL */

/*
 * Run the stage on one frame just read (now_mono: CLOCK_MONOTONIC µs, for
 * the log's rate limit). Returns 1 if the tracker wrote the frame's
 * skeleton, 0 if the frame was left as it came. Never allocates.
 */
int tracking_frame(struct tracking *t, struct camera_frame *f,
		   int64_t now_mono);

/* Say what rate-limited lines held back, once a camera is quiet. */
void tracking_tick(struct tracking *t, int64_t now_mono);

/*
 * Reload, in two steps: tracking_prepare() makes new trackers with cfg
 * (all or none: -ENOMEM with why), tracking_commit() swaps them in (each
 * camera starts over: it forgets its room and person), tracking_abort()
 * drops them. Not on the frame path: prepare allocates.
 */
int tracking_prepare(struct tracking *t, const struct tracker_config *cfg,
		     char *why, size_t whylen);
void tracking_commit(struct tracking *t);
void tracking_abort(struct tracking *t);

/*
 * Camera `camera`'s state into *out; reset: start the cost statistics
 * over. 0, or -EINVAL for a camera outside the rig.
 */
int tracking_get_camera(struct tracking *t, int camera,
			struct tracking_camera *out, int reset);

#endif /* MOCAP_TRACKING_H */
