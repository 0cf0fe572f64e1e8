/*
 * test_openni2.c - the "openni2" source (drivers/openni2.c) with the real
 * OpenNI2 2.2 library and its shipped drivers.
 *
 * 1. URL errors.
 * 2. Live: OpenNI2's own Dummy device ("openni2:Dummy") streams depth
 *    frames through the common interface, woken by the eventfd the
 *    new-frame callback writes.
 * 3. .oni playback, up to the boundary this machine allows: the test
 *    records a .oni from the Dummy device with OpenNI2's recorder
 *    (oniCreateRecorder / oniRecorderAttachStream), then opens it through
 *    the source. The OniFile driver opens it and creates its depth stream,
 *    but delivers zero frames (the Dummy stream has no cropping property,
 *    which the recorder therefore does not write and the player needs:
 *    FACTS.md); the source must end with a clear error within
 *    OPENNI2_FIRST_FRAME_MS instead of hanging, and never seek.
 * Each part with OpenNI2 runs in a child process with an alarm, because
 * OpenNI2 has its own threads and known hangs.
 */
#include <errno.h>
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
		skel &= fb->f.skel.layout == 20 &&
			fb->f.skel.joint[0].state == JOINT_NOT_TRACKED;
	}
	CHECK(n == 20, "20 depth frames from the Dummy device through the "
	      "source interface (%d)", n);
	CHECK(sizes, "320x240 (the Dummy's mode), depth present, intrinsics "
	      "from its field of view");
	CHECK(mono, "capture times increase");
	CHECK(skel, "no skeleton: layout 20, NOT_TRACKED (no NiTE2)");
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

static int playback(const char *path)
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
		CHECK(rc == -ENODATA, "the recording played %d frames and ended",
		      n);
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
	CHECK(rc == 0 && stat(path, &st) == 0 && st.st_size > 1000,
	      "OpenNI2's recorder wrote %s from the Dummy device (%lld bytes)",
	      path, (long long)(rc == 0 ? st.st_size : 0));
	rc = child(playback, path, 30);
	CHECK(rc == 0, "playback part passed (exit %d)", rc);
	unlink(path);
	rmdir(dir);
	return test_done();
}
