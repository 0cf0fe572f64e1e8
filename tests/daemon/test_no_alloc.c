/*
 * test_no_alloc.c - after start-up, the daemon allocates nothing.
 *
 * Runs the real loop (simulated rig -> sync -> fusion -> encode -> LCM
 * publish over real udpm multicast) under the malloc-counting LD_PRELOAD
 * shim, which sees every allocation in the process, libraries and threads
 * included. Warm-up first (LCM learns its channels), then the shim is
 * armed and must count zero:
 *  - 10,000 framesets through loop_run_framesets() without face detection,
 *    live and with the fixed-lag smoother, and 600 with it;
 *  - the whole loop_run() on the shipped etc/mocapd.conf as it is (face
 *    detection on, real time, status and calibration at 1 Hz, LCM publish)
 *    for 8 s, with mocapctl asking for a take over LCM (receive) that the
 *    shipped config refuses (no record_dir);
 *  - the same with record_dir set: the take starts and stops by mocapctl
 *    inside the window (LCM receive, the recorder's queue and writer);
 *  - a fusion node: loop_run() with source = lcm, role = fuse, fed by a
 *    mocapd capture node in another process (LCM receive of camera frames);
 *  - the tracker stage: depth-only cameras ([sim] sensor_skeleton = no,
 *    surface_detail, 320x240, the actor leaving the room and coming back),
 *    600 framesets through loop_run_framesets() in which the trackers
 *    track, lose the actor and acquire it again (their log lines at info),
 *    then the whole loop_run() on it for 8 s (status with the trackers'
 *    state at 1 Hz).
 * Face detection's OpenCV allocations come from its arena (fusion/arena.h),
 * whose overflows must be zero too. A positive control proves the shim
 * counts.
 *
 * The program re-executes itself in a private network namespace with the
 * shim preloaded.
 */
#include <dlfcn.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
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

/* Depth-only cameras: the tracker stage on every frame. */
static void tracker_conf(struct conf *c)
{
	char why[128];

	conf_default(c);
	snprintf(c->lcm_url, sizeof(c->lcm_url), "%s",
		 "udpm://239.255.76.67:7667?ttl=0");
	c->realtime = 0;
	c->fusion.face_detection = 0;
	sim_options_set(&c->sim, "width", "320", why, sizeof(why));
	sim_options_set(&c->sim, "height", "240", why, sizeof(why));
	sim_options_set(&c->sim, "frames", "0", why, sizeof(why));
	sim_options_set(&c->sim, "scenario", "leave", why, sizeof(why));
	sim_options_set(&c->sim, "sensor_skeleton", "no", why, sizeof(why));
	sim_options_set(&c->sim, "surface_detail", "yes", why, sizeof(why));
	c->tracker_enable = CONF_TRACKER_AUTO;
}

extern char **environ;

/* The arming thread: arm after warm_s, disarm after window_s more. */
struct window {
	double warm_s, window_s;
	long counted;
};

static void sleep_s(double s)
{
	struct timespec ts = { (time_t)s, (long)((s - (double)(time_t)s) * 1e9) };

	while (nanosleep(&ts, &ts) < 0)
		;
}

static void *arming(void *arg)
{
	struct window *w = arg;
	get_fn get = (get_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "malloc_count_get");
	arm_fn arm = (arm_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "malloc_count_arm");
	long before;

	sleep_s(w->warm_s);
	before = get();
	arm(1);
	sleep_s(w->window_s);
	arm(0);
	w->counted = get() - before;
	return NULL;
}

/* Spawn a shell command (before arming: posix_spawn is the parent's). */
static pid_t spawn(char *cmd)
{
	char sh[] = "sh", dash_c[] = "-c";
	char *argv[] = { sh, dash_c, cmd, NULL };
	pid_t pid;

	if (posix_spawn(&pid, "/bin/sh", NULL, NULL, argv, environ) != 0)
		return -1;
	return pid;
}

/*
 * The whole loop_run() of config c for warm_s + window_s + 1 s, the shim
 * armed for the window. Returns the allocations counted, -1 on a failure.
 */
static long run_window(struct conf *c, double warm_s, double window_s,
		       struct loop_stats *st)
{
	static volatile sig_atomic_t sig;
	struct window w = { warm_s, window_s, -1 };
	char err[512];
	struct loop *l;
	pthread_t th;

