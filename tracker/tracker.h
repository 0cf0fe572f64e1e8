/*
 * tracker.h - the plain C face of the C++17 skeleton tracker: one camera's
 * depth (+ colour where present) in, that camera's skeleton out.
 *
 * A Kinect on Linux gives depth and colour but no skeleton (NiTE is closed);
 * the tracker finds the person in the depth and fits an articulated body
 * model to it, so such a camera feeds fusion like any sensor with its own
 * skeleton. Per frame: the working image (a fixed, lower resolution), the
 * floor plane and a background model of the room, the foreground inside the
 * capture volume, connected regions, the actor (the region tracked last; at
 * start the person nearest the optical axis); then a fit of the body model
 * (capsules on a kinematic skeleton) seeded by the last pose and a motion
 * prediction, with automatic initialisation from the silhouette. The body's
 * bone lengths and radii are estimated from the depth in the first seconds
 * and refined during the take. docs/tracker.md describes the method and
 * what was measured.
 *
 * The skeleton it reports follows SKELETON_BODY: the body's own left and
 * right, whichever way it faces (the Kinect SDK instead fits a frontal body
 * even from behind). Joints it cannot see are INFERRED, never passed off as
 * TRACKED; with nobody there every joint is NOT_TRACKED (no ghost).
 *
 * Conventions: functions return 0 or a negative errno value; no exception
 * crosses this header; tracker_create() allocates everything the frame loop
 * will need and tracker_step() allocates nothing.
 *
 * Ownership: the caller owns the tracker and frees it with
 * tracker_destroy(). One tracker serves one camera (it keeps that camera's
 * room and person); frames are borrowed for the call only. A tracker is
 * used by one thread at a time; different trackers may run in different
 * threads.
 */
#ifndef MOCAP_TRACKER_H
#define MOCAP_TRACKER_H

#include <stddef.h>
#include <stdint.h>

#include "../model/frame.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#define TRACKER_API __attribute__((visibility("default")))
#else
#define TRACKER_API
#endif

/* Largest depth image a tracker accepts (Azure Kinect NFOV is 640x576,
 * Kinect v2 512x424; the bound leaves room for 1024x1024 WFOV). */
#define TRACKER_MAX_WIDTH 1024
#define TRACKER_MAX_HEIGHT 1024

struct tracker_config {
	int layout;		/* 20 or 25: the skeleton layout to report */
	int work_width;		/* working image width, pixels (default 160) */
	int max_points;		/* depth points in the fit (default 400) */
	int iterations;		/* fit iterations per frame (default 7) */
	float max_range_m;	/* farthest depth considered (default 5.5) */
	float max_body_range_m;	/* farthest person tracked, m (default 4.5:
				   a Kinect v1 is rated to 4 m) */
	float learn_s;		/* seconds of shape estimation (default 2) */
	int use_colour;		/* 1: face/hair cue from colour (default 1) */
	int min_region_px;	/* smallest person region, working pixels */
};

/* Fill *c with the defaults for `layout` (20 or 25). Never fails. */
TRACKER_API void tracker_config_default(struct tracker_config *c, int layout);

/*
 * Set one [tracker] option from its configuration text. Returns 0, -ENOENT
 * for an unknown key, -EINVAL with `why` saying what was expected.
 */
TRACKER_API int tracker_config_set(struct tracker_config *c, const char *key,
				   const char *value, char *why,
				   size_t whylen);

/* Validate the whole configuration. 0 or -EINVAL with `why`. */
TRACKER_API int tracker_config_check(const struct tracker_config *c,
				     char *why, size_t whylen);

/*
 * Create a tracker. Returns NULL with a message in err on failure (bad
 * configuration, out of memory). Everything tracker_step() needs is
 * allocated here.
 */
TRACKER_API struct tracker *tracker_create(const struct tracker_config *c,
					   char *err, size_t errlen);
TRACKER_API void tracker_destroy(struct tracker *t);	/* accepts NULL */

/* What the tracker is doing (tracker_report.state). */
enum tracker_state {
	TRACKER_SEARCHING = 0,	/* nobody in view: every joint NOT_TRACKED */
	TRACKER_ACQUIRING = 1,	/* a person found, the first fit under way */
	TRACKER_TRACKING = 2,	/* the person is tracked */
};

/* What the tracker did with the last frame, for status, logs and tests. */
struct tracker_report {
	int state;		/* enum tracker_state */
	int acquisitions;	/* people acquired since create */
	int losses;		/* tracks lost since create */
	float residual_m;	/* robust mean distance of points to the model */
	int points;		/* depth points in the fit */
	int inliers;		/* ... explained by the model (within 10 cm) */
	int silhouette_misses;	/* model samples where the camera sees past */
	float colour_cue;	/* +1 face seen .. -1 back of the head; -9 none */
	int region_px;		/* working pixels of the actor's region */
	int others;		/* other person-like regions (bystanders) */
	float height_m;		/* the body model's stature estimate */
	float facing_deg;	/* body forward vs the direction to the camera:
				   0 faces it, 180 its back; -1 unknown */
	int floor_known;	/* 1: floor plane found */
	float floor[4];		/* n.p + d = 0 in the camera frame, n up */
	int64_t cost_us;	/* thread CPU time of the last step */
};

/*
 * Track one frame. `in` must have depth (in->depth non-NULL, in->k the
 * intrinsics, width x height within the TRACKER_MAX bounds); colour is
 * used when present. *out receives the camera's skeleton in the camera
 * frame, layout = the configured layout, convention SKELETON_BODY, every
 * joint NOT_TRACKED when no person is tracked. `out` may be &in->skel.
 * *rep (may be NULL) says what happened. Returns 0, or -EINVAL for a frame
 * without depth, of a size beyond the bounds, or with intrinsics no
 * sensor has (focal lengths not finite and positive, or beyond 10^5 px)
 * (then *out is a skeleton with every joint NOT_TRACKED). Never allocates.
 */
TRACKER_API int tracker_step(struct tracker *t, const struct camera_frame *in,
			     struct skeleton *out, struct tracker_report *rep);

/* Forget the room and the person (a camera was moved or replaced). */
TRACKER_API void tracker_reset(struct tracker *t);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_TRACKER_H */
