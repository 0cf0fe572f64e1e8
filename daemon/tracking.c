/*
 * tracking.c - see tracking.h.
 */
#include "tracking.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "log.h"

struct tcam {
	struct tracker *tr;
	struct tracker *next;	/* tracking_prepare()'s, until commit */
	int state;		/* enum tracker_state, -1 never ran */
	int announced;		/* "the tracker runs on camera c" logged */
	float confidence;
	int64_t since_mono;	/* of the last acquisition */
	int64_t frames, no_depth, errors;
	int acquisitions, losses;	/* since start, across reloads */
	int acq_base, loss_base;	/* ... before the current tracker */
	/* cost since the last tracking_get_camera(reset) */
	int64_t cost_us_sum, cost_us_max, cost_n;
	/* the log's rate limit */
	int64_t last_log;
	int quiet_acq, quiet_loss;
};

struct tracking {
	const struct conf *conf;
	int ncameras;
	struct tcam cam[MOCAP_MAX_CAMERAS];
};

static void free_set(struct tracking *t, int next)
{
	for (int c = 0; c < t->ncameras; c++) {
		struct tracker **p = next ? &t->cam[c].next : &t->cam[c].tr;

		tracker_destroy(*p);
		*p = NULL;
	}
}

/* One tracker per camera into cam[].tr or cam[].next: all or none. */
static int make_set(struct tracking *t, const struct tracker_config *cfg,
		    int next, char *err, size_t errlen)
{
	char why[256];

	for (int c = 0; c < t->ncameras; c++) {
		struct tracker *tr = tracker_create(cfg, why, sizeof(why));

		if (!tr) {
			snprintf(err, errlen, "camera %d: %s", c, why);
			free_set(t, next);
			return -ENOMEM;
		}
		if (next)
			t->cam[c].next = tr;
		else
			t->cam[c].tr = tr;
	}
	return 0;
}

struct tracking *tracking_create(const struct conf *c, int ncameras,
				 char *err, size_t errlen)
{
	struct tracking *t;

	if (ncameras < 1 || ncameras > MOCAP_MAX_CAMERAS) {
		snprintf(err, errlen, "tracker: %d cameras, expected 1..%d",
			 ncameras, MOCAP_MAX_CAMERAS);
		return NULL;
	}
	t = calloc(1, sizeof(*t));
	if (!t) {
		snprintf(err, errlen, "tracker: out of memory");
		return NULL;
	}
	t->conf = c;
	t->ncameras = ncameras;
	for (int i = 0; i < ncameras; i++)
		t->cam[i].state = -1;
	if (make_set(t, &c->tracker, 0, err, errlen) < 0) {
		free(t);
		return NULL;
	}
	return t;
}

void tracking_destroy(struct tracking *t)
{
	if (!t)
		return;
	free_set(t, 0);
	free_set(t, 1);
	free(t);
}

/* What the rate limit held back, as words for the next line. */
static void held_back(struct tcam *k, char *buf, size_t len)
{
	char a[48] = "", b[48] = "";

	buf[0] = '\0';
	if (k->quiet_acq)
		snprintf(a, sizeof(a), "%d acquisition%s", k->quiet_acq,
			 k->quiet_acq > 1 ? "s" : "");
	if (k->quiet_loss)
		snprintf(b, sizeof(b), "%d loss%s", k->quiet_loss,
			 k->quiet_loss > 1 ? "es" : "");
	if (a[0] || b[0])
		snprintf(buf, len, " (and %s%s%s before it, not logged: at most "
			 "one line every %d s)", a, a[0] && b[0] ? " and " : "",
			 b, TRACKING_LOG_US / 1000000);
	k->quiet_acq = k->quiet_loss = 0;
}

static int may_log(struct tcam *k, int64_t now)
{
	return !k->last_log || now - k->last_log >= TRACKING_LOG_US;
}

