/*
 * test_conf.c - every kind of configuration error names the file, the
 * line, the section and key, the value and what was expected.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "daemon/conf.h"
#include "drivers/clock.h"
#include "tests/harness.h"

static struct conf c;
static char err[512];

/* Parse text; expect failure whose message contains every needle. */
static void bad(const char *what, const char *text, const char *n1,
		const char *n2, const char *n3)
{
	int rc = conf_parse_string(&c, "test.conf", text, err, sizeof(err));

	CHECK(rc == -EINVAL && strstr(err, n1) && strstr(err, n2) &&
	      strstr(err, n3), "%s -> %s", what, err);
}

/* No raw control byte in a message. */
static int clean(const char *m)
{
	for (; *m; m++)
		if ((unsigned char)*m < 0x20 || (unsigned char)*m == 0x7f)
			return 0;
	return 1;
}

/* conf_load(path) refused within 1 s with every needle in the message. */
static void refused(const char *what, const char *path, const char *n1,
		    const char *n2)
{
	int64_t t0 = mono_us(), dt;
	int rc = conf_load(&c, path, err, sizeof(err));

	dt = mono_us() - t0;
	CHECK(rc == -EINVAL && strstr(err, n1) && strstr(err, n2) &&
	      clean(err) && dt < 1000000, "%s refused in %lld ms: %s", what,
	      (long long)dt / 1000, err);
}

/* The file is input: kind, size, encoding; escaped in messages. */
static void test_input(void)
{
	char dir[] = "/tmp/mocap-conf-XXXXXX", p[600];
	FILE *f;
	int rc;

	if (!mkdtemp(dir))
		return;
	refused("a directory", dir, dir, "is a directory");
	snprintf(p, sizeof(p), "%s/fifo", dir);
	mkfifo(p, 0600);
	refused("a FIFO (no writer: open must not block)", p, "fifo",
		"is a FIFO");
	unlink(p);
	refused("/dev/zero", "/dev/zero", "/dev/zero", "character device");
	refused("/dev/urandom", "/dev/urandom", "/dev/urandom",
		"character device");
	snprintf(p, sizeof(p), "%s/big.conf", dir);
	f = fopen(p, "w");
	for (int i = 0; f && i < CONF_MAX_BYTES / 16 + 1; i++)
		fputs("# a comment ...\n", f);
	if (f)
		fclose(f);
	refused("a file over CONF_MAX_BYTES", p, "big.conf", "at most 65536");
	snprintf(p, sizeof(p), "%s/garbage.conf", dir);
	f = fopen(p, "w");
	if (f) {
		fputs("[mocapd]\nsource = sim\n\x1b[31mred\x07\n", f);
		fclose(f);
	}
	refused("an escape sequence and a bell", p, "garbage.conf:3:",
		"0x1b, expected UTF-8 text");
	snprintf(p, sizeof(p), "%s/latin1.conf", dir);
	f = fopen(p, "w");
	if (f) {
		fputs("[mocapd]\n# caf\xe9\n", f);
		fclose(f);
	}
	refused("Latin-1 (not UTF-8)", p, "latin1.conf:2:", "0xe9");
	snprintf(p, sizeof(p), "%s/utf8.conf", dir);
	f = fopen(p, "w");
	if (f) {
		fputs("# caf\xc3\xa9: UTF-8 comments are fine\n[mocapd]\n"
		      "source = sim\n", f);
		fclose(f);
	}
	rc = conf_load(&c, p, err, sizeof(err));
	CHECK(rc == 0, "UTF-8 text is accepted (%s)", rc ? err : "ok");
	unlink(p);
	snprintf(p, sizeof(p), "%s/garbage.conf", dir);
	unlink(p);
	snprintf(p, sizeof(p), "%s/latin1.conf", dir);
	unlink(p);
	snprintf(p, sizeof(p), "%s/big.conf", dir);
	unlink(p);
	rmdir(dir);
	/* A value echoed in a message is escaped (a DEL survives the check
	 * as text; the name of a file can carry anything). */
	rc = conf_parse_string(&c, "a\x1b]0;x\x07.conf",
			       "[mocapd]\nrealtime = \x7fyes\n", err,
			       sizeof(err));
	CHECK(rc == -EINVAL && clean(err) && strstr(err, "\\x7fyes") &&
	      strstr(err, "a\\x1b]0;x\\x07.conf:2:"),
	      "control bytes in the file name and value are escaped: %s", err);
}

