// debug.h - what the tracker saw and decided in its last step, for the
// tracker's own tests and development tools (not part of the C API).
#ifndef MOCAP_TRACKER_DEBUG_H
#define MOCAP_TRACKER_DEBUG_H

#include "tracker.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The geodesic ends found in the last frame (camera frame) and, for each,
 * the model point it was matched to (-1 none). Returns their count. */
TRACKER_API int tracker_debug_ends(const struct tracker *t, float (*pos)[3],
				   int *matched, int max);

/* The fit energy of the tracker's pose in the last frame (*mine) and of the
 * model posed on `truth` (camera frame) by fitting its joints (*theirs):
 * tells a search failure (theirs < mine) from an energy that prefers the
 * wrong pose. 0, or -EINVAL before a person is tracked. */
TRACKER_API int tracker_debug_energy(struct tracker *t,
				     const struct skeleton *truth,
				     float *mine, float *theirs);

/* The tracker's depth input alone, everything tracker_step() does before
 * the fit (the frame checked, the working image, floor, background, the
 * people's regions, the actor's chosen and its points collected), for the
 * input's fuzz target: the fit costs too much for 10^7 executions. Returns
 * the actor's region (-1 none) or what tracker_step() would (-EINVAL,
 * -ENOMEM); *points: the actor's points collected, *max_abs: the largest
 * |coordinate| among them (INFINITY if one is not finite). */
TRACKER_API int tracker_debug_input(struct tracker *t,
				    const struct camera_frame *in,
				    int *points, float *max_abs);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_TRACKER_DEBUG_H */
