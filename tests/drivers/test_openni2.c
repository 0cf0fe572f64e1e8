/*
 * test_openni2.c - the "openni2" source (drivers/openni2.c) with the real
 * OpenNI2 2.2 library and its shipped drivers.
 *
 * 1. URL errors.
 * 2. Live: OpenNI2's own Dummy device ("openni2:Dummy") streams depth
 *    frames through the common interface, woken by the eventfd the
 *    new-frame callback writes.
 * 3. .oni recorded from the Dummy device with OpenNI2's own recorder
 *    (oniCreateRecorder / oniRecorderAttachStream): the OniFile driver
 *    opens it but plays zero frames, because the Dummy stream has no
 *    ONI_STREAM_PROPERTY_CROPPING, so the recorder writes no "xnCropping"
 *    record, and PlayerStream::OnNewDataCallback drops every frame when
 *    its source has no cropping property (docs/facts.md). The source must end
 *    with a clear error within OPENNI2_FIRST_FRAME_MS, and never seek.
 * 4. A .oni written here (write_oni(), from the record format read in
 *    OpenNI2's OniDataRecords / PlayerNode / PlayerDevice sources): one
 *    uncompressed ("NONE" codec) depth node with known pixels, times and
 *    field of view, and an "xnCropping" record (disabled). The real
 *    OniFile driver plays it through "openni2:FILE.oni": every frame,
 *    every pixel, the sizes, intrinsics from the recorded FOV and
 *    increasing capture times come out of the common source interface.
 *    The same file without the xnCropping record plays zero frames: the
 *    control that shows that record is what the player needs.
 * 5. The tracker through that real path: a short simulator take of a person
 *    (320x240 depth, sensor_skeleton = no, surface_detail) written as such
 *    a .oni, played by the OniFile driver through "openni2:FILE.oni", each
 *    frame through the daemon's tracker stage (daemon/tracking.h): tracked
 *    skeletons in the tracker's convention, as near the simulator's truth
 *    as the same take tracked straight from the simulator's depth.
 * Each part with OpenNI2 runs in a child process with an alarm, because
 * OpenNI2 has its own threads and known hangs.
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

typedef struct _OniDevice _OniDevice;
typedef struct _OniStream _OniStream;
typedef struct _OniRecorder _OniRecorder;
#include <OniCAPI.h>

#include "drivers/clock.h"
#include "drivers/openni2.h"
#include "drivers/source.h"
#include "tests/drivers/sim_take.h"
#include "tests/harness.h"

static struct frame_buf *new_buf(void)
{
	static struct frame_buf b;

	b.depth_cap = MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
	b.colour_cap = b.depth_cap * 3;
	b.depth_buf = malloc(b.depth_cap * 2);
	b.colour_buf = malloc(b.colour_cap);
	return &b;
}

static int live(void)
{
	struct source_options so = { .want_images = 1 };
	struct frame_buf *fb = new_buf();
	char err[512];
	struct source *s = source_open("openni2:Dummy", &so, err, sizeof(err));
	int n = 0, sizes = 1, mono = 1, skel = 1;
	int64_t prev = 0, end;

	CHECK(s != NULL, "openni2:Dummy opens (%s)", s ? "ok" : err);
	if (!s)
		return test_done();
	CHECK(source_fd(s) >= 0 && source_ncameras(s) == 1,
	      "one camera, an fd to poll (the eventfd)");
	end = mono_us() + 5000000;
	while (n < 20 && mono_us() < end) {
		struct pollfd p = { source_fd(s), POLLIN, 0 };
		int rc;

		poll(&p, 1, 100);
		rc = source_read(s, fb);
		if (rc < 0)
			break;
		if (rc == 0)
			continue;
		n++;
		sizes &= fb->f.k.width == 320 && fb->f.k.height == 240 &&
			 fb->f.depth != NULL && fb->f.k.fx > 100;
		if (prev)
			mono &= fb->f.utime > prev;
		prev = fb->f.utime;
		skel &= fb->f.skel.layout == 0;
	}
	CHECK(n == 20, "20 depth frames from the Dummy device through the "
	      "source interface (%d)", n);
	CHECK(sizes, "320x240 (the Dummy's mode), depth present, intrinsics "
	      "from its field of view");
	CHECK(mono, "capture times increase");
	CHECK(skel, "no skeleton: layout 0 (no NiTE2)");
	source_close(s);
	return test_done();
}

static int record(const char *path)
{
	OniDeviceHandle dev;
	OniStreamHandle ds;
	OniRecorderHandle rec;
	int frames = 0;

	if (oniInitialize(ONI_API_VERSION) != ONI_STATUS_OK ||
	    oniDeviceOpen("Dummy", &dev) != ONI_STATUS_OK ||
	    oniDeviceCreateStream(dev, ONI_SENSOR_DEPTH, &ds) != ONI_STATUS_OK ||
	    oniStreamStart(ds) != ONI_STATUS_OK ||
	    oniCreateRecorder(path, &rec) != ONI_STATUS_OK ||
	    oniRecorderAttachStream(rec, ds, 0) != ONI_STATUS_OK ||
	    oniRecorderStart(rec) != ONI_STATUS_OK) {
		printf("# recorder: %s\n", oniGetExtendedError());
		return 1;
	}
	for (int i = 0; i < 60; i++) {
		OniFrame *f;
		int idx;

		if (oniWaitForAnyStream(&ds, 1, &idx, 1000) == ONI_STATUS_OK &&
		    oniStreamReadFrame(ds, &f) == ONI_STATUS_OK) {
			frames++;
			oniFrameRelease(f);
		}
	}
	oniRecorderStop(rec);
	oniRecorderDestroy(&rec);
	oniStreamStop(ds);
	oniStreamDestroy(ds);
	oniDeviceClose(dev);	/* no oniShutdown(): it segfaults here */
	printf("# recorded %d frames from the Dummy device into %s\n", frames,
	       path);
	return frames == 60 ? 0 : 1;
}

