/*
 * source.c - the provider table and the dispatch of source.h.
 *
 * Like LCM's provider table: the URL's scheme picks the vtable, the rest of
 * the URL is the provider's argument ("replay:take.lcmlog" -> "take.lcmlog").
 */
#include "source.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim/sim.h"

extern const struct source_ops replay_source_ops;
extern const struct source_ops lcm_source_ops;
extern const struct source_ops fault_source_ops;
extern const struct source_ops kinect_source_ops;
extern const struct source_ops openni2_source_ops;

static const struct source_ops *const providers[] = {
	&sim_source_ops,
	&replay_source_ops,
	&lcm_source_ops,
	&fault_source_ops,
	&kinect_source_ops,
	&openni2_source_ops,
};

struct source {
	const struct source_ops *ops;
	void *impl;
};

static const struct source_ops *lookup(const char *url, const char **arg)
{
	/* the scheme ends at ':' (its argument follows) or '#' (options) */
	size_t n = strcspn(url, ":#");
	const char *colon = url[n] == ':' ? url + n : NULL;

	for (size_t i = 0; i < sizeof(providers) / sizeof(providers[0]); i++) {
		if (strlen(providers[i]->scheme) == n &&
		    strncmp(providers[i]->scheme, url, n) == 0) {
			*arg = colon ? colon + 1 : url + n;
			return providers[i];
		}
	}
	return NULL;
}

int source_known(const char *url)
{
	const char *arg;

	return url && lookup(url, &arg) != NULL;
}

struct source *source_open(const char *url, const struct source_options *opt,
			   char *err, size_t errlen)
{
	char dummy[8];
	const char *arg;
	const struct source_ops *ops;
	struct source *s;
	int rc;

	if (!err) {
		err = dummy;
		errlen = sizeof(dummy);
	}
	err[0] = '\0';
	ops = url ? lookup(url, &arg) : NULL;
	if (!ops) {
		snprintf(err, errlen, "source '%s': unknown scheme, expected "
			 "%s", url ? url : "", SOURCE_SCHEMES);
		return NULL;
	}
	s = calloc(1, sizeof(*s));
	if (!s) {
		snprintf(err, errlen, "source '%s': out of memory", url);
		return NULL;
	}
	s->ops = ops;
	rc = ops->open(&s->impl, arg, opt, err, errlen);
	if (rc < 0) {
		if (!err[0])
			snprintf(err, errlen, "source '%s': %s", url,
				 strerror(-rc));
		free(s);
		return NULL;
	}
	return s;
}

void source_close(struct source *s)
{
	if (!s)
		return;
	s->ops->close(s->impl);
	free(s);
}

int source_ncameras(struct source *s)
{
	return s->ops->ncameras(s->impl);
}

int64_t source_period_us(struct source *s)
{
	return s->ops->period_us(s->impl);
}

int source_fd(struct source *s)
{
	return s->ops->fd ? s->ops->fd(s->impl) : -1;
}

int64_t source_next_due(struct source *s)
{
	return s->ops->next_due ? s->ops->next_due(s->impl) : 0;
}

int source_read(struct source *s, struct frame_buf *out)
{
	return s->ops->read(s->impl, out);
}

int source_truth(struct source *s, int64_t utime, struct skeleton *out)
{
	return s->ops->truth ? s->ops->truth(s->impl, utime, out) : -ENOENT;
}

int source_extrinsics(struct source *s, int camera, struct pose *out)
{
	return s->ops->extrinsics ? s->ops->extrinsics(s->impl, camera, out)
				  : -ENOENT;
}

int64_t source_malformed(struct source *s)
{
	return s->ops->malformed ? s->ops->malformed(s->impl) : 0;
}

const char *source_scheme(const struct source *s)
{
	return s->ops->scheme;
}

const char *source_error(struct source *s)
{
	const char *e = s->ops->error ? s->ops->error(s->impl) : NULL;

	return e ? e : "";
}

int source_get_camera_status(struct source *s, int camera,
			 struct source_camera_status *out)
{
	memset(out, 0, sizeof(*out));
	if (camera < 0 || camera >= MOCAP_MAX_CAMERAS)
		return -EINVAL;
	return s->ops->camera_status
		       ? s->ops->camera_status(s->impl, camera, out) : 0;
}

void source_device_arrived(struct source *s)
{
	if (s->ops->device_arrived)
		s->ops->device_arrived(s->impl);
}

unsigned source_caps(struct source *s)
{
	return s->ops->caps ? s->ops->caps(s->impl) : 0;
}

int source_layout(struct source *s)
{
	return s->ops->layout ? s->ops->layout(s->impl) : 0;
}

const char *source_notice(struct source *s)
{
	const char *n = s->ops->notice ? s->ops->notice(s->impl) : NULL;

	return n ? n : "";
}

int source_next_event(struct source *s, char *buf, size_t len)
{
	return s->ops->next_event ? s->ops->next_event(s->impl, buf, len) : 0;
}

int source_get_sender_status(struct source *s, int i,
			     struct source_sender_status *out)
{
	memset(out, 0, sizeof(*out));
	if (i < 0 || !s->ops->sender_status)
		return -ENOENT;
	return s->ops->sender_status(s->impl, i, out);
}
