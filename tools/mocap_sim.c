/*
 * mocap-sim - write an LCM log (LCM's own log format) of a simulated take.
 *
 * Usage: mocap-sim [--config FILE] [--scenario S] [--frames N] [--seed N]
 *                  [--images] -o OUT.lcmlog
 *
 * Channels: MOCAP_CAMERA (camera_frame_t, one per present camera frame;
 * depth and colour only with --images), MOCAP_TRUTH (skeleton_t, camera
 * -1, frame = the frameset number, world frame) and MOCAP_CALIBRATION
 * (calibration_t, the true extrinsics; once at the start, and every
 * frameset when a camera is hand-held). The same seed and configuration
 * give a byte-identical file: start_utime defaults to a fixed instant here.
 * Exit 0, 1 on a runtime error, 2 on bad usage or configuration.
 */
#include <errno.h>
#include <ini.h>
#include <lcm/eventlog.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/camera_msg.h"
#include "drivers/sim/sim.h"
#include "mocap_calibration_t.h"

/* 2020-01-01T00:00:00Z: frame 0 of every recording unless configured. */
#define FIXED_START_UTIME 1577836800000000LL

struct cfg {
	struct sim_options *o;
	const char *path;
	char err[512];
};

static int on_ini_key(void *user, const char *section, const char *key,
		       const char *value)
{
	struct cfg *c = user;
	char why[192];
	int rc;

	if (strcmp(section, "sim"))
		return 1;	/* other sections belong to mocapd */
	rc = sim_options_set(c->o, key, value, why, sizeof(why));
	if (rc == -ENOENT)
		snprintf(c->err, sizeof(c->err), "unknown key in [sim]: %s",
			 key);
	else if (rc < 0)
		snprintf(c->err, sizeof(c->err), "[sim] %s = '%s': expected %s",
			 key, value, why);
	return rc == 0;
}

static void usage(void)
{
	fprintf(stderr, "usage: mocap-sim [--config FILE] [--scenario S] "
		"[--frames N] [--seed N] [--images] -o OUT.lcmlog\n");
}

static int write_event(lcm_eventlog_t *log, const char *channel,
		       int64_t utime, void *data, int len)
{
	lcm_eventlog_event_t ev;

	memset(&ev, 0, sizeof(ev));
	ev.timestamp = utime;
	ev.channellen = (int32_t)strlen(channel);
	ev.channel = (char *)(uintptr_t)channel;
	ev.datalen = len;
	ev.data = data;
	return lcm_eventlog_write_event(log, &ev);
}

static int write_calibration(lcm_eventlog_t *log, struct sim *s,
			     int64_t utime, uint8_t *buf, size_t cap)
{
	mocap_calibration_t m;
	int n;

	memset(&m, 0, sizeof(m));
	m.utime = utime;
	m.source = MOCAP_CALIBRATION_T_SOURCE_TRUTH;
	m.reference = -1;
	m.ncameras = (int8_t)sim_ncameras(s);
	for (int c = 0; c < sim_ncameras(s); c++) {
		struct pose p;

		sim_extrinsics(s, c, &p);
		m.cameras[c].camera = (int8_t)c;
		m.cameras[c].valid = 1;
		memcpy(m.cameras[c].rotation, p.r, sizeof(p.r));
		memcpy(m.cameras[c].translation, p.t, sizeof(p.t));
	}
	n = mocap_calibration_t_encode(buf, 0, (int)cap, &m);
	if (n < 0)
		return -EINVAL;
	return write_event(log, "MOCAP_CALIBRATION", utime, buf, n);
}

