/*
 * test_trigger.c - the trigger's edge logic (debounce, active-low, edge
 * selection, edge->action) through the edge-source back end, which feeds
 * the same code the libgpiod back end feeds; and the libgpiod back end's
 * failure on a machine without the chip (this one: docs/facts.md).
 */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "daemon/trigger.h"
#include "tests/harness.h"

#define MS 1000000LL	/* ns */

struct edge {
	int64_t ms;
	int level;
};

/* Press with bounce at 1000 ms, release with bounce at 1500, press at 2000. */
static const struct edge bouncy[] = {
	{ 1000, 1 }, { 1001, 0 }, { 1002, 1 }, { 1003, 0 }, { 1005, 1 },
	{ 1500, 0 }, { 1501, 1 }, { 1502, 0 },
	{ 2000, 1 }, { 2002, 0 }, { 2004, 1 },
};
#define NBOUNCY (int)(sizeof(bouncy) / sizeof(bouncy[0]))

static struct trigger *open_pipe(const struct trigger_config *cfg,
				 int initial, int *wfd)
{
	char err[256];
	int p[2];
	struct trigger *t;

	if (pipe(p) < 0)
		return NULL;
	t = trigger_open_fd(cfg, p[0], initial, err, sizeof(err));
	if (!t) {
		printf("# open: %s\n", err);
		close(p[1]);
		return NULL;
	}
	*wfd = p[1];
	return t;
}

static void feed(int fd, const struct edge *e, int n, int invert)
{
	char line[64];
	int i;

	for (i = 0; i < n; i++) {
		int len = snprintf(line, sizeof(line), "%lld %d\n",
				   (long long)(e[i].ms * MS),
				   invert ? !e[i].level : e[i].level);

		if (write(fd, line, (size_t)len) != len)
			abort();
	}
}

/* Run a sequence; return the actions in ev (up to max). */
static int run(const struct trigger_config *cfg, int initial,
	       const struct edge *e, int n, int invert,
	       struct trigger_event *ev, int max, int64_t *bounces)
{
	int wfd, got;
	struct trigger *t = open_pipe(cfg, initial, &wfd);

	if (!t)
		return -1;
	feed(wfd, e, n, invert);
	got = trigger_read(t, ev, max);
	if (bounces)
		trigger_counters(t, NULL, bounces, NULL);
	close(wfd);
	trigger_close(t);
	return got;
}

static int is(const struct trigger_event *e, int action, int edge, int64_t ms)
{
	return e->action == action && e->edge == edge && e->mono_ns == ms * MS;
}

static void test_toggle_on_rising(void)
{
	struct trigger_config cfg;
	struct trigger_event ev[16];
	int64_t bounces = 0;
	int n;

	trigger_config_default(&cfg);
	cfg.chip = "test";
	trigger_config_set_edges(&cfg, TRIGGER_EDGE_RISING,
				 TRIGGER_ACTION_TOGGLE);
	n = run(&cfg, 0, bouncy, NBOUNCY, 0, ev, 16, &bounces);
	CHECK(n == 2, "rising+toggle, 20 ms debounce: 11 bouncy edges give "
	      "exactly 2 actions (got %d)", n);
	CHECK(n == 2 && is(&ev[0], TRIGGER_ACTION_TOGGLE, TRIGGER_EDGE_RISING,
			   1000) &&
	      is(&ev[1], TRIGGER_ACTION_TOGGLE, TRIGGER_EDGE_RISING, 2000),
	      "the toggles are the first edges of the presses (1000, 2000 ms)");
	CHECK(bounces == 8, "8 edges dismissed as bounce (got %lld)",
	      (long long)bounces);
	CHECK(n >= 1 && ev[0].utime > 0, "utime is filled (%lld)",
	      n >= 1 ? (long long)ev[0].utime : 0LL);
}

static void test_both_start_stop(void)
{
	struct trigger_config cfg;
	struct trigger_event ev[16];
	int n;

	trigger_config_default(&cfg);
	cfg.chip = "test";
	trigger_config_set_edges(&cfg, TRIGGER_EDGE_BOTH, TRIGGER_ACTION_START);
	n = run(&cfg, 0, bouncy, NBOUNCY, 0, ev, 16, NULL);
	CHECK(n == 3 && is(&ev[0], TRIGGER_ACTION_START, TRIGGER_EDGE_RISING, 1000) &&
	      is(&ev[1], TRIGGER_ACTION_STOP, TRIGGER_EDGE_FALLING, 1500) &&
	      is(&ev[2], TRIGGER_ACTION_START, TRIGGER_EDGE_RISING, 2000),
	      "both edges, start/stop: start 1000, stop 1500, start 2000 (got %d)",
	      n);
}