static int playback_impl(const char *path, int must_be_zero)
{
	struct source_options so = { .want_images = 1 };
	struct frame_buf *fb = new_buf();
	char err[512], url[300];
	struct source *s;
	int rc = 0, n = 0;
	int64_t t0;

	snprintf(url, sizeof(url), "openni2:%s", path);
	s = source_open(url, &so, err, sizeof(err));
	CHECK(s != NULL, "the OniFile driver opens the recording and its depth "
	      "stream (%s)", s ? "ok" : err);
	if (!s)
		return test_done();
	t0 = mono_us();
	while ((rc = source_read(s, fb)) >= 0 && mono_us() - t0 < 10000000) {
		struct pollfd p = { source_fd(s), POLLIN, 0 };

		n += rc;
		poll(&p, 1, 50);
	}
	printf("# played %d frames; ended with %d: %s\n", n, rc,
	       source_error(s));
	if (n > 0) {
		CHECK(!must_be_zero && rc == -ENODATA,
		      "the recording played %d frames and ended%s", n,
		      must_be_zero ? " (expected none)" : "");
	} else {
		CHECK(rc == -ENODATA && strstr(source_error(s), "no frame") &&
		      strstr(source_error(s), "cropping") &&
		      mono_us() - t0 < (OPENNI2_FIRST_FRAME_MS + 2000) * 1000LL,
		      "zero frames (the Dummy-recording bug): the stream ends "
		      "with a clear error within %d ms, no hang",
		      OPENNI2_FIRST_FRAME_MS + 2000);
	}
	source_close(s);	/* the parent checks this child ends in time */
	return test_done();
}

/*
 * A minimal .oni ("NI10", file format 1.0.1.0) as the OniFile driver of
 * OpenNI2 2.2 reads it. Little-endian throughout, no padding.
 *   file header (24): "NI10", u8 major 1, u8 minor 0, u16 maintenance 1,
 *       u32 build 0, u64 max timestamp, u32 max node id
 *   record header (28): u32 magic "NIR\0", u32 type, u32 node id,
 *       u32 fields size (including this header), u32 payload size,
 *       u64 undo position (0: nothing to undo; we never seek)
 *   string field: u32 length including the NUL, the bytes
 * Records: NODE_ADDED (name, node type, codec, frames, min/max time, seek
 * table position 0 = none), the properties the player turns into the
 * stream's video mode, FOV and cropping, NODE_STATE_READY,
 * NODE_DATA_BEGIN, one NEW_DATA per frame (u64 time in us, u32 frame
 * number from 1, payload = the raw 16-bit pixels), END.
 */
#define ONI_W 160
#define ONI_H 120
#define ONI_FRAMES 30
#define ONI_PERIOD_US 33333
#define ONI_HFOV 1.0
#define ONI_VFOV 0.8

