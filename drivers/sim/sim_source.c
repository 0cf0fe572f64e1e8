/*
 * sim_source.c - the simulator as a frame source ("sim", "sim:SCENARIO").
 *
 * read() hands out one camera frame per call: the present cameras of the
 * current frameset in order, then the next frameset is rendered. With
 * opt->realtime the framesets are paced at the capture rate on
 * CLOCK_MONOTONIC through next_due(); otherwise they come as fast as the
 * caller reads. truth() looks up a small ring of recent framesets' truths.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../clock.h"
#include "sim_internal.h"

#define TRUTH_RING 16

struct sim_src {
	struct sim *sim;
	struct frameset fs;
	int have, next_cam, ended, realtime;
	int64_t t0_mono;
	struct {
		int64_t utime;
		struct skeleton s;
	} ring[TRUTH_RING];
	int nring, ring_head;
	struct skeleton truth;
};

static int src_open(void **impl, const char *arg,
		    const struct source_options *opt, char *err,
		    size_t errlen)
{
	struct sim_options o;
	struct sim_src *p;
	char e[256];

	if (opt && opt->sim)
		o = *opt->sim;
	else
		sim_options_default(&o);
	if (arg && *arg) {
		if (sim_scenario_parse(arg) < 0) {
			snprintf(err, errlen, "sim:%s: unknown scenario, "
				 "expected one of walk, turn, box, idle, "
				 "crouch, leave, spin, figure8, dance, reach",
				 arg);
			return -EINVAL;
		}
		snprintf(o.scenario, sizeof(o.scenario), "%s", arg);
	}
	if (opt && !opt->want_images)
		o.render_depth = o.render_colour = 0;
	p = calloc(1, sizeof(*p));
	if (!p) {
		snprintf(err, errlen, "sim: out of memory");
		return -ENOMEM;
	}
	p->sim = sim_create(&o, e, sizeof(e));
	if (!p->sim) {
		snprintf(err, errlen, "%s", e);
		free(p);
		return -EINVAL;
	}
	p->realtime = opt ? opt->realtime : 0;
	p->t0_mono = mono_us();
	/*
	 * A start_utime still ahead (or under a second behind) is a common
	 * start instant: frame n is due when the wall clock reads start_utime
	 * + n periods, so rigs split over several processes (capture nodes)
	 * emit in lockstep, like a genlocked studio.
	 */
	if (o.start_utime) {
		struct timespec ts;
		int64_t ahead;

		clock_gettime(CLOCK_REALTIME, &ts);
		ahead = o.start_utime - ((int64_t)ts.tv_sec * 1000000 +
					 ts.tv_nsec / 1000);
		if (ahead > -1000000)
			p->t0_mono += ahead;
	}
	*impl = p;
	return 0;
}

static void src_close(void *impl)
{
	struct sim_src *p = impl;

	if (!p)
		return;
	sim_destroy(p->sim);
	free(p);
}

static int src_ncameras(void *impl)
{
	return sim_ncameras(((struct sim_src *)impl)->sim);
}

static int64_t src_period(void *impl)
{
	return sim_period_us(((struct sim_src *)impl)->sim);
}

static int src_fd(void *impl)
{
	return -1;
}

static int pending(const struct sim_src *p)
{
	if (!p->have)
		return 0;
	for (int c = p->next_cam; c < p->fs.ncameras; c++)
		if (p->fs.present[c])
			return 1;
	return 0;
}

static int64_t src_next_due(void *impl)
{
	struct sim_src *p = impl;

	if (!p->realtime || pending(p) || p->ended)
		return 0;
	return p->t0_mono + p->sim->frame * p->sim->period_us;
}

static int copy_frame(const struct camera_frame *f, struct frame_buf *out)
{
	size_t npx = (size_t)f->k.width * f->k.height;

	out->f = *f;
	out->f.depth = NULL;
	out->f.colour = NULL;
	if (f->depth && out->depth_buf) {
		if (out->depth_cap < npx)
			return -ENOSPC;
		memcpy(out->depth_buf, f->depth, npx * 2);
		out->f.depth = out->depth_buf;
	}
	if (f->colour && out->colour_buf) {
		if (out->colour_cap < npx * 3)
			return -ENOSPC;
		memcpy(out->colour_buf, f->colour, npx * 3);
		out->f.colour = out->colour_buf;
	}
	return 0;
}

static int src_read(void *impl, struct frame_buf *out)
{
	struct sim_src *p = impl;

	for (;;) {
		if (!pending(p)) {
			int rc;

			if (p->ended)
				return -ENODATA;
			if (p->realtime && mono_us() < src_next_due(p))
				return 0;
			rc = sim_next(p->sim, &p->fs, &p->truth);
			if (rc == -ENODATA) {
				p->ended = 1;
				p->have = 0;
				return -ENODATA;
			}
			if (rc < 0)
				return rc;
			p->ring[p->ring_head].utime = p->fs.utime;
			p->ring[p->ring_head].s = p->truth;
			p->ring_head = (p->ring_head + 1) % TRUTH_RING;
			if (p->nring < TRUTH_RING)
				p->nring++;
			p->have = 1;
			p->next_cam = 0;
			continue;
		}
		while (!p->fs.present[p->next_cam])
			p->next_cam++;
		{
			int rc = copy_frame(&p->fs.cam[p->next_cam], out);

			p->next_cam++;
			return rc < 0 ? rc : 1;
		}
	}
}

static int src_truth(void *impl, int64_t utime, struct skeleton *out)
{
	struct sim_src *p = impl;
	int64_t best = INT64_MAX;
	int bi = -1;

	for (int i = 0; i < p->nring; i++) {
		int64_t d = p->ring[i].utime - utime;

		d = d < 0 ? -d : d;
		if (d < best) {
			best = d;
			bi = i;
		}
	}
	if (bi < 0 || best > TRUTH_RING * p->sim->period_us)
		return -ENOENT;
	*out = p->ring[bi].s;
	return 0;
}

static int src_extrinsics(void *impl, int camera, struct pose *out)
{
	return sim_extrinsics(((struct sim_src *)impl)->sim, camera, out) ?
		-ENOENT : 0;
}

static int64_t src_malformed(void *impl)
{
	return 0;
}

/* The simulator's extrinsics are the rig's ground truth. */
static unsigned src_caps(void *impl)
{
	return SOURCE_CAP_TRUTH_EXTRINSICS;
}

const struct source_ops sim_source_ops = {
	.scheme = "sim",
	.open = src_open,
	.close = src_close,
	.ncameras = src_ncameras,
	.period_us = src_period,
	.fd = src_fd,
	.next_due = src_next_due,
	.read = src_read,
	.truth = src_truth,
	.extrinsics = src_extrinsics,
	.malformed = src_malformed,
	.caps = src_caps,
};
