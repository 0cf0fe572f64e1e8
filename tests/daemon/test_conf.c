/*
 * test_conf.c - every kind of configuration error names the file, the
 * line, the section and key, the value and what was expected.
 */
#include <errno.h>
#include <string.h>

#include "daemon/conf.h"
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
	return test_done();
}