enum { REC_INT = 3, REC_GENERAL = 6, REC_STATE_READY = 9,
       REC_DATA_BEGIN = 8, REC_NEW_DATA = 10, REC_END = 11,
       REC_NODE_ADDED = 13 };

struct oni_out {
	FILE *f;
	uint8_t fields[256];
	size_t n;
};

static void put(struct oni_out *o, const void *p, size_t len)
{
	if (o->n + len <= sizeof(o->fields)) {
		memcpy(o->fields + o->n, p, len);
		o->n += len;
	}
}

static void put32(struct oni_out *o, uint32_t v)
{
	uint8_t b[4] = { v, v >> 8, v >> 16, v >> 24 };

	put(o, b, 4);
}

static void put64(struct oni_out *o, uint64_t v)
{
	put32(o, (uint32_t)v);
	put32(o, (uint32_t)(v >> 32));
}

static void put_str(struct oni_out *o, const char *s)
{
	put32(o, (uint32_t)strlen(s) + 1);
	put(o, s, strlen(s) + 1);
}

/* Write the record whose fields are in o->fields, then its payload. */
static void emit(struct oni_out *o, uint32_t type, uint32_t node,
		 const void *payload, uint32_t plen)
{
	struct oni_out h = { 0 };

	put32(&h, 0x0052494E);	/* "NIR\0" */
	put32(&h, type);
	put32(&h, node);
	put32(&h, (uint32_t)(28 + o->n));
	put32(&h, plen);
	put64(&h, 0);
	fwrite(h.fields, 1, h.n, o->f);
	fwrite(o->fields, 1, o->n, o->f);
	if (plen)
		fwrite(payload, 1, plen, o->f);
	o->n = 0;
}

static void int_prop(struct oni_out *o, const char *name, uint64_t v)
{
	put_str(o, name);
	put32(o, 8);
	put64(o, v);
	emit(o, REC_INT, 1, NULL, 0);
}

/* The depth every pixel of frame i carries, in mm. */
static uint16_t oni_depth(int i, int x, int y)
{
	return (uint16_t)(700 + 13 * i + x + 5 * y);
}

/* What a written .oni holds: size, frames, field of view, the pixels. */
struct oni_spec {
	int w, h, frames;
	double hfov, vfov;
	void (*fill)(int i, uint16_t *px, const void *user);
	const void *user;
};

static void pattern_fill(int i, uint16_t *px, const void *user)
{
	for (int y = 0; y < ONI_H; y++)
		for (int x = 0; x < ONI_W; x++)
			px[y * ONI_W + x] = oni_depth(i, x, y);
}

