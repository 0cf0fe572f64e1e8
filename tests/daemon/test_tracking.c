/*
 * test_tracking.c - the loop's tracker stage (daemon/tracking.c) on its
 * own: which frames it tracks, what it writes into them, what it counts
 * and logs, and the reload's prepare / commit / abort.
 *
 *  - enable = auto: a frame with a sensor skeleton is left byte for byte;
 *    a depth-only frame (layout 0) of a person gets the tracker's skeleton
 *    (layout 20, SKELETON_BODY, tracked joints, confidence 0..1) in place;
 *    a layout-0 frame without depth is left and counted (no_depth); a
 *    camera id outside the rig is left alone;
 *  - enable = yes: the sensor's skeleton is replaced;
 *  - role = capture: only the cameras it publishes are tracked;
 *  - the log: one line when a camera's tracker first runs, one when it
 *    acquires, one when it loses the person; within 5 s of the last line
 *    of a camera the next is held back and counted, and said by
 *    tracking_tick() once 5 s have passed;
 *  - reload: tracking_prepare + commit swaps in new trackers (the camera
 *    acquires again, the counters go on), abort leaves the running ones.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "daemon/log.h"
#include "daemon/tracking.h"
#include "drivers/sim/sim.h"
#include "tests/harness.h"

#define W 320
#define H 240

static char logpath[] = "/tmp/mocap-tracking-log-XXXXXX";
static struct frameset fs;
static struct sim *g_sim;
static uint16_t zeros[W * H];

/* How many lines of the log so far contain `needle`. */
static int log_count(const char *needle)
{
	char line[512];
	int n = 0;
	FILE *f;

	fflush(stderr);
	f = fopen(logpath, "r");
	while (f && fgets(line, sizeof(line), f))
		n += strstr(line, needle) != NULL;
	if (f)
		fclose(f);
	return n;
}

/* The next simulated depth-only frame of camera 0 (a person in it). */
static struct camera_frame person(void)
{
	struct skeleton truth;

	sim_next(g_sim, &fs, &truth);
	return fs.cam[0];
}

static int tracked_joints(const struct skeleton *s)
{
	int n = 0;

	for (int j = 0; j < s->layout; j++)
		n += s->joint[j].state == JOINT_TRACKED;
	return n;
}

