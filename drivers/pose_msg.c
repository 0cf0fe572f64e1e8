/*
 * pose_msg.c - see pose_msg.h.
 */
#include "pose_msg.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "mocap_pose_t.h"

int pose_msg_encode(const struct body_pose *p, uint8_t *buf, size_t cap)
{
	mocap_pose_t m;

	if (!skeleton_layout_get(p->layout))
		return -EINVAL;
	if (cap < POSE_MSG_SIZE)
		return -ENOSPC;
	memset(&m, 0, sizeof(m));
	m.utime = p->utime;
	m.frame = p->frame;
	m.layout = (int8_t)p->layout;
	memcpy(m.parent, p->parent, sizeof(m.parent));
	memcpy(m.rest_offset, p->rest_offset, sizeof(m.rest_offset));
	memcpy(m.offset, p->offset, sizeof(m.offset));
	memcpy(m.root_position, p->root, sizeof(m.root_position));
	memcpy(m.rotation, p->rotation, sizeof(m.rotation));
	memcpy(m.state, p->state, sizeof(m.state));
	return mocap_pose_t_encode(buf, 0, (int)cap, &m);
}

static int fail(char *why, size_t whylen, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));
static int fail(char *why, size_t whylen, const char *fmt, ...)
{
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(why, whylen, fmt, ap);
	va_end(ap);
	return -EBADMSG;
}

int pose_msg_decode(const uint8_t *buf, size_t len, struct body_pose *p,
		    char *why, size_t whylen)
{
	mocap_pose_t m;
	const struct skeleton_layout *l;

	if (len != POSE_MSG_SIZE)
		return fail(why, whylen, "pose_t: %zu bytes, expected %d", len,
			    POSE_MSG_SIZE);
	/* fixed-size fields only: the generated decoder allocates nothing */
	if (mocap_pose_t_decode(buf, 0, (int)len, &m) < 0)
		return fail(why, whylen, "pose_t: fingerprint %02x%02x%02x%02x"
			    "..., not pose_t's", buf[0], buf[1], buf[2],
			    buf[3]);
	l = skeleton_layout_get(m.layout);
	if (!l)
		return fail(why, whylen, "pose_t.layout = %d, expected 20 or 25",
			    m.layout);
	for (int j = 0; j < 25; j++) {
		int in = j < l->njoints;
		int want = -1;
		double n = 0;

		for (int k = 0; k < l->nbones; k++)
			if (l->bones[k].child == j)
				want = l->bones[k].parent;
		if (m.parent[j] != (in ? want : -1))
			return fail(why, whylen, "pose_t.parent[%d] = %d, "
				    "expected %d (layout %d)", j, m.parent[j],
				    in ? want : -1, m.layout);
		for (int i = 0; i < 3; i++)
			if (!isfinite(m.rest_offset[j][i]) ||
			    !isfinite(m.offset[j][i]))
				return fail(why, whylen, "pose_t: offset of "
					    "joint %d not finite", j);
		for (int i = 0; i < 4; i++) {
			if (!isfinite(m.rotation[j][i]))
				return fail(why, whylen, "pose_t.rotation[%d] "
					    "not finite", j);
			n += (double)m.rotation[j][i] * m.rotation[j][i];
		}
		if (fabs(n - 1.0) > 2e-3)
			return fail(why, whylen, "pose_t.rotation[%d]: norm %g, "
				    "expected a unit quaternion", j, sqrt(n));
		if (m.state[j] < 0 || m.state[j] > 2)
			return fail(why, whylen, "pose_t.state[%d] = %d, "
				    "expected 0, 1 or 2", j, m.state[j]);
	}
	for (int i = 0; i < 3; i++)
		if (!isfinite(m.root_position[i]))
			return fail(why, whylen, "pose_t.root_position not "
				    "finite");
	p->utime = m.utime;
	p->frame = m.frame;
	p->layout = m.layout;
	memcpy(p->parent, m.parent, sizeof(p->parent));
	memcpy(p->rest_offset, m.rest_offset, sizeof(p->rest_offset));
	memcpy(p->offset, m.offset, sizeof(p->offset));
	memcpy(p->root, m.root_position, sizeof(p->root));
	memcpy(p->rotation, m.rotation, sizeof(p->rotation));
	memcpy(p->state, m.state, sizeof(p->state));
	return 0;
}