int main(int argc, char **argv)
{
	struct sim_options o;
	const char *config = NULL, *out = NULL, *scenario = NULL;
	const char *frames = NULL, *seed = NULL;
	int images = 0, rc = 1;
	char err[512], why[192];
	struct sim *s = NULL;
	lcm_eventlog_t *log = NULL;
	uint8_t *buf = NULL;
	size_t cap = CAMERA_MSG_MAX_SIZE;
	struct frameset fs;
	struct skeleton truth;
	long long nframes = 0, nevents = 0;

	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		const char **dst = NULL;

		if (!strcmp(a, "--config"))
			dst = &config;
		else if (!strcmp(a, "--scenario"))
			dst = &scenario;
		else if (!strcmp(a, "--frames"))
			dst = &frames;
		else if (!strcmp(a, "--seed"))
			dst = &seed;
		else if (!strcmp(a, "-o") || !strcmp(a, "--output"))
			dst = &out;
		else if (!strcmp(a, "--images"))
			images = 1;
		else if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
			usage();
			return 0;
		} else {
			fprintf(stderr, "mocap-sim: unknown argument '%s'\n", a);
			usage();
			return 2;
		}
		if (dst) {
			if (++i >= argc) {
				fprintf(stderr, "mocap-sim: %s needs a value\n",
					a);
				return 2;
			}
			*dst = argv[i];
		}
	}
	if (!out) {
		usage();
		return 2;
	}
	sim_options_default(&o);
	o.frames = 600;
	if (config) {
		struct cfg c = {&o, config, ""};
		int line = ini_parse(config, on_ini_key, &c);

		if (line < 0) {
			fprintf(stderr, "mocap-sim: %s: cannot read: %s\n",
				config, strerror(errno));
			return 2;
		}
		if (line > 0) {
			fprintf(stderr, "mocap-sim: %s:%d: %s\n", config, line,
				c.err[0] ? c.err : "syntax error");
			return 2;
		}
	}
#define OPT(flag, key, val) \
	if (val && sim_options_set(&o, key, val, why, sizeof(why)) < 0) { \
		fprintf(stderr, "mocap-sim: %s '%s': expected %s\n", flag, \
			val, why); \
		return 2; \
	}
	OPT("--scenario", "scenario", scenario)
	OPT("--frames", "frames", frames)
	OPT("--seed", "seed", seed)
#undef OPT
	if (o.frames == 0) {
		fprintf(stderr, "mocap-sim: frames = 0 (endless) cannot be "
			"recorded; give --frames N\n");
		return 2;
	}
	if (!images)
		o.render_depth = o.render_colour = 0;
	if (!o.start_utime)
		o.start_utime = FIXED_START_UTIME;
	s = sim_create(&o, err, sizeof(err));
	if (!s) {
		fprintf(stderr, "mocap-sim: %s\n", err);
		return 2;
	}
	buf = malloc(cap);
	log = lcm_eventlog_create(out, "w");
	if (!buf || !log) {
		fprintf(stderr, "mocap-sim: %s: cannot create: %s\n", out,
			strerror(errno));
		goto done;
	}
	for (;;) {
		int r = sim_next(s, &fs, &truth), n;

		if (r == -ENODATA)
			break;
		if (r < 0) {
			fprintf(stderr, "mocap-sim: frameset %lld: %s\n",
				nframes, strerror(-r));
			goto done;
		}
		if ((fs.frame == 0 || o.handheld_camera >= 0) &&
		    write_calibration(log, s, fs.utime, buf, cap) < 0)
			goto io;
		for (int c = 0; c < fs.ncameras; c++) {
			if (!fs.present[c])
				continue;
			struct camera_frame f = fs.cam[c];

			/* sensor_skeleton = no: the frame carries no
			 * skeleton (layout 0), as a Kinect on Linux: a
			 * depth-only recording (docs/lcm.md) */
			n = camera_msg_encode(&f, images ? CAMERA_MSG_DEPTH |
					      CAMERA_MSG_COLOUR : 0, buf, cap);
			if (n < 0) {
				fprintf(stderr, "mocap-sim: encoding camera %d "
					"of frameset %lld: %s\n", c,
					(long long)fs.frame, strerror(-n));
				goto done;
			}
			if (write_event(log, "MOCAP_CAMERA", fs.cam[c].utime,
					buf, n) < 0)
				goto io;
			nevents++;
		}
		n = skeleton_msg_encode(&truth, fs.utime, fs.frame, -1, buf,
					cap);
		if (n < 0 || write_event(log, "MOCAP_TRUTH", fs.utime, buf,
					 n) < 0)
			goto io;
		nevents++;
		nframes++;
	}
	rc = 0;
	fprintf(stderr, "mocap-sim: %s: %lld framesets, %lld events (%s, "
		"seed %llu)\n", out, nframes, nevents, o.scenario,
		(unsigned long long)o.seed);
	goto done;
io:
	fprintf(stderr, "mocap-sim: %s: write failed: %s\n", out,
		strerror(errno));
done:
	if (log)
		lcm_eventlog_destroy(log);
	free(buf);
	sim_destroy(s);
	return rc;
}