static void test_falling(void)
{
	struct trigger_config cfg;
	struct trigger_event ev[16];
	int n;

	trigger_config_default(&cfg);
	cfg.chip = "test";
	trigger_config_set_edges(&cfg, TRIGGER_EDGE_FALLING,
				 TRIGGER_ACTION_STOP);
	n = run(&cfg, 0, bouncy, NBOUNCY, 0, ev, 16, NULL);
	CHECK(n == 1 && is(&ev[0], TRIGGER_ACTION_STOP, TRIGGER_EDGE_FALLING, 1500),
	      "falling+stop: one stop at the release, 1500 ms (got %d)", n);
}

static void test_active_low(void)
{
	struct trigger_config cfg;
	struct trigger_event ev[16];
	int n;

	/* A button to ground with a pull-up: the pin idles high, a press
	 * pulls it low. The same presses, physically inverted. */
	trigger_config_default(&cfg);
	cfg.chip = "test";
	cfg.active_low = 1;
	trigger_config_set_edges(&cfg, TRIGGER_EDGE_RISING,
				 TRIGGER_ACTION_TOGGLE);
	n = run(&cfg, 1, bouncy, NBOUNCY, 1, ev, 16, NULL);
	CHECK(n == 2 && is(&ev[0], TRIGGER_ACTION_TOGGLE, TRIGGER_EDGE_RISING, 1000) &&
	      is(&ev[1], TRIGGER_ACTION_TOGGLE, TRIGGER_EDGE_RISING, 2000),
	      "active-low: pin falling = logical rising, toggles at the "
	      "presses 1000, 2000 ms (got %d)", n);
	cfg.active_low = 0;
	n = run(&cfg, 1, bouncy, NBOUNCY, 1, ev, 16, NULL);
	CHECK(n == 1 && is(&ev[0], TRIGGER_ACTION_TOGGLE, TRIGGER_EDGE_RISING, 1500),
	      "the same pin read active-high toggles at the release only "
	      "(got %d)", n);
}

static void test_glitch_and_missed(void)
{
	static const struct edge glitch[] = { { 1000, 1 }, { 1002, 0 },
					      { 3000, 1 } };
	static const struct edge dup[] = { { 1000, 1 }, { 2000, 1 } };
	struct trigger_config cfg;
	struct trigger_event ev[16];
	int n;

	trigger_config_default(&cfg);
	cfg.chip = "test";
	trigger_config_set_edges(&cfg, TRIGGER_EDGE_BOTH, TRIGGER_ACTION_START);
	n = run(&cfg, 0, glitch, 3, 0, ev, 16, NULL);
	CHECK(n == 3 && is(&ev[0], TRIGGER_ACTION_START, TRIGGER_EDGE_RISING, 1000) &&
	      is(&ev[1], TRIGGER_ACTION_STOP, TRIGGER_EDGE_FALLING, 1002) &&
	      is(&ev[2], TRIGGER_ACTION_START, TRIGGER_EDGE_RISING, 3000),
	      "a 2 ms glitch: the settled low is delivered (1002) before the "
	      "next edge, the level is never lost (got %d)", n);
	n = run(&cfg, 0, dup, 2, 0, ev, 16, NULL);
	CHECK(n == 1 && is(&ev[0], TRIGGER_ACTION_START, TRIGGER_EDGE_RISING, 1000),
	      "a repeated rising edge (a missed falling) changes nothing "
	      "(got %d)", n);
	/* Unknown initial level: the first edge is taken as it comes. */
	n = run(&cfg, -1, dup, 2, 0, ev, 16, NULL);
	CHECK(n == 1, "unknown initial level: first edge accepted (got %d)", n);
	n = run(&cfg, 1, dup, 2, 0, ev, 16, NULL);
	CHECK(n == 0, "initial level high: rising edges change nothing "
	      "(got %d)", n);
}

