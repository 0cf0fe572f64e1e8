/*
 * sim_take.h - a short simulator take with a person in it, for the driver
 * tests that play depth through the real driver paths (fakenect, OniFile)
 * and check that the tracker stage makes skeletons of it. Header-only test
 * code (static functions), shared by test_freenect.c and test_openni2.c.
 *
 * sim_take_make(): one simulated depth-only camera (sensor_skeleton = no,
 * surface_detail = yes, the walk scenario) of w x h, n frames of depth (mm)
 * and colour, and the ground truth in that camera's frame. The truth goes
 * to the child process that reads the driver through a file
 * (sim_take_save_truth / sim_take_load_truth). track_score_frame() runs
 * one frame through the daemon's tracker stage (daemon/tracking.h, as the
 * loop does) and scores its skeleton against the truth of frame `index`.
 */
#ifndef MOCAP_TESTS_SIM_TAKE_H
#define MOCAP_TESTS_SIM_TAKE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "daemon/tracking.h"
#include "drivers/sim/sim.h"

struct sim_take {
	int n, w, h;
	struct intrinsics k;
	uint16_t *depth;	/* n frames of w*h mm */
	uint8_t *colour;	/* n frames of w*h*3 RGB8 */
	float (*truth)[SKELETON_MAX_JOINTS][3];	/* camera frame, m */
	int8_t (*truth_state)[SKELETON_MAX_JOINTS];
};

static inline int sim_take_alloc(struct sim_take *t, int w, int h, int n)
{
	size_t px = (size_t)w * (size_t)h;

	memset(t, 0, sizeof(*t));
	t->n = n;
	t->w = w;
	t->h = h;
	t->depth = (uint16_t *)calloc((size_t)n * px, 2);
	t->colour = (uint8_t *)calloc((size_t)n * px, 3);
	t->truth = (float (*)[SKELETON_MAX_JOINTS][3])calloc(
		(size_t)n, sizeof(*t->truth));
	t->truth_state = (int8_t (*)[SKELETON_MAX_JOINTS])calloc(
		(size_t)n, sizeof(*t->truth_state));
	return t->depth && t->colour && t->truth && t->truth_state ? 0 : -1;
}

static inline void sim_take_free(struct sim_take *t)
{
	free(t->depth);
	free(t->colour);
	free(t->truth);
	free(t->truth_state);
}

static inline int sim_take_make(struct sim_take *t, int w, int h, int n,
				char *err, size_t errlen)
{
	static struct frameset fs;
	struct sim_options o;
	struct skeleton truth;
	struct pose ext;
	struct sim *s;
	char why[128], v[32];
	size_t px = (size_t)w * (size_t)h;

	sim_options_default(&o);
	snprintf(v, sizeof(v), "%d", w);
	sim_options_set(&o, "width", v, why, sizeof(why));
	snprintf(v, sizeof(v), "%d", h);
	sim_options_set(&o, "height", v, why, sizeof(why));
	sim_options_set(&o, "cameras", "1", why, sizeof(why));
	sim_options_set(&o, "sensor_skeleton", "no", why, sizeof(why));
	sim_options_set(&o, "surface_detail", "yes", why, sizeof(why));
	sim_options_set(&o, "drop_rate", "0", why, sizeof(why));
	snprintf(o.face_image, sizeof(o.face_image), "%s/share/face.ppm",
		 getenv("BUILD") ? getenv("BUILD") : "build");
	if (sim_take_alloc(t, w, h, n) < 0) {
		snprintf(err, errlen, "out of memory");
		return -1;
	}
	s = sim_create(&o, err, errlen);
	if (!s)
		return -1;
	sim_extrinsics(s, 0, &ext);
	for (int i = 0; i < n; i++) {
		if (sim_next(s, &fs, &truth) < 0 || !fs.present[0] ||
		    !fs.cam[0].depth || !fs.cam[0].colour) {
			snprintf(err, errlen, "sim frame %d: no depth", i);
			sim_destroy(s);
			return -1;
		}
		t->k = fs.cam[0].k;
		memcpy(t->depth + (size_t)i * px, fs.cam[0].depth, px * 2);
		memcpy(t->colour + (size_t)i * px * 3, fs.cam[0].colour, px * 3);
		for (int j = 0; j < truth.layout; j++) {
			pose_apply_inverse(&ext, truth.joint[j].pos,
					   t->truth[i][j]);
			t->truth_state[i][j] = truth.joint[j].state;
		}
	}
	sim_destroy(s);
	return 0;
}

static inline int sim_take_save_truth(const struct sim_take *t,
				      const char *path)
{
	FILE *f = fopen(path, "wb");
	int ok = f && fwrite(&t->n, sizeof(t->n), 1, f) == 1 &&
		 fwrite(t->truth, sizeof(*t->truth), (size_t)t->n, f) ==
			 (size_t)t->n &&
		 fwrite(t->truth_state, sizeof(*t->truth_state), (size_t)t->n,
			f) == (size_t)t->n;

	if (f && fclose(f))
		ok = 0;
	return ok ? 0 : -1;
}

static inline int sim_take_load_truth(struct sim_take *t, const char *path)
{
	FILE *f = fopen(path, "rb");
	int n = 0, ok;

	ok = f && fread(&n, sizeof(n), 1, f) == 1 && n > 0 && n < 100000 &&
	     sim_take_alloc(t, 1, 1, n) == 0 &&
	     fread(t->truth, sizeof(*t->truth), (size_t)n, f) == (size_t)n &&
	     fread(t->truth_state, sizeof(*t->truth_state), (size_t)n, f) ==
		     (size_t)n;
	if (f)
		fclose(f);
	return ok ? 0 : -1;
}

struct track_score {
	int frames;		/* frames through the stage */
	int tracked;		/* ... with >= 10 joints TRACKED */
	int body;		/* ... whose skeleton has the tracker's marks:
				   layout 20, convention SKELETON_BODY */
	double err_sum;		/* m, over TRACKED joints against the truth */
	int err_n;
};

/* One frame of the driver through the tracker stage, scored against the
 * truth of take frame `index` (-1: unknown, not scored). */
static inline void track_score_frame(struct tracking *tr,
				     struct camera_frame *f,
				     const struct sim_take *truth, int index,
				     int64_t now, struct track_score *sc)
{
	int nt = 0;

	tracking_frame(tr, f, now);
	sc->frames++;
	sc->body += f->skel.layout == 20 &&
		    f->skel.convention == SKELETON_BODY;
	for (int j = 0; j < f->skel.layout; j++) {
		const float *p = f->skel.joint[j].pos, *q;

		if (f->skel.joint[j].state != JOINT_TRACKED)
			continue;
		nt++;
		if (index < 0 || index >= truth->n ||
		    truth->truth_state[index][j] == JOINT_NOT_TRACKED)
			continue;
		q = truth->truth[index][j];
		sc->err_sum += sqrt((double)(p[0] - q[0]) * (p[0] - q[0]) +
				    (double)(p[1] - q[1]) * (p[1] - q[1]) +
				    (double)(p[2] - q[2]) * (p[2] - q[2]));
		sc->err_n++;
	}
	sc->tracked += nt >= 10;
}

#endif /* MOCAP_TESTS_SIM_TAKE_H */
