/*
 * test_takes.c - a bouncy button makes exactly the expected takes: the
 * trigger (edge source back end) and the recorder glued the way the main
 * loop glues them (trigger_read -> trigger_resolve -> recorder_start/stop,
 * a trigger_t event written into the take at each), on a simulated 30 Hz
 * timeline of frames. Each take is read back with liblcm's lcm_eventlog
 * reader: it starts with its START event, holds every frame written while
 * it ran, and ends with its STOP event (the last one stopped as on
 * SIGTERM).
 */
#include <lcm/eventlog.h>
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "daemon/recorder.h"
#include "daemon/trigger.h"
#include "mocap_trigger_t.h"
#include "tests/harness.h"

#define MS 1000000LL
#define T0_US 1765000000000000LL	/* utime of the timeline's 0 ms */

struct edge {
	int64_t ms;
	int level;
};

/* Three presses, each bouncing; the button is active-low. */
static const struct edge presses[] = {
	{ 500, 0 }, { 501, 1 }, { 502, 0 }, { 504, 1 }, { 505, 0 },
	{ 700, 1 }, { 701, 0 }, { 702, 1 },
	{ 1500, 0 }, { 1502, 1 }, { 1503, 0 },
	{ 1650, 1 }, { 1652, 0 }, { 1653, 1 },
	{ 2300, 0 }, { 2301, 1 }, { 2302, 0 },
	{ 2450, 1 },
};
#define NPRESSES (int)(sizeof(presses) / sizeof(presses[0]))

struct take_info {
	int number;
	int64_t first_frame_ms, last_frame_ms;
	int frames;
};

static void write_event(struct recorder *r, int action, int source, int take,
			int64_t utime, int64_t frame)
{
	mocap_trigger_t ev;
	uint8_t buf[128];	/* trigger_t: 87 bytes with its mac */
	int n;

	memset(&ev, 0, sizeof(ev));
	ev.utime = utime;
	ev.kind = MOCAP_TRIGGER_T_KIND_EVENT;
	ev.source = (int8_t)source;
	ev.action = (int8_t)action;
	ev.take = take;
	ev.frame = frame;
	n = mocap_trigger_t_encode(buf, 0, sizeof(buf), &ev);
	if (n > 0)
		recorder_write(r, "MOCAP_TRIGGER", utime, buf, (size_t)n);
}

/* Check one take file: START, frames [first..last], STOP. */
static void check_take(const char *path, const struct take_info *ti)
{
	lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
	lcm_eventlog_event_t *e;
	int n = 0, frames = 0, start_ok = 0, stop_ok = 0, order_ok = 1;
	int64_t prev = -1, first = -1, last = -1;

	if (!CHECK(log != NULL, "take %d file %s opens", ti->number, path))
		return;
	while ((e = lcm_eventlog_read_next_event(log))) {
		if (!strcmp(e->channel, "MOCAP_TRIGGER")) {
			mocap_trigger_t t;

			if (mocap_trigger_t_decode(e->data, 0, e->datalen, &t) > 0) {
				if (n == 0 && t.action == MOCAP_TRIGGER_T_ACTION_START &&
				    t.take == ti->number)
					start_ok = 1;
				else if (t.action == MOCAP_TRIGGER_T_ACTION_STOP &&
					 t.take == ti->number)
					stop_ok = n;	/* index of the stop */
				mocap_trigger_t_decode_cleanup(&t);
			}
		} else if (!strcmp(e->channel, "MOCAP_SKELETON")) {
			int64_t ms = (e->timestamp - T0_US) / 1000;

			if (ms <= prev)
				order_ok = 0;
			if (first < 0)
				first = ms;
			last = prev = ms;
			frames++;
		}
		n++;
		lcm_eventlog_free_event(e);
	}
	lcm_eventlog_destroy(log);
	CHECK(start_ok, "take %d begins with its START trigger event", ti->number);
	CHECK(stop_ok == n - 1, "take %d ends with its STOP trigger event "
	      "(event %d of %d)", ti->number, stop_ok, n);
	CHECK(frames == ti->frames && first == ti->first_frame_ms &&
	      last == ti->last_frame_ms && order_ok,
	      "take %d holds its %d frames, %lld..%lld ms, in order (found %d, "
	      "%lld..%lld)", ti->number, ti->frames,
	      (long long)ti->first_frame_ms, (long long)ti->last_frame_ms,
	      frames, (long long)first, (long long)last);
}