static void test_no_debounce_and_small_reads(void)
{
	struct trigger_config cfg;
	struct trigger_event ev[16];
	int wfd, n, total = 0, calls = 0;
	struct trigger *t;

	trigger_config_default(&cfg);
	cfg.chip = "test";
	cfg.debounce_ms = 0;
	trigger_config_set_edges(&cfg, TRIGGER_EDGE_BOTH,
				 TRIGGER_ACTION_TOGGLE);
	n = run(&cfg, 0, bouncy, NBOUNCY, 0, ev, 16, NULL);
	CHECK(n == NBOUNCY, "debounce 0: every one of %d edges acts (got %d)",
	      NBOUNCY, n);

	t = open_pipe(&cfg, 0, &wfd);
	if (!t)
		return;
	feed(wfd, bouncy, NBOUNCY, 0);
	while ((n = trigger_read(t, ev + total, 1)) > 0 && total < 16) {
		total += n;
		calls++;
	}
	CHECK(total == NBOUNCY && ev[0].mono_ns == 1000 * MS &&
	      ev[NBOUNCY - 1].mono_ns == 2004 * MS,
	      "read one action per call: all %d, in order (got %d in %d calls)",
	      NBOUNCY, total, calls);
	CHECK(n == 0, "then 0: nothing pending, read did not block (%d)", n);
	close(wfd);
	trigger_close(t);
}

static void test_malformed(void)
{
	struct trigger_config cfg;
	struct trigger_event ev[4];
	int wfd, n;
	int64_t bad = 0;
	struct trigger *t;
	const char *junk = "garbage\n5 7\n";

	trigger_config_default(&cfg);
	cfg.chip = "test";
	t = open_pipe(&cfg, 0, &wfd);
	if (!t)
		return;
	if (write(wfd, junk, strlen(junk)) < 0)
		abort();
	n = trigger_read(t, ev, 4);
	trigger_counters(t, NULL, NULL, &bad);
	CHECK(n == -EBADMSG && bad == 2,
	      "malformed edge lines: -EBADMSG and counted (rc %d, %lld)", n,
	      (long long)bad);
	feed(wfd, bouncy, 1, 0);
	n = trigger_read(t, ev, 4);
	CHECK(n == 1 && ev[0].action == TRIGGER_ACTION_TOGGLE,
	      "a good edge after them still acts (%d)", n);
	close(wfd);
	trigger_close(t);
}

static void test_fifo_and_poll(void)
{
	char path[] = "/tmp/mocap-trig-XXXXXX", fifo[64], err[256];
	struct trigger_config cfg;
	struct trigger_event ev[4];
	struct trigger *t;
	struct pollfd pfd;
	int wfd, n;

	if (!mkdtemp(path))
		abort();
	snprintf(fifo, sizeof(fifo), "fifo:%s/edges", path);
	CHECK(mkfifo(fifo + 5, 0600) == 0, "mkfifo %s", fifo + 5);
	trigger_config_default(&cfg);
	cfg.chip = fifo;
	cfg.tally_offset = 3;
	t = trigger_open(&cfg, err, sizeof(err));
	CHECK(t != NULL, "trigger_open(\"%s\") selects the edge source (%s)",
	      fifo, t ? trigger_describe(t) : err);
	if (!t)
		return;
	pfd.fd = trigger_fd(t);
	pfd.events = POLLIN;
	CHECK(poll(&pfd, 1, 0) == 0, "poll: nothing readable before an edge");
	wfd = open(fifo + 5, O_WRONLY);
	if (wfd < 0 || write(wfd, "- 1\n", 4) != 4)
		abort();
	close(wfd);	/* the writer leaves: no hang-up for us */
	n = poll(&pfd, 1, 1000);
	CHECK(n == 1 && (pfd.revents & POLLIN) &&
	      !(pfd.revents & POLLHUP),
	      "poll: POLLIN after an edge, no POLLHUP when the writer left "
	      "(revents %#x)", pfd.revents);
	n = trigger_read(t, ev, 4);
	CHECK(n == 1 && ev[0].action == TRIGGER_ACTION_TOGGLE,
	      "\"- 1\" (now, rising) toggles (%d)", n);
	CHECK(trigger_set_tally(t, 1) == 0 && trigger_tally(t) == 1,
	      "tally on while recording");
	CHECK(trigger_set_tally(t, 0) == 0 && trigger_tally(t) == 0,
	      "tally off");
	trigger_close(t);
	unlink(fifo + 5);
	rmdir(path);

	cfg.chip = "fifo:/nonexistent/edges";
	t = trigger_open(&cfg, err, sizeof(err));
	CHECK(!t && strstr(err, "/nonexistent/edges"),
	      "a missing FIFO is a clear error: %s", err);
	trigger_close(t);
}

