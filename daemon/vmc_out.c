/*
 * vmc_out.c - see vmc_out.h.
 */
#include "vmc_out.h"

#include <errno.h>
#include <netdb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <lo/lo.h>

#include "../drivers/pose_msg.h"

#define VMC_MAX_PACKET 8192	/* 25 bones x ~64 bytes, and headroom */

/* Our joints as Unity's HumanBodyBones: the bone a joint's rotation turns.
 * Leaves (hand, foot, head tips) turn nothing and are not sent; the
 * clavicles (Left/RightShoulder) stay at rest: our shoulder joints are
 * the upper arms' heads. */
static const char *const kV1Bones[SKELETON_LAYOUT_V1] = {
	"Hips", "Spine", "Chest", "Head",
	"LeftUpperArm", "LeftLowerArm", "LeftHand", NULL,
	"RightUpperArm", "RightLowerArm", "RightHand", NULL,
	"LeftUpperLeg", "LeftLowerLeg", "LeftFoot", NULL,
	"RightUpperLeg", "RightLowerLeg", "RightFoot", NULL,
};

static const char *const kV2Bones[SKELETON_LAYOUT_V2] = {
	"Hips", "Spine", "Neck", "Head",
	"LeftUpperArm", "LeftLowerArm", "LeftHand", NULL,
	"RightUpperArm", "RightLowerArm", "RightHand", NULL,
	"LeftUpperLeg", "LeftLowerLeg", "LeftFoot", NULL,
	"RightUpperLeg", "RightLowerLeg", "RightFoot", NULL,
	"Chest", NULL, NULL, NULL, NULL,
};

struct vmc_out {
	int fd;
	int layout;
	lo_bundle bundle;
	lo_message ok, t, root;
	lo_message bone[SKELETON_MAX_JOINTS];	/* NULL: not sent */
	lo_arg **t_arg;
	lo_arg **bone_arg[SKELETON_MAX_JOINTS];
	int64_t first_utime;
	int have_first;
	int64_t sent, errors, malformed;
	uint8_t buf[VMC_MAX_PACKET];
};

const char *vmc_bone_name(int layout, int joint)
{
	if (joint < 0 || joint >= layout)
		return NULL;
	if (layout == SKELETON_LAYOUT_V1)
		return kV1Bones[joint];
	if (layout == SKELETON_LAYOUT_V2)
		return kV2Bones[joint];
	return NULL;
}

void vmc_unity_rotation(const float q[4], float out[4])
{
	/* mirror x: the axis (x, y, z) -> (-x, y, z) and the angle reversed
	 * (the handedness changes): (w, x, y, z) -> (w, x, -y, -z) */
	out[0] = q[1];
	out[1] = -q[2];
	out[2] = -q[3];
	out[3] = q[0];
}

static lo_message pos_message(const char *name)
{
	lo_message m = lo_message_new();

	if (m && lo_message_add(m, "sfffffff", name, 0.0f, 0.0f, 0.0f, 0.0f,
				0.0f, 0.0f, 1.0f) < 0) {
		lo_message_free(m);
		return NULL;
	}
	return m;
}

