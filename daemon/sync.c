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
	/* The frameset grid: instants ref + k * period. */
	int have_ref;
	int64_t ref;
	/* Each camera's phase: where on the grid its frames fall, µs in
	 * [-half, half). Free-running sensors sample anywhere in the period;
	 * a window centred on each camera's own phase (not on one stamp)
	 * keeps all of them in one frameset, and jitter never flips one to
	 * the next. */
	int have_phase[MOCAP_MAX_CAMERAS];
	int64_t phase[MOCAP_MAX_CAMERAS];
	int64_t last_seen[MOCAP_MAX_CAMERAS];	/* utime of its last frame */
	int settle;			/* framesets left to centre the grid */
	int64_t last_t;			/* grid instant of the last frameset */
	int have_last;
	int64_t newest;			/* newest capture time seen */
	int64_t frame;
};

/* Phase gain per frameset (1/8: ~8 framesets to follow a clock's drift);
 * the grid's largest step per frameset when it re-centres; the margin
 * (1/16 period, 2 ms at 30 Hz) by which a phase may pass half a period
 * before it wraps, and by which re-centring must gain before the grid
 * moves: without them jitter at an edge flips a camera between slots. */
#define PHASE_GAIN 8
#define CENTRE_STEP_DIV 64
#define MARGIN_DIV 16
/* A camera silent for this many periods has its phase measured anew;
 * then the grid centres itself for this many framesets. */
#define PHASE_STALE 10
#define SETTLE 30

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

/* floor(x / period) * period, saturated. */
static int64_t grid_floor(const struct sync *s, int64_t x)
{
	int64_t q = x / s->period, r;

	if (x % s->period != 0 && x < 0)
		q--;
	if (__builtin_mul_overflow(q, s->period, &r))
		return q < 0 ? INT64_MIN : INT64_MAX;
	return r;
}

/* x brought into [-half, period - half). */
static int64_t wrap(const struct sync *s, int64_t x)
{
	return sat_sub64(x, grid_floor(s, sat_add64(x, s->half)));
}

/* Sort n <= 8 values (insertion). */
static void sort64(int64_t *v, int n)
{
	for (int i = 1; i < n; i++)
		for (int j = i; j > 0 && v[j - 1] > v[j]; j--) {
			int64_t tmp = v[j];

			v[j] = v[j - 1];
			v[j - 1] = tmp;
		}
}

/* A phase kept within half a period + the margin: past it, it wraps. */
static int64_t rewrap(const struct sync *s, int64_t x)
{
	const int64_t m = s->half + s->period / MARGIN_DIV;

	if (x > m)
		return x - s->period;
	if (x < -m)
		return x + s->period;
	return x;
}

/* The grid instant camera c's frame stamped u belongs to (saturating:
 * stamps come from outside). */
