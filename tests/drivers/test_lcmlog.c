/*
 * test_lcmlog.c - the validating LCM log reader against liblcm's writer,
 * tests/data/bad-inputs/, and every truncation of a real log.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <lcm/eventlog.h>

#include "drivers/lcmlog.h"
#include "tests/harness.h"

static char path[] = "/tmp/test_lcmlog_XXXXXX";

static void write_log(int n)
{
	lcm_eventlog_t *w = lcm_eventlog_create(path, "w");

	for (int i = 0; i < n; i++) {
		char data[64];
		lcm_eventlog_event_t ev = { 0 };

		memset(data, 'a' + i, sizeof(data));
		ev.timestamp = 1000 + i;
		ev.channel = (char *)(uintptr_t)(i % 2 ? "MOCAP_CAMERA" : "B");
		ev.channellen = (int32_t)strlen(ev.channel);
		ev.datalen = 10 + i;
		ev.data = data;
		lcm_eventlog_write_event(w, &ev);
	}
	lcm_eventlog_destroy(w);
}

static const char *bad_inputs(void)
{
	static const char *dirs[] = { "tests/data/bad-inputs" };
	static char p[512];

	for (size_t i = 0; i < sizeof(dirs) / sizeof(dirs[0]); i++) {
		snprintf(p, sizeof(p), "%s/lcmlog-datalen-int32max.lcmlog",
			 dirs[i]);
		if (access(p, R_OK) == 0)
			return p;
	}
	return NULL;
}

int main(void)
{
	char err[512];
	struct lcmlog_event ev;
	struct lcmlog *l;
	int fd = mkstemp(path), rc, n = 0, ok = 1;

	close(fd);
	write_log(5);
	l = lcmlog_open(path, 1 << 20, err, sizeof(err));
	CHECK(l != NULL, "open a log written by liblcm");
	while ((rc = lcmlog_next(l, &ev, err, sizeof(err))) == 1) {
		if (ev.utime != 1000 + n || ev.len != (size_t)(10 + n) ||
		    ev.data[0] != 'a' + n ||
		    strcmp(ev.channel, n % 2 ? "MOCAP_CAMERA" : "B"))
			ok = 0;
		n++;
	}
	CHECK(rc == 0 && n == 5 && ok, "reads back all 5 events exactly "
	      "(rc %d, n %d)", rc, n);
	CHECK(lcmlog_rewind(l) == 0 && lcmlog_next(l, &ev, err, sizeof(err)) == 1
	      && ev.utime == 1000, "rewind goes back to the first event");
	lcmlog_close(l);

	/* Every truncation: whole events, then -ENOMSG naming an offset. */
	FILE *f = fopen(path, "rb");
	static uint8_t whole[4096];
	size_t size = fread(whole, 1, sizeof(whole), f);
	fclose(f);
	int trunc_ok = 1;
	for (size_t cut = 1; cut < size; cut++) {
		f = fopen(path, "wb");
		fwrite(whole, 1, cut, f);
		fclose(f);
		l = lcmlog_open(path, 1 << 20, err, sizeof(err));
		while ((rc = lcmlog_next(l, &ev, err, sizeof(err))) == 1)
			;
		/* a cut on an event boundary is a clean end */
		if (rc != 0 && (rc != -ENOMSG || !strstr(err, "byte offset")))
			trunc_ok = 0;
		lcmlog_close(l);
	}
	CHECK(trunc_ok, "each of %zu truncations ends cleanly or with "
	      "-ENOMSG and a byte offset", size - 1);

	/* A corrupt sync word in the middle. */
	f = fopen(path, "wb");
	whole[0] ^= 0xff;
	fwrite(whole, 1, size, f);
	fclose(f);
	l = lcmlog_open(path, 1 << 20, err, sizeof(err));
	rc = lcmlog_next(l, &ev, err, sizeof(err));
	CHECK(rc == -EBADMSG && strstr(err, "sync word") &&
	      strstr(err, "byte offset 0"), "bad sync word: %s", err);
	lcmlog_close(l);

	/* The known-bad input that crashes liblcm 1.3.1. */
	const char *bad = bad_inputs();
	if (CHECK(bad != NULL, "found tests/data/bad-inputs")) {
		l = lcmlog_open(bad, 1 << 20, err, sizeof(err));
		rc = lcmlog_next(l, &ev, err, sizeof(err));
		CHECK(rc == -EBADMSG && strstr(err, "data length 2147483647"),
		      "datalen INT32_MAX is refused: %s", err);
		lcmlog_close(l);
	}
	CHECK(lcmlog_open("/nonexistent/x.lcmlog", 16, err, sizeof(err)) ==
	      NULL && strstr(err, "/nonexistent/x.lcmlog"),
	      "a missing file is named: %s", err);
	unlink(path);
	return test_done();
}