/* A person acquired or lost on camera c: one line, rate-limited. */
static void news(struct tcam *k, int c, int acquired,
		 const struct tracker_report *rep, const struct skeleton *s,
		 int64_t now)
{
	char more[128];

	if (!may_log(k, now)) {
		if (acquired)
			k->quiet_acq++;
		else
			k->quiet_loss++;
		return;
	}
	held_back(k, more, sizeof(more));
	k->last_log = now;
	if (acquired) {
		const struct skeleton_layout *lay =
			skeleton_layout_get(s->layout);
		const float *p = lay ? s->joint[lay->root].pos : NULL;
		float d = p ? sqrtf(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
			    : 0.0f;

		log_info("camera %d: tracker acquired a person (%.2f m tall, "
			 "%.1f m away)%s", c, (double)rep->height_m, (double)d,
			 more);
	} else {
		log_info("camera %d: tracker lost the person after %.1f s%s", c,
			 (double)(now - k->since_mono) / 1e6, more);
	}
}

int tracking_frame(struct tracking *t, struct camera_frame *f,
		   int64_t now_mono)
{
	const struct conf *c = t->conf;
	struct tracker_report rep;
	struct tcam *k;
	int was, rc;

	if (f->camera < 0 || f->camera >= t->ncameras)
		return 0;	/* sync drops it and counts it */
	if (c->role == ROLE_CAPTURE && !(c->capture_mask & (1u << f->camera)))
		return 0;	/* this node does not publish it */
	if (c->tracker_enable == CONF_TRACKER_NO ||
	    (c->tracker_enable == CONF_TRACKER_AUTO && f->skel.layout != 0))
		return 0;
	k = &t->cam[f->camera];
	if (!f->depth) {
		k->no_depth++;
		return 0;
	}
	if (!k->announced) {
		k->announced = 1;
		if (c->tracker_enable == CONF_TRACKER_AUTO)
			log_info("camera %d: its frames bring no skeleton: the "
				 "tracker fits one to its depth", f->camera);
		else
			log_info("camera %d: the tracker fits its skeleton "
				 "([tracker] enable = yes: the sensor's own is "
				 "replaced)", f->camera);
	}
	rc = tracker_step(k->tr, f, &f->skel, &rep);
	k->frames++;
	k->cost_us_sum += rep.cost_us;
	if (rep.cost_us > k->cost_us_max)
		k->cost_us_max = rep.cost_us;
	k->cost_n++;
	if (rc < 0) {
		/* a frame beyond its bounds, or a failure inside: the
		 * skeleton it wrote has every joint NOT_TRACKED */
		if (!k->errors++)
			log_warnx("camera %d: tracker: %s (frame %dx%d, "
				  "fx %g fy %g: expected depth, at most "
				  "1024x1024, focal lengths in 0..1e5 px); such "
				  "frames give no skeleton and are counted",
				  f->camera, rc == -EINVAL ? "frame refused"
				  : "failed", f->k.width, f->k.height,
				  (double)f->k.fx, (double)f->k.fy);
	}
	was = k->state;
	k->state = rep.state;
	k->confidence = f->skel.confidence;
	k->acquisitions = k->acq_base + rep.acquisitions;
	k->losses = k->loss_base + rep.losses;
	/* news when a skeleton starts (the acquisition's fits spread over
	 * a few frames are done) and when one that was there ends */
	if (was != TRACKER_TRACKING && rep.state == TRACKER_TRACKING) {
		k->since_mono = now_mono;
		news(k, f->camera, 1, &rep, &f->skel, now_mono);
	} else if (was == TRACKER_TRACKING &&
		   rep.state == TRACKER_SEARCHING) {
		news(k, f->camera, 0, &rep, &f->skel, now_mono);
	}
	return 1;
}

void tracking_tick(struct tracking *t, int64_t now_mono)
{
	static const char *const what[] = { "searching (nobody in view)",
					    "acquiring", "tracking" };

	for (int c = 0; c < t->ncameras; c++) {
		struct tcam *k = &t->cam[c];
		char more[128];

		if ((!k->quiet_acq && !k->quiet_loss) || !may_log(k, now_mono))
			continue;
		held_back(k, more, sizeof(more));
		k->last_log = now_mono;
		log_info("camera %d: tracker now %s%s", c,
			 k->state >= 0 && k->state <= 2 ? what[k->state] : "?",
			 more);
	}
}

int tracking_prepare(struct tracking *t, const struct tracker_config *cfg,
		     char *why, size_t whylen)
{
	free_set(t, 1);
	return make_set(t, cfg, 1, why, whylen);
}

void tracking_commit(struct tracking *t)
{
	for (int c = 0; c < t->ncameras; c++) {
		struct tcam *k = &t->cam[c];

		if (!k->next)
			continue;
		tracker_destroy(k->tr);
		k->tr = k->next;
		k->next = NULL;
		/* a new tracker knows nobody: the next acquisition is news;
		 * its counters start from 0 */
		if (k->state > TRACKER_SEARCHING)
			k->state = TRACKER_SEARCHING;
		k->acq_base = k->acquisitions;
		k->loss_base = k->losses;
	}
}

void tracking_abort(struct tracking *t)
{
	free_set(t, 1);
}

int tracking_get_camera(struct tracking *t, int camera,
			struct tracking_camera *out, int reset)
{
	struct tcam *k;

	if (!t || camera < 0 || camera >= t->ncameras)
		return -EINVAL;
	k = &t->cam[camera];
	memset(out, 0, sizeof(*out));
	out->state = k->state;
	out->confidence = k->confidence;
	out->cost_ms = k->cost_n ? (float)((double)k->cost_us_sum /
					   (double)k->cost_n / 1000.0)
				 : 0.0f;
	out->cost_max_ms = (float)((double)k->cost_us_max / 1000.0);
	out->frames = k->frames;
	out->no_depth = k->no_depth;
	out->errors = k->errors;
	out->acquisitions = k->acquisitions;
	out->losses = k->losses;
	if (reset)
		k->cost_us_sum = k->cost_us_max = k->cost_n = 0;
	return 0;
}