/* Write the file; with_cropping = 0 leaves out the xnCropping record. */
static int write_oni_spec(const char *path, int with_cropping,
			  const struct oni_spec *sp)
{
	static uint16_t px[MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT];
	size_t frame_bytes = (size_t)sp->w * (size_t)sp->h * 2;
	struct oni_out o = { .f = fopen(path, "wb") };
	uint64_t last = (uint64_t)(sp->frames - 1) * ONI_PERIOD_US;

	if (!o.f)
		return -errno;
	put(&o, "NI10", 4);
	put(&o, (uint8_t[4]){ 1, 0, 1, 0 }, 4);
	put32(&o, 0);			/* build */
	put64(&o, UINT64_MAX);		/* max timestamp (as the recorder) */
	put32(&o, 1);			/* max node id */
	fwrite(o.fields, 1, o.n, o.f);
	o.n = 0;

	put_str(&o, "Depth");
	put32(&o, 2);			/* node type: depth */
	put(&o, "NONE", 4);		/* codec: uncompressed */
	put32(&o, (uint32_t)sp->frames);
	put64(&o, 0);
	put64(&o, last);
	put64(&o, 0);			/* no seek table */
	emit(&o, REC_NODE_ADDED, 1, NULL, 0);
	int_prop(&o, "oniRequiredFrameSize", frame_bytes);
	int_prop(&o, "xnIsGenerating", 1);
	int_prop(&o, "xnDeviceMaxDepth", 10000);
	put_str(&o, "xnMapOutputMode");	/* XnMapOutputMode: x, y, fps */
	put32(&o, 12);
	put32(&o, (uint32_t)sp->w);
	put32(&o, (uint32_t)sp->h);
	put32(&o, 30);
	emit(&o, REC_GENERAL, 1, NULL, 0);
	int_prop(&o, "xnPixelFormat", 4);	/* grayscale 16 bit */
	int_prop(&o, "oniPixelFormat", ONI_PIXEL_FORMAT_DEPTH_1_MM);
	{
		double fov[2] = { sp->hfov, sp->vfov };	/* XnFieldOfView */
		uint64_t b[2];

		memcpy(b, fov, sizeof(b));
		put_str(&o, "xnFOV");
		put32(&o, 16);
		put64(&o, b[0]);
		put64(&o, b[1]);
		emit(&o, REC_GENERAL, 1, NULL, 0);
	}
	if (with_cropping) {
		/* XnCropping: 32-bit enabled flag, then x, y, w, h as u16
		 * (12 bytes; the player rejects any other size). */
		put_str(&o, "xnCropping");
		put32(&o, 12);
		put32(&o, 0);
		put64(&o, 0);
		emit(&o, REC_GENERAL, 1, NULL, 0);
	}
	emit(&o, REC_STATE_READY, 1, NULL, 0);
	put32(&o, (uint32_t)sp->frames);
	put64(&o, last);
	emit(&o, REC_DATA_BEGIN, 1, NULL, 0);
	for (int i = 0; i < sp->frames; i++) {
		sp->fill(i, px, sp->user);
		put64(&o, (uint64_t)i * ONI_PERIOD_US);
		put32(&o, (uint32_t)i + 1);
		emit(&o, REC_NEW_DATA, 1, px, (uint32_t)frame_bytes);
	}
	emit(&o, REC_END, 0, NULL, 0);
	return fclose(o.f) == 0 ? 0 : -EIO;
}

static int write_oni(const char *path, int with_cropping)
{
	struct oni_spec sp = { ONI_W, ONI_H, ONI_FRAMES, ONI_HFOV, ONI_VFOV,
			       pattern_fill, NULL };

	return write_oni_spec(path, with_cropping, &sp);
}

/* 5: the simulator's take of a person, as a .oni, through the tracker. */
#define SIM_W 320
#define SIM_H 240
#define SIM_FRAMES 60
static struct sim_take g_take;
static double g_direct;	/* its error tracked from the simulator's depth */

static void take_fill(int i, uint16_t *px, const void *user)
{
	const struct sim_take *t = user;

	memcpy(px, t->depth + (size_t)i * SIM_W * SIM_H, SIM_W * SIM_H * 2);
}

/* The take tracked straight from the simulator's depth (no colour, as
 * the .oni has none): mean error, m. */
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
		f.depth = t->depth + (size_t)i * SIM_W * SIM_H;
		track_score_frame(tr, &f, t, i, mono_us(), &sc);
	}
	tracking_destroy(tr);
	return sc.err_n ? sc.err_sum / sc.err_n : -1;
}

