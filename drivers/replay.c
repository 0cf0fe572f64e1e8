/*
 * replay.c - the "replay:FILE" source: camera frames from an LCM log.
 *
 * Reads MOCAP_CAMERA (camera_frame_t), MOCAP_TRUTH (skeleton_t) and
 * MOCAP_CALIBRATION (calibration_t) events from a log written by mocapd's
 * recorder, mocap-sim or any LCM tool (lcm-logger). Camera frames may come
 * on capture nodes' channels too (MOCAP_CAMERA/<node>, a log of the LAN):
 * as on the wire, each camera belongs to the first channel that carries
 * it, and the same camera on another channel (a node's frames republished
 * by a fusion node, publish_camera) is skipped and counted. Other channels
 * are skipped. A malformed camera frame is dropped and counted; a corrupt
 * record ends the replay with an error naming the file and byte offset.
 * All buffers are allocated at open.
 *
 * Pacing trusts no single time stamp. When a frame's utime jumps more than
 * REPLAY_JUMP_US (or 4 frame periods) from the last one paced, the next
 * camera frame is read ahead to tell: if it goes back to the old times,
 * the jump was one corrupt stamp, handed out at once, never waited for
 * (the daemon's gate refuses it, gate.h); if it continues from the jump,
 * the recording has a gap (forward, up to REPLAY_MAX_WAIT_US: waited for,
 * as recorded) or its clock stepped (back, or further forward: pacing goes
 * on from there at once).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "clock.h"
#include "../util/sat.h"
#include "camera_msg.h"
#include "lcmlog.h"
#include "source.h"

#include "mocap_calibration_t.h"

#define TRUTH_RING 64
/* Events scanned at open to learn the rig (cameras, calibration). */
#define SCAN_EVENTS 4000
/* A jump in utime that pacing looks twice at, µs. */
#define REPLAY_JUMP_US 1000000
/* The longest gap in a recording that real-time replay waits through. */
#define REPLAY_MAX_WAIT_US 30000000
/* Channel names kept per camera to tell its owner (longer ones compare
 * on their first bytes). */
#define REPLAY_CHANNEL_LEN 64

struct replay {
	struct lcmlog *log;
	int ncameras;
	int layout;		/* of the first skeleton in the log, 0 none */
	int64_t period_us;
	int realtime;
	double speed;
	int64_t t0_log, t0_mono;	/* pacing: first utime, its mono time */
	int64_t jump;			/* a utime jump not waited for, µs */
	int have_last;
	int64_t last_utime;		/* of the last frame paced */
	int ahead_jump;			/* the frame ahead is an outlier: at
					   once, and not paced by */
	int ended;
	int64_t malformed;
	char owner[MOCAP_MAX_CAMERAS][REPLAY_CHANNEL_LEN];  /* "" none yet */
	struct pose extr[MOCAP_MAX_CAMERAS];
	int have_extr[MOCAP_MAX_CAMERAS];
	struct { int64_t utime; struct skeleton s; } truth[TRUTH_RING];
	int ntruth, truth_head;
	/* the next camera frame, decoded ahead so pacing knows its time,
	 * and the one after it when a jump needs a second look */
	struct frame_buf ahead, peek;
	int have_ahead, have_peek;
	int peek_end;			/* reading the peek found the end */
	int peek_rc;			/* ... and what lcmlog_next said */
	char err[256];
};

static void take_calibration(struct replay *r, const struct lcmlog_event *ev)
{
	mocap_calibration_t m;

	if (mocap_calibration_t_decode(ev->data, 0, (int)ev->len, &m) < 0) {
		r->malformed++;
		return;
	}
	for (int i = 0; i < m.ncameras && i < 8; i++) {
		const mocap_camera_pose_t *p = &m.cameras[i];
		int ok = p->valid && p->camera >= 0 &&
			 p->camera < MOCAP_MAX_CAMERAS;

		for (int k = 0; ok && k < 9; k++)
			ok = isfinite(p->rotation[k]);
		for (int k = 0; ok && k < 3; k++)
			ok = isfinite(p->translation[k]);
		if (!ok)
			continue;
		memcpy(r->extr[p->camera].r, p->rotation, sizeof(p->rotation));
		memcpy(r->extr[p->camera].t, p->translation,
		       sizeof(p->translation));
		r->have_extr[p->camera] = 1;
	}
}