int main(void)
{
	static struct conf c;
	struct tracking_camera tc;
	struct camera_frame f, g;
	struct tracking *t;
	struct sim_options o;
	char err[256], why[64];
	int64_t now = 1000000000;
	int fd, rc, ok, any;

	fd = mkstemp(logpath);
	if (fd < 0 || dup2(fd, 2) < 0)
		return 1;
	log_init("test_tracking", LOG_LEVEL_INFO);
	sim_options_default(&o);
	sim_options_set(&o, "width", "320", why, sizeof(why));
	sim_options_set(&o, "height", "240", why, sizeof(why));
	sim_options_set(&o, "sensor_skeleton", "no", why, sizeof(why));
	sim_options_set(&o, "drop_rate", "0", why, sizeof(why));
	g_sim = sim_create(&o, err, sizeof(err));
	if (!CHECK(g_sim != NULL, "simulated depth-only rig (%s)",
		   g_sim ? "ok" : err))
		return test_done();

	conf_default(&c);	/* enable = auto */
	t = tracking_create(&c, 4, err, sizeof(err));
	if (!CHECK(t != NULL, "four trackers made (%s)", t ? "ok" : err))
		return test_done();
	tracking_get_camera(t, 0, &tc, 0);
	CHECK(tc.state == -1 && tc.frames == 0, "before any frame: state -1");

	/* auto: a sensor's skeleton is left alone */
	f = person();
	f.skel.layout = 20;
	f.skel.joint[3].state = JOINT_TRACKED;
	f.skel.joint[3].pos[2] = 2.0f;
	g = f;
	rc = tracking_frame(t, &f, now);
	CHECK(rc == 0 && !memcmp(&f, &g, sizeof(f)), "auto: a frame with a "
	      "sensor skeleton is left byte for byte");
	/* auto: depth-only frames of a person are tracked in place */
	ok = 1;
	any = 0;
	/* (an acquisition spreads its fits over 15 frames: tracker.cpp) */
	for (int i = 0; i < 30; i++) {
		f = person();
		ok &= f.skel.layout == 0;
		ok &= tracking_frame(t, &f, now += 33333) == 1;
		ok &= f.skel.layout == 20 &&
		      f.skel.convention == SKELETON_BODY &&
		      f.skel.confidence >= 0 && f.skel.confidence <= 1;
		any += tracked_joints(&f.skel) >= 10;
	}
	CHECK(ok, "auto: 30 depth-only frames (layout 0) each get the "
	      "tracker's skeleton in place: layout 20, the body's "
	      "convention, a confidence 0..1");
	CHECK(any >= 14, "... %d of them with 10 or more joints tracked (from "
	      "the acquisition's end, at most 16 frames in)", any);
	tracking_get_camera(t, 0, &tc, 0);
	CHECK(tc.state == TRACKER_TRACKING && tc.frames == 30 &&
	      tc.acquisitions == 1 && tc.cost_ms > 0 &&
	      tc.cost_max_ms >= tc.cost_ms, "status: tracking, 30 frames, 1 "
	      "acquisition, %.2f ms mean, %.2f ms max", (double)tc.cost_ms,
	      (double)tc.cost_max_ms);
	tracking_get_camera(t, 0, &tc, 1);
	tracking_get_camera(t, 0, &tc, 0);
	CHECK(tc.cost_ms == 0 && tc.frames == 30, "a read with reset starts "
	      "the cost statistics over, not the counters");
	CHECK(log_count("camera 0: its frames bring no skeleton") == 1 &&
	      log_count("camera 0: tracker acquired a person") == 1,
	      "the log: the tracker runs on camera 0, it acquired a person "
	      "(one line each)");

	/* no depth: left, counted */
	f = person();
	f.depth = NULL;
	rc = tracking_frame(t, &f, now += 33333);
	tracking_get_camera(t, 0, &tc, 0);
	CHECK(rc == 0 && f.skel.layout == 0 && tc.no_depth == 1,
	      "a frame without depth is left as it came and counted "
	      "(no_depth %lld)", (long long)tc.no_depth);
	f = person();
	f.camera = 5;
	CHECK(tracking_frame(t, &f, now) == 0 && f.skel.layout == 0,
	      "camera 5 of a 4-camera rig: left alone (sync drops it)");

	/* loss within 5 s of the last line: held back, then said */
	for (int i = 0; i < 8; i++) {
		f = person();
		f.depth = zeros;	/* nobody there any more */
		tracking_frame(t, &f, now += 33333);
	}
	tracking_get_camera(t, 0, &tc, 0);
	CHECK(tc.state == TRACKER_SEARCHING && tc.losses == 1 &&
	      tracked_joints(&f.skel) == 0 && f.skel.layout == 20,
	      "empty depth: the tracker loses the person (state %d, %d "
	      "losses), every joint NOT_TRACKED", tc.state, tc.losses);
	CHECK(log_count("tracker lost") == 0, "... the loss, 0.3 s after the "
	      "last line, is held back");
	tracking_tick(t, now + 1000000);
	CHECK(log_count("tracker now") == 0, "... and not said at 1.3 s");
	tracking_tick(t, now + 5000000);
	CHECK(log_count("camera 0: tracker now searching (nobody in view) "
			"(and 1 loss before it, not logged") == 1,
	      "... but 5 s on: the camera's state and what was held back");
	for (int i = 0; i < 20; i++) {
		f = person();
		tracking_frame(t, &f, now + 5100000 + i * 33333);
	}
	CHECK(log_count("camera 0: tracker acquired a person") == 1,
	      "acquired again 0.1-0.7 s after that line: held back too");
	now += 11000000;
	for (int i = 0; i < 8; i++) {
		f = person();
		f.depth = zeros;
		tracking_frame(t, &f, now += 33333);
	}
	CHECK(log_count("camera 0: tracker lost the person after") == 1 &&
	      log_count("(and 1 acquisition before it") == 1,
	      "a loss 5 s after the last line is said, with the acquisition "
	      "held back before it");

	/* reload: prepare + commit, abort */
	{
		struct tracker_config nc = c.tracker;

		nc.iterations = 5;
		nc.work_width = 5000;	/* refused by the tracker */
		rc = tracking_prepare(t, &nc, why, sizeof(why));
		CHECK(rc == -ENOMEM && strstr(why, "camera 0") &&
		      strstr(why, "work_width"), "prepare with a bad "
		      "configuration: refused, saying why: %s", why);
		nc.work_width = c.tracker.work_width;
		rc = tracking_prepare(t, &nc, why, sizeof(why));
		CHECK(rc == 0, "prepare: new trackers made aside");
		tracking_abort(t);
		f = person();
		tracking_frame(t, &f, now += 33333);
		tracking_get_camera(t, 0, &tc, 0);
		CHECK(tc.acquisitions == 2, "abort: the running trackers go "
		      "on (still %d acquisitions)", tc.acquisitions);
		rc = tracking_prepare(t, &nc, why, sizeof(why));
		tracking_commit(t);
		any = 0;
		for (int i = 0; i < 25; i++) {
			f = person();
			tracking_frame(t, &f, now += 33333);
			any += tracked_joints(&f.skel) >= 10;
		}
		tracking_get_camera(t, 0, &tc, 0);
		CHECK(rc == 0 && tc.state == TRACKER_TRACKING &&
		      tc.acquisitions == 3 && any >= 5, "commit: the new "
		      "tracker acquires the person again; the counters go on "
		      "(%d acquisitions, %d losses)", tc.acquisitions,
		      tc.losses);
	}
	tracking_destroy(t);

	/* yes: the sensor's skeleton is replaced */
	c.tracker_enable = CONF_TRACKER_YES;
	t = tracking_create(&c, 4, err, sizeof(err));
	ok = t != NULL;
	for (int i = 0; ok && i < 5; i++) {
		f = person();
		f.skel.layout = 20;	/* a sensor skeleton */
		f.skel.convention = SKELETON_SENSOR;
		ok &= tracking_frame(t, &f, now += 33333) == 1 &&
		      f.skel.convention == SKELETON_BODY;
	}
	CHECK(ok, "enable = yes: a sensor's skeleton is replaced by the "
	      "tracker's");
	CHECK(log_count("the sensor's own is replaced") == 1, "... and the "
	      "log says so");
	tracking_destroy(t);

	/* capture role: only the cameras this node publishes */
	c.tracker_enable = CONF_TRACKER_AUTO;
	c.role = ROLE_CAPTURE;
	c.capture_mask = 1u << 2;
	t = tracking_create(&c, 4, err, sizeof(err));
	f = person();
	g = f;
	g.camera = 2;
	CHECK(t && tracking_frame(t, &f, now) == 0 && f.skel.layout == 0 &&
	      tracking_frame(t, &g, now) == 1 && g.skel.layout == 20,
	      "role = capture, capture_cameras = 2: camera 0 is not tracked, "
	      "camera 2 is");
	tracking_destroy(t);
	sim_destroy(g_sim);
	unlink(logpath);
	return test_done();
}