static void test_gpiod_missing_chip(void)
{
	struct trigger_config cfg;
	struct trigger *t;
	char err[256];
	struct stat st;

	if (stat("/dev/gpiochip0", &st) == 0) {
		printf("# /dev/gpiochip0 exists: the gpio-sim test covers "
		       "this back end here\n");
	}
	trigger_config_default(&cfg);
	cfg.chip = "gpiochip77";
	cfg.line = "BUTTON";
	err[0] = '\0';
	t = trigger_open(&cfg, err, sizeof(err));
	CHECK(t == NULL, "libgpiod back end: opening a missing chip fails");
	CHECK(strstr(err, "gpiochip77") && strstr(err, "cannot open chip"),
	      "the error names the chip: \"%s\"", err);
	CHECK(strstr(err, strerror(ENOENT)) != NULL,
	      "and says why (%s)", strerror(ENOENT));
	trigger_close(t);

	cfg.chip = "/dev/gpiochip76";
	t = trigger_open(&cfg, err, sizeof(err));
	CHECK(t == NULL && strstr(err, "/dev/gpiochip76"),
	      "by path too: \"%s\"", err);
	trigger_close(t);
}

static void test_config_errors(void)
{
	struct trigger_config cfg;
	struct trigger *t;
	char err[256];
	int v;

	trigger_config_default(&cfg);
	cfg.chip = "fifo:/tmp/x";
	cfg.debounce_ms = 5000;
	t = trigger_open(&cfg, err, sizeof(err));
	CHECK(!t && strstr(err, "debounce_ms") && strstr(err, "5000") &&
	      strstr(err, "0..1000"),
	      "debounce 5000 ms: error names key, value, range: %s", err);
	trigger_config_default(&cfg);
	cfg.chip = "";
	t = trigger_open(&cfg, err, sizeof(err));
	CHECK(!t && strstr(err, "chip"), "empty chip: %s", err);
	CHECK(trigger_parse_edge("both", &v) == 0 && v == TRIGGER_EDGE_BOTH &&
	      trigger_parse_edge("up", &v) == -EINVAL,
	      "parse edge: both ok, 'up' -EINVAL");
	CHECK(trigger_parse_action("toggle", &v) == 0 &&
	      v == TRIGGER_ACTION_TOGGLE &&
	      trigger_parse_action("record", &v) == -EINVAL,
	      "parse action: toggle ok, 'record' -EINVAL");
	CHECK(trigger_resolve(TRIGGER_ACTION_TOGGLE, 0) == TRIGGER_ACTION_START &&
	      trigger_resolve(TRIGGER_ACTION_TOGGLE, 1) == TRIGGER_ACTION_STOP &&
	      trigger_resolve(TRIGGER_ACTION_START, 1) == TRIGGER_ACTION_NONE &&
	      trigger_resolve(TRIGGER_ACTION_STOP, 0) == TRIGGER_ACTION_NONE &&
	      trigger_resolve(TRIGGER_ACTION_START, 0) == TRIGGER_ACTION_START &&
	      trigger_resolve(TRIGGER_ACTION_STOP, 1) == TRIGGER_ACTION_STOP,
	      "resolve: toggle by state; start/stop only when they change it");
	CHECK(trigger_parse_bias("pull-up", &v) == 0 &&
	      v == TRIGGER_BIAS_PULL_UP && trigger_parse_bias("up", &v) == -EINVAL,
	      "parse bias: pull-up ok, 'up' -EINVAL");
}

/* ---- the libgpiod back end on a gpio-sim chip (test_trigger_gpiosim.sh) ---- */

static int sysfs_write(const char *path, const char *v)
{
	int fd = open(path, O_WRONLY);
	ssize_t n = -1;

	if (fd >= 0) {
		n = write(fd, v, strlen(v));
		close(fd);
	}
	return n == (ssize_t)strlen(v) ? 0 : -1;
}

static int sysfs_read(const char *path)
{
	char buf[8] = "";
	int fd = open(path, O_RDONLY);
	ssize_t n = -1;

	if (fd >= 0) {
		n = read(fd, buf, sizeof(buf) - 1);
		close(fd);
	}
	return n > 0 ? atoi(buf) : -1;
}

