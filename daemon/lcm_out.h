/*
 * lcm_out.h - everything mocapd publishes, encoded into buffers it owns.
 *
 * The generated <type>_publish() mallocs on every call: here each message
 * is encoded with <type>_encode() into a buffer sized at open from the
 * type's bound, then handed to lcm_publish(). A tap (the recorder) sees
 * every message, including camera frames that are recorded but not
 * published. Channels: MOCAP_SKELETON, MOCAP_POSE, MOCAP_CAMERA, MOCAP_TRUTH,
 * MOCAP_STATUS, MOCAP_TRIGGER, MOCAP_CALIBRATION (docs/lcm.md).
 *
 * Ownership: lcm_out_open() returns an object freed by lcm_out_close(); it
 * owns its lcm_t. Used from the loop's thread only.
 */
#ifndef MOCAP_LCM_OUT_H
#define MOCAP_LCM_OUT_H

#include <stddef.h>
#include <stdint.h>

#include <lcm/lcm.h>

#include "../model/frame.h"
#include "../model/pose.h"

#include "mocap_calibration_t.h"
#include "mocap_status_t.h"
#include "mocap_trigger_t.h"

#define CH_SKELETON "MOCAP_SKELETON"
#define CH_CAMERA "MOCAP_CAMERA"
#define CH_TRUTH "MOCAP_TRUTH"
#define CH_POSE "MOCAP_POSE"
#define CH_STATUS "MOCAP_STATUS"
#define CH_TRIGGER "MOCAP_TRIGGER"
#define CH_CALIBRATION "MOCAP_CALIBRATION"

/* Called with every encoded message; must not block or keep `data`. */
typedef void (*lcm_out_tap_fn)(void *ctx, const char *channel,
			       int64_t utime, const void *data, size_t len);

struct lcm_out;

/* What lcm_out_open() is to do with camera frames. */
enum lcm_out_flags {
	LCM_OUT_PUBLISH_CAMERA = 1,	/* publish MOCAP_CAMERA frames */
	LCM_OUT_IMAGES = 2,		/* with depth and colour images */
	LCM_OUT_LZ4 = 4,		/* LZ4-compressed */
	LCM_OUT_PATCHES = 8,		/* with depth patches at the joints */
};

/*
 * Open LCM at url; flags (enum lcm_out_flags) say what camera frames carry
 * (published, and tapped into takes). Returns NULL with a message in err.
 */
struct lcm_out *lcm_out_open(const char *url, int flags, char *err,
			     size_t errlen);
void lcm_out_close(struct lcm_out *o);

/* The lcm_t, for subscriptions and its fd (borrowed). */
lcm_t *lcm_out_lcm(struct lcm_out *o);

void lcm_out_set_tap(struct lcm_out *o, lcm_out_tap_fn fn, void *ctx);

/* Publish camera frames or not (LCM_OUT_PUBLISH_CAMERA; a reload). What
 * they carry, set at open, does not change. Never fails. */
void lcm_out_set_publish_camera(struct lcm_out *o, int on);

/*
 * Publish camera frames on MOCAP_CAMERA/<node> (NULL or "": MOCAP_CAMERA),
 * so that a fusion node counts this sender's drops apart from the others
 * (drivers/lcm_source.h). Takes keep MOCAP_CAMERA. 0 or -ENAMETOOLONG.
 */
int lcm_out_set_node(struct lcm_out *o, const char *node);

/* Each returns 0 or a negative errno value (the message is dropped). */
int lcm_out_skeleton(struct lcm_out *o, const struct unified_skeleton *u);
int lcm_out_pose(struct lcm_out *o, const struct body_pose *p);
int lcm_out_truth(struct lcm_out *o, const struct skeleton *s, int64_t utime,
		  int64_t frame);
int lcm_out_camera(struct lcm_out *o, const struct camera_frame *f);
int lcm_out_status(struct lcm_out *o, const mocap_status_t *s);
int lcm_out_trigger(struct lcm_out *o, const mocap_trigger_t *t);
int lcm_out_calibration(struct lcm_out *o, const mocap_calibration_t *c);

/* Messages published and failures since open. */
int64_t lcm_out_published(const struct lcm_out *o);
int64_t lcm_out_errors(const struct lcm_out *o);

#endif /* MOCAP_LCM_OUT_H */
