/*
 * mocapctl - talk to a running mocapd over LCM.
 *
 *   mocapctl status                 wait for one MOCAP_STATUS, print it
 *                                   (its node and role on the first line)
 *   mocapctl take start|stop        ask for a take to start or stop
 *                                   (trigger_t request on MOCAP_TRIGGER)
 *                                   and wait for mocapd's trigger event
 *   mocapctl calibrate FILE         follow mocapd's self-calibration on
 *                                   MOCAP_CALIBRATION (someone walks the
 *                                   volume) until every camera is
 *                                   calibrated, then write the poses to
 *                                   FILE (calibration_file's format,
 *                                   fusion/calib_file.h) and print each
 *                                   camera's residual; at the timeout
 *                                   (default 30 s here) nothing is written
 *   options: --lcm-url URL (default $LCM_DEFAULT_URL, else mocapd's
 *            default), --timeout SECONDS (default 3), --node NAME (only
 *            the status of the mocapd with [mocapd] node = NAME; "" for
 *            the unnamed one), --key-file FILE (sign take requests
 *            with the key mocapd's [mocapd] command_key_file names:
 *            HMAC-SHA256 and a growing counter, daemon/cmdauth.h)
 *
 * Exit status: 0 done, 1 no (valid) answer within the timeout (calibrate:
 * a camera still not calibrated, or FILE not written), 2 usage,
 * 3 nothing to do: a take start while a take records, or a take stop with
 * none recording (said at once, from mocapd's next status).
 *
 * Everything received is untrusted: status_t carries strings, whose
 * generated decoder mallocs whatever length the message claims and does
 * not check it against the message (tests/data/bad-inputs/README.md), so
 * each message is walked and every length checked against its bound and
 * the bytes left before the generated decoder sees it.
 */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "daemon/conf.h"
#include "util/num.h"
#include "util/text.h"
#include "mocap_calibration_t.h"
#include "mocap_status_t.h"
#include "mocap_trigger_t.h"
#include "drivers/status_msg.h"

#define CH_STATUS "MOCAP_STATUS"
#define CH_TRIGGER "MOCAP_TRIGGER"
#define CH_CALIBRATION "MOCAP_CALIBRATION"

/* Bounds on status_t strings (bytes including the NUL). */
#define NODE_MAX 64

struct ctl {
	int want;		/* what we wait for: 's' status, 't' trigger,
				   'c' a calibrated rig */
	int action;		/* trigger action waited for */
	int done;
	int bad;		/* malformed messages seen */
	mocap_trigger_t ev;	/* the confirming event */
	const char *node;	/* --node, or NULL: any */
	int64_t asked;		/* CLOCK_MONOTONIC µs of the take request */
	int nothing;		/* a status said the take is as asked already */
	int take_state, take_number;
	char take_file[256];
	mocap_calibration_t cal;	/* calibrate: the last solved one */
	int have_cal;
	char cal_line[128];	/* its states as last printed */
};

