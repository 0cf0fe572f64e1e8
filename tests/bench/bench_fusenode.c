/*
 * bench_fusenode.c - a fusion node's latency: from the last camera frame of
 * a frameset leaving a capture node to that frameset's MOCAP_SKELETON
 * arriving back, through a real mocapd (role = fuse, source = lcm) in
 * another process over udpm on loopback.
 *
 * This process plays four capture nodes: it runs the simulator (320x240
 * depth, no colour) in real time, stamps each frameset with the wall clock,
 * encodes its four camera frames as a capture node sends them (skeleton,
 * face decision, 15x15 depth patches) and publishes them on
 * MOCAP_CAMERA/bench (no frame dropped: a frameset missing a camera waits
 * for the sync deadline by design). The latency is the skeleton's LCM
 * receive time minus
 * the time the fourth frame was published: two udpm hops plus the node's
 * decode, frameset assembly, fusion, encode and publish.
 *
 * Baseline, measured in the same run: the udpm hop itself (a skeleton-sized
 * message published and received by this process), counted twice. Prints
 * medians, p99 and the ratio.
 */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "drivers/camera_msg.h"
#include "drivers/clock.h"
#include "drivers/sim/sim.h"
#include "fusion/fusion.h"
#include "mocap_skeleton_t.h"

#define URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
#define N 450		/* framesets: 15 s at 30 fps */
#define WARMUP 30	/* framesets not counted (the node learns bones) */
#define PINGS 450
#define CAMS 4

struct sent {
	int64_t utime;	/* the frameset's capture time (its key) */
	int64_t last;	/* wall clock after the 4th frame was published */
};

struct bench {
	struct sent sent[N];
	double lat[N];
	int nlat;
	int64_t ping_sent;
	double hop[PINGS];
	int nhop;
};

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

static double report(const char *what, double *v, int n)
{
	if (n <= 0) {
		printf("  %-52s no samples\n", what);
		return 0;
	}
	qsort(v, (size_t)n, sizeof(*v), cmp);
	printf("  %-52s median %8.3f ms  p99 %8.3f ms  (%d)\n", what,
	       v[n / 2] / 1000, v[n * 99 / 100] / 1000, n);
	return v[n / 2];
}

static void on_skeleton(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
	struct bench *b = u;
	mocap_skeleton_t s;

	if (mocap_skeleton_t_decode(rb->data, 0, (int)rb->data_size, &s) < 0)
		return;
	for (int i = WARMUP; i < N; i++)
		if (b->sent[i].utime == s.utime && b->sent[i].last) {
			b->lat[b->nlat++] = (double)(rb->recv_utime -
						     b->sent[i].last);
			b->sent[i].last = 0;	/* once */
			break;
		}
	mocap_skeleton_t_decode_cleanup(&s);
}

static void on_ping(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
	struct bench *b = u;

	if (b->nhop < PINGS && b->ping_sent)
		b->hop[b->nhop++] = (double)(rb->recv_utime - b->ping_sent);
	b->ping_sent = 0;
}

/* Handle what arrives until the wall-clock µs `until`. */
static void pump(lcm_t *lcm, int64_t until)
{
	for (;;) {
		int64_t left = until - real_us();
		struct pollfd p = { lcm_get_fileno(lcm), POLLIN, 0 };

		if (left <= 0)
			return;
		if (poll(&p, 1, (int)(left / 1000) + 1) > 0)
			lcm_handle(lcm);
	}
}

