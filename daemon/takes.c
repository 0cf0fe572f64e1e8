/*
 * takes.c - see takes.h.
 */
#include "takes.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../drivers/clock.h"
#include "../drivers/lcm_poll.h"
#include "../drivers/lcm_rx.h"
#include "log.h"
#include "trigger.h"

/* LCM messages (commands) handled per turn of the loop at most */
#define TAKES_HANDLE_PER_POLL 64
/* datagrams read per turn from our own socket (lcm_rx): all there are,
 * within reason; an address over 2000 a second is cut off anyway */
#define TAKES_DRAIN_PER_POLL 8192

/* kinds of log line, each limited on its own: take events, start-rate
 * refusals, and one per reason a signature is refused */
enum { SAY_TAKE, SAY_RATE, SAY_REFUSED, SAY_KINDS = SAY_REFUSED +
       CMDAUTH_NRESULTS };

struct takes {
	struct lcm_out *out;		/* borrowed */
	lcm_subscription_t *sub;	/* MOCAP_TRIGGER requests (liblcm) */
	struct lcm_rx *rx;	/* the same on udpm, read by us (lcm_rx.h):
				   lcm_out's liblcm instance never receives,
				   so it keeps no record of channel names */
	struct recorder *rec;		/* NULL without record_dir */
	struct trigger *trig;		/* NULL without [trigger] */
	int active;		/* we started a take that has not stopped */
	/* trigger requests heard on MOCAP_TRIGGER, handled in takes_poll() */
	struct { int action, source; int64_t utime; } req[TAKES_REQUESTS];
	int nreq;
	int64_t malformed;
	struct recorder_status rst;
	/* requests from the network (issue 13): take starts at most one per
	 * TAKES_MIN_START_US, their log lines at most one a second of each
	 * kind (so a flood of one refusal hides no other reason) */
	int from_net;		/* handling t->req[] now */
	int64_t last_net_start;	/* mono µs, 0 never */
	int64_t next_net_log[SAY_KINDS];	/* mono µs */
	int64_t net_suppressed[SAY_KINDS];	/* not logged since the last */
	struct cmdauth_key key;	/* requests must be signed when set */
	struct cmdauth_replay replay;
	int64_t refused;	/* requests refused: auth, start rate */
};

/* A log line of one kind; caused by a network request, at most one a
 * second of that kind, with how many were held back. */
static void say(struct takes *t, int kind, int warn, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));

static void say(struct takes *t, int kind, int warn, const char *fmt, ...)
{
	char line[300];
	va_list ap;
	int64_t now = mono_us();

	va_start(ap, fmt);
	vsnprintf(line, sizeof(line), fmt, ap);
	va_end(ap);
	if (t->from_net) {
		if (now < t->next_net_log[kind]) {
			t->net_suppressed[kind]++;
			return;
		}
		t->next_net_log[kind] = now + 1000000;
		if (t->net_suppressed[kind]) {
			size_t n = strlen(line);

			snprintf(line + n, sizeof(line) - n, " (%lld lines "
				 "caused by MOCAP_TRIGGER held back: at most "
				 "one a second)",
				 (long long)t->net_suppressed[kind]);
			t->net_suppressed[kind] = 0;
		}
	}
	if (warn)
		log_warnx("%s", line);
	else
		log_info("%s", line);
}

/*
 * A message on MOCAP_TRIGGER: a request (from mocapctl or any client) is
 * queued for the loop; our own events echo back and are ignored. Untrusted:
 * trigger_t is fixed-size, so the generated decoder allocates nothing, and
 * every field is checked before use.
 */
