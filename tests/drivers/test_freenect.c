/*
 * test_freenect.c - the "kinect" source (drivers/freenect.c).
 *
 * 1. With the real libfreenect (no USB bus here): URL errors and kinect:*
 *    fail with clear messages; a configured serial that is not plugged in
 *    opens lost, is named, and is retried once a second; the timestamp map on
 *    synthetic data with a known drift, offset and random delays.
 * 2. Through fakenect (libfreenect-bin): the test writes a fakenect
 *    recording (INDEX.txt + d-*.pgm raw 11-bit depth + r-*.ppm RGB, the
 *    format of libfreenect's fakenect/record.c) of a synthetic scene with
 *    known depths, a frame number in each image and a device counter that
 *    wraps, re-executes itself with LD_LIBRARY_PATH pointing at fakenect's
 *    libfreenect and FAKENECT_PATH at the recording, and reads it through
 *    source_open("kinect:SERIAL"): 640x480 frames, depth in mm against the
 *    scene, colour paired with the depth of the same frame, increasing
 *    capture times 33 ms apart, no skeleton.
 * 3. The tracker through that real path: a short simulator take of a person
 *    (640x480, sensor_skeleton = no, surface_detail) written as a fakenect
 *    recording (depth as raw 11-bit disparity, colour with the frame number
 *    in its first pixel), played through the real libfreenect's fakenect
 *    into source_open("kinect:SERIAL"), each frame through the daemon's
 *    tracker stage (daemon/tracking.h): tracked skeletons, the tracker's
 *    convention, as near the simulator's truth as the same take tracked
 *    straight from the simulator's depth (within 3 cm: the driver's
 *    disparity-to-mm conversion costs a few mm of bias).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "drivers/clock.h"
#include "drivers/freenect.h"
#include "drivers/source.h"
#include "tests/drivers/sim_take.h"
#include "tests/harness.h"

#define W 640
#define H 480
#define NFRAMES 45
#define FAKENECT_LIB "/usr/lib/x86_64-linux-gnu/fakenect"
/* device counter start: wraps 2^32 after 10 frames */
#define TICK0 (4294967296ull - 10ull * 2000000ull + 12345ull)

static uint16_t raw_for_mm(double mm)
{
	return (uint16_t)lround((atan(mm / 1000.0 / 0.1236) - 1.1863) * 2842.5);
}

/* Scene: left half 1.0 m, right half 2.5 m, a 40x40 hole, (0,0) = frame. */
static uint16_t scene_raw(int x, int y, int frame)
{
	if (x == 0 && y == 0)
		return (uint16_t)(500 + frame);
	if (x >= 300 && x < 340 && y >= 220 && y < 260)
		return 2047;
	return raw_for_mm(x < W / 2 ? 1000.0 : 2500.0);
}

static int write_recording(const char *dir)
{
	static uint16_t d[W * H];
	static uint8_t c[W * H * 3];
	char path[512];
	FILE *idx, *f;

	snprintf(path, sizeof(path), "%s/INDEX.txt", dir);
	idx = fopen(path, "w");
	if (!idx)
		return -1;
	for (int i = 0; i < NFRAMES; i++) {
		double t = 1000.0 + i / 30.0;
		uint32_t ts = (uint32_t)(TICK0 + (uint64_t)i * 2000000u);
		char name[128];

		for (int y = 0; y < H; y++)
			for (int x = 0; x < W; x++)
				d[y * W + x] = scene_raw(x, y, i);
		snprintf(name, sizeof(name), "d-%f-%u.pgm", t, ts);
		snprintf(path, sizeof(path), "%s/%s", dir, name);
		f = fopen(path, "wb");
		fprintf(f, "P5 %d %d 65535\n", W, H);
		fwrite(d, 2, W * H, f);	/* raw buffer, as record.c dumps it */
		fclose(f);
		fprintf(idx, "%s\n", name);
		for (int k = 0; k < W * H; k++) {
			c[3 * k] = (uint8_t)i;
			c[3 * k + 1] = (uint8_t)(k % 251);
			c[3 * k + 2] = 77;
		}
		snprintf(name, sizeof(name), "r-%f-%u.ppm", t + 0.004,
			 ts + 240000u);
		snprintf(path, sizeof(path), "%s/%s", dir, name);
		f = fopen(path, "wb");
		fprintf(f, "P6 %d %d 255\n", W, H);
		fwrite(c, 3, W * H, f);
		fclose(f);
		fprintf(idx, "%s\n", name);
	}
	fclose(idx);
	return 0;
}