static int64_t instant_of(const struct sync *s, int c, int64_t u)
{
	int64_t d = sat_sub64(sat_sub64(u, s->phase[c]), s->ref);

	return sat_add64(s->ref, grid_floor(s, sat_add64(d, s->half)));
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
	if (!s->have_ref) {
		s->ref = utime;
		s->have_ref = 1;
	}
	/* a camera's first frame, or its first after a silence (unplugged,
	 * restarted: it samples at a new phase), places it on the grid */
	if (!s->have_phase[c] || utime < s->last_seen[c] ||
	    sat_sub64(utime, s->last_seen[c]) > PHASE_STALE * s->period) {
		s->phase[c] = wrap(s, sat_sub64(utime, s->ref));
		s->have_phase[c] = 1;
		s->settle = SETTLE;
	}
	s->last_seen[c] = utime;
	/* the grid moves a little per frameset (follow()): a slot is
	 * compared within half a period */
	if (s->have_last &&
	    instant_of(s, c, utime) < sat_add64(s->last_t, s->half)) {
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

/* The pending frameset's grid instant T and its first arrival, or 0 if
 * nothing pends. */
static int pending(const struct sync *s, int64_t *t, int64_t *arrival)
{
	int any = 0;

	for (int c = 0; c < s->ncameras; c++) {
		int i = oldest(s, c);
		if (i < 0)
			continue;
		int64_t ti = instant_of(s, c, s->ring[c][i].fb.f.utime);
		if (!any || ti < *t)
			*t = ti;
		any = 1;
	}
	if (!any)
		return 0;
	/* first arrival among the frames that belong to T */
	any = 0;
	for (int c = 0; c < s->ncameras; c++)
		for (int i = 0; i < RING; i++) {
			const struct slot *sl = &s->ring[c][i];

			if (sl->used && i != s->handed[c] &&
			    instant_of(s, c, sl->fb.f.utime) == *t &&
			    (!any || sl->arrival < *arrival)) {
				*arrival = sl->arrival;
				any = 1;
			}
		}
	return 1;
}

/* Camera c's pending frame for instant t nearest its phase, or -1. */
static int member_of(const struct sync *s, int c, int64_t t)
{
	int best = -1;
	int64_t best_d = 0;

	for (int i = 0; i < RING; i++) {
		const struct slot *sl = &s->ring[c][i];
		int64_t d;

		if (!sl->used || i == s->handed[c] ||
		    instant_of(s, c, sl->fb.f.utime) != t)
			continue;
		d = sat_absdiff64(sl->fb.f.utime,
				  sat_add64(t, s->phase[c]));
		if (best < 0 || d < best_d) {
			best = i;
			best_d = d;
		}
	}
	return best;
}

/*
 * After frameset t: each member's phase follows its stamps (a clock that
 * drifts, jitter averaged). The grid keeps the nominal period and stays
 * put, so a camera whose clock runs fast or slow crosses its edge alone,
 * at the cost of one of its frames, and drags no other across. While the
 * rig settles (a camera placed anew), or when it would bring the farthest
 * camera a quarter period nearer, the grid walks, a little per frameset,
 * to the middle of the smallest arc that holds the phases of the cameras
 * seen lately (members or not: one missing frame must not move it), so
 * the frameset's instant sits among its cameras (the least any camera's
 * skeleton has to be moved to it: fusion/align.h).
 */
static void follow(struct sync *s, int64_t t, const int *member)
{
	int64_t p[MOCAP_MAX_CAMERAS];
	int64_t gap = -1, lo = 0, hi = 0, step, worst = 0;
	int n = 0;

	for (int c = 0; c < s->ncameras; c++) {
		if (member[c] >= 0) {
			int64_t d = sat_sub64(s->ring[c][member[c]].fb.f.utime,
					      t);

			s->phase[c] = rewrap(s, sat_add64(s->phase[c],
				sat_sub64(d, s->phase[c]) / PHASE_GAIN));
		}
		if (s->have_phase[c] &&
		    sat_sub64(s->newest, s->last_seen[c]) <=
			    PHASE_STALE * s->period) {
			int64_t a = s->phase[c] < 0 ? -s->phase[c]
						    : s->phase[c];

			if (a > worst)
				worst = a;
			p[n++] = wrap(s, s->phase[c]);
		}
	}
	if (n == 0)
		return;
	sort64(p, n);
	/* the largest gap between neighbours on the circle; the arc is the
	 * rest, from the phase after it round to the phase before it */
	for (int i = 0; i < n; i++) {
		int64_t next = i + 1 < n ? p[i + 1] : p[0] + s->period;

		if (next - p[i] > gap) {
			gap = next - p[i];
			lo = i + 1 < n ? p[i + 1] : p[0];
			hi = p[i];
		}
	}
	if (hi < lo)
		hi += s->period;
	if (s->settle <= 0 && (hi - lo) / 2 + s->period / 4 >= worst)
		return;
	if (s->settle > 0)
		s->settle--;
	step = wrap(s, lo + (hi - lo) / 2);
	if (step > s->period / CENTRE_STEP_DIV)
		step = s->period / CENTRE_STEP_DIV;
	if (step < -s->period / CENTRE_STEP_DIV)
		step = -s->period / CENTRE_STEP_DIV;
	s->ref = sat_add64(s->ref, step);
	for (int c = 0; c < s->ncameras; c++)
		if (s->have_phase[c])
			s->phase[c] = rewrap(s, s->phase[c] - step);
}

/* Frames still pending for the last frameset's slot or before (a second
 * frame of a camera for T; a camera whose phase just wrapped) are late. */
static void drop_late(struct sync *s)
{
	for (int c = 0; c < s->ncameras; c++)
		for (int i = 0; i < RING; i++) {
			struct slot *sl = &s->ring[c][i];

			if (sl->used && i != s->handed[c] &&
			    instant_of(s, c, sl->fb.f.utime) <
				    sat_add64(s->last_t, s->half)) {
				sl->used = 0;
				s->stats[c].late++;
			}
		}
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
		member[c] = member_of(s, c, t);
		if (member[c] < 0 && oldest(s, c) < 0 && !timed_out)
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
	follow(s, t, member);
	drop_late(s);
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