static int play_take(const char *path)
{
	struct source_options so = { .want_images = 1 };
	struct frame_buf *fb = new_buf();
	struct track_score sc = { 0 };
	static struct conf c;
	struct tracking *tr;
	char err[512], url[300];
	struct source *s;
	int rc = 0, n = 0, skel = 1;
	int64_t t0;

	conf_default(&c);	/* [tracker] enable = auto, layout 20 */
	tr = tracking_create(&c, 1, err, sizeof(err));
	if (!CHECK(tr != NULL, "the tracker stage for one camera (%s)",
		   tr ? "ok" : err))
		return test_done();
	snprintf(url, sizeof(url), "openni2:%s", path);
	s = source_open(url, &so, err, sizeof(err));
	if (!CHECK(s != NULL, "the OniFile driver opens the simulator's take "
		   "(%s)", s ? "ok" : err))
		return test_done();
	t0 = mono_us();
	while (mono_us() - t0 < 20000000) {
		struct pollfd p = { source_fd(s), POLLIN, 0 };

		rc = source_read(s, fb);
		if (rc < 0)
			break;
		if (rc == 0) {
			poll(&p, 1, 50);
			continue;
		}
		/* the player never skips: frame n is the n-th written */
		skel &= fb->f.skel.layout == 0 && fb->f.depth &&
			fb->f.k.width == SIM_W;
		track_score_frame(tr, &fb->f, &g_take, n, mono_us(), &sc);
		n++;
	}
	printf("# %d frames through OniFile and the tracker stage: %d with "
	       "10+ joints tracked, %.1f cm over %d joints (straight from the "
	       "simulator: %.1f cm)\n", sc.frames, sc.tracked,
	       sc.err_n ? 100 * sc.err_sum / sc.err_n : -1.0, sc.err_n,
	       100 * g_direct);
	CHECK(n == SIM_FRAMES && skel, "all %d frames of depth without a "
	      "skeleton came out of the real OniFile driver (%d)", SIM_FRAMES,
	      n);
	CHECK(sc.body == sc.frames, "the tracker stage gave every one a "
	      "skeleton of layout 20, the body's convention (%d)", sc.body);
	CHECK(sc.tracked >= (sc.frames - 5) * 8 / 10, "%d of them have 10 or "
	      "more joints TRACKED", sc.tracked);
	CHECK(sc.err_n >= 10 * sc.tracked && g_direct > 0 &&
	      sc.err_sum / sc.err_n < g_direct + 0.03 &&
	      sc.err_sum / sc.err_n < 0.12, "the tracked joints are %.1f cm "
	      "from the simulator's truth (%d joints), tracked straight from "
	      "the simulator's depth %.1f cm (at most 3 cm more, and < 12)",
	      sc.err_n ? 100 * sc.err_sum / sc.err_n : -1.0, sc.err_n,
	      100 * g_direct);
	source_close(s);
	tracking_destroy(tr);
	return test_done();
}

/* Play the written file through the source: all of it, exactly. */
static int play_written(const char *path)
{
	struct source_options so = { .want_images = 1 };
	struct frame_buf *fb = new_buf();
	char err[512], url[300];
	struct source *s;
	int rc = 0, n = 0, sizes = 1, pixels = 1, mono = 1, skel = 1;
	int64_t t0, prev = 0;
	double fx = 0.5 * ONI_W / tan(0.5 * ONI_HFOV);
	double fy = 0.5 * ONI_H / tan(0.5 * ONI_VFOV);

	snprintf(url, sizeof(url), "openni2:%s", path);
	s = source_open(url, &so, err, sizeof(err));
	CHECK(s != NULL, "the OniFile driver opens the written .oni (%s)",
	      s ? "ok" : err);
	if (!s)
		return test_done();
	CHECK(source_ncameras(s) == 1 && source_fd(s) >= 0,
	      "one camera, an fd to poll");
	t0 = mono_us();
	while (mono_us() - t0 < 15000000) {
		struct pollfd p = { source_fd(s), POLLIN, 0 };

		rc = source_read(s, fb);
		if (rc < 0)
			break;
		if (rc == 0) {
			poll(&p, 1, 50);
			continue;
		}
		sizes &= fb->f.k.width == ONI_W && fb->f.k.height == ONI_H &&
			 fb->f.depth != NULL &&
			 fabs(fb->f.k.fx - fx) < 0.01 * fx &&
			 fabs(fb->f.k.fy - fy) < 0.01 * fy;
		/* frame n (0-based) must be the n-th written: the player
		 * never skips, and the source never seeks */
		for (int y = 0; fb->f.depth && y < ONI_H; y++)
			for (int x = 0; x < ONI_W; x++)
				pixels &= fb->f.depth[y * ONI_W + x] ==
					  oni_depth(n, x, y);
		if (n)
			mono &= fb->f.utime > prev;
		prev = fb->f.utime;
		skel &= fb->f.skel.layout == 0;
		n++;
	}
	printf("# played %d of %d written frames in %.1f s; ended with %d "
	       "(%s)\n", n, ONI_FRAMES, (mono_us() - t0) / 1e6, rc,
	       source_error(s));
	CHECK(n == ONI_FRAMES, "all %d frames of the written .oni come out "
	      "of the source (%d)", ONI_FRAMES, n);
	CHECK(sizes, "%dx%d, depth present, fx %.1f fy %.1f from the recorded "
	      "field of view", ONI_W, ONI_H, fx, fy);
	CHECK(pixels, "every pixel of every frame is the depth written, in "
	      "order");
	CHECK(mono, "capture times increase");
	CHECK(skel, "no skeleton: layout 0 in every frame");
	CHECK(rc == -ENODATA, "the end of the recording ends the stream "
	      "(%d)", rc);
	source_close(s);
	return test_done();
}