	c->duration_s = warm_s + window_s + 1.0;
	l = loop_create(c, err, sizeof(err));
	if (!l) {
		printf("# loop_create: %s\n", err);
		return -1;
	}
	pthread_create(&th, NULL, arming, &w);
	loop_run(l, &sig);
	pthread_join(th, NULL);
	loop_get_stats(l, st);
	loop_destroy(l);
	return w.counted;
}

/* etc/mocapd.conf as shipped, then with takes, then a fusion node. */
static void test_shipped(void)
{
	static struct conf c;
	struct loop_stats st;
	char err[512], cmd[1024], dir[] = "/tmp/mocap-noalloc-XXXXXX";
	const char *bin = getenv("BIN") ? getenv("BIN") : "build/bin";
	long counted;
	pid_t pid;
	int status;

	if (!CHECK(conf_load(&c, "etc/mocapd.conf", err, sizeof(err)) == 0,
		   "the shipped etc/mocapd.conf loads (%s)", err))
		return;
	CHECK(c.fusion.face_detection && c.realtime && c.publish_truth,
	      "... as shipped: face detection on, real time, truth published");
	/* A take asked for over LCM inside the window: refused, no
	 * record_dir (LCM receive of MOCAP_TRIGGER, and the log line). One
	 * request in the warm-up too: liblcm 1.3.1 allocates, on its receive
	 * thread, once for every channel name it hears for the first time
	 * (its handler table, docs/facts.md); after that, nothing. */
	snprintf(cmd, sizeof(cmd), "sleep 1.5; %s/mocapctl --timeout 1 take "
		 "stop >/dev/null 2>&1; sleep 2.5; %s/mocapctl --timeout 1 take "
		 "start >/dev/null 2>&1; sleep 2; %s/mocapctl status "
		 ">/dev/null 2>&1", bin, bin, bin);
	pid = spawn(cmd);
	counted = run_window(&c, 3.0, 8.0, &st);
	waitpid(pid, &status, 0);
	CHECK(counted == 0 && st.published > 200, "the whole loop_run() on "
	      "etc/mocapd.conf, 8 s armed (face detection, status and "
	      "calibration at 1 Hz, LCM receive and publish): %ld heap "
	      "allocations, %lld skeletons published", counted,
	      (long long)st.published);

	/* With takes: started and stopped over LCM inside the window. */
	if (!mkdtemp(dir))
		return;
	snprintf(c.record_dir, sizeof(c.record_dir), "%s", dir);
	snprintf(cmd, sizeof(cmd), "sleep 1.5; %s/mocapctl --timeout 1 take "
		 "stop >/dev/null 2>&1; sleep 2.5; %s/mocapctl take start "
		 ">%s/start.txt 2>&1; sleep 3; %s/mocapctl take stop "
		 ">%s/stop.txt 2>&1", bin, bin, dir, bin, dir);
	pid = spawn(cmd);
	counted = run_window(&c, 3.0, 8.0, &st);
	waitpid(pid, &status, 0);
	snprintf(cmd, sizeof(cmd), "grep -q 'take 1 started' %s/start.txt && "
		 "grep -q 'take 1 stopped' %s/stop.txt && "
		 "[ -s %s/mocap-*-take0001.lcmlog ]", dir, dir, dir);
	CHECK(system(cmd) == 0, "a take started and stopped by mocapctl "
	      "inside the window, its file written");
	CHECK(counted == 0, "... and the loop_run() around it: %ld heap "
	      "allocations (LCM receive, takes, recorder)", counted);
	snprintf(cmd, sizeof(cmd), "rm -rf %s", dir);
	if (system(cmd) != 0)
		printf("# could not remove %s\n", dir);

	/* A fusion node fed by a capture node in another process. */
	conf_load(&c, "etc/mocapd.conf", err, sizeof(err));
	snprintf(c.source, sizeof(c.source), "lcm");
	c.role = ROLE_FUSE;
	c.publish_truth = 0;
	c.fusion.face_detection = 0;	/* capture nodes decide the face */
	{
		char conf_path[] = "/tmp/mocap-capture-XXXXXX";
		int fd = mkstemp(conf_path);
		FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;

		if (f) {
			fprintf(f, "[mocapd]\nrole = capture\nsource = sim\n"
				   "lcm_url = %s\n[sim]\nwidth = 320\n"
				   "height = 240\n", c.lcm_url);
			fclose(f);
		}
		snprintf(cmd, sizeof(cmd), "exec %s/mocapd --foreground "
			 "--duration 14 -f %s 2>/dev/null", bin, conf_path);
		pid = spawn(cmd);
		sleep_s(1.0);
		counted = run_window(&c, 4.0, 8.0, &st);
		kill(pid, SIGTERM);
		waitpid(pid, &status, 0);
		unlink(conf_path);
	}
	CHECK(counted == 0 && st.published > 150, "a fusion node (source "
	      "lcm) fed by a capture node over multicast, 8 s armed: %ld heap "
	      "allocations, %lld skeletons published", counted,
	      (long long)st.published);
}