#define SIM_FRAMES 60

/* The take tracked straight from the simulator's depth: mean error, m. */
static double direct_error(const struct sim_take *t)
{
	static struct conf c;
	struct track_score sc = { 0 };
	struct tracking *tr;
	char err[256];

	conf_default(&c);
	tr = tracking_create(&c, 1, err, sizeof(err));
	if (!tr)
		return -1;
	for (int i = 0; i < t->n; i++) {
		struct camera_frame f;

		memset(&f, 0, sizeof(f));
		f.k = t->k;
		f.depth = t->depth + (size_t)i * W * H;
		f.colour = t->colour + (size_t)i * W * H * 3;
		track_score_frame(tr, &f, t, i, mono_us(), &sc);
	}
	tracking_destroy(tr);
	return sc.err_n ? sc.err_sum / sc.err_n : -1;
}

/* The simulator's take as a fakenect recording, and its truth. */
static int write_sim_recording(const char *dir, double *direct, char *err,
			       size_t errlen)
{
	static uint16_t d[W * H];
	struct sim_take t;
	char path[512];
	FILE *idx, *f;
	int rc = -1;

	if (sim_take_make(&t, W, H, SIM_FRAMES, err, errlen) < 0)
		goto out;
	*direct = direct_error(&t);
	snprintf(path, sizeof(path), "%s/truth.bin", dir);
	if (sim_take_save_truth(&t, path) < 0)
		goto out;
	snprintf(path, sizeof(path), "%s/INDEX.txt", dir);
	idx = fopen(path, "w");
	if (!idx)
		goto out;
	for (int i = 0; i < SIM_FRAMES; i++) {
		const uint16_t *mm = t.depth + (size_t)i * W * H;
		uint8_t *c = t.colour + (size_t)i * W * H * 3;
		double ts = 2000.0 + i / 30.0;
		uint32_t tick = 12345u + (uint32_t)i * 2000000u;
		char name[128];

		/* 0 (no reading) is raw 2047, as the sensor sends it */
		for (int k = 0; k < W * H; k++)
			d[k] = mm[k] ? raw_for_mm(mm[k]) : 2047;
		snprintf(name, sizeof(name), "d-%f-%u.pgm", ts, tick);
		snprintf(path, sizeof(path), "%s/%s", dir, name);
		f = fopen(path, "wb");
		if (!f)
			break;
		fprintf(f, "P5 %d %d 65535\n", W, H);
		fwrite(d, 2, W * H, f);
		fclose(f);
		fprintf(idx, "%s\n", name);
		c[0] = (uint8_t)i;	/* the frame number, in the colour */
		c[1] = 0xab;
		snprintf(name, sizeof(name), "r-%f-%u.ppm", ts + 0.004,
			 tick + 240000u);
		snprintf(path, sizeof(path), "%s/%s", dir, name);
		f = fopen(path, "wb");
		if (!f)
			break;
		fprintf(f, "P6 %d %d 255\n", W, H);
		fwrite(c, 3, W * H, f);
		fclose(f);
		fprintf(idx, "%s\n", name);
		rc = i == SIM_FRAMES - 1 ? 0 : -1;
	}
	fclose(idx);
out:
	sim_take_free(&t);
	return rc;
}