struct vmc_out *vmc_out_open(const char *host, int port, int layout,
			     char *err, size_t errlen)
{
	struct vmc_out *v;
	struct addrinfo hints, *ai = NULL;
	char ports[16];
	int rc;

	if (!skeleton_layout_get(layout)) {
		snprintf(err, errlen, "vmc: layout %d, expected 20 or 25",
			 layout);
		return NULL;
	}
	if (port < 1 || port > 65535) {
		snprintf(err, errlen, "vmc: port %d, expected 1..65535", port);
		return NULL;
	}
	v = calloc(1, sizeof(*v));
	if (!v) {
		snprintf(err, errlen, "vmc: out of memory");
		return NULL;
	}
	v->fd = -1;
	v->layout = layout;
	memset(&hints, 0, sizeof(hints));
	hints.ai_family = AF_UNSPEC;
	hints.ai_socktype = SOCK_DGRAM;
	snprintf(ports, sizeof(ports), "%d", port);
	rc = getaddrinfo(host, ports, &hints, &ai);
	if (rc) {
		snprintf(err, errlen, "vmc: host '%s': %s", host,
			 gai_strerror(rc));
		goto fail;
	}
	v->fd = socket(ai->ai_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	if (v->fd < 0 || connect(v->fd, ai->ai_addr, ai->ai_addrlen) < 0) {
		snprintf(err, errlen, "vmc: %s:%d: %s", host, port,
			 strerror(errno));
		freeaddrinfo(ai);
		goto fail;
	}
	freeaddrinfo(ai);
	v->bundle = lo_bundle_new(LO_TT_IMMEDIATE);
	v->ok = lo_message_new();
	v->t = lo_message_new();
	v->root = pos_message("root");
	if (!v->bundle || !v->ok || !v->t || !v->root ||
	    lo_message_add_int32(v->ok, 1) < 0 ||
	    lo_message_add_float(v->t, 0.0f) < 0)
		goto oom;
	/* (argv is made once, here: it points into the message's data) */
	v->t_arg = lo_message_get_argv(v->t);
	if (!v->t_arg || lo_bundle_add_message(v->bundle, "/VMC/Ext/OK", v->ok) ||
	    lo_bundle_add_message(v->bundle, "/VMC/Ext/T", v->t) ||
	    lo_bundle_add_message(v->bundle, "/VMC/Ext/Root/Pos", v->root))
		goto oom;
	for (int j = 0; j < layout; j++) {
		const char *name = vmc_bone_name(layout, j);

		if (!name)
			continue;
		v->bone[j] = pos_message(name);
		if (!v->bone[j])
			goto oom;
		v->bone_arg[j] = lo_message_get_argv(v->bone[j]);
		if (!v->bone_arg[j] ||
		    lo_bundle_add_message(v->bundle, "/VMC/Ext/Bone/Pos",
					  v->bone[j]))
			goto oom;
	}
	if (lo_bundle_length(v->bundle) > sizeof(v->buf)) {
		snprintf(err, errlen, "vmc: bundle of %zu bytes",
			 lo_bundle_length(v->bundle));
		goto fail;
	}
	return v;
oom:
	snprintf(err, errlen, "vmc: out of memory (liblo)");
fail:
	vmc_out_close(v);
	return NULL;
}

void vmc_out_close(struct vmc_out *v)
{
	if (!v)
		return;
	if (v->bundle)
		lo_bundle_free_recursive(v->bundle);	/* and its messages */
	else {
		if (v->ok)
			lo_message_free(v->ok);
		if (v->t)
			lo_message_free(v->t);
		if (v->root)
			lo_message_free(v->root);
	}
	if (v->fd >= 0)
		close(v->fd);
	free(v);
}

int vmc_out_send(struct vmc_out *v, const struct body_pose *p)
{
	const struct skeleton_layout *l = skeleton_layout_get(v->layout);
	size_t len = 0;

	if (p->layout != v->layout)
		return -EINVAL;
	if (!v->have_first) {
		v->first_utime = p->utime;
		v->have_first = 1;
	}
	v->t_arg[0]->f = (float)((double)(p->utime - v->first_utime) * 1e-6);
	for (int j = 0; j < v->layout; j++) {
		lo_arg **a = v->bone_arg[j];
		const float *o = j == l->root ? p->root : p->offset[j];
		float q[4];

		if (!v->bone[j])
			continue;
		vmc_unity_rotation(p->rotation[j], q);
		a[1]->f = -o[0];
		a[2]->f = o[1];
		a[3]->f = o[2];
		for (int i = 0; i < 4; i++)
			a[4 + i]->f = q[i];
	}
	if (!lo_bundle_serialise(v->bundle, v->buf, &len) || len > sizeof(v->buf)) {
		v->errors++;
		return -EMSGSIZE;
	}
	if (send(v->fd, v->buf, len, 0) < 0) {
		int e = errno;

		v->errors++;
		return -e;
	}
	v->sent++;
	return 0;
}

int vmc_out_handle(struct vmc_out *v, const void *data, size_t len,
		   char *why, size_t whylen)
{
	struct body_pose p;

	if (pose_msg_decode(data, len, &p, why, whylen) < 0) {
		v->malformed++;
		return -EBADMSG;
	}
	if (p.layout != v->layout) {
		snprintf(why, whylen, "pose_t.layout = %d, expected %d (the "
			 "layout of the first pose)", p.layout, v->layout);
		v->malformed++;
		return -EBADMSG;
	}
	return vmc_out_send(v, &p);
}

int64_t vmc_out_malformed(const struct vmc_out *v)
{
	return v->malformed;
}

int64_t vmc_out_sent(const struct vmc_out *v)
{
	return v->sent;
}

int64_t vmc_out_errors(const struct vmc_out *v)
{
	return v->errors;
}
