/*
 * tracker_frames.h - the input both of the tracker's fuzz targets take
 * (fuzz_tracker.c: the whole step; fuzz_tracker_input.c: its depth input
 * alone) and its decoder into camera frames. Header-only (static: one copy
 * per target); the frame buffers are its own.
 *
 * Input (little-endian):
 *   [0]      flags: bit 0 colour present; bit 1 a scene drawn from the
 *            payload (a room and a person: walls, floor, torso, head,
 *            arms, legs) instead of raw depth; bit 2 tracker_reset()
 *            first; bits 3-4 + 1 frames stepped (the person moves a
 *            little in each); bit 5 a frame without depth
 *   [1..4]   width, height: int16 each, any value
 *   [5..20]  fx, fy, cx, cy: float bit patterns
 *   [21..]   payload: raw depth (uint16, tiled over the image) and colour
 *            (the same bytes), or the scene's parameters
 * Under libFuzzer (FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION, make fuzz) an
 * in-bounds image larger than the target's cap is taken at 1/s of its
 * size (the intrinsics too, as a sensor binned by s), so that executions
 * are cheap enough for 10^7; the tracker takes any size, and sizes beyond
 * its bounds still go to it as they are. The gcc driver (make test's
 * replay) keeps the seeds' real sizes.
 */
#ifndef MOCAP_FUZZ_TRACKER_FRAMES_H
#define MOCAP_FUZZ_TRACKER_FRAMES_H

#include <stdlib.h>
#include <string.h>

#include "model/frame.h"
#include "tracker/tracker.h"

#define MAXW TRACKER_MAX_WIDTH
#define MAXH TRACKER_MAX_HEIGHT

static uint16_t depth[MAXW * MAXH];
static uint8_t colour[MAXW * MAXH * 3];

struct fuzz_frames {
	int flags, w, h, frames;
	struct camera_frame f;
	const uint8_t *pay;
	size_t npay;
};

static float get_f32(const uint8_t *p)
{
	uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 |
		     (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
	float f;

	memcpy(&f, &u, sizeof(f));
	return f;
}

static uint8_t byte_at(const uint8_t *d, size_t n, size_t i)
{
	return n ? d[i % n] : 0;
}

/* A room and a person, their sizes and places from the payload. */
static void scene(int w, int h, const uint8_t *d, size_t n, int frame)
{
	int wall = 1500 + byte_at(d, n, 0) * 22;	/* 1.5..7.1 m */
	int zp = 900 + byte_at(d, n, 1) * 16;		/* 0.9..5 m */
	int cu = w / 4 + byte_at(d, n, 2) * w / 512 + frame * 2;
	int ph = h / 3 + byte_at(d, n, 3) * h / 512;	/* person, px */
	int top = byte_at(d, n, 4) * h / 1024;
	int tw = ph / 6 + 1, arm = byte_at(d, n, 5) % 4;
	int noise = byte_at(d, n, 6) % 64;

	for (int v = 0; v < h; v++)
		for (int u = 0; u < w; u++) {
			int z = wall;
			int dv = v - top, du = u - cu;

			if (v > h * 2 / 3)	/* the floor, nearer below */
				z = wall - (v - h * 2 / 3) * (wall - 800) /
					       (h / 3 + 1);
			if (dv >= 0 && dv < ph) {
				int head = dv < ph / 8 &&
					   du * du * 64 < ph * ph;
				int torso = dv >= ph / 8 && dv < ph / 2 &&
					    abs(du) < tw;
				int legs = dv >= ph / 2 && abs(du) < tw &&
					   abs(du) > tw / 5;
				int arms = dv >= ph / 8 + arm * ph / 16 &&
					   dv < ph / 8 + arm * ph / 16 +
							ph / 14 &&
					   abs(du) < tw * 3;

				if (head || torso || legs || arms)
					z = zp + (du * du) / (tw + 1);
			}
			if (noise && byte_at(d, n, (size_t)(u * 31 + v * 17)) <
					     noise)
				z = 0;	/* holes */
			depth[(size_t)v * w + u] = (uint16_t)(z > 0 ? z : 0);
		}
}

/* The tracker the target keeps across inputs (created on the first, with
 * the defaults and `work_width` when > 0), tracker_reset() first when the
 * input's flag says so. Aborts if it cannot be created. */
static struct tracker *fuzz_tracker(const struct fuzz_frames *ff,
				    int work_width, struct tracker_config *c)
{
	static struct tracker *t;
	char err[256];

	if (!t) {
		tracker_config_default(c, 20);
		if (work_width > 0)
			c->work_width = work_width;
		t = tracker_create(c, err, sizeof(err));
		if (!t)
			abort();
	}
	if (ff->flags & 4)
		tracker_reset(t);
	return t;
}

/* The input's header into *ff, an in-bounds image beyond cap_w x cap_h
 * binned under libFuzzer. -1 for an input too short to hold one. */
static int fuzz_frames_decode(const uint8_t *data, size_t size, int cap_w,
			      int cap_h, struct fuzz_frames *ff)
{
	int w, h;

	if (size < 21)
		return -1;
	memset(ff, 0, sizeof(*ff));
	ff->flags = data[0];
	w = (int16_t)(data[1] | data[2] << 8);
	h = (int16_t)(data[3] | data[4] << 8);
	ff->f.k.fx = get_f32(data + 5);
	ff->f.k.fy = get_f32(data + 9);
	ff->f.k.cx = get_f32(data + 13);
	ff->f.k.cy = get_f32(data + 17);
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
	if (w > 0 && h > 0 && w <= MAXW && h <= MAXH &&
	    (w > cap_w || h > cap_h)) {
		int s = (w + cap_w - 1) / cap_w;

		if ((h + cap_h - 1) / cap_h > s)
			s = (h + cap_h - 1) / cap_h;
		w /= s;
		h /= s;
		ff->f.k.fx /= (float)s;
		ff->f.k.fy /= (float)s;
		ff->f.k.cx /= (float)s;
		ff->f.k.cy /= (float)s;
	}
#else
	(void)cap_w;
	(void)cap_h;
#endif
	ff->w = w;
	ff->h = h;
	ff->f.k.width = w;
	ff->f.k.height = h;
	ff->pay = data + 21;
	ff->npay = size - 21;
	ff->frames = 1 + ((ff->flags >> 3) & 3);
	return 0;
}

/* Frame i of the input into the buffers (the tracker must refuse an image
 * beyond its bounds before it reads a pixel, so those get none). */
static void fuzz_frames_fill(struct fuzz_frames *ff, int i)
{
	const int w = ff->w, h = ff->h, flags = ff->flags;

	if (w > 0 && h > 0 && w <= MAXW && h <= MAXH) {
		size_t px = (size_t)w * (size_t)h;

		if (flags & 2) {
			scene(w, h, ff->pay, ff->npay, i);
		} else {
			for (size_t k = 0; k < px; k++)
				depth[k] = (uint16_t)(byte_at(ff->pay,
					ff->npay, 2 * k) | byte_at(ff->pay,
					ff->npay, 2 * k + 1) << 8);
		}
		for (size_t k = 0; (flags & 1) && k < px * 3; k++)
			colour[k] = byte_at(ff->pay, ff->npay, k + 7);
	}
	ff->f.depth = flags & 32 ? NULL : depth;
	ff->f.colour = flags & 1 ? colour : NULL;
}

#endif