static void take_truth(struct replay *r, const struct lcmlog_event *ev)
{
	int64_t utime;
	int slot = r->truth_head;

	if (skeleton_msg_decode(ev->data, ev->len, &r->truth[slot].s, &utime,
				NULL, NULL, NULL, NULL, NULL, 0) < 0) {
		r->malformed++;
		return;
	}
	r->truth[slot].utime = utime;
	r->truth_head = (slot + 1) % TRUTH_RING;
	if (r->ntruth < TRUTH_RING)
		r->ntruth++;
}

/* MOCAP_CAMERA, or a capture node's MOCAP_CAMERA/<node>. */
static int camera_channel(const char *ch)
{
	return strncmp(ch, "MOCAP_CAMERA", 12) == 0 &&
	       (ch[12] == '\0' || (ch[12] == '/' && ch[13] != '\0'));
}

/* Whether camera c's frame on channel ch is its owner's (the first channel
 * that carried it; set on first sight). */
static int owned(struct replay *r, int c, const char *ch)
{
	if (!r->owner[c][0]) {
		snprintf(r->owner[c], sizeof(r->owner[c]), "%s", ch);
		return 1;
	}
	return strncmp(r->owner[c], ch, REPLAY_CHANNEL_LEN - 1) == 0;
}

#define PERIOD_STEPS 512

static int cmp_i64(const void *a, const void *b)
{
	int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;

	return x < y ? -1 : x > y;
}

/* Learn the cameras and the first calibration from the head of the log. */
static int scan(struct replay *r, struct frame_buf *scratch, char *err,
		size_t errlen)
{
	struct lcmlog_event ev;
	int64_t first = 0, prev[MOCAP_MAX_CAMERAS] = { 0 };
	int64_t best_period = 0;
	/* each camera's frame-to-frame steps: the period is their median
	 * (the smallest was used before, and a rig whose cameras sample with
	 * a millisecond of jitter, issue 17, read as 34 fps: sync's window of
	 * half a period then split its framesets) */
	int64_t steps[PERIOD_STEPS];
	int nsteps = 0;
	int rc = 0, n = 0, maxcam = -1, nwhy = 0;
	char why[160] = "", why_ch[REPLAY_CHANNEL_LEN] = "";

	while (n++ < SCAN_EVENTS &&
	       (rc = lcmlog_next(r->log, &ev, err, errlen)) > 0) {
		if (strcmp(ev.channel, "MOCAP_CALIBRATION") == 0) {
			take_calibration(r, &ev);
			continue;
		}
		if (!camera_channel(ev.channel))
			continue;
		if (camera_msg_decode(ev.data, ev.len, scratch,
				      nwhy ? NULL : why, sizeof(why)) < 0) {
			if (!nwhy++)
				snprintf(why_ch, sizeof(why_ch), "%s",
					 ev.channel);
			continue;
		}
		int c = scratch->f.camera;
		if (!owned(r, c, ev.channel))
			continue;
		if (c > maxcam)
			maxcam = c;
		if (!r->layout && scratch->f.skel.layout)
			r->layout = scratch->f.skel.layout;
		if (!first)
			first = scratch->f.utime;
		if (prev[c]) {
			int64_t d = scratch->f.utime - prev[c];
			if (d > 1000 && nsteps < PERIOD_STEPS)
				steps[nsteps++] = d;
		}
		prev[c] = scratch->f.utime;
	}
	if (maxcam < 0) {
		if ((!err[0] || rc >= 0) && nwhy)
			snprintf(err, errlen, "no valid MOCAP_CAMERA event in "
				 "the first %d events (%d refused; the first, "
				 "on %s: %s)", SCAN_EVENTS, nwhy, why_ch, why);
		else if (!err[0] || rc >= 0)
			snprintf(err, errlen, "no MOCAP_CAMERA event in "
				 "the first %d events", SCAN_EVENTS);
		return -ENODATA;
	}
	r->ncameras = maxcam + 1;
	if (nsteps) {
		qsort(steps, (size_t)nsteps, sizeof(steps[0]), cmp_i64);
		best_period = steps[nsteps / 2];
	}
	r->period_us = best_period ? best_period : 33333;
	err[0] = '\0';
	return lcmlog_rewind(r->log);
}