static int64_t now_us(clockid_t c)
{
	struct timespec ts;

	clock_gettime(c, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* ---- printing ---- */

static void print_bytes(const char *label, int64_t b)
{
	static const char *const unit[] = { "B", "KiB", "MiB", "GiB", "TiB" };
	double v = (double)b;
	int u = 0;

	if (b < 0) {
		printf("%s unknown\n", label);
		return;
	}
	while (v >= 1024 && u < 4) {
		v /= 1024;
		u++;
	}
	printf("%s %.1f %s (%" PRId64 " bytes)\n", label, v, unit[u], b);
}

static void print_status(const mocap_status_t *s)
{
	static const char *const cam_state[] = { "absent", "streaming", "lost" };
	static const char *const trk_state[] = { "searching (nobody in view)",
						 "acquiring", "tracking" };
	static const char *const take_state[] = { "idle", "recording",
						  "ended on error" };
	static const char *const role[] = { "all", "capture", "fuse" };
	time_t t = (time_t)(s->utime / 1000000);
	int64_t up = s->uptime_us / 1000000;
	struct tm tm;
	char when[32] = "?";
	int i;

	if (gmtime_r(&t, &tm))
		strftime(when, sizeof(when), "%Y-%m-%d %H:%M:%SZ", &tm);
	printf("mocapd status at %s, up %" PRId64 "h%02" PRId64 "m%02" PRId64 "s\n",
	       when, up / 3600, up / 60 % 60, up % 60);
	{
		char node[2 * NODE_MAX];

		printf("  node:       %s (role %s)\n",
		       s->node && s->node[0] ? text_escape(s->node, node,
							 sizeof(node))
					     : "(unnamed)",
		       s->role >= 0 && s->role <= 2 ? role[s->role] : "?");
	}
	printf("  message:    %s\n", s->message);
	printf("  framesets:  %" PRId64 " assembled, %" PRId64 " published, %"
	       PRId64 " dropped, %" PRId64 " malformed inputs\n",
	       s->framesets, s->published, s->dropped, s->malformed);
	printf("  fusion:     p50 %.2f ms, p99 %.2f ms\n",
	       (double)s->fusion_p50_ms, (double)s->fusion_p99_ms);
	printf("  cameras:    %d\n", s->ncameras);
	for (i = 0; i < s->ncameras; i++) {
		const mocap_camera_status_t *c = &s->cameras[i];

		printf("    camera %d: %s, %.1f fps, %" PRId64 " frames, %" PRId64
		       " dropped, clock offset %+" PRId64 " us%s%s\n",
		       c->camera,
		       c->state >= 0 && c->state <= 2 ? cam_state[c->state] : "?",
		       (double)c->fps, c->frames, c->dropped,
		       c->clock_offset_us, c->last_error[0] ? ", last error: " : "",
		       c->last_error);
		if (c->tracker_state >= 0 && c->tracker_state <= 2)
			printf("      tracker: %s, confidence %.2f, %.2f ms per "
			       "frame (max %.2f), %d acquired, %d lost%s\n",
			       trk_state[c->tracker_state],
			       (double)c->tracker_confidence,
			       (double)c->tracker_ms,
			       (double)c->tracker_max_ms,
			       c->tracker_acquisitions, c->tracker_losses,
			       c->tracker_no_depth ? ", frames without depth"
						   : "");
		else
			printf("      tracker: off (%s)\n", c->tracker_state == -1
			       ? "frames bring their own skeleton, or enable = "
				 "no" : "?");
	}
	printf("  take:       %s", s->take_state >= 0 && s->take_state <= 2 ?
	       take_state[s->take_state] : "?");
	if (s->take_number > 0)
		printf(", take %d, %s", s->take_number,
		       s->take_file[0] ? s->take_file : "(no file)");
	printf("\n");
	if (s->take_number > 0) {
		print_bytes("  take size: ", s->take_bytes);
		printf("  take drops: %" PRId64 "\n", s->take_dropped);
	}
	print_bytes("  disk free: ", s->disk_free_bytes);
}

/* ---- LCM handlers ---- */

/* Is this status from the node asked for (--node)? */
static int node_wanted(const struct ctl *c, const mocap_status_t *s)
{
	return !c->node || !strcmp(c->node, s->node ? s->node : "");
}

static void on_status(const lcm_recv_buf_t *rb, const char *channel,
		      void *user)
{
	struct ctl *c = user;
	mocap_status_t s;
	const char *why = "too large";

	if (c->done)
		return;
	if (rb->data_size > INT32_MAX ||
	    status_msg_check(rb->data, rb->data_size, &why) < 0) {
		fprintf(stderr, "mocapctl: malformed status_t on %s (%u bytes): "
			"%s\n", channel, rb->data_size, why);
		c->bad++;
		return;
	}
	memset(&s, 0, sizeof(s));	/* cleanup frees only what decode set */
	if (mocap_status_t_decode(rb->data, 0, (int)rb->data_size, &s) < 0) {
		fprintf(stderr, "mocapctl: status_t on %s does not decode "
			"(fingerprint or layout of another version?)\n",
			channel);
		c->bad++;
	} else if (!node_wanted(c, &s)) {
		/* another node's */
	} else if (c->want == 's') {
		print_status(&s);
		c->done = 1;
	} else if (now_us(CLOCK_MONOTONIC) - c->asked > 200000) {
		/* A status sent well after mocapd had our request: had it
		 * started or stopped a take, its event would have come. */
		int recording = s.take_state == 1;

		if (recording == (c->action == MOCAP_TRIGGER_T_ACTION_START)) {
			c->nothing = 1;
			c->take_state = s.take_state;
			c->take_number = s.take_number;
			text_escape(s.take_file ? s.take_file : "", c->take_file,
				    sizeof(c->take_file));
			c->done = 1;
		}
	}
	mocap_status_t_decode_cleanup(&s);
}

static void on_trigger(const lcm_recv_buf_t *rb, const char *channel,
		       void *user)
{
	struct ctl *c = user;
	mocap_trigger_t t;

	if (c->want != 't' || c->done)
		return;
	memset(&t, 0, sizeof(t));
	/* Fixed size: the generated decoder allocates nothing and checks
	 * maxlen on every field. */
	if (rb->data_size > INT32_MAX ||
	    mocap_trigger_t_decode(rb->data, 0, (int)rb->data_size, &t) < 0) {
		c->bad++;
		mocap_trigger_t_decode_cleanup(&t);
		return;
	}
	if (t.kind == MOCAP_TRIGGER_T_KIND_EVENT && t.action == c->action &&
	    t.source == MOCAP_TRIGGER_T_SOURCE_CLI) {
		c->ev = t;
		c->done = 1;
	}
	mocap_trigger_t_decode_cleanup(&t);
}

/* The camera states of a calibration, one word each, into out. */
static void cal_states(const mocap_calibration_t *m, char *out, size_t len)
{
	static const char *const st[] = { "uncalibrated", "converging",
					  "calibrated", "drifted" };
	size_t n = 0;

	out[0] = '\0';
	for (int i = 0; i < m->ncameras && n < len; i++) {
		const mocap_camera_pose_t *p = &m->cameras[i];

		n += (size_t)snprintf(out + n, len - n, "%scamera %d %s",
				      i ? ", " : "", p->camera,
				      p->state >= 0 && p->state <= 3 ?
				      st[p->state] : "?");
	}
}

/* MOCAP_CALIBRATION: fusion's solved poses (source SKELETON; the
 * simulator's truth and a file's are not a calibration of this rig by
 * fusion). Fixed size: the generated decoder allocates nothing. */
static void on_calibration(const lcm_recv_buf_t *rb, const char *channel,
			   void *user)
{
	struct ctl *c = user;
	mocap_calibration_t m;
	char line[sizeof(c->cal_line)];
	int all = 1;

	if (c->want != 'c' || c->done)
		return;
	if (rb->data_size > INT32_MAX ||
	    mocap_calibration_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0 ||
	    m.ncameras < 1 || m.ncameras > 8) {
		c->bad++;
		return;
	}
	if (m.source != MOCAP_CALIBRATION_T_SOURCE_SKELETON)
		return;
	for (int i = 0; i < m.ncameras; i++) {
		const mocap_camera_pose_t *p = &m.cameras[i];
		int ok = p->valid && p->state == MOCAP_CAMERA_POSE_T_STATE_CALIBRATED;

		for (int k = 0; ok && k < 9; k++)
			ok = isfinite(p->rotation[k]);
		for (int k = 0; ok && k < 3; k++)
			ok = isfinite(p->translation[k]);
		all &= ok;
	}
	c->cal = m;
	c->have_cal = 1;
	cal_states(&m, line, sizeof(line));
	if (strcmp(line, c->cal_line)) {
		printf("%s\n", line);
		fflush(stdout);
		snprintf(c->cal_line, sizeof(c->cal_line), "%s", line);
	}
	if (all)
		c->done = 1;
}

/* The calibrated rig into path (fusion/calib_file.h's format), written to
 * a temporary file and renamed: a reader never sees half of one. */
static int write_calibration(const mocap_calibration_t *m, const char *path)
{
	char tmp[4200];
	FILE *f;
	int bad = 0;

	if (snprintf(tmp, sizeof(tmp), "%s.tmp", path) >= (int)sizeof(tmp))
		return -ENAMETOOLONG;
	f = fopen(tmp, "w");
	if (!f)
		return -errno;
	fprintf(f, "# mocapctl calibrate: world from camera, row-major "
		"rotation, translation (m), residual (m), joints used\n");
	for (int i = 0; i < m->ncameras; i++) {
		const mocap_camera_pose_t *p = &m->cameras[i];

		fprintf(f, "camera %d", p->camera);
		for (int k = 0; k < 9; k++)
			fprintf(f, " %.9f", p->rotation[k]);
		for (int k = 0; k < 3; k++)
			fprintf(f, " %.6f", p->translation[k]);
		fprintf(f, " %.4f %d\n", (double)p->residual_m, p->joints_used);
	}
	bad = ferror(f);
	if (fclose(f) != 0 || bad) {
		unlink(tmp);
		return -EIO;
	}
	if (rename(tmp, path) < 0) {
		int e = -errno;

		unlink(tmp);
		return e;
	}
	return 0;
}

/* Handle LCM until c->done or the deadline (CLOCK_MONOTONIC µs). */
static int wait_for(lcm_t *lcm, struct ctl *c, int64_t deadline)
{
	struct pollfd pfd = { .fd = lcm_get_fileno(lcm), .events = POLLIN };

	while (!c->done) {
		int64_t left = deadline - now_us(CLOCK_MONOTONIC);
		int rc;

		if (left <= 0)
			return -ETIMEDOUT;
		rc = poll(&pfd, 1, (int)((left + 999) / 1000));
		if (rc < 0 && errno != EINTR)
			return -errno;
		if (rc > 0 && lcm_handle(lcm) < 0)
			return -EIO;
	}
	return 0;
}

/* After calibrate's wait: the file and each camera's residual, or why
 * not (nothing written). The exit status. */
static int calibrate_done(const struct ctl *c, int rc, const char *path,
			  const char *url, double timeout)
{
	int e;

	if (rc < 0) {
		if (!c->have_cal)
			fprintf(stderr, "mocapctl: no calibration solved from "
				"skeletons on %s at '%s' within %.1f s (is "
				"mocapd running there, calibrating itself: no "
				"extrinsics given, [fusion] calibration not "
				"fixed?); %s not written\n", CH_CALIBRATION,
				url, timeout, path);
		else
			fprintf(stderr, "mocapctl: not every camera calibrated "
				"within %.1f s (%s): walk the volume, facing "
				"each camera in turn, and try again; %s not "
				"written\n", timeout, c->cal_line, path);
		return 1;
	}
	e = write_calibration(&c->cal, path);
	if (e < 0) {
		fprintf(stderr, "mocapctl: %s: cannot write: %s\n", path,
			strerror(-e));
		return 1;
	}
	for (int i = 0; i < c->cal.ncameras; i++) {
		const mocap_camera_pose_t *p = &c->cal.cameras[i];

		if (p->camera == c->cal.reference)
			printf("camera %d: the reference camera\n", p->camera);
		else
			printf("camera %d: residual %.1f cm over %d joints, %d "
			       "agreeing framesets\n", p->camera,
			       100.0 * p->residual_m, p->joints_used,
			       p->frames);
	}
	printf("wrote %s: set [mocapd] calibration_file to it (and [fusion] "
	       "calibration = fixed to keep it as it is)\n", path);
	return 0;
}

static void usage(FILE *f)
{
	fprintf(f,
		"usage: mocapctl [--lcm-url URL] [--timeout SECONDS] [--node NAME] "
		"COMMAND\n"
		"  status       wait for one MOCAP_STATUS message and print it\n"
		"  take start   ask mocapd to start a take, wait for its event\n"
		"  take stop    ask mocapd to stop the take, wait for its event\n"
		"  calibrate FILE  follow mocapd's self-calibration while "
		"someone walks the volume;\n"
		"               when every camera is calibrated, write FILE "
		"(for calibration_file)\n"
		"               and print each camera's residual (--timeout "
		"default 30 s here)\n"
		"--node NAME: only that mocapd's status ([mocapd] node; \"\" "
		"for the unnamed one)\n"
		"--key-file FILE: sign take requests with the key of mocapd's "
		"[mocapd] command_key_file\n"
		"Exit: 0 done, 1 no answer in time, 2 usage, 3 nothing to do "
		"(the take is already as asked)\n"
		"URL defaults to $LCM_DEFAULT_URL, else %s\n",
		CONF_DEFAULT_URL);
}

int main(int argc, char **argv)
{
	const char *url = getenv("LCM_DEFAULT_URL");
	const char *cmd = NULL, *sub = NULL;
	double timeout = 3.0;
	int timeout_set = 0;
	struct ctl c;
	struct cmdauth_key key = { 0 };
	lcm_t *lcm;
	int i, rc;

	memset(&c, 0, sizeof(c));
	for (i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--lcm-url") && i + 1 < argc) {
			url = argv[++i];
		} else if (!strcmp(argv[i], "--timeout") && i + 1 < argc) {
			if (num_double(argv[++i], 0.0, 3600.0, &timeout) < 0 ||
			    !(timeout > 0)) {
				fprintf(stderr, "mocapctl: --timeout '%s': "
					"expected seconds in (0, 3600]\n",
					argv[i]);
				return 2;
			}
			timeout_set = 1;
		} else if (!strcmp(argv[i], "--node") && i + 1 < argc) {
			c.node = argv[++i];
		} else if (!strcmp(argv[i], "--key-file") && i + 1 < argc) {
			char why[600];

			if (cmdauth_key_load(argv[++i], &key, why,
					     sizeof(why)) < 0) {
				fprintf(stderr, "mocapctl: --key-file: %s\n",
					why);
				return 2;
			}
		} else if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
			usage(stdout);
			return 0;
		} else if (!cmd) {
			cmd = argv[i];
		} else if (!sub) {
			sub = argv[i];
		} else {
			usage(stderr);
			return 2;
		}
	}
	if (cmd && !strcmp(cmd, "status") && !sub) {
		c.want = 's';
	} else if (cmd && !strcmp(cmd, "take") && sub &&
		   (!strcmp(sub, "start") || !strcmp(sub, "stop"))) {
		c.want = 't';
		c.action = !strcmp(sub, "start") ? MOCAP_TRIGGER_T_ACTION_START :
			   MOCAP_TRIGGER_T_ACTION_STOP;
	} else if (cmd && !strcmp(cmd, "calibrate") && sub && sub[0]) {
		c.want = 'c';
		if (!timeout_set)
			timeout = 30.0;
	} else {
		if (cmd)
			fprintf(stderr, "mocapctl: unknown command '%s%s%s'\n",
				cmd, sub ? " " : "", sub ? sub : "");
		usage(stderr);
		return 2;
	}
	if (!url || !*url)
		url = CONF_DEFAULT_URL;
	lcm = lcm_create(url);
	if (!lcm) {
		fprintf(stderr, "mocapctl: cannot open LCM at '%s'\n", url);
		return 1;
	}
	/* a take request listens to status too: a take already as asked
	 * gets no event, and the next status says so */
	if (c.want == 'c')
		lcm_subscribe(lcm, CH_CALIBRATION, on_calibration, &c);
	else
		lcm_subscribe(lcm, CH_STATUS, on_status, &c);
	if (c.want == 't')
		lcm_subscribe(lcm, CH_TRIGGER, on_trigger, &c);

	if (c.want == 't') {
		mocap_trigger_t req;
		uint8_t buf[128];
		int n;

		memset(&req, 0, sizeof(req));
		req.utime = now_us(CLOCK_REALTIME);
		req.kind = MOCAP_TRIGGER_T_KIND_REQUEST;
		req.source = MOCAP_TRIGGER_T_SOURCE_CLI;
		req.action = (int8_t)c.action;
		/* signed when a key is given: a counter that only grows
		 * (this clock, µs) against replay (daemon/cmdauth.h) */
		req.counter = req.utime;
		if (key.set && cmdauth_sign(&key, &req) < 0) {
			fprintf(stderr, "mocapctl: cannot sign the request "
				"(libsodium)\n");
			lcm_destroy(lcm);
			return 1;
		}
		n = mocap_trigger_t_encode(buf, 0, (int)sizeof(buf), &req);
		c.asked = now_us(CLOCK_MONOTONIC);
		if (n < 0 || lcm_publish(lcm, CH_TRIGGER, buf, (unsigned)n) < 0) {
			fprintf(stderr, "mocapctl: cannot publish on %s at '%s'\n",
				CH_TRIGGER, url);
			lcm_destroy(lcm);
			return 1;
		}
	}
	rc = wait_for(lcm, &c, now_us(CLOCK_MONOTONIC) +
		      (int64_t)(timeout * 1e6));
	lcm_destroy(lcm);
	if (c.want == 'c')
		return calibrate_done(&c, rc, sub, url, timeout);
	if (rc == 0 && c.want == 't' && c.nothing) {
		if (c.action == MOCAP_TRIGGER_T_ACTION_START)
			printf("take %d is already recording (%s): nothing to "
			       "start; stop it first (mocapctl take stop)\n",
			       c.take_number, c.take_file);
		else
			printf("no take is recording: nothing to stop%s\n",
			       c.take_state == 2 ? " (the last one ended on an "
						   "error; see mocapctl status)"
						 : "");
		return 3;
	}
	if (rc == 0 && c.want == 't') {
		printf("take %d %s (mocapd event at utime %" PRId64
		       ", frameset %" PRId64 ")\n", c.ev.take,
		       c.action == MOCAP_TRIGGER_T_ACTION_START ?
		       "started" : "stopped", c.ev.utime, c.ev.frame);
		return 0;
	}
	if (rc == 0)
		return 0;
	if (c.want == 's')
		fprintf(stderr, "mocapctl: no %sstatus on %s at '%s' within "
			"%.1f s: is mocapd running on that URL?\n",
			c.bad ? "valid " : "", CH_STATUS, url, timeout);
	else
		fprintf(stderr, "mocapctl: mocapd did not confirm 'take %s' on "
			"%s at '%s' within %.1f s (not running there, or "
			"%s; see mocapctl status)\n", sub, CH_TRIGGER, url,
			timeout, c.action == MOCAP_TRIGGER_T_ACTION_START ?
			"a take is already recording" : "no take is recording");
	return 1;
}
