/*
 * sync.c - see sync.h.
 */
#include "sync.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "../util/sat.h"

#define RING 4	/* frames pending per camera */

struct slot {
	struct frame_buf fb;
	int64_t arrival;
	int used;
};

struct sync {
	int ncameras;
	int64_t period, half, deadline;
	struct slot staging;
	struct slot ring[MOCAP_MAX_CAMERAS][RING];
	int handed[MOCAP_MAX_CAMERAS];	/* slot index given out, -1 */
	struct sync_camera_stats stats[MOCAP_MAX_CAMERAS];
	int64_t last_t;			/* capture time of the last frameset */
	int have_last;
	int64_t newest;			/* newest capture time seen */
	int64_t frame;
};

static int alloc_buf(struct frame_buf *fb, size_t depth_cap, size_t colour_cap)
{
	fb->depth_cap = depth_cap;
	fb->colour_cap = colour_cap;
	fb->depth_buf = depth_cap ? malloc(depth_cap * sizeof(uint16_t)) : NULL;
	fb->colour_buf = colour_cap ? malloc(colour_cap) : NULL;
	return (depth_cap && !fb->depth_buf) || (colour_cap && !fb->colour_buf)
		       ? -ENOMEM : 0;
}

struct sync *sync_create(int ncameras, int64_t period_us, int64_t deadline_us,
			 size_t depth_cap, size_t colour_cap)
{
	struct sync *s;

	if (ncameras < 1 || ncameras > MOCAP_MAX_CAMERAS || period_us <= 0 ||
	    deadline_us <= 0)
		return NULL;
	s = calloc(1, sizeof(*s));
	if (!s)
		return NULL;
	s->ncameras = ncameras;
	s->period = period_us;
	s->half = period_us / 2;
	s->deadline = deadline_us;
	if (alloc_buf(&s->staging.fb, depth_cap, colour_cap) < 0)
		goto fail;
	for (int c = 0; c < ncameras; c++) {
		s->handed[c] = -1;
		for (int i = 0; i < RING; i++)
			if (alloc_buf(&s->ring[c][i].fb, depth_cap,
				      colour_cap) < 0)
				goto fail;
	}
	return s;
fail:
	sync_destroy(s);
	return NULL;
}

static void free_buf(struct frame_buf *fb)
{
	free(fb->depth_buf);
	free(fb->colour_buf);
}

void sync_destroy(struct sync *s)
{
	if (!s)
		return;
	free_buf(&s->staging.fb);
	for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
		for (int i = 0; i < RING; i++)
			free_buf(&s->ring[c][i].fb);
	free(s);
}

struct frame_buf *sync_slot(struct sync *s)
{
	return &s->staging.fb;
}

/* Release the slots handed out in the last frameset. */
static void release(struct sync *s)
{
	for (int c = 0; c < s->ncameras; c++) {
		if (s->handed[c] >= 0)
			s->ring[c][s->handed[c]].used = 0;
		s->handed[c] = -1;
	}
}

/* The oldest pending slot of camera c, or -1. */
static int oldest(const struct sync *s, int c)
{
	int best = -1;

	for (int i = 0; i < RING; i++) {
		const struct slot *sl = &s->ring[c][i];
		if (sl->used && i != s->handed[c] &&
		    (best < 0 || sl->fb.f.utime < s->ring[c][best].fb.f.utime))
			best = i;
	}
	return best;
}

/* Swap the staging buffers into slot dst (no copy of images). */
static void swap_in(struct sync *s, struct slot *dst, int64_t now)
{
	struct frame_buf tmp = dst->fb;

	dst->fb = s->staging.fb;
	s->staging.fb = tmp;
	dst->arrival = now;
	dst->used = 1;
}

int sync_push(struct sync *s, int64_t now_mono)
{
	int c = s->staging.fb.f.camera, free_i = -1;
	int64_t utime = s->staging.fb.f.utime;

	release(s);
	if (c < 0 || c >= s->ncameras)
		return -EINVAL;
	/* capture times come from outside: saturating arithmetic */
	if (s->have_last && utime <= sat_add64(s->last_t, s->half)) {
		s->stats[c].late++;
		return -ESTALE;
	}
	for (int i = 0; i < RING && free_i < 0; i++)
		if (!s->ring[c][i].used)
			free_i = i;
	if (free_i < 0) {
		free_i = oldest(s, c);
		s->stats[c].overflow++;
	}
	swap_in(s, &s->ring[c][free_i], now_mono);
	s->stats[c].frames++;
	s->stats[c].last_mono = now_mono;
	if (utime > s->newest)
		s->newest = utime;
	return 0;
}

/* Pending capture time T and its first arrival, or 0 if nothing pends. */
static int pending(const struct sync *s, int64_t *t, int64_t *arrival)
{
	int any = 0;

	for (int c = 0; c < s->ncameras; c++) {
		int i = oldest(s, c);
		if (i < 0)
			continue;
		const struct slot *sl = &s->ring[c][i];
		if (!any || sl->fb.f.utime < *t) {
			*t = sl->fb.f.utime;
			*arrival = sl->arrival;
		}
		any = 1;
	}
	if (!any)
		return 0;
	/* first arrival among the frames that belong to T */
	for (int c = 0; c < s->ncameras; c++) {
		int i = oldest(s, c);
		if (i >= 0 &&
		    s->ring[c][i].fb.f.utime <= sat_add64(*t, s->half) &&
		    s->ring[c][i].arrival < *arrival)
			*arrival = s->ring[c][i].arrival;
	}
	return 1;
}

int sync_set_deadline(struct sync *s, int64_t deadline_us)
{
	if (deadline_us <= 0)
		return -EINVAL;
	s->deadline = deadline_us;
	return 0;
}

int64_t sync_deadline(const struct sync *s)
{
	int64_t t, arrival;

	return pending(s, &t, &arrival) ? arrival + s->deadline : -1;
}

int sync_pop(struct sync *s, int64_t now_mono, int flush,
	     struct frameset *out)
{
	int64_t t = 0, arrival = 0;
	int member[MOCAP_MAX_CAMERAS];
	int timed_out;

	release(s);
	if (!pending(s, &t, &arrival))
		return 0;
	timed_out = flush || now_mono - arrival >= s->deadline ||
		    sat_sub64(s->newest, t) >= s->deadline;
	for (int c = 0; c < s->ncameras; c++) {
		int i = oldest(s, c);

		member[c] = -1;
		if (i >= 0 && s->ring[c][i].fb.f.utime <= sat_add64(t, s->half))
			member[c] = i;
		else if (i < 0 && !timed_out)
			return 0;	/* camera c may still deliver T */
	}
	out->utime = t;
	out->frame = s->frame++;
	out->ncameras = s->ncameras;
	for (int c = 0; c < s->ncameras; c++) {
		out->present[c] = member[c] >= 0;
		if (member[c] < 0) {
			s->stats[c].missing++;
			memset(&out->cam[c], 0, sizeof(out->cam[c]));
			continue;
		}
		out->cam[c] = s->ring[c][member[c]].fb.f;
		s->handed[c] = member[c];
	}
	for (int c = s->ncameras; c < MOCAP_MAX_CAMERAS; c++)
		out->present[c] = 0;
	s->last_t = t;
	s->have_last = 1;
	return 1;
}

int sync_camera_stats(const struct sync *s, int camera,
		      struct sync_camera_stats *out)
{
	if (camera < 0 || camera >= s->ncameras)
		return -EINVAL;
	*out = s->stats[camera];
	return 0;
}
