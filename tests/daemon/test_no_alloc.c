/*
 * test_no_alloc.c - after start-up, the frame loop allocates nothing.
 *
 * Runs the real loop (simulated rig -> sync -> fusion -> encode -> LCM
 * publish over real udpm multicast) under the malloc-counting LD_PRELOAD
 * shim, which sees every allocation in the process, libraries and threads
 * included. Warm-up first (LCM learns its channels), then the shim is
 * armed for 10,000 framesets and must count zero. A positive control
 * proves the shim counts. Face detection (OpenCV allocates inside
 * detectMultiScale) is measured separately and reported, not asserted.
 *
 * The program re-executes itself in a private network namespace with the
 * shim preloaded.
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "daemon/conf.h"
#include "daemon/log.h"
#include "daemon/loop.h"
#include "tests/harness.h"

#define FRAMESETS 10000
#define WARMUP 300

typedef void (*arm_fn)(int);
typedef long (*get_fn)(void);

static void reexec(char **argv)
{
	const char *build = getenv("BUILD") ? getenv("BUILD") : "build";
	char shim[512], script[1400];

	snprintf(shim, sizeof(shim), "%s/lib/malloc_count.so", build);
	if (access(shim, R_OK) != 0) {
		printf("FAIL - malloc-counting shim %s not built\n", shim);
		printf("0 passed, 1 failed\n");
		exit(1);
	}
	snprintf(script, sizeof(script),
		 "ip link set lo up && ip route add 224.0.0.0/4 dev lo && "
		 "exec env LD_PRELOAD=%s MALLOC_COUNT_ACTIVE=1 \"$0\"", shim);
	execlp("unshare", "unshare", "-n", "sh", "-c", script, argv[0],
	       (char *)NULL);
	perror("unshare");
	exit(1);
}

static struct loop *make_loop(int face_detection, int lookahead)
{
	static struct conf c;
	char err[512], why[128];
	struct loop *l;

	conf_default(&c);
	snprintf(c.lcm_url, sizeof(c.lcm_url), "%s",
		 "udpm://239.255.76.67:7667?ttl=0");
	c.realtime = 0;
	c.publish_truth = 1;
	sim_options_set(&c.sim, "width", "160", why, sizeof(why));
	sim_options_set(&c.sim, "height", "120", why, sizeof(why));
	sim_options_set(&c.sim, "frames", "0", why, sizeof(why));
	c.fusion.face_detection = face_detection;
	/* the selection extras etc/mocapd.conf turns on */
	c.fusion.blend = 1;
	c.fusion.hysteresis = 0.3f;
	c.fusion.smoothing = 0.4f;
	c.fusion.relative_filter = 1;
	c.fusion.coherence = 0.6f;
	c.fusion.blend_margin = 1.0f;
	c.fusion.all_views = 1;
	if (lookahead) {	/* the recording profile */
		c.fusion.smooth_lookahead = lookahead;
		c.fusion.smoothing = 0.0f;
	}
	l = loop_create(&c, err, sizeof(err));
	if (!l)
		printf("# loop_create: %s\n", err);
	return l;
}

int main(int argc, char **argv)
{
	arm_fn arm;
	get_fn get;
	struct loop *l;
	long before, after;
	int64_t n;

#if defined(__SANITIZE_ADDRESS__)
	test_skip("ASan replaces malloc: the counting shim cannot preload");
#endif
	if (!getenv("MALLOC_COUNT_ACTIVE"))
		reexec(argv);
	log_init("test_no_alloc", LOG_LEVEL_WARNING);
	arm = (arm_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "malloc_count_arm");
	get = (get_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "malloc_count_get");
	if (!CHECK(arm && get, "the malloc-counting shim is preloaded"))
		return test_done();

	/* Positive control: the shim sees an allocation. */
	before = get();
	arm(1);
	void *volatile p = malloc(24);
	arm(0);
	free(p);
	CHECK(get() - before == 1, "positive control: one malloc counted");

	l = make_loop(0, 0);
	if (!CHECK(l != NULL, "loop over the simulated rig created"))
		return test_done();
	n = loop_run_framesets(l, WARMUP);
	CHECK(n == WARMUP, "warm-up: %lld framesets", (long long)n);
	before = get();
	arm(1);
	n = loop_run_framesets(l, FRAMESETS);
	arm(0);
	after = get();
	struct loop_stats st;
	loop_get_stats(l, &st);
	CHECK(n == FRAMESETS, "%lld framesets through sim -> sync -> fusion "
	      "-> encode -> publish", (long long)n);
	CHECK(st.published >= FRAMESETS, "%lld unified skeletons published",
	      (long long)st.published);
	CHECK(after - before == 0, "zero heap allocations over %d framesets "
	      "(counted %ld)", FRAMESETS, after - before);
	loop_destroy(l);

	/* The recording profile: skeletons 4 framesets late; the first 4
	 * framesets publish nothing, and that is no error. */
	l = make_loop(0, 4);
	if (CHECK(l != NULL, "loop with smooth_lookahead = 4 created")) {
		n = loop_run_framesets(l, WARMUP);
		loop_get_stats(l, &st);
		CHECK(st.fusion_errors == 0 && st.published == n - 4,
		      "look-ahead: %lld published of %lld framesets, %lld "
		      "fusion errors", (long long)st.published, (long long)n,
		      (long long)st.fusion_errors);
		before = get();
		arm(1);
		n = loop_run_framesets(l, FRAMESETS);
		arm(0);
		after = get();
		CHECK(after - before == 0, "look-ahead: zero heap allocations "
		      "over %lld framesets (counted %ld)", (long long)n,
		      after - before);
		loop_destroy(l);
	}

	/* Face detection, measured separately. */
	l = make_loop(1, 0);
	if (l) {
		loop_run_framesets(l, 30);
		before = get();
		arm(1);
		n = loop_run_framesets(l, 300);
		arm(0);
		after = get();
		printf("# with face detection: %ld allocations over %lld "
		       "framesets (%.1f per frameset, all inside OpenCV's "
		       "detectMultiScale)\n", after - before, (long long)n,
		       n ? (double)(after - before) / (double)n : 0.0);
		loop_destroy(l);
	}
	return test_done();
}
