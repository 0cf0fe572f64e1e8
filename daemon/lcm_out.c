/*
 * lcm_out.c - see lcm_out.h.
 */
#include "lcm_out.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../drivers/camera_msg.h"
#include "../drivers/lcm_poll.h"
#include "../drivers/lcm_rx.h"
#include "../drivers/pose_msg.h"

#define SMALL_BUF 8192	/* status, trigger, calibration: bounded well below */

struct lcm_out {
	lcm_t *lcm;
	int publish_camera;
	int camera_flags;	/* CAMERA_MSG_* for camera frames */
	lcm_out_tap_fn tap;
	void *tap_ctx;
	uint8_t skel_buf[SKELETON_MSG_SIZE];
	uint8_t pose_buf[POSE_MSG_SIZE];
	uint8_t small_buf[SMALL_BUF];
	uint8_t *camera_buf;
	size_t camera_cap;
	uint8_t *scratch;	/* LZ4 output, CAMERA_MSG_SCRATCH bytes */
	int64_t published, errors;
	char camera_channel[64];	/* where camera frames are published */
};

struct lcm_out *lcm_out_open(const char *url, int flags, char *err,
			     size_t errlen)
{
	struct lcm_out *o = calloc(1, sizeof(*o));
	int images = flags & LCM_OUT_IMAGES;

	if (!o) {
		snprintf(err, errlen, "lcm: out of memory");
		return NULL;
	}
	o->publish_camera = !!(flags & LCM_OUT_PUBLISH_CAMERA);
	lcm_out_set_node(o, NULL);
	if (images)
		o->camera_flags = CAMERA_MSG_DEPTH | CAMERA_MSG_COLOUR |
				  ((flags & LCM_OUT_LZ4) ? CAMERA_MSG_LZ4 : 0);
	else if (flags & LCM_OUT_PATCHES)
		o->camera_flags = CAMERA_MSG_PATCHES;
	o->camera_cap = images ? CAMERA_MSG_MAX_SIZE
			       : 4096 + 2 * CAMERA_MSG_MAX_PATCHES;
	o->camera_buf = malloc(o->camera_cap);
	if (o->camera_flags & (CAMERA_MSG_LZ4 | CAMERA_MSG_PATCHES))
		o->scratch = malloc(CAMERA_MSG_SCRATCH);
	if (!o->camera_buf || (o->camera_flags && !images && !o->scratch) ||
	    ((o->camera_flags & CAMERA_MSG_LZ4) && !o->scratch)) {
		snprintf(err, errlen, "lcm: out of memory");
		lcm_out_close(o);
		return NULL;
	}
	o->lcm = lcm_create(url);
	/* On udpm this instance only publishes (its input is read by
	 * drivers/lcm_rx): asking for its fd would start liblcm's receive
	 * thread, which joins the group and keeps a record of every channel
	 * name it hears, for ever (issue 13). */
	if ((!o->lcm || !lcm_rx_url_supported(url)) &&
	    lcm_poll_usable(o->lcm, url, err, errlen) < 0) {
		lcm_out_close(o);
		return NULL;
	}
	return o;
}

void lcm_out_close(struct lcm_out *o)
{
	if (!o)
		return;
	if (o->lcm)
		lcm_destroy(o->lcm);
	free(o->camera_buf);
	free(o->scratch);
	free(o);
}

lcm_t *lcm_out_lcm(struct lcm_out *o)
{
	return o->lcm;
}

void lcm_out_set_tap(struct lcm_out *o, lcm_out_tap_fn fn, void *ctx)
{
	o->tap = fn;
	o->tap_ctx = ctx;
}

void lcm_out_set_publish_camera(struct lcm_out *o, int on)
{
	o->publish_camera = !!on;
}

/* Publish on pub (when asked) and tap on channel an encoded message. */
static int emit_to(struct lcm_out *o, const char *channel, const char *pub,
		   int64_t utime, const uint8_t *buf, int len, int publish)
{
	if (len < 0) {
		o->errors++;
		return -EMSGSIZE;
	}
	if (o->tap)
		o->tap(o->tap_ctx, channel, utime, buf, (size_t)len);
	if (!publish)
		return 0;
	if (lcm_publish(o->lcm, pub, buf, (unsigned int)len) < 0) {
		o->errors++;
		return -EIO;
	}
	o->published++;
	return 0;
}

static int emit(struct lcm_out *o, const char *channel, int64_t utime,
		const uint8_t *buf, int len, int publish)
{
	return emit_to(o, channel, channel, utime, buf, len, publish);
}

int lcm_out_set_node(struct lcm_out *o, const char *node)
{
	if (!node || !node[0]) {
		snprintf(o->camera_channel, sizeof(o->camera_channel), "%s",
			 CH_CAMERA);
		return 0;
	}
	if (strlen(CH_CAMERA) + 1 + strlen(node) >= sizeof(o->camera_channel))
		return -ENAMETOOLONG;
	snprintf(o->camera_channel, sizeof(o->camera_channel), "%s/%s",
		 CH_CAMERA, node);
	return 0;
}

int lcm_out_skeleton(struct lcm_out *o, const struct unified_skeleton *u)
{
	int len = skeleton_msg_encode_unified(u, o->skel_buf,
					      sizeof(o->skel_buf));

	return emit(o, CH_SKELETON, u->utime, o->skel_buf, len, 1);
}

int lcm_out_pose(struct lcm_out *o, const struct body_pose *p)
{
	int len = pose_msg_encode(p, o->pose_buf, sizeof(o->pose_buf));

	return emit(o, CH_POSE, p->utime, o->pose_buf, len, 1);
}

int lcm_out_truth(struct lcm_out *o, const struct skeleton *s, int64_t utime,
		  int64_t frame)
{
	int len = skeleton_msg_encode(s, utime, frame, -1, o->skel_buf,
				      sizeof(o->skel_buf));

	return emit(o, CH_TRUTH, utime, o->skel_buf, len, 1);
}

int lcm_out_camera(struct lcm_out *o, const struct camera_frame *f)
{
	int len;

	if (!o->publish_camera && !o->tap)
		return 0;
	len = camera_msg_encode_packed(f, o->camera_flags, o->scratch,
				       o->scratch ? CAMERA_MSG_SCRATCH : 0,
				       o->camera_buf, o->camera_cap);
	return emit_to(o, CH_CAMERA, o->camera_channel, f->utime,
		       o->camera_buf, len, o->publish_camera);
}

int lcm_out_status(struct lcm_out *o, const mocap_status_t *s)
{
	int len = -1;

	if (mocap_status_t_encoded_size(s) <= SMALL_BUF)
		len = mocap_status_t_encode(o->small_buf, 0, SMALL_BUF, s);
	return emit(o, CH_STATUS, s->utime, o->small_buf, len, 1);
}

int lcm_out_trigger(struct lcm_out *o, const mocap_trigger_t *t)
{
	int len = mocap_trigger_t_encode(o->small_buf, 0, SMALL_BUF, t);

	return emit(o, CH_TRIGGER, t->utime, o->small_buf, len, 1);
}

int lcm_out_calibration(struct lcm_out *o, const mocap_calibration_t *c)
{
	int len = mocap_calibration_t_encode(o->small_buf, 0, SMALL_BUF, c);

	return emit(o, CH_CALIBRATION, c->utime, o->small_buf, len, 1);
}

int64_t lcm_out_published(const struct lcm_out *o)
{
	return o->published;
}

int64_t lcm_out_errors(const struct lcm_out *o)
{
	return o->errors;
}