/* Child: the simulator's take through fakenect and the tracker stage. */
static int run_fakenect_sim(const char *dir, double direct)
{
	struct source_options so = { .want_images = 1 };
	struct frame_buf fb = { 0 };
	struct track_score sc = { 0 };
	static struct conf c;
	struct tracking *tr;
	struct sim_take truth;
	struct source *s;
	char err[512], path[512];
	int rc, scored = 0;

	snprintf(path, sizeof(path), "%s/truth.bin", dir);
	if (!CHECK(sim_take_load_truth(&truth, path) == 0, "the take's truth "
		   "read"))
		return test_done();
	conf_default(&c);	/* [tracker] enable = auto, layout 20 */
	tr = tracking_create(&c, 1, err, sizeof(err));
	if (!CHECK(tr != NULL, "the tracker stage for one camera (%s)",
		   tr ? "ok" : err))
		return test_done();
	fb.depth_cap = W * H;
	fb.colour_cap = W * H * 3;
	fb.depth_buf = malloc(fb.depth_cap * 2);
	fb.colour_buf = malloc(fb.colour_cap);
	s = source_open("kinect:A00366A00922043A", &so, err, sizeof(err));
	if (!CHECK(s != NULL, "kinect source opens on fakenect playing the "
		   "simulator's take (%s)", s ? "ok" : err))
		return test_done();
	while ((rc = source_read(s, &fb)) >= 0) {
		int index = -1;

		if (rc == 0)
			continue;
		if (fb.f.skel.layout != 0 || !fb.f.depth)
			continue;	/* counted below: frames != n */
		if (fb.f.colour && fb.f.colour[1] == 0xab)
			index = fb.f.colour[0];
		scored += index >= 0;
		track_score_frame(tr, &fb.f, &truth, index, mono_us(), &sc);
	}
	printf("# %d frames through fakenect and the tracker stage: %d with "
	       "10+ joints tracked, %d scored, %.1f cm over %d joints\n",
	       sc.frames, sc.tracked, scored,
	       sc.err_n ? 100 * sc.err_sum / sc.err_n : -1.0, sc.err_n);
	CHECK(sc.frames >= SIM_FRAMES - 2, "%d of %d frames of depth without "
	      "a skeleton (layout 0) came through the real libfreenect",
	      sc.frames, SIM_FRAMES);
	CHECK(sc.body == sc.frames, "the tracker stage gave every one a "
	      "skeleton of layout 20, the body's convention (%d)", sc.body);
	CHECK(sc.tracked >= (sc.frames - 5) * 8 / 10, "%d of them have 10 or "
	      "more joints TRACKED (acquired within the first frames)",
	      sc.tracked);
	CHECK(scored >= sc.frames - 2 && sc.err_n >= 10 * sc.tracked &&
	      direct > 0 && sc.err_sum / sc.err_n < direct + 0.03 &&
	      sc.err_sum / sc.err_n < 0.12, "the tracked joints are %.1f cm "
	      "from the simulator's truth (%d joints), tracked straight from "
	      "the simulator's depth %.1f cm (at most 3 cm more, and < 12)",
	      sc.err_n ? 100 * sc.err_sum / sc.err_n : -1.0, sc.err_n,
	      100 * direct);
	source_close(s);
	tracking_destroy(tr);
	sim_take_free(&truth);
	free(fb.depth_buf);
	free(fb.colour_buf);
	return test_done();
}

static void test_real_library(void)
{
	char err[512];
	struct source *s;

	s = source_open("kinect", NULL, err, sizeof(err));
	CHECK(!s && strstr(err, "kinect:SERIAL"), "bare 'kinect' rejected: %s",
	      err);
	s = source_open("kinect:A,B,C,D,E", NULL, err, sizeof(err));
	CHECK(!s && strstr(err, "at most 4"), "five serials rejected: %s", err);
	s = source_open("kinect:A00366,", NULL, err, sizeof(err));
	CHECK(!s && strstr(err, "empty serial"), "trailing comma rejected: %s",
	      err);
	s = source_open("kinect:*", NULL, err, sizeof(err));
	CHECK(!s && (strstr(err, "no Kinect") || strstr(err, "libusb")),
	      "kinect:* with no USB bus: clear error: %s", err);
	source_close(s);
	/* A configured sensor that is not plugged in: the source opens (the
	 * other sensors would stream), says which one is missing, and tries
	 * its serial again once a second through the real libfreenect. */
	s = source_open("kinect:A00366A00922043A", NULL, err, sizeof(err));
	CHECK(s != NULL, "a missing sensor does not stop the source opening "
	      "(%s)", s ? "opened" : err);
	if (s) {
		struct source_camera_status cs;
		struct frame_buf *fb = calloc(1, sizeof(*fb));
		int64_t end = mono_us() + 2300000;
		int got = 0, rc = 0;

		/* the supervisor thread's first attempt comes at once */
		for (int i = 0; i < 50 && !strstr(source_error(s), "retrying");
		     i++)
			usleep(10000);
		CHECK(strstr(source_error(s), "A00366A00922043A") &&
		      strstr(source_error(s), "not found, retrying"),
		      "it names the missing serial: %s", source_error(s));
		while (mono_us() < end && rc >= 0) {
			rc = source_read(s, fb);
			got += rc == 1;
			usleep(20000);
		}
		CHECK(rc >= 0 && got == 0, "reads return nothing, not an error "
		      "(rc %d, %d frames)", rc, got);
		source_get_camera_status(s, 0, &cs);
		CHECK(strstr(cs.error, "A00366A00922043A not found") &&
		      (strstr(cs.error, "; 3 opens") || strstr(cs.error, "; 4 opens")),
		      "status: %s (at start, then once a second)",
		      cs.error);
		/* A Kinect plugged in (hotplug): the supervisor looks again
		 * at once, not at the next second. */
		{
			long a0 = -1, a1 = -1;
			const char *p;
			int64_t t0;

			source_get_camera_status(s, 0, &cs);
			p = strstr(cs.error, "; ");
			if (p)
				a0 = strtol(p + 2, NULL, 10);
			t0 = mono_us();
			source_device_arrived(s);
			while (mono_us() - t0 < 300000 && a1 <= a0) {
				usleep(5000);
				source_get_camera_status(s, 0, &cs);
				p = strstr(cs.error, "; ");
				if (p)
					a1 = strtol(p + 2, NULL, 10);
			}
			CHECK(a0 > 0 && a1 == a0 + 1, "a device arrival makes the "
			      "supervisor try the serial again at once (%ld -> %ld "
			      "attempts in %lld ms)", a0, a1,
			      (long long)(mono_us() - t0) / 1000);
		}
		free(fb);
	}
	source_close(s);
	CHECK(strstr(kinect_no_skeleton_reason(), "bring no skeleton") != NULL,
	      "the no-skeleton reason is stated: %.60s...",
	      kinect_no_skeleton_reason());
}