static void replay_close(void *impl)
{
	struct replay *r = impl;

	if (!r)
		return;
	lcmlog_close(r->log);
	free(r->ahead.depth_buf);
	free(r->ahead.colour_buf);
	free(r->peek.depth_buf);
	free(r->peek.colour_buf);
	free(r);
}

static int replay_open(void **impl, const char *arg,
		       const struct source_options *opt, char *err,
		       size_t errlen)
{
	struct replay *r = calloc(1, sizeof(*r));
	char why[256] = "";
	int rc;

	if (!r)
		return -ENOMEM;
	r->ahead.depth_cap = (size_t)MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
	r->ahead.colour_cap = r->ahead.depth_cap * 3;
	r->ahead.depth_buf = malloc(r->ahead.depth_cap * 2);
	r->ahead.colour_buf = malloc(r->ahead.colour_cap);
	r->peek.depth_cap = r->ahead.depth_cap;
	r->peek.colour_cap = r->ahead.colour_cap;
	r->peek.depth_buf = malloc(r->peek.depth_cap * 2);
	r->peek.colour_buf = malloc(r->peek.colour_cap);
	if (!r->ahead.depth_buf || !r->ahead.colour_buf || !r->peek.depth_buf ||
	    !r->peek.colour_buf) {
		snprintf(err, errlen, "replay: out of memory");
		replay_close(r);
		return -ENOMEM;
	}
	if (!arg || !*arg) {
		snprintf(err, errlen, "replay: expected replay:FILE");
		free(r);
		return -EINVAL;
	}
	r->log = lcmlog_open(arg, CAMERA_MSG_MAX_SIZE, err, errlen);
	if (!r->log) {
		replay_close(r);
		return -ENOENT;
	}
	rc = scan(r, &r->ahead, why, sizeof(why));
	if (rc < 0) {
		snprintf(err, errlen, "%s: %s", arg, why);
		replay_close(r);
		return rc;
	}
	r->realtime = opt ? opt->realtime : 0;
	r->jump = 4 * r->period_us > REPLAY_JUMP_US ? 4 * r->period_us
						   : REPLAY_JUMP_US;
	r->speed = opt && opt->speed > 0 ? opt->speed : 1.0;
	*impl = r;
	return 0;
}

static int replay_ncameras(void *impl)
{
	return ((struct replay *)impl)->ncameras;
}

static int64_t replay_period(void *impl)
{
	return ((struct replay *)impl)->period_us;
}

static int replay_fd(void *impl)
{
	return -1;
}

static int64_t replay_next_due(void *impl)
{
	struct replay *r = impl;
	double d;

	if (!r->realtime || !r->have_ahead || r->ahead_jump)
		return 0;
	/* saturating: a utime off by years is no overflow */
	d = (double)sat_sub64(r->ahead.f.utime, r->t0_log) / r->speed;
	if (d > 1e15)
		d = 1e15;
	if (d < -1e15)
		d = -1e15;
	return sat_add64(r->t0_mono, (int64_t)d);
}

/* The next valid camera frame of the log into fb (truth and calibration
 * taken on the way): 1, or what lcmlog_next() said (0 the end, < 0). */
static int next_camera(struct replay *r, struct frame_buf *fb)
{
	struct lcmlog_event ev;
	int rc;

	while ((rc = lcmlog_next(r->log, &ev, r->err, sizeof(r->err))) > 0) {
		if (strcmp(ev.channel, "MOCAP_TRUTH") == 0) {
			take_truth(r, &ev);
			continue;
		}
		if (strcmp(ev.channel, "MOCAP_CALIBRATION") == 0) {
			take_calibration(r, &ev);
			continue;
		}
		if (!camera_channel(ev.channel))
			continue;
		if (camera_msg_decode(ev.data, ev.len, fb, NULL, 0) < 0 ||
		    fb->f.camera >= r->ncameras) {
			r->malformed++;
			continue;
		}
		if (!owned(r, fb->f.camera, ev.channel)) {
			r->malformed++;	/* another sender's copy */
			continue;
		}
		return 1;
	}
	return rc;
}

