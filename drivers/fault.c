/*
 * fault.c - the "faulty:" source (fault.h): another source with a camera
 * that disappears for a while and a camera whose frames arrive late.
 *
 * The wrapper never changes a frame it passes on; it only withholds frames
 * (lost), or parks them in a fixed ring of FAULT_HOLD buffers and hands them
 * out once their release time on CLOCK_MONOTONIC has come (stalled), which
 * next_due() tells the loop. Nothing allocates after open.
 */
#include "fault.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../util/num.h"
#include "clock.h"

struct held {
	struct frame_buf fb;
	int64_t release;	/* CLOCK_MONOTONIC µs, 0 = slot free */
};

struct fault {
	struct fault_options o;
	struct source *inner;
	int ncameras;
	int64_t seen[MOCAP_MAX_CAMERAS];	/* frames read per camera */
	struct held hold[FAULT_HOLD];
	int lost_now;
	struct fault_stats st;
	char err[256];
};

void fault_options_default(struct fault_options *o)
{
	memset(o, 0, sizeof(*o));
	o->lose_camera = -1;
	o->lose_at = 100;
	o->lose_frames = 60;
	o->stall_camera = -1;
	o->stall_at = 100;
	o->stall_frames = 30;
	o->stall_ms = 200;
	snprintf(o->inner, sizeof(o->inner), "sim");
}

static int parse_int(const char *key, const char *value, int64_t lo,
		     int64_t hi, int64_t *out, char *why, size_t whylen)
{
	int64_t v;

	if (num_int(value, lo, hi, &v) < 0) {	/* util/num.h */
		snprintf(why, whylen, "faulty: %s = '%s', expected an integer "
			 "%lld..%lld", key, value, (long long)lo,
			 (long long)hi);
		return -EINVAL;
	}
	*out = v;
	return 0;
}

int fault_options_set(struct fault_options *o, const char *key,
		      const char *value, char *why, size_t whylen)
{
	int64_t v;
	int rc;

	if (!strcmp(key, "lose_camera") || !strcmp(key, "stall_camera")) {
		rc = parse_int(key, value, -1, MOCAP_MAX_CAMERAS - 1, &v, why,
			       whylen);
		if (rc == 0)
			*(key[0] == 'l' ? &o->lose_camera : &o->stall_camera) =
				(int)v;
		return rc;
	}
	struct { const char *k; int64_t *p; int64_t lo, hi; } t[] = {
		{ "lose_at", &o->lose_at, 0, INT64_MAX / 2 },
		{ "lose_frames", &o->lose_frames, 0, INT64_MAX / 2 },
		{ "stall_at", &o->stall_at, 0, INT64_MAX / 2 },
		{ "stall_frames", &o->stall_frames, 0, INT64_MAX / 2 },
		{ "stall_ms", &o->stall_ms, 0, 60000 },
	};
	for (size_t i = 0; i < sizeof(t) / sizeof(t[0]); i++)
		if (!strcmp(key, t[i].k))
			return parse_int(key, value, t[i].lo, t[i].hi, t[i].p,
					 why, whylen);
	snprintf(why, whylen, "faulty: unknown key '%s', expected lose_camera,"
		 " lose_at, lose_frames, stall_camera, stall_at, stall_frames "
		 "or stall_ms", key);
	return -ENOENT;
}

int fault_options_parse(struct fault_options *o, const char *arg, char *why,
			size_t whylen)
{
	char buf[FAULT_INNER_LEN], *save = NULL, *kv;
	const char *semi = strchr(arg, ';');
	size_t n = semi ? (size_t)(semi - arg) : strlen(arg);

	fault_options_default(o);
	if (n >= sizeof(buf) || (semi && strlen(semi + 1) >= sizeof(o->inner))) {
		snprintf(why, whylen, "faulty: URL argument too long (%zu "
			 "bytes), expected < %zu", strlen(arg), sizeof(buf));
		return -EINVAL;
	}
	memcpy(buf, arg, n);
	buf[n] = '\0';
	if (semi && semi[1])
		snprintf(o->inner, sizeof(o->inner), "%s", semi + 1);
	for (kv = strtok_r(buf, ",", &save); kv; kv = strtok_r(NULL, ",", &save)) {
		char *eq = strchr(kv, '=');

		if (!eq) {
			snprintf(why, whylen, "faulty: '%s', expected KEY=VALUE",
				 kv);
			return -EINVAL;
		}
		*eq = '\0';
		if (fault_options_set(o, kv, eq + 1, why, whylen) < 0)
			return -EINVAL;
	}
	if (!strncmp(o->inner, "faulty", 6)) {
		snprintf(why, whylen, "faulty: inner source '%s', expected a "
			 "source other than faulty", o->inner);
		return -EINVAL;
	}
	return 0;
}

static void fault_close(void *impl)
{
	struct fault *f = impl;

	if (!f)
		return;
	source_close(f->inner);
	for (int i = 0; i < FAULT_HOLD; i++) {
		free(f->hold[i].fb.depth_buf);
		free(f->hold[i].fb.colour_buf);
	}
	free(f);
}