int main(void)
{
	char dir[] = "/tmp/mocap-takes-XXXXXX", err[256], cmd[600];
	struct recorder_config rc = { 0 };
	struct trigger_config tc;
	struct trigger_event ev[8];
	struct recorder_status st;
	struct take_info takes[8];
	char files[8][RECORDER_PATH_MAX + 300];
	struct recorder *r;
	struct trigger *t;
	int p[2], next = 0, ntakes = 0, cur = -1, i, nfiles = 0;
	int64_t ms, frame = 0;
	uint8_t skel[512];
	DIR *d;
	struct dirent *de;

	if (!mkdtemp(dir) || pipe(p) < 0)
		abort();
	rc.dir = dir;
	rc.queue_bytes = 4u << 20;
	r = recorder_open(&rc, err, sizeof(err));
	trigger_config_default(&tc);
	tc.chip = "test";
	tc.active_low = 1;
	tc.tally_offset = 1;
	trigger_config_set_edges(&tc, TRIGGER_EDGE_RISING,
				 TRIGGER_ACTION_TOGGLE);
	t = trigger_open_fd(&tc, p[0], 1, err, sizeof(err));
	if (!CHECK(r && t, "recorder and trigger open (%s)", r && t ? "" : err))
		return test_done();
	memset(skel, 7, sizeof(skel));
	memset(takes, 0, sizeof(takes));

	/* The loop: every 33 ms, the edges up to now, then a frame. */
	for (ms = 0; ms <= 3000; ms += 33, frame++) {
		int n, k;

		while (next < NPRESSES && presses[next].ms <= ms) {
			char line[64];
			int len = snprintf(line, sizeof(line), "%lld %d\n",
					   (long long)(presses[next].ms * MS),
					   presses[next].level);

			if (write(p[1], line, (size_t)len) != len)
				abort();
			next++;
		}
		n = trigger_read(t, ev, 8);
		for (k = 0; k < n; k++) {
			int a = trigger_resolve(ev[k].action, recorder_recording(r));
			int64_t ut = T0_US + ev[k].mono_ns / 1000;
			int take;

			if (a == TRIGGER_ACTION_START &&
			    recorder_start(r, ut, &take) == 0) {
				write_event(r, a, MOCAP_TRIGGER_T_SOURCE_GPIO,
					    take, ut, frame);
				trigger_set_tally(t, 1);
				cur = ntakes++;
				takes[cur].number = take;
				takes[cur].first_frame_ms = -1;
			} else if (a == TRIGGER_ACTION_STOP) {
				write_event(r, a, MOCAP_TRIGGER_T_SOURCE_GPIO,
					    takes[cur].number, ut, frame);
				recorder_stop(r);
				trigger_set_tally(t, 0);
				cur = -1;
			}
		}
		if (recorder_recording(r) &&
		    recorder_write(r, "MOCAP_SKELETON", T0_US + ms * 1000, skel,
				   sizeof(skel)) == 0) {
			if (takes[cur].first_frame_ms < 0)
				takes[cur].first_frame_ms = ms;
			takes[cur].last_frame_ms = ms;
			takes[cur].frames++;
		}
	}
	CHECK(trigger_tally(t) == 1, "tally on while the second take records");
	/* SIGTERM: the loop stops the running take. */
	if (cur >= 0) {
		write_event(r, TRIGGER_ACTION_STOP, MOCAP_TRIGGER_T_SOURCE_SIGNAL,
			    takes[cur].number, T0_US + ms * 1000, frame);
		recorder_stop(r);
	}
	recorder_status(r, &st);
	recorder_close(r);
	trigger_close(t);
	close(p[1]);

	CHECK(ntakes == 2, "3 bouncy presses, toggle: takes start at press 1 "
	      "and 3, press 2 stops the first: 2 takes (got %d)", ntakes);
	CHECK(ntakes == 2 && takes[0].first_frame_ms == 528 &&
	      takes[0].last_frame_ms == 1485 && takes[1].first_frame_ms == 2310,
	      "frames from the first loop tick after each press");
	CHECK(st.drops_total == 0, "no drops (%lld)", (long long)st.drops_total);
	d = opendir(dir);
	while (d && (de = readdir(d)))
		if (strstr(de->d_name, ".lcmlog") && nfiles < 8)
			snprintf(files[nfiles++], sizeof(files[0]), "%s/%s", dir,
				 de->d_name);
	if (d)
		closedir(d);
	CHECK(nfiles == ntakes, "one file per take in %s (%d)", dir, nfiles);
	for (i = 0; i < ntakes && i < nfiles; i++) {
		char want[16];
		int j;

		snprintf(want, sizeof(want), "-take%04d.", takes[i].number);
		for (j = 0; j < nfiles; j++)
			if (strstr(files[j], want))
				check_take(files[j], &takes[i]);
	}
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	if (system(cmd) != 0)
		printf("# could not remove %s\n", dir);
	return test_done();
}
