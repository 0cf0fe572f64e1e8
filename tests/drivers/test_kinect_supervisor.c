/*
 * test_kinect_supervisor.c - the frame thread never blocks on USB: a
 * sensor's reopen that stalls for 2 s costs the other cameras no frame.
 *
 * Three Kinects A, B, C through the real drivers/freenect.c, on a stand-in
 * libfreenect (tests/shim/fake_freenect.c, LD_PRELOAD; this machine has no
 * USB bus): B goes silent 1 s after it opens (pulled out), the source
 * marks it lost within 3 frame periods and gives it to its supervisor
 * thread, which closes it and tries its serial again a second later, and
 * that open sleeps 2 s (a slow enumeration) before it succeeds. Meanwhile
 * the test reads the source as the daemon's loop does, timing every
 * read(): A and C must keep coming at 30 fps with no gap, no read() may
 * take long, and B must come back after the stall. On the old code the
 * reopen ran inside read(): A and C stopped for 2 s.
 *
 * The program re-executes itself with the stand-in preloaded.
 */
#include <dlfcn.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "drivers/clock.h"
#include "drivers/source.h"
#include "model/frame.h"
#include "tests/harness.h"

#define RUN_US 7000000
#define MAXF 2000

static void reexec(char **argv)
{
	const char *build = getenv("BUILD") ? getenv("BUILD") : "build";
	char shim[512];

	snprintf(shim, sizeof(shim), "%s/lib/fake_freenect.so", build);
	if (access(shim, R_OK) != 0) {
		printf("FAIL - stand-in libfreenect %s not built\n", shim);
		printf("0 passed, 1 failed\n");
		exit(1);
	}
	setenv("LD_PRELOAD", shim, 1);
	setenv("FAKE_FREENECT_SERIALS", "A,B,C", 1);
	setenv("FAKE_FREENECT_SILENT", "B:1000", 1);
	setenv("FAKE_FREENECT_STALL", "B:2000", 1);
	setenv("FAKE_FREENECT_ACTIVE", "1", 1);
	execv("/proc/self/exe", argv);
	perror("execv");
	exit(1);
}

int main(int argc, char **argv)
{
	static int64_t at[3][MAXF];
	int n[3] = { 0 }, rc = 0, lost_seen = 0;
	int64_t t0, now, longest = 0, gap[3] = { 0 }, stall_from = 0;
	int (*opens)(const char *);
	struct source_options so = { 0 };
	struct frame_buf *fb = calloc(1, sizeof(*fb));
	struct source *s;
	char err[512], back[256] = "";

#if defined(__SANITIZE_ADDRESS__)
	test_skip("ASan: the stand-in libfreenect is preloaded before it");
#endif
	if (!getenv("FAKE_FREENECT_ACTIVE"))
		reexec(argv);
	opens = (int (*)(const char *))(uintptr_t)dlsym(RTLD_DEFAULT,
							 "fake_freenect_opens");
	if (!CHECK(opens != NULL, "the stand-in libfreenect is preloaded"))
		return test_done();
	fb->depth_cap = 640 * 480;
	fb->colour_cap = 640 * 480 * 3;
	fb->depth_buf = malloc(fb->depth_cap * 2);
	fb->colour_buf = malloc(fb->colour_cap);
	so.want_images = 1;
	s = source_open("kinect:A,B,C", &so, err, sizeof(err));
	if (!CHECK(s && source_ncameras(s) == 3, "kinect:A,B,C opens, 3 "
		   "cameras (%s)", s ? "" : err))
		return test_done();
	t0 = mono_us();
	while ((now = mono_us()) - t0 < RUN_US && rc >= 0) {
		struct pollfd p = { source_fd(s), POLLIN, 0 };
		int64_t due = source_next_due(s), t, wait_ms;
		struct source_camera_status cs;

		wait_ms = due <= 0 ? 0 : (due - now) / 1000;
		poll(&p, p.fd >= 0 ? 1 : 0, wait_ms > 50 ? 50 : (int)wait_ms);
		do {
			t = mono_us();
			rc = source_read(s, fb);
			t = mono_us() - t;
			if (t > longest)
				longest = t;
			if (rc == 1 && fb->f.camera >= 0 && fb->f.camera < 3 &&
			    n[fb->f.camera] < MAXF)
				at[fb->f.camera][n[fb->f.camera]++] =
					mono_us() - t0;
		} while (rc == 1);
		source_get_camera_status(s, 1, &cs);
		if (cs.error[0] && !lost_seen && now - t0 > 500000) {
			lost_seen = 1;
			stall_from = now - t0;
		}
		if (strstr(source_error(s), "back"))
			snprintf(back, sizeof(back), "%s", source_error(s));
	}
	CHECK(rc >= 0, "the source streamed for 7 s (rc %d)", rc);
	for (int c = 0; c < 3; c += 2)
		for (int i = 1; i < n[c]; i++)
			if (at[c][i] > 500000 && at[c][i] - at[c][i - 1] > gap[c])
				gap[c] = at[c][i] - at[c][i - 1];
	{
		int in_stall[3] = { 0 }, b_before = 0, b_after = 0;

		for (int c = 0; c < 3; c++)
			for (int i = 0; i < n[c]; i++) {
				if (at[c][i] > 2300000 && at[c][i] < 4000000)
					in_stall[c]++;
				if (c == 1 && at[c][i] < 1000000)
					b_before++;
				if (c == 1 && at[c][i] > 4000000)
					b_after++;
			}
		CHECK(lost_seen && stall_from < 1300000, "camera B went silent "
		      "and was marked lost at %.2f s", stall_from / 1e6);
		CHECK(opens("B") == 2, "B's serial was opened again once, the "
		      "open that stalls 2 s (%d opens)", opens("B"));
		CHECK(in_stall[0] >= 45 && in_stall[2] >= 45 && in_stall[1] == 0,
		      "during B's stalled reopen (2.3-4.0 s) A gave %d frames, C "
		      "%d (30 fps: 51), B none", in_stall[0], in_stall[2]);
		CHECK(gap[0] < 200000 && gap[2] < 200000, "A and C never paused: "
		      "longest gap %.0f ms and %.0f ms (one frame: 33 ms)",
		      gap[0] / 1e3, gap[2] / 1e3);
		CHECK(n[0] >= 195 && n[2] >= 195, "A and C lost no frame: %d and "
		      "%d of ~210 in 7 s", n[0], n[2]);
		CHECK(longest < 100000, "no read() blocked: the longest took "
		      "%.1f ms", longest / 1e3);
		CHECK(b_before >= 20 && b_after >= 60, "B streamed before it "
		      "went silent (%d frames) and again after the reopen (%d)",
		      b_before, b_after);
		CHECK(back[0] != '\0', "the source says B is back: %s", back);
	}
	source_close(s);
	free(fb->depth_buf);
	free(fb->colour_buf);
	free(fb);
	return test_done();
}