/* The frame just decoded ahead: is it paced by, waited for? */
static void pace_ahead(struct replay *r)
{
	int64_t u = r->ahead.f.utime, p;

	r->ahead_jump = 0;
	if (!r->have_last || sat_absdiff64(u, r->last_utime) <= r->jump)
		return;
	if (!r->have_peek && !r->peek_end) {
		int rc = next_camera(r, &r->peek);

		r->have_peek = rc > 0;
		r->peek_end = rc <= 0;
		r->peek_rc = rc;
	}
	p = r->peek.f.utime;
	if (r->have_peek && sat_absdiff64(p, u) <= r->jump &&
	    sat_absdiff64(p, r->last_utime) > r->jump) {
		/* what follows continues from it: a gap in the recording,
		 * waited through as recorded, or its clock stepped: paced
		 * on from here at once */
		int64_t gap = sat_sub64(u, r->last_utime);

		if (gap > 0 && gap <= REPLAY_MAX_WAIT_US)
			return;
		r->t0_log = u;
		r->t0_mono = mono_us();
		return;
	}
	r->ahead_jump = 1;	/* one corrupt stamp: at once */
}

/* Hand the frame decoded ahead to the caller (images copied). */
static int give(struct replay *r, struct frame_buf *out)
{
	const struct camera_frame *f = &r->ahead.f;
	size_t pixels = (size_t)f->k.width * (size_t)f->k.height;

	if ((f->depth && out->depth_cap < pixels) ||
	    (f->colour && out->colour_cap < pixels * 3))
		return -ENOSPC;
	out->f = *f;
	if (f->depth) {
		memcpy(out->depth_buf, f->depth, pixels * 2);
		out->f.depth = out->depth_buf;
	}
	if (f->colour) {
		memcpy(out->colour_buf, f->colour, pixels * 3);
		out->f.colour = out->colour_buf;
	}
	r->have_ahead = 0;
	if (!r->ahead_jump) {
		r->have_last = 1;
		r->last_utime = f->utime;
	}
	r->ahead_jump = 0;
	return 1;
}

static int replay_read(void *impl, struct frame_buf *out)
{
	struct replay *r = impl;
	int rc;

	if (r->have_ahead)
		return replay_next_due(r) > mono_us() ? 0 : give(r, out);
	if (r->ended)
		return -ENODATA;
	if (r->have_peek) {	/* read ahead already: no copy, a swap */
		struct frame_buf tmp = r->ahead;

		r->ahead = r->peek;
		r->peek = tmp;
		r->have_peek = 0;
		rc = 1;
	} else if (r->peek_end) {
		rc = r->peek_rc;
	} else {
		rc = next_camera(r, &r->ahead);
	}
	if (rc > 0) {
		r->have_ahead = 1;
		if (!r->t0_log) {
			r->t0_log = r->ahead.f.utime;
			r->t0_mono = mono_us();
		}
		pace_ahead(r);
		return replay_read(r, out);
	}
	r->ended = 1;
	/* A record cut short is how a take ends after kill -9 or a power
	 * cut: everything before it was whole, so it is the end, with the
	 * reason kept in err. A corrupt record is an error. */
	return rc == 0 || rc == -ENOMSG ? -ENODATA : rc;
}

static int replay_truth(void *impl, int64_t utime, struct skeleton *out)
{
	struct replay *r = impl;
	int best = -1;
	int64_t bestd = 0;

	for (int i = 0; i < r->ntruth; i++) {
		int64_t d = sat_absdiff64(r->truth[i].utime, utime);
		if (best < 0 || d < bestd) {
			best = i;
			bestd = d;
		}
	}
	if (best < 0 || bestd > r->period_us / 2)
		return -ENOENT;
	*out = r->truth[best].s;
	return 0;
}

static int replay_extrinsics(void *impl, int camera, struct pose *out)
{
	struct replay *r = impl;

	if (camera < 0 || camera >= MOCAP_MAX_CAMERAS || !r->have_extr[camera])
		return -ENOENT;
	*out = r->extr[camera];
	return 0;
}

static int64_t replay_malformed(void *impl)
{
	return ((struct replay *)impl)->malformed;
}

static const char *replay_error(void *impl)
{
	return ((struct replay *)impl)->err;
}

static int replay_layout(void *impl)
{
	return ((struct replay *)impl)->layout;
}

const struct source_ops replay_source_ops = {
	.scheme = "replay",
	.open = replay_open,
	.close = replay_close,
	.ncameras = replay_ncameras,
	.period_us = replay_period,
	.fd = replay_fd,
	.next_due = replay_next_due,
	.read = replay_read,
	.truth = replay_truth,
	.extrinsics = replay_extrinsics,
	.malformed = replay_malformed,
	.error = replay_error,
	.layout = replay_layout,
};