static void request(struct takes *t, const void *data, size_t len)
{
	mocap_trigger_t m;

	if (len > 65536 || mocap_trigger_t_decode(data, 0, (int)len, &m) !=
	    (int)len) {
		t->malformed++;
		return;
	}
	if (m.kind != MOCAP_TRIGGER_T_KIND_REQUEST)
		return;
	if (t->key.set) {
		int a = cmdauth_verify(&t->key, &t->replay, &m, real_us());

		if (a != CMDAUTH_OK) {
			t->refused++;
			say(t, SAY_REFUSED + a, 1, "trigger: request on %s "
			    "refused: %s (a key is configured: requests "
			    "must carry its HMAC, docs/operations.md)", CH_TRIGGER,
			    cmdauth_result_name(a));
			return;
		}
	}
	if (m.action < MOCAP_TRIGGER_T_ACTION_START ||
	    m.action > MOCAP_TRIGGER_T_ACTION_TOGGLE ||
	    m.source < MOCAP_TRIGGER_T_SOURCE_GPIO ||
	    m.source > MOCAP_TRIGGER_T_SOURCE_SIGNAL) {
		t->malformed++;
		return;
	}
	if (t->nreq >= TAKES_REQUESTS) {
		t->malformed++;	/* a flood: dropped, counted */
		return;
	}
	t->req[t->nreq].action = m.action;
	t->req[t->nreq].source = m.source;
	t->req[t->nreq].utime = m.utime;
	t->nreq++;
}

static void on_request(const lcm_recv_buf_t *rbuf, const char *channel,
		       void *user)
{
	request(user, rbuf->data, rbuf->data_size);
}

static void on_rx(void *user, const struct lcm_rx_msg *m)
{
	request(user, m->data, m->len);
}

static struct trigger *open_trigger(const struct conf *c, char *err,
				     size_t errlen)
{
	struct trigger *trig;
	struct trigger_config tc;

	trigger_config_default(&tc);
	tc.chip = c->trigger_chip;
	tc.line = c->trigger_line[0] ? c->trigger_line : NULL;
	tc.offset = c->trigger_offset;
	tc.active_low = c->trigger_active_low;
	tc.bias = c->trigger_bias;
	tc.debounce_ms = c->trigger_debounce_ms;
	if (c->trigger_tally[0]) {
		char *end;
		long off = strtol(c->trigger_tally, &end, 10);
		if (*end == '\0' && end != c->trigger_tally)
			tc.tally_offset = (int)off;
		else
			tc.tally_line = c->trigger_tally;
	}
	trigger_config_set_edges(&tc, c->trigger_edge, c->trigger_action);
	trig = trigger_open(&tc, err, errlen);
	if (trig)
		log_info("trigger: %s", trigger_describe(trig));
	return trig;
}

static struct recorder *open_recorder(const struct conf *c, char *err,
				      size_t errlen)
{
	struct recorder_config rc = { 0 };

	rc.dir = c->record_dir;
	rc.queue_bytes = (size_t)c->recorder_queue_mb << 20;
	rc.fsync_ms = (unsigned)c->recorder_fsync_ms;
	return recorder_open(&rc, err, errlen);
}

struct takes *takes_open(const struct conf *c, struct lcm_out *out, char *err,
			 size_t errlen)
{
	struct takes *t = calloc(1, sizeof(*t));

	if (!t) {
		snprintf(err, errlen, "takes: out of memory");
		return NULL;
	}
	t->out = out;
	t->key = c->command_key;
	if (c->record_dir[0] && !(t->rec = open_recorder(c, err, errlen)))
		goto fail;
	if (c->trigger_enabled && !(t->trig = open_trigger(c, err, errlen)))
		goto fail;
	if (lcm_rx_url_supported(c->lcm_url)) {
		/* no budget for requests: a start is limited to one a second
		 * below, and every request is decoded and counted. Short
		 * messages on other channels are dropped in the kernel (the
		 * channel-head filter: a flood on MOCAP_CAMERA/... never
		 * reaches this socket); fragments still do, so an address
		 * sending more than 2000 datagrams a second is dropped too,
		 * from a bucket of 256, not a second's 2000: each datagram read
		 * here costs the loop ~3 us (without the head filter, a flood
		 * cost the node +7-14 ms of CPU in one go, bench_flood). The
		 * head filter was off in round 2: test_tracker_nodes failed
		 * with it then (7 of 7, not explained); it passes 8 of 8 on
		 * this tree. */
		struct lcm_rx_options ro = {
			.url = c->lcm_url, .channel = CH_TRIGGER,
			.max_msg = 65536, .frag_slots = 1,
			.any_rate = 2000, .any_burst = 256,
		};

		t->rx = lcm_rx_open(&ro, err, errlen);
		if (!t->rx)
			goto fail;
		return t;
	}
	t->sub = lcm_subscribe(lcm_out_lcm(out), CH_TRIGGER, on_request, t);
	return t;
fail:
	takes_close(t);
	return NULL;
}