static void test_raw_to_mm(void)
{
	int ok = 1;

	for (double mm = 500; mm <= 8000; mm += 250) {
		uint16_t r = raw_for_mm(mm), got = kinect_raw_to_mm(r);
		/* one raw step at z is about z^2 / (0.1236 * 2842.5) m */
		double step = mm * mm / 1000.0 / (0.1236 * 2842.5) + 1.0;

		ok &= fabs(got - mm) <= step;
	}
	CHECK(ok, "raw disparity -> mm inverts the fit within one raw step, "
	      "0.5..8 m");
	CHECK(kinect_raw_to_mm(2047) == 0 && kinect_raw_to_mm(1200) == 0,
	      "no reading (2047) and beyond range give 0");
}

static void test_tsmap(uint64_t seed)
{
	struct kinect_tsmap m;
	int64_t host0 = 1767225600000000LL, offset = 123456;
	double drift = 80e-6;	/* the sensor's crystal runs 80 ppm slow */
	double max_err = 0;
	uint32_t raw = 4294967296u - 30u * 2000000u;	/* wraps after 30 */

	srand((unsigned)seed);
	kinect_tsmap_init(&m);
	for (int i = 0; i < 1800; i++) {
		double dev_us = i * 33333.333;
		double true_host = host0 + offset + dev_us * (1 + drift);
		int64_t delay = 1000 + rand() % 8000;	/* USB + scheduling */
		int64_t t = kinect_tsmap_add(&m, raw, (int64_t)true_host + delay);

		if (i >= 300) {
			double e = fabs((double)t - (true_host + 1000));
			if (e > max_err)
				max_err = e;
		}
		raw += 2000000u;	/* 33.3 ms of 60 MHz ticks */
	}
	CHECK(max_err < 1500, "after 10 s, mapped capture times within 1.5 ms of "
	      "truth + the least delay, despite 1..9 ms random delays (max %.0f us)",
	      max_err);
	CHECK(fabs((m.slope - 1 - drift) * 1e6) < 20, "drift estimated %.1f "
	      "ppm over a minute, true 80 ppm", (m.slope - 1) * 1e6);
}