static void test_tracker(arm_fn arm, get_fn get)
{
	static struct conf c;
	struct loop_stats s0, s1;
	struct loop *l;
	char err[512];
	long before, after;
	int64_t n;

	tracker_conf(&c);
	l = loop_create(&c, err, sizeof(err));
	if (!CHECK(l != NULL, "loop with depth-only cameras and the tracker "
		   "(%s)", l ? "ok" : err))
		return;
	n = loop_run_framesets(l, 60);
	loop_get_stats(l, &s0);
	CHECK(n == 60 && s0.tracker_acquisitions >= 4, "warm-up: %lld "
	      "framesets, %lld acquisitions", (long long)n,
	      (long long)s0.tracker_acquisitions);
	log_set_level(LOG_LEVEL_INFO);	/* its acquired/lost lines too */
	before = get();
	arm(1);
	n = loop_run_framesets(l, 600);
	arm(0);
	after = get();
	log_set_level(LOG_LEVEL_WARNING);
	loop_get_stats(l, &s1);
	/* the actor leaves: framesets with nobody tracked publish nothing
	 * (counted as unfused), the others one skeleton each */
	CHECK(n == 600 && s1.tracked_frames - s0.tracked_frames >= 4 * 590 &&
	      s1.published - s0.published >= 300 &&
	      s1.unfused > s0.unfused &&
	      (s1.published - s0.published) + (s1.unfused - s0.unfused) ==
		      600, "%lld framesets, %lld camera frames through the "
	      "tracker stage, %lld skeletons published, %lld framesets with "
	      "nobody tracked", (long long)n,
	      (long long)(s1.tracked_frames - s0.tracked_frames),
	      (long long)(s1.published - s0.published),
	      (long long)(s1.unfused - s0.unfused));
	CHECK(s1.tracker_losses > s0.tracker_losses &&
	      s1.tracker_acquisitions > s0.tracker_acquisitions,
	      "... in which the trackers lost the actor (%lld) and acquired "
	      "it again (%lld): the actor left and came back",
	      (long long)(s1.tracker_losses - s0.tracker_losses),
	      (long long)(s1.tracker_acquisitions - s0.tracker_acquisitions));
	CHECK(after - before == 0, "the tracker on: zero heap allocations "
	      "over %lld framesets (counted %ld)", (long long)n,
	      after - before);
	loop_destroy(l);

	/* The whole loop_run(): real time, status with the trackers' state. */
	tracker_conf(&c);
	c.realtime = 1;
	c.publish_camera = 1;
	{
		struct loop_stats st;
		long counted = run_window(&c, 3.0, 8.0, &st);

		CHECK(counted == 0 && st.tracked_frames > 4 * 8 * 25,
		      "the whole loop_run() with the tracker, 8 s armed "
		      "(status at 1 Hz, camera frames published): %ld heap "
		      "allocations, %lld frames tracked, %lld skeletons "
		      "published", counted, (long long)st.tracked_frames,
		      (long long)st.published);
	}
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

	/* Face detection: its OpenCV allocations come from the arena. */
	l = make_loop(1, 0);
	if (CHECK(l != NULL, "loop with face detection created")) {
		loop_run_framesets(l, 30);
		before = get();
		arm(1);
		n = loop_run_framesets(l, 600);
		arm(0);
		after = get();
		CHECK(after - before == 0, "face detection on: zero heap "
		      "allocations over %lld framesets (counted %ld)",
		      (long long)n, after - before);
		loop_destroy(l);
	}
	test_tracker(arm, get);
	test_shipped();
	return test_done();
}