/* What a reload would change, by key class. */
static void test_diff(void)
{
	static struct conf a, b;
	struct conf_diff d;

	conf_parse_string(&a, "a.conf", "[mocapd]\nsync_deadline_ms = 50\n",
			  err, sizeof(err));
	conf_parse_string(&b, "b.conf", "[mocapd]\nsync_deadline_ms = 50\n",
			  err, sizeof(err));
	conf_diff(&a, &b, &d);
	CHECK(d.nlive == 0 && d.nrestart == 0, "the same file: nothing differs");
	conf_parse_string(&b, "b.conf",
			  "[mocapd]\nsync_deadline_ms = 80\nlog_level = debug\n"
			  "[fusion]\nhysteresis = 0.5\n[trigger]\n"
			  "chip = fifo:/tmp/x\n[recorder]\nfsync_ms = 500\n",
			  err, sizeof(err));
	conf_diff(&a, &b, &d);
	CHECK(d.nrestart == 0 && d.nlive == 6 &&
	      strstr(d.live, "[mocapd] log_level") &&
	      strstr(d.live, "[mocapd] sync_deadline_ms") &&
	      strstr(d.live, "[fusion] hysteresis") &&
	      strstr(d.live, "[trigger] chip") &&
	      strstr(d.live, "[recorder] fsync_ms"),
	      "live keys, each named: %s (%d)", d.live, d.nlive);
	conf_parse_string(&b, "b.conf",
			  "[mocapd]\nsource = sim:box\nlcm_url = memq://\n"
			  "role = capture\n[sim]\ncameras = 3\nwidth = 320\n"
			  "[fusion]\nface_lookahead = 2\nsmoothing = 0.5\n",
			  err, sizeof(err));
	conf_diff(&a, &b, &d);
	CHECK(d.nrestart == 6 && strstr(d.restart, "[mocapd] source") &&
	      strstr(d.restart, "[mocapd] lcm_url") &&
	      strstr(d.restart, "[mocapd] role") &&
	      strstr(d.restart, "[sim] cameras") &&
	      strstr(d.restart, "[sim] width") &&
	      strstr(d.restart, "[fusion] face_lookahead") &&
	      strstr(d.live, "[fusion] smoothing"),
	      "restart keys, each named: %s | live: %s", d.restart, d.live);
}