/* Drain actions for wait_ms. */
static int collect(struct trigger *t, struct trigger_event *ev, int max,
		   int wait_ms)
{
	struct pollfd pfd = { .fd = trigger_fd(t), .events = POLLIN };
	int n = 0, rc;

	while (n < max && poll(&pfd, 1, wait_ms) > 0) {
		rc = trigger_read(t, ev + n, max - n);
		if (rc < 0)
			return rc;
		n += rc;
	}
	return n;
}

/*
 * chip: the gpio-sim chip (gpiochipN); dir: its sysfs device directory
 * (/sys/devices/platform/gpio-sim.X/gpiochipN). Line 0 is named BUTTON
 * (input, a button to ground: active-low), line 1 TALLY (output).
 */
static int run_gpiosim(const char *chip, const char *dir)
{
	char pull[256], tally[256], err[256];
	struct trigger_config cfg;
	struct trigger_event ev[8];
	struct trigger *t;
	int n;

	snprintf(pull, sizeof(pull), "%s/sim_gpio0/pull", dir);
	snprintf(tally, sizeof(tally), "%s/sim_gpio1/value", dir);
	if (sysfs_write(pull, "pull-up") < 0) {
		printf("FAIL - cannot write %s\n", pull);
		return test_done() | 1;
	}
	trigger_config_default(&cfg);
	cfg.chip = chip;
	cfg.line = "BUTTON";
	cfg.active_low = 1;
	cfg.debounce_ms = 20;
	cfg.tally_line = "TALLY";
	trigger_config_set_edges(&cfg, TRIGGER_EDGE_RISING,
				 TRIGGER_ACTION_TOGGLE);
	t = trigger_open(&cfg, err, sizeof(err));
	if (!CHECK(t != NULL, "libgpiod: open %s line BUTTON, tally TALLY "
		   "(%s)", chip, t ? trigger_describe(t) : err))
		return test_done();
	CHECK(sysfs_read(tally) == 0, "tally starts off");
	/* A press with bounce: three edges within a millisecond or two. */
	sysfs_write(pull, "pull-down");
	sysfs_write(pull, "pull-up");
	sysfs_write(pull, "pull-down");
	n = collect(t, ev, 8, 200);
	CHECK(n == 1 && ev[0].action == TRIGGER_ACTION_TOGGLE &&
	      ev[0].edge == TRIGGER_EDGE_RISING,
	      "a bouncy press on the active-low line: one toggle (got %d)", n);
	CHECK(trigger_set_tally(t, 1) == 0 && sysfs_read(tally) == 1,
	      "tally line high while recording");
	sysfs_write(pull, "pull-up");
	n = collect(t, ev, 8, 200);
	CHECK(n == 0, "the release (logical falling, action none): nothing "
	      "(got %d)", n);
	CHECK(trigger_set_tally(t, 0) == 0 && sysfs_read(tally) == 0,
	      "tally line low again");
	trigger_close(t);

	/* By offset, active-high, both edges start/stop. */
	trigger_config_default(&cfg);
	cfg.chip = chip;
	cfg.offset = 0;
	trigger_config_set_edges(&cfg, TRIGGER_EDGE_BOTH, TRIGGER_ACTION_START);
	t = trigger_open(&cfg, err, sizeof(err));
	if (!CHECK(t != NULL, "libgpiod: open %s line 0 by offset (%s)", chip,
		   t ? trigger_describe(t) : err))
		return test_done();
	sysfs_write(pull, "pull-down");
	usleep(50000);
	sysfs_write(pull, "pull-up");
	n = collect(t, ev, 8, 200);
	CHECK(n == 2 && ev[0].action == TRIGGER_ACTION_STOP &&
	      ev[1].action == TRIGGER_ACTION_START &&
	      ev[1].mono_ns - ev[0].mono_ns > 40 * MS,
	      "low then high 50 ms later: stop, start, kernel timestamps "
	      "50 ms apart (got %d)", n);
	trigger_close(t);
	cfg.offset = 1000;
	t = trigger_open(&cfg, err, sizeof(err));
	CHECK(!t && strstr(err, "1000"), "offset 1000: %s", err);
	trigger_close(t);
	return test_done();
}

int main(int argc, char **argv)
{
	if (argc == 4 && !strcmp(argv[1], "--gpiosim"))
		return run_gpiosim(argv[2], argv[3]);
	test_toggle_on_rising();
	test_both_start_stop();
	test_falling();
	test_active_low();
	test_glitch_and_missed();
	test_no_debounce_and_small_reads();
	test_malformed();
	test_fifo_and_poll();
	test_gpiod_missing_chip();
	test_config_errors();
	return test_done();
}