void takes_close(struct takes *t)
{
	if (!t)
		return;
	if (t->sub)
		lcm_unsubscribe(lcm_out_lcm(t->out), t->sub);
	lcm_rx_close(t->rx);
	trigger_close(t->trig);
	recorder_close(t->rec);	/* drains, syncs and closes a running take */
	free(t);
}

/* Publish a trigger event (into the take too, while one is recording). */
static void event(struct takes *t, int action, int source, int64_t utime,
		  int take, int64_t frame)
{
	mocap_trigger_t m;

	memset(&m, 0, sizeof(m));
	m.utime = utime ? utime : real_us();
	m.kind = MOCAP_TRIGGER_T_KIND_EVENT;
	m.source = (int8_t)source;
	m.action = (int8_t)action;
	m.take = take;
	m.frame = frame;
	lcm_out_trigger(t->out, &m);
}

/* The take is over: no tap, no tally. */
static void ended(struct takes *t)
{
	lcm_out_set_tap(t->out, NULL, NULL);
	t->active = 0;
	if (t->trig)
		trigger_set_tally(t->trig, 0);
}

/*
 * Every start and stop is a trigger event on MOCAP_TRIGGER and inside the
 * take: the start event is the take's first message, the stop event its
 * last.
 */
void takes_action(struct takes *t, int action, int source, int64_t utime,
		  int64_t frame)
{
	int a, take = 0;

	if (!t->rec) {
		if (source != MOCAP_TRIGGER_T_SOURCE_SIGNAL)
			say(t, SAY_TAKE, 1, "trigger: no record_dir configured, "
			    "%s ignored", action == TRIGGER_ACTION_STOP ? "stop"
								  : "start");
		return;
	}
	a = trigger_resolve(action, recorder_recording(t->rec));
	if (a == TRIGGER_ACTION_START && t->from_net && t->last_net_start &&
	    mono_us() - t->last_net_start < TAKES_MIN_START_US) {
		/* a toggle flood makes no hundreds of takes */
		t->refused++;
		say(t, SAY_RATE, 1, "take: start from MOCAP_TRIGGER "
		    "refused: the last one began %lld ms ago, expected at most one start per "
		    "%d ms", (long long)(mono_us() - t->last_net_start) / 1000,
		    TAKES_MIN_START_US / 1000);
		return;
	}
	if (a == TRIGGER_ACTION_START) {
		if (recorder_start(t->rec, utime ? utime : real_us(), &take) < 0) {
			say(t, SAY_TAKE, 1, "take: cannot start (writer busy)");
			return;
		}
		if (t->from_net)
			t->last_net_start = mono_us();
		t->active = 1;
		lcm_out_set_tap(t->out, recorder_tap, t->rec);
		event(t, a, source, utime, take, frame);
		if (t->trig)
			trigger_set_tally(t->trig, 1);
		say(t, SAY_TAKE, 0, "take %d started", take);
	} else if (a == TRIGGER_ACTION_STOP) {
		recorder_status(t->rec, &t->rst);
		event(t, a, source, utime, t->rst.take, frame);
		recorder_stop(t->rec);
		ended(t);
		say(t, SAY_TAKE, 0, "take %d stopped", t->rst.take);
	} else if (source == MOCAP_TRIGGER_T_SOURCE_CLI ||
		   source == MOCAP_TRIGGER_T_SOURCE_GPIO) {
		/* asked for what already is: no event; say so (mocapctl
		 * reads it from the next status) */
		recorder_status(t->rec, &t->rst);
		if (recorder_recording(t->rec))
			say(t, SAY_TAKE, 0, "take: start asked while take %d "
			    "records: nothing to do", t->rst.take);
		else
			say(t, SAY_TAKE, 0, "take: stop asked with no take "
			    "recording: nothing to do");
	}
}

/* A take that ended by itself (full disk, I/O error) is stopped here. */
static void check(struct takes *t, int64_t frame)
{
	if (!t->active || recorder_recording(t->rec))
		return;
	recorder_status(t->rec, &t->rst);
	if (t->rst.state != RECORDER_ERROR)
		return;
	log_err("take %d: %s", t->rst.take, t->rst.error);
	lcm_out_set_tap(t->out, NULL, NULL);
	event(t, TRIGGER_ACTION_STOP, MOCAP_TRIGGER_T_SOURCE_SIGNAL, 0,
	      t->rst.take, frame);
	recorder_stop(t->rec);
	ended(t);
}