/* [tracker]: enable, the tracker's own keys, their errors, reload. */
static void test_tracker(void)
{
	static struct conf a, b;
	struct conf_diff d;
	int rc;

	rc = conf_parse_string(&c, "t.conf", "", err, sizeof(err));
	CHECK(rc == 0 && c.tracker_enable == CONF_TRACKER_AUTO &&
	      c.tracker.layout == 20 && c.tracker.work_width == 160,
	      "default: [tracker] enable = auto, the rig's layout, the "
	      "tracker's defaults");
	rc = conf_parse_string(&c, "t.conf",
			       "[mocapd]\nlayout = 25\n[sim]\nlayout = 25\n"
			       "[tracker]\nenable = yes\nwork_width = 0x100\n"
			       "max_points = 800\niterations = 010\n"
			       "max_range = 4.5\nlearn_s = 1.5\n"
			       "use_colour = off\nmin_region_px =  200 \n",
			       err, sizeof(err));
	CHECK(rc == 0 && c.tracker_enable == CONF_TRACKER_YES &&
	      c.tracker.layout == 25 && c.tracker.work_width == 256 &&
	      c.tracker.max_points == 800 && c.tracker.iterations == 10 &&
	      c.tracker.max_range_m == 4.5f && c.tracker.learn_s == 1.5f &&
	      c.tracker.use_colour == 0 && c.tracker.min_region_px == 200,
	      "every key taken, numbers and booleans in the house's syntax "
	      "(0x100, 010 is ten, off, blanks): %s", rc ? err : "ok");
	rc = conf_parse_string(&c, "t.conf", "[tracker]\nenable = no\n", err,
			       sizeof(err));
	CHECK(rc == 0 && c.tracker_enable == CONF_TRACKER_NO, "enable = no");
	bad("bad enable", "[tracker]\nenable = sometimes\n", "t.conf:2:",
	    "[tracker] enable = 'sometimes'", "expected auto");
	bad("unknown [tracker] key", "[mocapd]\n[tracker]\nwork_widht = 160\n",
	    "t.conf:3:", "[tracker] work_widht = '160'",
	    "unknown key in [tracker], expected enable, work_width");
	bad("work_width out of range", "[tracker]\nwork_width = 1000\n",
	    "t.conf:2:", "[tracker] work_width = '1000'", "expected an integer "
	    "between 80 and 320 (pixels)");
	bad("max_points not a number", "[tracker]\nmax_points = many\n",
	    "t.conf:2:", "[tracker] max_points = 'many'", "expected an integer "
	    "between 100 and");
	bad("max_range beyond 8 m", "[tracker]\n\nmax_range = 12\n",
	    "t.conf:3:", "[tracker] max_range = '12'", "between 1 and 8 "
	    "(metres)");
	bad("max_range not finite", "[tracker]\nmax_range = nan\n",
	    "t.conf:2:", "[tracker] max_range = 'nan'", "(metres)");
	bad("use_colour not a boolean", "[tracker]\nuse_colour = maybe\n",
	    "t.conf:2:", "[tracker] use_colour = 'maybe'", "expected yes or no");
	bad("iterations with trailing text", "[tracker]\niterations = 7x\n",
	    "t.conf:2:", "[tracker] iterations = '7x'", "between 1 and 50");
	bad("learn_s negative", "[tracker]\nlearn_s = -1\n", "t.conf:2:",
	    "[tracker] learn_s = '-1'", "seconds between 0 and 60");

	/* reload: enable and what sizes buffers need a restart */
	conf_parse_string(&a, "a.conf", "[tracker]\nenable = auto\n", err,
			  sizeof(err));
	conf_parse_string(&b, "b.conf", "[tracker]\nenable = auto\n"
			  "iterations = 9\nmax_points = 900\nlearn_s = 3\n"
			  "use_colour = no\nmin_region_px = 150\n", err,
			  sizeof(err));
	conf_diff(&a, &b, &d);
	CHECK(d.nrestart == 0 && d.nlive == 5 &&
	      strstr(d.live, "[tracker] iterations") &&
	      strstr(d.live, "[tracker] max_points") &&
	      strstr(d.live, "[tracker] learn_s") &&
	      strstr(d.live, "[tracker] use_colour") &&
	      strstr(d.live, "[tracker] min_region_px"),
	      "[tracker] live keys, each named: %s", d.live);
	conf_parse_string(&b, "b.conf", "[tracker]\nenable = no\n"
			  "work_width = 200\nmax_range = 4\niterations = 9\n",
			  err, sizeof(err));
	conf_diff(&a, &b, &d);
	CHECK(d.nrestart == 3 && strstr(d.restart, "[tracker] enable") &&
	      strstr(d.restart, "[tracker] work_width") &&
	      strstr(d.restart, "[tracker] max_range") &&
	      strstr(d.live, "[tracker] iterations"),
	      "[tracker] restart keys, each named: %s | live: %s", d.restart,
	      d.live);
	b = a;
	b.tracker.layout = 25;	/* derived: named as [mocapd] layout */
	conf_diff(&a, &b, &d);
	CHECK(d.nrestart == 0 && d.nlive == 0, "the derived layout is not a "
	      "[tracker] key");
}

