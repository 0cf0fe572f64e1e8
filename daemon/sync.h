/*
 * sync.h - camera frames grouped into framesets by capture time.
 *
 * Framesets fall on a grid of instants one frame period apart. Each
 * camera has a phase, where on the grid its frames fall (measured from its
 * stamps and followed as its clock drifts), and a frameset at instant T
 * takes from each camera its frame within half a period of T + phase:
 * free-running sensors, sampling anywhere in the period, meet in one
 * frameset, and jitter never flips a camera to the next one. The grid
 * centres itself among the phases (the least any camera's skeleton has to
 * be moved to T: fusion/align.h); the frameset's utime is T. A frameset is
 * complete when every camera has either given its frame or shown it has
 * none (a newer frame came, or the deadline passed: in wall time since the
 * first frame of T arrived, or in capture time, whichever comes first), so
 * one slow or lost camera never stalls the stream. Frames for an instant
 * already given out are late and dropped (a camera whose clock runs fast
 * loses its extra frame so); a camera's ring overflowing drops its oldest
 * frame. Both are counted per camera.
 *
 * All frame buffers are allocated by sync_create(). Frames handed out in a
 * frameset stay valid until the next sync_pop() or sync_push(). One thread.
 */
#ifndef MOCAP_SYNC_H
#define MOCAP_SYNC_H

#include <stddef.h>
#include <stdint.h>

#include "../drivers/source.h"

struct sync;

struct sync_camera_stats {
	int64_t frames;		/* frames accepted */
	int64_t late;		/* dropped: older than the last frameset */
	int64_t overflow;	/* dropped: ring full */
	int64_t missing;	/* framesets completed without this camera */
	int64_t last_mono;	/* arrival of the last frame, µs, 0 none */
};

/*
 * ncameras: cameras in the rig; period_us: nominal frame period;
 * deadline_us: longest a frameset waits; depth_cap/colour_cap: image
 * capacity per buffer in samples/bytes (0 for skeleton-only).
 * Returns NULL on a bad argument or no memory.
 */
struct sync *sync_create(int ncameras, int64_t period_us, int64_t deadline_us,
			 size_t depth_cap, size_t colour_cap);
void sync_destroy(struct sync *s);	/* accepts NULL */

/* The buffer the next frame is to be read into (owned by sync). */
struct frame_buf *sync_slot(struct sync *s);

/*
 * Take the frame just read into sync_slot(), which arrived at now_mono.
 * Returns 0, -EINVAL for a camera id outside the rig (dropped), -ESTALE
 * for a late frame (dropped).
 */
int sync_push(struct sync *s, int64_t now_mono);

/*
 * Complete the oldest frameset if it can be (flush: the source has ended,
 * complete whatever is pending). Returns 1 with *out filled, 0 if none is
 * complete yet.
 */
int sync_pop(struct sync *s, int64_t now_mono, int flush,
	     struct frameset *out);

/* Change the deadline (deadline_us > 0; a reload). 0 or -EINVAL. */
int sync_set_deadline(struct sync *s, int64_t deadline_us);

/* When the pending frameset's wall-time deadline falls, µs, -1 none. */
int64_t sync_deadline(const struct sync *s);

int sync_camera_stats(const struct sync *s, int camera,
		      struct sync_camera_stats *out);

#endif /* MOCAP_SYNC_H */