/* The Dummy recording: zero frames (measured), or, should a later OpenNI2
 * fix its recorder, frames and a clean end. */
static int playback(const char *path)
{
	return playback_impl(path, 0);
}

/* The control file without xnCropping: zero frames, clear error. */
static int playback_zero(const char *path)
{
	return playback_impl(path, 1);
}

/* Run fn(arg) in a child with a deadline; its exit status. */
static int child(int (*fn)(const char *), const char *arg, int secs)
{
	pid_t pid;
	int st = -1, rc;

	fflush(stdout);
	pid = fork();
	if (pid == 0) {
		test_passed_ = test_failed_ = 0;
		alarm((unsigned)secs);
		rc = fn(arg);
		fflush(stdout);
		_exit(rc);
	}
	waitpid(pid, &st, 0);
	if (WIFSIGNALED(st))
		printf("# child killed by signal %d\n", WTERMSIG(st));
	return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static int live_arg(const char *unused)
{
	return live();
}

int main(void)
{
	char dir[] = "/tmp/mocap-oni-XXXXXX", path[300], err[512];
	struct source *s;
	struct stat st;
	int rc;

	s = source_open("openni2", NULL, err, sizeof(err));
	CHECK(!s && strstr(err, "openni2:URI"), "bare 'openni2' rejected: %s",
	      err);
	s = source_open("openni2:/nonexistent/take.oni", NULL, err,
			sizeof(err));
	CHECK(!s && strstr(err, "/nonexistent/take.oni"),
	      "missing .oni rejected naming it: %s", err);
	rc = child(live_arg, NULL, 30);
	CHECK(rc == 0, "live Dummy-device part passed, closed without a crash "
	      "(exit %d)", rc);
	if (!mkdtemp(dir)) {
		CHECK(0, "mkdtemp");
		return test_done();
	}
	snprintf(path, sizeof(path), "%s/dummy.oni", dir);
	rc = child(record, path, 30);
	if (stat(path, &st) != 0)
		st.st_size = 0;
	CHECK(rc == 0 && st.st_size > 1000,
	      "OpenNI2's recorder wrote %s from the Dummy device (%lld bytes)",
	      path, (long long)(rc == 0 ? st.st_size : 0));
	rc = child(playback, path, 30);
	CHECK(rc == 0, "Dummy-recording playback part passed (exit %d)", rc);
	unlink(path);
	snprintf(path, sizeof(path), "%s/written.oni", dir);
	rc = write_oni(path, 1);
	if (stat(path, &st) != 0)
		st.st_size = 0;
	CHECK(rc == 0 && st.st_size > ONI_FRAMES * ONI_W * ONI_H * 2,
	      "wrote %s: %d uncompressed depth frames (%lld bytes)", path,
	      ONI_FRAMES, (long long)(rc == 0 ? st.st_size : 0));
	rc = child(play_written, path, 40);
	CHECK(rc == 0, "written-.oni playback part passed (exit %d)", rc);
	rc = write_oni(path, 0);
	CHECK(rc == 0, "wrote the same file without the xnCropping record");
	rc = child(playback_zero, path, 30);
	CHECK(rc == 0, "without xnCropping the player gives zero frames and "
	      "the source a clear error (exit %d)", rc);
	unlink(path);

	/* 5: the tracker through the OniFile path */
	rc = sim_take_make(&g_take, SIM_W, SIM_H, SIM_FRAMES, err, sizeof(err));
	if (CHECK(rc == 0, "a %d-frame simulator take of a person, %dx%d (%s)",
		  SIM_FRAMES, SIM_W, SIM_H, rc ? err : "ok")) {
		struct oni_spec sp = {
			SIM_W, SIM_H, SIM_FRAMES,
			2 * atan(0.5 * SIM_W / g_take.k.fx),
			2 * atan(0.5 * SIM_H / g_take.k.fy), take_fill, &g_take
		};

		g_direct = direct_error(&g_take);
		snprintf(path, sizeof(path), "%s/take.oni", dir);
		rc = write_oni_spec(path, 1, &sp);
		CHECK(rc == 0, "wrote it as %s", path);
		rc = child(play_take, path, 60);
		CHECK(rc == 0, "the tracker run through OniFile passed (exit "
		      "%d)", rc);
		unlink(path);
	}
	sim_take_free(&g_take);
	rmdir(dir);
	return test_done();
}