int main(void)
{
	int rc;

	rc = conf_parse_string(&c, "test.conf", "", err, sizeof(err));
	CHECK(rc == 0 && !strcmp(c.source, "sim") && c.layout == 20 &&
	      c.realtime == 1, "empty file gives the defaults (%s)",
	      rc ? err : "ok");
	rc = conf_parse_string(&c, "test.conf",
			       "# comment\n[mocapd]\nsource = sim:box\n"
			       "role = all\nrealtime = no\nduration = 2.5\n"
			       "lcm_url = udpm://239.255.76.67:7667?ttl=0\n",
			       err, sizeof(err));
	CHECK(rc == 0 && !strcmp(c.source, "sim:box") && !c.realtime &&
	      c.duration_s == 2.5, "good values are taken (%s)",
	      rc ? err : "ok");

	bad("unknown section", "[mocapd]\nsource = sim\n\n[camera]\nx = 1\n",
	    "test.conf:5:", "[camera] x = '1'", "unknown section");
	bad("unknown key", "[mocapd]\nsorce = sim\n", "test.conf:2:",
	    "[mocapd] sorce = 'sim'", "unknown key");
	bad("bad boolean", "[mocapd]\nrealtime = maybe\n", "test.conf:2:",
	    "realtime = 'maybe'", "expected yes or no");
	bad("number out of range", "[mocapd]\n\nsync_deadline_ms = 5000\n",
	    "test.conf:3:", "sync_deadline_ms = '5000'", "between 1 and 1000");
	bad("not a number", "[mocapd]\nduration = soon\n", "test.conf:2:",
	    "duration = 'soon'", "expected seconds");
	bad("bad enum", "[mocapd]\nrole = boss\n", "test.conf:2:",
	    "role = 'boss'", "expected all, capture or fuse");
	bad("bad node name", "[mocapd]\nnode = cam 1/x\n", "test.conf:2:",
	    "node = 'cam 1/x'", "expected a node name of 1..31");
	rc = conf_parse_string(&c, "test.conf", "[mocapd]\nnode = left-1\n",
			       err, sizeof(err));
	CHECK(rc == 0 && !strcmp(c.node, "left-1"), "node = left-1 taken (%s)",
	      rc ? err : c.node);
	bad("bad layout", "[mocapd]\nlayout = 21\n", "test.conf:2:",
	    "layout = '21'", "20 (Kinect v1) or 25");
	bad("unknown source scheme", "[mocapd]\nsource = kinnect:0\n",
	    "test.conf:2:", "source = 'kinnect:0'", "expected sim");
	bad("bad LCM URL", "[mocapd]\nlcm_url = 239.255.76.67\n",
	    "test.conf:2:", "lcm_url = '239.255.76.67'", "expected an LCM URL");
	bad("not an INI line", "[mocapd]\nsource sim\n", "test.conf:2:",
	    "not an INI line", "key = value");
	bad("unknown [fusion] key", "[fusion]\nsigmaa = 1.2\n", "test.conf:2:",
	    "[fusion] sigmaa = '1.2'", "unknown key");
	bad("fusion look-ahead out of range", "[fusion]\nsmooth_lookahead = 9\n",
	    "test.conf:2:", "[fusion] smooth_lookahead = '9'", "0 (live: off) to 8");
	rc = conf_parse_string(&c, "test.conf",
			       "[fusion]\nsmoothing = 0.95\nhysteresis = 5\n",
			       err, sizeof(err));
	CHECK(rc == 0 && c.fusion.smoothing == 0.95f,
	      "a float key takes its documented maximum (smoothing = 0.95: "
	      "%s)", rc ? err : "ok");
	bad("side and back views without the blend", "[fusion]\nall_views = 1\n",
	    "test.conf", "all_views = 1 with blend = 0", "expected blend = 1");
	bad("bad [sim] value", "[sim]\ncameras = nine\n", "test.conf:2:",
	    "[sim] cameras = 'nine'", "expected");
	bad("unknown [sim] key", "[sim]\ncamras = 4\n", "test.conf:2:",
	    "[sim] camras = '4'", "unknown key");
	bad("inconsistent keys", "[mocapd]\nrecord_at_start = yes\n",
	    "test.conf", "record_at_start", "record_dir");

	rc = conf_load(&c, "/nonexistent/mocapd.conf", err, sizeof(err));
	CHECK(rc == -ENOENT && strstr(err, "/nonexistent/mocapd.conf"),
	      "a missing file is named: %s", err);
	rc = conf_load(&c, "etc/mocapd.conf", err, sizeof(err));
	CHECK(rc == 0, "the shipped etc/mocapd.conf is valid (%s)",
	      rc ? err : "ok");
	test_input();
	test_diff();
	test_tracker();
	return test_done();
}