void takes_poll(struct takes *t, int64_t frame)
{
	struct trigger_event ev[8];
	int n;

	/* only what is readable now: poll(), never liblcm's select() */
	t->from_net = 1;
	if (t->rx)
		/* everything there now: requests beyond TAKES_REQUESTS are
		 * dropped and counted, not left for later turns (a flood
		 * would go on making takes after it ended) */
		lcm_rx_handle(t->rx, on_rx, t, TAKES_DRAIN_PER_POLL);
	else
		lcm_poll_handle(lcm_out_lcm(t->out), TAKES_HANDLE_PER_POLL);
	for (int i = 0; i < t->nreq; i++)
		takes_action(t, t->req[i].action, t->req[i].source,
			     t->req[i].utime, frame);
	t->from_net = 0;
	t->nreq = 0;
	if (t->trig) {
		n = trigger_read(t->trig, ev, 8);
		if (n < 0 && n != -EAGAIN)
			log_warnx("trigger: %s", strerror(-n));
		for (int i = 0; i < n; i++)
			takes_action(t, ev[i].action,
				     MOCAP_TRIGGER_T_SOURCE_GPIO, ev[i].utime,
				     frame);
	}
	check(t, frame);
}

static int trigger_changed(const struct conf *a, const struct conf *b)
{
	return a->trigger_enabled != b->trigger_enabled ||
	       strcmp(a->trigger_chip, b->trigger_chip) ||
	       strcmp(a->trigger_line, b->trigger_line) ||
	       a->trigger_offset != b->trigger_offset ||
	       a->trigger_active_low != b->trigger_active_low ||
	       a->trigger_bias != b->trigger_bias ||
	       a->trigger_edge != b->trigger_edge ||
	       a->trigger_action != b->trigger_action ||
	       a->trigger_debounce_ms != b->trigger_debounce_ms ||
	       strcmp(a->trigger_tally, b->trigger_tally);
}

static int recorder_changed(const struct conf *a, const struct conf *b)
{
	return strcmp(a->record_dir, b->record_dir) ||
	       a->recorder_queue_mb != b->recorder_queue_mb ||
	       a->recorder_fsync_ms != b->recorder_fsync_ms;
}

int takes_reconfigure(struct takes *t, const struct conf *old,
		      const struct conf *next, char *err, size_t errlen)
{
	struct trigger *trig = NULL;
	struct recorder *rec = NULL;
	int new_trig = trigger_changed(old, next);
	int new_rec = recorder_changed(old, next);

	if (new_rec && takes_recording(t)) {
		snprintf(err, errlen, "record_dir / [recorder]: a take is "
			 "recording; stop it (mocapctl take stop) and reload "
			 "again");
		return -EBUSY;
	}
	/* Open what is new first: on failure the old ones stay. */
	if (new_trig && next->trigger_enabled &&
	    !(trig = open_trigger(next, err, errlen)))
		return -EINVAL;
	if (new_rec && next->record_dir[0] &&
	    !(rec = open_recorder(next, err, errlen))) {
		trigger_close(trig);
		return -EINVAL;
	}
	if (new_trig) {
		trigger_close(t->trig);
		t->trig = trig;
		if (t->trig)
			trigger_set_tally(t->trig, takes_recording(t));
	}
	if (new_rec) {
		recorder_close(t->rec);	/* idle: nothing to drain */
		t->rec = rec;
		t->active = 0;
	}
	return 0;
}

int takes_net_fd(struct takes *t)
{
	return t->rx ? lcm_rx_fileno(t->rx)
		     : lcm_get_fileno(lcm_out_lcm(t->out));
}

int takes_fd(const struct takes *t)
{
	return t->trig ? trigger_fd(t->trig) : -1;
}

int takes_recording(const struct takes *t)
{
	return t->rec && recorder_recording(t->rec);
}

int64_t takes_malformed(const struct takes *t)
{
	return t->malformed;
}

int64_t takes_refused(const struct takes *t)
{
	return t->refused;
}

int takes_status(struct takes *t, struct recorder_status *out)
{
	if (!t->rec)
		return -ENOENT;
	return recorder_status(t->rec, out);
}