int main(void)
{
	static struct bench b;
	static struct frameset fs;
	static uint8_t msg[64 * 1024];
	static uint8_t ping[SKELETON_MSG_SIZE];
	struct sim_options so;
	struct fusion_config fc;
	struct skeleton truth;
	char err[256], why[128], dir[] = "/tmp/bench_fusenode.XXXXXX";
	char conf[320], calib[320], bin[320];
	const char *build = getenv("BUILD") ? getenv("BUILD") : "build";
	struct sim *sim;
	struct fusion *fu;
	lcm_t *lcm;
	pid_t pid;
	FILE *f;
	int64_t t0;
	double hop, lat;

	if (!mkdtemp(dir)) {
		perror("mkdtemp");
		return 1;
	}
	sim_options_default(&so);
	sim_options_set(&so, "resolution", "320x240", why, sizeof(why));
	so.render_colour = 0;
	so.start_utime = 1;
	/* No dropped frames: a frameset with a camera missing waits for the
	 * sync deadline by design, which is not the latency measured here. */
	so.drop_rate = 0;
	sim = sim_create(&so, err, sizeof(err));
	fusion_config_default(&fc, CAMS, 20);
	fu = sim ? fusion_create(&fc, err, sizeof(err)) : NULL;
	if (!sim || !fu) {
		printf("setup: %s\n", err);
		return 1;
	}
	/* the node knows the rig: the simulator's extrinsics in its file */
	for (int c = 0; c < CAMS; c++) {
		struct pose p;

		sim_extrinsics(sim, c, &p);
		fusion_set_extrinsics(fu, c, &p);
	}
	snprintf(calib, sizeof(calib), "%s/calib.txt", dir);
	snprintf(conf, sizeof(conf), "%s/fuse.conf", dir);
	snprintf(bin, sizeof(bin), "%s/bin/mocapd", build);
	if (fusion_save_calibration(fu, calib, err, sizeof(err)) < 0) {
		printf("calibration: %s\n", err);
		return 1;
	}
	fusion_destroy(fu);
	f = fopen(conf, "w");
	if (!f)
		return 1;
	fprintf(f, "[mocapd]\nrole = fuse\nsource = lcm#cameras=4\n"
		"lcm_url = %s\ncalibration_file = %s\nlog_level = warning\n"
		"[fusion]\ncalibration = fixed\n", URL, calib);
	fclose(f);

	lcm = lcm_create(URL);
	if (!lcm) {
		printf("cannot open %s (run inside tools/bench.sh)\n", URL);
		return 1;
	}
	lcm_subscribe(lcm, "MOCAP_SKELETON", on_skeleton, &b);
	lcm_subscribe(lcm, "BENCH_PING", on_ping, &b);

	/* Baseline: the udpm hop, at the same 30 Hz, before the node runs. */
	memset(ping, 0x5a, sizeof(ping));
	t0 = real_us();
	for (int i = 0; i < PINGS; i++) {
		b.ping_sent = real_us();
		lcm_publish(lcm, "BENCH_PING", ping, sizeof(ping));
		pump(lcm, t0 + (int64_t)(i + 1) * 33333 / 4);
	}

	pid = fork();
	if (pid == 0) {
		execl(bin, bin, "--foreground", "--config", conf, (char *)NULL);
		_exit(127);
	}
	pump(lcm, real_us() + 1500000);	/* the node starts */

	t0 = real_us();
	for (int i = 0; i < N; i++) {
		int64_t now;

		if (sim_next(sim, &fs, &truth) < 0)
			break;
		now = real_us();
		b.sent[i].utime = now;
		for (int c = 0; c < CAMS; c++) {
			int len;

			fs.cam[c].utime = now;	/* simultaneous capture */
			len = camera_msg_encode(&fs.cam[c], CAMERA_MSG_PATCHES,
						msg, sizeof(msg));
			if (len > 0)
				lcm_publish(lcm, "MOCAP_CAMERA/bench", msg,
					    (unsigned)len);
		}
		b.sent[i].last = real_us();
		pump(lcm, t0 + (int64_t)(i + 1) * 33333);
	}
	pump(lcm, real_us() + 300000);
	kill(pid, SIGTERM);
	waitpid(pid, NULL, 0);
	lcm_destroy(lcm);
	sim_destroy(sim);
	unlink(calib);
	unlink(conf);
	rmdir(dir);

	printf("fusion node (mocapd role = fuse, 4 cameras with 15x15 depth "
	       "patches, fusion without face detection), %d framesets:\n",
	       N - WARMUP);
	lat = report("last camera frame published -> MOCAP_SKELETON received",
		     b.lat, b.nlat);
	hop = report("baseline: one udpm hop (skeleton-sized message)", b.hop,
		     b.nhop);
	printf("  framesets fused: %d of %d\n", b.nlat, N - WARMUP);
	if (hop > 0)
		printf("  ratio latency / two hops (median): %.1f; the node's "
		       "own share: %.3f ms\n", lat / (2 * hop),
		       (lat - 2 * hop) / 1000);
	return b.nlat > 0 ? 0 : 1;
}
