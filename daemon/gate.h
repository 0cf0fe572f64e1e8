/*
 * gate.h - the plausibility gate at the door: every camera frame, from any
 * source, is checked before sync and fusion see it (issue 13).
 *
 * Time. A frame's utime comes from outside (a capture node, a file). It is
 * checked against the stream's time: the newest capture time accepted from
 * any camera, and the CLOCK_MONOTONIC time it arrived. A frame more than
 * GATE_TIME_JUMP_US (or 4 frame periods, if longer) behind it, or ahead of
 * it by more than that plus the monotonic time since (so a live stream
 * that went silent for a while comes back unchanged, and a replay as fast
 * as possible is judged frame to frame), is refused and counted
 * (GATE_TIME): it is never waited for, and never moves the sync's notion of
 * "newest". If the same
 * camera's next frame continues from the refused one (it advances by less
 * than the jump limit), the jump was a clock step, not a corrupt stamp:
 * from then on that camera's times are mapped onto the stream's
 * (utime + a per-camera offset, saturating arithmetic), continuing one
 * frame period after the last accepted time. So one corrupt stamp costs
 * one frame, a clock step of any size in either direction one frame per
 * camera (one frameset when every camera steps together). The mapped time
 * is written into the frame: sync, fusion and what is published see a time
 * that never jumps.
 *
 * Joints (camera frame, metres). A joint that is not NOT_TRACKED must be
 *   GATE_DEPTH    in front of the sensor within its working range
 *                 (GATE_MIN_DEPTH_M..GATE_MAX_DEPTH_M along +z);
 *   GATE_LATERAL  within a sane lateral extent, |x| and |y| at most
 *                 GATE_LATERAL_SLOPE * z + GATE_LATERAL_MARGIN_M (wider
 *                 than any Kinect's field of view: inferred joints may lie
 *                 outside it);
 *   GATE_SPEED    no faster than a human, GATE_MAX_SPEED_MPS, from where
 *                 the same joint was seen last (at most GATE_SPEED_WINDOW_US
 *                 ago), plus GATE_SPEED_SLACK_M for the trackers' own
 *                 jumps (a limb jumping 20-50 cm, left and right swapped);
 *   GATE_BONE     on bones no longer than GATE_MAX_BONE_M: the joint that
 *                 most of its bones (to joints that passed) condemn.
 * A failing joint becomes NOT_TRACKED, counted per camera and reason. A
 * skeleton that loses more than half its valid joints is dropped whole
 * (every joint NOT_TRACKED, GATE_SKELETON counted once): fusion never sees
 * any of it, and the other cameras go on.
 *
 * Log: the first refusal is logged at once with the camera, joint, value
 * and limit; then at most one line a second, with what was refused since.
 *
 * Memory: gate_create() allocates everything; gate_frame() allocates
 * nothing. One thread (the loop's). Logs through daemon/log.h.
 * Ownership: the caller owns the gate and frees it with gate_destroy().
 */
#ifndef MOCAP_GATE_H
#define MOCAP_GATE_H

#include <stdint.h>

#include "../model/frame.h"

#define GATE_MIN_DEPTH_M 0.2f
#define GATE_MAX_DEPTH_M 8.0f
#define GATE_LATERAL_SLOPE 1.0f
#define GATE_LATERAL_MARGIN_M 1.0f
#define GATE_MAX_SPEED_MPS 10.0f
#define GATE_SPEED_SLACK_M 0.5f
#define GATE_SPEED_WINDOW_US 500000
#define GATE_MAX_BONE_M 1.0f
#define GATE_TIME_JUMP_US 1000000
#define GATE_LOG_PERIOD_US 1000000

enum gate_reason {
	GATE_DEPTH = 0,	/* joints */
	GATE_LATERAL,	/* joints */
	GATE_BONE,	/* joints */
	GATE_SPEED,	/* joints */
	GATE_SKELETON,	/* skeletons dropped whole */
	GATE_TIME,	/* frames refused: utime far from the stream's */
	GATE_NREASONS
};

struct gate_camera_stats {
	int64_t refused[GATE_NREASONS];
	int64_t frames;		/* frames passed (possibly trimmed) */
};

struct gate;

/* ncameras 1..MOCAP_MAX_CAMERAS, period_us > 0; NULL on a bad argument
 * or no memory. */
struct gate *gate_create(int ncameras, int64_t period_us);
void gate_destroy(struct gate *g);	/* accepts NULL */

/*
 * The time check (call before anything reads f->utime, e.g. the tracker):
 * f (arrived at now_mono, CLOCK_MONOTONIC µs) gets its utime mapped onto
 * the stream's time. Returns 0 (pass it on), -ETIME (refused: its time is
 * far from the stream's; counted and logged, do not pass it on), -EINVAL
 * (a camera id outside the rig).
 */
int gate_time(struct gate *g, struct camera_frame *f, int64_t now_mono);

/* The joint checks, in place, on a frame gate_time() passed (after the
 * tracker, so that its skeletons are checked too): implausible joints made
 * NOT_TRACKED, or the whole skeleton. Never fails. */
void gate_joints(struct gate *g, struct camera_frame *f, int64_t now_mono);

/* gate_time(), then gate_joints() if it passed; gate_time()'s result. */
int gate_frame(struct gate *g, struct camera_frame *f, int64_t now_mono);

/* Everything refused since creation, over cameras and reasons. */
int64_t gate_refused(const struct gate *g);

/* 0 with *out, or -EINVAL for a camera outside the rig. */
int gate_camera_stats(const struct gate *g, int camera,
		      struct gate_camera_stats *out);

/* "depth", "lateral", ... ("?" outside the enum). Static text. */
const char *gate_reason_name(int reason);

#endif /* MOCAP_GATE_H */
