/*
 * fuzz_tracker.c - the tracker's input (tracker/tracker.h): arbitrary depth
 * and colour bytes, image sizes within and beyond its bounds, and any bit
 * pattern for the intrinsics (NaN, infinities, 0, negative), into one
 * tracker kept across inputs (so its room, person and fit carry over, as
 * in the daemon). Seeded with tests/fuzz/corpus/tracker (made by
 * mkcorpus.c: person-shaped scenes at the sensors' sizes, raw depth, sizes
 * beyond the bounds, NaN focal lengths) and tests/data/bad-inputs.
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
 * in-bounds image larger than FUZZ_W x FUZZ_H is taken at 1/s of its size
 * (the intrinsics too, as a sensor binned by s): a VGA frame costs ~10 ms
 * under ASan, so 10^7 executions need small frames; the tracker takes any
 * size, and sizes beyond its bounds still go to it as they are. The gcc
 * driver (make test's replay) keeps the seeds' real sizes.
 * What must hold, else abort(): tracker_step() returns 0, -EINVAL or
 * -ENOMEM; its skeleton has the configured layout and the body's
 * convention, a confidence in 0..1, joint states 0..2, finite positions
 * for every joint not NOT_TRACKED; its report's state is 0..2.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"
#include "tracker/tracker.h"

#define MAXW TRACKER_MAX_WIDTH
#define MAXH TRACKER_MAX_HEIGHT
#define FUZZ_W 160
#define FUZZ_H 120

static uint16_t depth[MAXW * MAXH];
static uint8_t colour[MAXW * MAXH * 3];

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

static void check(int rc, const struct skeleton *s,
		  const struct tracker_report *rep, int layout)
{
	if (rc != 0 && rc != -EINVAL && rc != -ENOMEM)
		abort();
	if (s->layout != layout || s->convention != SKELETON_BODY ||
	    !(s->confidence >= 0.0f && s->confidence <= 1.0f))
		abort();
	for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
		const struct joint_sample *js = &s->joint[j];

		if (js->state < JOINT_NOT_TRACKED || js->state > JOINT_TRACKED)
			abort();
		if (js->state != JOINT_NOT_TRACKED &&
		    (!isfinite(js->pos[0]) || !isfinite(js->pos[1]) ||
		     !isfinite(js->pos[2]) || !(js->conf >= 0.0f &&
						js->conf <= 1.0f)))
			abort();
	}
	if (rep->state < TRACKER_SEARCHING || rep->state > TRACKER_TRACKING)
		abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct tracker *t;
	static struct tracker_config c;
	struct camera_frame f;
	const uint8_t *pay;
	size_t npay;
	int flags, w, h, frames;
	char err[256];

	if (!t) {
		tracker_config_default(&c, 20);
		t = tracker_create(&c, err, sizeof(err));
		if (!t)
			abort();
	}
	if (size < 21)
		return 0;
	flags = data[0];
	w = (int16_t)(data[1] | data[2] << 8);
	h = (int16_t)(data[3] | data[4] << 8);
	memset(&f, 0, sizeof(f));
	f.k.fx = get_f32(data + 5);
	f.k.fy = get_f32(data + 9);
	f.k.cx = get_f32(data + 13);
	f.k.cy = get_f32(data + 17);
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
	if (w > 0 && h > 0 && w <= MAXW && h <= MAXH &&
	    (w > FUZZ_W || h > FUZZ_H)) {
		int s = (w + FUZZ_W - 1) / FUZZ_W;

		if ((h + FUZZ_H - 1) / FUZZ_H > s)
			s = (h + FUZZ_H - 1) / FUZZ_H;
		w /= s;
		h /= s;
		f.k.fx /= (float)s;
		f.k.fy /= (float)s;
		f.k.cx /= (float)s;
		f.k.cy /= (float)s;
	}
#endif
	f.k.width = w;
	f.k.height = h;
	pay = data + 21;
	npay = size - 21;
	if (flags & 4)
		tracker_reset(t);
	frames = 1 + ((flags >> 3) & 3);
	for (int i = 0; i < frames; i++) {
		struct skeleton out;
		struct tracker_report rep;
		int rc;

		/* the buffers hold any in-bounds image; beyond the bounds the
		 * tracker must refuse before it reads a pixel */
		if (w > 0 && h > 0 && w <= MAXW && h <= MAXH) {
			size_t px = (size_t)w * (size_t)h;

			if (flags & 2) {
				scene(w, h, pay, npay, i);
			} else {
				for (size_t k = 0; k < px; k++)
					depth[k] = (uint16_t)(byte_at(pay,
						npay, 2 * k) | byte_at(pay,
						npay, 2 * k + 1) << 8);
			}
			for (size_t k = 0; (flags & 1) && k < px * 3; k++)
				colour[k] = byte_at(pay, npay, k + 7);
		}
		f.depth = flags & 32 ? NULL : depth;
		f.colour = flags & 1 ? colour : NULL;
		memset(&out, 0x5a, sizeof(out));
		rc = tracker_step(t, &f, &out, &rep);
		check(rc, &out, &rep, c.layout);
	}
	return 0;
}
