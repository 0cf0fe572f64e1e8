/*
 * bench_drivers.c - per-frameset costs of the remote-camera path, measured
 * in one run against a baseline:
 *  1. decode + validate of 4 camera frames (skeleton + 7x7 depth patches,
 *     as a capture node sends them) through the lcm source's handler path
 *     and read(), against the generated mocap_camera_frame_t_decode() of
 *     the same bytes (which trusts lengths and mallocs) + _decode_cleanup;
 *  2. frameset assembly: those 4 frames through sync_push/sync_pop;
 *  3. bytes per second a capture node sends per camera at 30 fps with
 *     skeleton + depth patches, against raw full 640x480 depth (+ colour).
 * Prints median and p99 per frameset, and the ratios.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "drivers/clock.h"
#include "daemon/sync.h"
#include "drivers/camera_msg.h"
#include "drivers/lcm_source.h"
#include "mocap_camera_frame_t.h"

#define N 20000
#define CAMS 4
#define R 3

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

static void stats(const char *what, double *t, int n, double *median)
{
	qsort(t, (size_t)n, sizeof(*t), cmp);
	*median = t[n / 2];
	printf("%-52s median %8.2f us  p99 %8.2f us\n", what, t[n / 2] * 1e6,
	       t[n * 99 / 100] * 1e6);
}

static int encode(int cam, int64_t utime, int64_t seq, int16_t *patch,
		  uint8_t *buf, size_t cap)
{
	mocap_camera_frame_t m;

	memset(&m, 0, sizeof(m));
	m.utime = utime;
	m.sequence = seq;
	m.camera = (int8_t)cam;
	m.fx = m.fy = 525;
	m.cx = 319.5f;
	m.cy = 239.5f;
	m.width = 640;
	m.height = 480;
	m.skeleton.utime = utime;
	m.skeleton.frame = seq;
	m.skeleton.layout = 20;
	m.skeleton.camera = (int8_t)cam;
	for (int j = 0; j < 20; j++) {
		m.skeleton.joints[j].position[0] = 0.1f * (float)j;
		m.skeleton.joints[j].position[2] = 2.5f;
		m.skeleton.joints[j].state = 2;
		m.skeleton.joints[j].camera = (int8_t)cam;
	}
	for (int j = 20; j < 25; j++)
		m.skeleton.joints[j].camera = -1;
	m.face = 1;
	m.patch_radius = R;
	m.patch_count = 25 * (2 * R + 1) * (2 * R + 1);
	m.patch_depth = patch;
	return mocap_camera_frame_t_encode(buf, 0, (int)cap, &m);
}

int main(void)
{
	static int16_t patch[25 * 49];
	static uint8_t msg[CAMS][4096];
	int len[CAMS];
	double *t = malloc(sizeof(double) * N), med_ours, med_gen, med_sync;
	struct lcm_source_options o;
	struct lcm_source *s;
	struct frame_buf fb = { 0 };
	struct sync *sy;
	struct frameset fs;
	char err[256];
	int64_t ok = 0;

	for (int i = 0; i < 25 * 49; i++)
		patch[i] = (int16_t)(1500 + i % 300);
	lcm_source_options_default(&o);
	snprintf(o.url, sizeof(o.url), "memq://");
	o.stale_us = 3600000000LL;
	s = lcm_source_open(&o, 0, err, sizeof(err));
	if (!s) {
		fprintf(stderr, "%s\n", err);
		return 1;
	}
	int64_t t0 = real_us();
	for (int c = 0; c < CAMS; c++)
		len[c] = encode(c, t0, 0, patch, msg[c], sizeof(msg[c]));

	/* 1a. ours: inject (decode + validate into the ring) + read */
	for (int i = 0; i < N; i++) {
		double a = now_s();

		for (int c = 0; c < CAMS; c++) {
			lcm_source_inject(s, msg[c], (size_t)len[c], t0);
			ok += lcm_source_read(s, &fb);
		}
		t[i] = now_s() - a;
	}
	stats("decode+validate 4 frames (lcm source)", t, N, &med_ours);
	/* 1b. baseline: the generated decoder */
	for (int i = 0; i < N; i++) {
		double a = now_s();

		for (int c = 0; c < CAMS; c++) {
			mocap_camera_frame_t m;

			if (mocap_camera_frame_t_decode(msg[c], 0, len[c], &m) >= 0) {
				ok++;
				mocap_camera_frame_t_decode_cleanup(&m);
			}
		}
		t[i] = now_s() - a;
	}
	stats("baseline: generated _decode 4 frames (mallocs)", t, N, &med_gen);
	printf("ratio ours/baseline decode: %.2f\n", med_ours / med_gen);

	/* 2. frameset assembly */
	sy = sync_create(CAMS, 33333, 50000, 0, 0);
	int64_t mono = 1000000;
	for (int i = 0; i < N; i++) {
		double a = now_s();

		for (int c = 0; c < CAMS; c++) {
			struct frame_buf *slot = sync_slot(sy);

			memset(&slot->f, 0, sizeof(slot->f));
			slot->f.camera = c;
			slot->f.utime = t0 + (int64_t)i * 33333;
			slot->f.skel.layout = 20;
			sync_push(sy, mono);
		}
		while (sync_pop(sy, mono, 0, &fs) == 1)
			ok++;
		t[i] = now_s() - a;
		mono += 33333;
	}
	stats("frameset assembly, 4 cameras (sync push+pop)", t, N, &med_sync);
	printf("decode+assembly per frameset: %.2f us median\n",
	       (med_ours + med_sync) * 1e6);

	/* 3. bandwidth per camera at 30 fps */
	double node = (double)len[0] * 30, raw_d = (double)(len[0] - 2 * 25 * 49
				+ 640 * 480 * 2) * 30,
	       raw_dc = raw_d + 640.0 * 480 * 3 * 30;
	printf("capture node per camera: %d bytes/frame, %.1f kB/s "
	       "(skeleton + 25 x 7x7 depth patches)\n", len[0], node / 1e3);
	printf("baseline raw depth: %.1f MB/s, raw depth+colour %.1f MB/s; "
	       "ratio node/raw depth %.4f\n", raw_d / 1e6, raw_dc / 1e6,
	       node / raw_d);
	printf("# %lld frames handled\n", (long long)ok);
	sync_destroy(sy);
	lcm_source_close(s);
	free(t);
	return 0;
}