static int run_fakenect(const char *dir)
{
	struct source_options so = { .want_images = 1 };
	struct frame_buf fb = { 0 };
	char err[512];
	struct source *s;
	int n = 0, rc, paired = 0, sizes = 1, depth_ok = 1, mono = 1;
	int skel_ok = 1, order = 1, gaps = 1;
	int64_t prev = 0, prev_seq = -1;
	double dmin = 1e9, dmax = 0;

	fb.depth_cap = W * H;
	fb.colour_cap = W * H * 3;
	fb.depth_buf = malloc(fb.depth_cap * 2);
	fb.colour_buf = malloc(fb.colour_cap);
	s = source_open("kinect:A00366A00922043A", &so, err, sizeof(err));
	CHECK(s != NULL, "kinect source opens on fakenect (%s)",
	      s ? "ok" : err);
	if (!s)
		return 1;
	CHECK(source_ncameras(s) == 1 && source_period_us(s) == 33333,
	      "one camera at 30 fps");
	while ((rc = source_read(s, &fb)) >= 0) {
		const struct camera_frame *f = &fb.f;
		int frame;

		if (rc == 0)
			continue;
		n++;
		sizes &= f->k.width == W && f->k.height == H && f->depth &&
			 f->camera == 0;
		if (!f->depth)
			continue;
		/* the frame number in depth (0,0) and colour (0,0) */
		frame = -1;
		for (int i = 0; i < NFRAMES; i++)
			if (f->depth[0] == kinect_raw_to_mm((uint16_t)(500 + i)))
				frame = i;
		if (f->colour && f->colour[0] == frame)
			paired++;
		order &= frame > prev_seq;
		prev_seq = frame;
		depth_ok &= abs(f->depth[240 * W + 100] - 1000) <= 5 &&
			    abs(f->depth[240 * W + 500] - 2500) <= 25 &&
			    f->depth[240 * W + 320] == 0;
		if (prev) {
			double d = (double)(f->utime - prev);

			mono &= f->utime > prev;
			if (d < dmin)
				dmin = d;
			if (d > dmax)
				dmax = d;
		}
		prev = f->utime;
		skel_ok &= f->skel.layout == 0;
	}
	gaps = dmin >= 30000 && dmax <= 37000;
	CHECK(rc == -ENODATA, "the end of the recording ends the stream "
	      "(%d: %s)", rc, source_error(s));
	CHECK(n >= NFRAMES - 2, "%d of %d frames came through the source "
	      "interface", n, NFRAMES);
	CHECK(sizes, "each is 640x480, camera 0, with depth");
	CHECK(depth_ok, "depth in mm: 1000 mm and 2500 mm halves within one "
	      "raw step, the hole 0");
	CHECK(paired >= n - 2, "colour paired with the depth of the same "
	      "frame in %d of %d", paired, n);
	CHECK(order, "frames in recorded order");
	CHECK(mono && gaps, "capture times increase, %.1f..%.1f ms apart (the "
	      "device counter, wrapping once, mapped to host time)",
	      dmin / 1000, dmax / 1000);
	CHECK(skel_ok, "no skeleton: layout 0 in every frame");
	source_close(s);
	free(fb.depth_buf);
	free(fb.colour_buf);
	return test_done();
}

int main(int argc, char **argv)
{
	char dir[] = "/tmp/mocap-fakenect-XXXXXX";
	char cmd[600];
	double direct = -1;
	int rc;

	if (argc == 3 && !strcmp(argv[1], "--fakenect"))
		return run_fakenect(argv[2]);
	if (argc == 4 && !strcmp(argv[1], "--fakenect-sim"))
		return run_fakenect_sim(argv[2], atof(argv[3]));
	test_real_library();
	test_raw_to_mm();
	test_tsmap(test_seed());
	if (access(FAKENECT_LIB "/libfreenect.so.0.5", R_OK) != 0) {
		CHECK(0, "fakenect (libfreenect-bin) not installed");
		return test_done();
	}
	if (!mkdtemp(dir) || write_recording(dir) < 0) {
		CHECK(0, "write a fakenect recording in %s", dir);
		return test_done();
	}
	printf("# wrote a %d-frame fakenect recording in %s\n", NFRAMES, dir);
	fflush(stdout);
	snprintf(cmd, sizeof(cmd), "LD_LIBRARY_PATH=%s FAKENECT_PATH=%s "
		 "'%s' --fakenect %s", FAKENECT_LIB, dir, argv[0], dir);
	rc = system(cmd);
	CHECK(rc == 0, "the fakenect run passed (exit %d)", rc);
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'/*", dir);
	if (system(cmd) != 0)
		CHECK(0, "empty %s", dir);

	/* The tracker through the same real path. */
	if (!CHECK(write_sim_recording(dir, &direct, cmd, sizeof(cmd)) == 0,
		   "write the simulator's take as a fakenect recording (%s)",
		   cmd))
		return test_done();
	printf("# wrote a %d-frame simulator take as a fakenect recording\n",
	       SIM_FRAMES);
	fflush(stdout);
	snprintf(cmd, sizeof(cmd), "LD_LIBRARY_PATH=%s FAKENECT_PATH=%s "
		 "'%s' --fakenect-sim %s %.4f", FAKENECT_LIB, dir, argv[0], dir,
		 direct);
	rc = system(cmd);
	CHECK(rc == 0, "the tracker run through fakenect passed (exit %d)", rc);
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	if (system(cmd) != 0)
		CHECK(0, "remove %s", dir);
	return test_done();
}
