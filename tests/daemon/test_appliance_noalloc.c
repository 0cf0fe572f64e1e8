/*
 * test_appliance_noalloc.c - the appliance's per-frame calls allocate
 * nothing: recorder_write() (the frame loop's side of the take queue) and
 * trigger_read() (edges to actions), while the recorder's writer thread
 * drains to a real file. Counted by the malloc-counting LD_PRELOAD shim,
 * which sees every thread and library; a positive control proves it counts.
 * The program re-executes itself with the shim preloaded.
 */
#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "daemon/recorder.h"
#include "daemon/trigger.h"
#include "tests/harness.h"

#define MESSAGES 20000
#define EDGES 2000

typedef void (*arm_fn)(int);
typedef long (*get_fn)(void);

int main(int argc, char **argv)
{
	const char *build = getenv("BUILD") ? getenv("BUILD") : "build";
	static uint8_t msg[2048];
	char shim[512], dir[] = "/tmp/mocap-noalloc-XXXXXX", err[256];
	struct recorder_config rc = { 0 };
	struct trigger_config tc;
	struct trigger_event ev[16];
	struct recorder *r;
	struct trigger *t;
	arm_fn arm;
	get_fn get;
	long n_rec, n_trig, n_ctl;
	int i, p[2], actions = 0, queued = 0, drops = 0;
	char line[64];

#if defined(__SANITIZE_ADDRESS__)
	test_skip("ASan replaces malloc: the counting shim cannot preload");
#endif
	if (!getenv("MALLOC_COUNT_ACTIVE")) {
		snprintf(shim, sizeof(shim), "%s/lib/malloc_count.so", build);
		if (access(shim, R_OK) != 0) {
			printf("FAIL - malloc-counting shim %s not built\n", shim);
			printf("0 passed, 1 failed\n");
			return 1;
		}
		setenv("LD_PRELOAD", shim, 1);
		setenv("MALLOC_COUNT_ACTIVE", "1", 1);
		execv("/proc/self/exe", argv);
		perror("execv");
		return 1;
	}
	(void)argc;
	arm = (arm_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "malloc_count_arm");
	get = (get_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "malloc_count_get");
	if (!CHECK(arm && get, "the shim is preloaded"))
		return test_done();
	if (!mkdtemp(dir))
		abort();
	err[0] = '\0';

	rc.dir = dir;
	rc.queue_bytes = 8u << 20;
	r = recorder_open(&rc, err, sizeof(err));
	trigger_config_default(&tc);
	tc.chip = "test";
	tc.debounce_ms = 0;
	if (pipe(p) < 0)
		abort();
	t = trigger_open_fd(&tc, p[0], 0, err, sizeof(err));
	if (!CHECK(r && t, "recorder and trigger open (%s)", err))
		return test_done();
	recorder_start(r, 1765000000000000LL, NULL);
	for (i = 0; i < 100; i++)	/* warm-up: first writes, first edges */
		recorder_write(r, "MOCAP_SKELETON", i, msg, sizeof(msg));
	if (write(p[1], "1 1\n2 0\n", 8) != 8)
		abort();
	trigger_read(t, ev, 16);
	usleep(100000);

	arm(1);
	for (i = 0; i < MESSAGES; i++) {
		msg[0] = (uint8_t)i;
		int w = recorder_write(r, i & 1 ? "MOCAP_CAMERA" : "MOCAP_SKELETON",
				       i, msg, 200 + (size_t)(i % 1800));
		if (w == 0)
			queued++;
		else if (w == -EAGAIN)
			drops++;
		if (i % 100 == 0)
			usleep(1000);	/* the writer thread runs meanwhile */
	}
	arm(0);
	n_rec = get();
	CHECK(n_rec == 0, "%d recorder_write() calls (%d queued, %d dropped) "
	      "with the writer thread draining: %ld heap allocations", MESSAGES,
	      queued, drops, n_rec);

	arm(1);
	for (i = 0; i < EDGES; i++) {
		int len = snprintf(line, sizeof(line), "%d %d\n", 1000 + i * 50,
				   (i + 1) & 1);
		int got;

		arm(0);	/* the test's own pipe write is not under test */
		if (write(p[1], line, (size_t)len) != len)
			abort();
		arm(1);
		got = trigger_read(t, ev, 16);
		if (got > 0)
			actions += got;
	}
	arm(0);
	n_trig = get() - n_rec;
	CHECK(n_trig == 0 && actions == EDGES / 2,
	      "%d edges through trigger_read() -> %d toggles: %ld heap "
	      "allocations", EDGES, actions, n_trig);

	{
		void *volatile keep;

		arm(1);
		keep = malloc(16);	/* positive control */
		arm(0);
		free(keep);
	}
	n_ctl = get() - n_rec - n_trig;
	CHECK(n_ctl == 1, "positive control: one malloc counted (%ld)", n_ctl);

	recorder_stop(r);
	recorder_close(r);	/* drains, syncs, closes */
	trigger_close(t);
	close(p[1]);
	{
		char cmd[600];

		snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
		if (system(cmd) != 0)
			printf("# could not remove %s\n", dir);
	}
	return test_done();
}