static int fault_open(void **impl, const char *arg,
		      const struct source_options *opt, char *err,
		      size_t errlen)
{
	struct fault *f = calloc(1, sizeof(*f));
	size_t pixels = (size_t)MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
	int images = !opt || opt->want_images;

	if (!f)
		return -ENOMEM;
	if (fault_options_parse(&f->o, arg ? arg : "", err, errlen) < 0) {
		free(f);
		return -EINVAL;
	}
	for (int i = 0; images && i < FAULT_HOLD; i++) {
		struct frame_buf *b = &f->hold[i].fb;

		b->depth_cap = pixels;
		b->colour_cap = pixels * 3;
		b->depth_buf = malloc(pixels * 2);
		b->colour_buf = malloc(pixels * 3);
		if (!b->depth_buf || !b->colour_buf) {
			fault_close(f);
			snprintf(err, errlen, "faulty: out of memory");
			return -ENOMEM;
		}
	}
	f->inner = source_open(f->o.inner, opt, err, errlen);
	if (!f->inner) {
		fault_close(f);
		return -EINVAL;
	}
	f->ncameras = source_ncameras(f->inner);
	*impl = f;
	return 0;
}

static int fault_ncameras(void *impl)
{
	return ((struct fault *)impl)->ncameras;
}

static int64_t fault_period(void *impl)
{
	return source_period_us(((struct fault *)impl)->inner);
}

static int fault_fd(void *impl)
{
	return source_fd(((struct fault *)impl)->inner);
}

/* The held frame to release first, or -1. */
static int earliest(const struct fault *f)
{
	int best = -1;

	for (int i = 0; i < FAULT_HOLD; i++)
		if (f->hold[i].release &&
		    (best < 0 || f->hold[i].release < f->hold[best].release))
			best = i;
	return best;
}

static int64_t fault_next_due(void *impl)
{
	struct fault *f = impl;
	int64_t due = source_next_due(f->inner);
	int h = earliest(f);

	if (h < 0)
		return due;
	if (due < 0 || f->hold[h].release < due)
		return f->hold[h].release;
	return due;
}

/* Copy a frame with its images into a caller's buffer (-ENOSPC). */
static int copy_frame(const struct frame_buf *src, struct frame_buf *dst)
{
	const struct camera_frame *s = &src->f;
	size_t pixels = (size_t)s->k.width * (size_t)s->k.height;

	dst->f = *s;
	dst->f.depth = NULL;
	dst->f.colour = NULL;
	if (s->depth && dst->depth_buf && dst->depth_cap >= pixels) {
		memcpy(dst->depth_buf, s->depth, pixels * 2);
		dst->f.depth = dst->depth_buf;
	}
	if (s->colour && dst->colour_buf && dst->colour_cap >= pixels * 3) {
		memcpy(dst->colour_buf, s->colour, pixels * 3);
		dst->f.colour = dst->colour_buf;
	}
	return 0;
}

static int release(struct fault *f, int h, struct frame_buf *out)
{
	copy_frame(&f->hold[h].fb, out);
	f->hold[h].release = 0;
	f->st.delayed++;
	return 1;
}

static int in_window(int64_t n, int64_t at, int64_t len)
{
	return n >= at && n - at < len;
}

static int fault_read(void *impl, struct frame_buf *out)
{
	struct fault *f = impl;
	int64_t now = mono_us();
	int h = earliest(f);

	if (h >= 0 && f->hold[h].release <= now)
		return release(f, h, out);
	for (;;) {
		int rc = source_read(f->inner, out);
		int c;
		int64_t n;

		if (rc == -ENODATA && h >= 0)
			return release(f, h, out);	/* drain before end */
		if (rc <= 0)
			return rc;
		c = out->f.camera;
		if (c < 0 || c >= MOCAP_MAX_CAMERAS)
			return 1;
		n = f->seen[c]++;
		if (c == f->o.lose_camera) {
			int lost = in_window(n, f->o.lose_at, f->o.lose_frames);

			if (lost && !f->lost_now)
				snprintf(f->err, sizeof(f->err), "camera %d "
					 "lost (fault injection: its frames "
					 "%lld..%lld)", c,
					 (long long)f->o.lose_at,
					 (long long)(f->o.lose_at +
						     f->o.lose_frames - 1));
			if (!lost && f->lost_now)
				f->err[0] = '\0';
			f->lost_now = lost;
			if (lost) {
				f->st.lost++;
				continue;
			}
		}
		if (c == f->o.stall_camera &&
		    in_window(n, f->o.stall_at, f->o.stall_frames)) {
			int slot = -1;

			for (int i = 0; i < FAULT_HOLD && slot < 0; i++)
				if (!f->hold[i].release)
					slot = i;
			if (slot < 0) {
				f->st.hold_dropped++;
				continue;
			}
			copy_frame(out, &f->hold[slot].fb);
			/* the hold buffers are ours: repoint */
			f->hold[slot].release = now + f->o.stall_ms * 1000;
			if (f->hold[slot].release == 0)
				f->hold[slot].release = 1;
			continue;
		}
		return 1;
	}
}

static int fault_truth(void *impl, int64_t utime, struct skeleton *out)
{
	return source_truth(((struct fault *)impl)->inner, utime, out);
}

static int fault_extrinsics(void *impl, int camera, struct pose *out)
{
	return source_extrinsics(((struct fault *)impl)->inner, camera, out);
}

static int64_t fault_malformed(void *impl)
{
	return source_malformed(((struct fault *)impl)->inner);
}

static const char *fault_error(void *impl)
{
	struct fault *f = impl;
	const char *e = source_error(f->inner);

	return e[0] ? e : f->err;
}

void fault_source_stats(void *impl, struct fault_stats *out)
{
	*out = ((struct fault *)impl)->st;
}

const struct source_ops fault_source_ops = {
	.scheme = "faulty",
	.open = fault_open,
	.close = fault_close,
	.ncameras = fault_ncameras,
	.period_us = fault_period,
	.fd = fault_fd,
	.next_due = fault_next_due,
	.read = fault_read,
	.truth = fault_truth,
	.extrinsics = fault_extrinsics,
	.malformed = fault_malformed,
	.error = fault_error,
};
