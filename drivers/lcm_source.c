/*
 * lcm_source.c - camera frames from capture nodes over LCM (lcm_source.h).
 *
 * The subscription handler gets LCM's raw bytes and decodes them with
 * camera_msg_decode() into a spare slot of a preallocated ring; only a frame
 * that passes every check becomes part of the ring. read() runs LCM's
 * dispatch without blocking and copies the oldest frame out.
 */
#include "lcm_source.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "../util/num.h"
#include "../util/sat.h"
#include "camera_msg.h"
#include "clock_offset.h"
#include "lcm_poll.h"
#include "lcm_rx.h"

/* Messages dispatched per read() at most, so one read stays short. */
#define HANDLE_PER_READ 256
/* liblcm's queue of messages heard and not yet handled (its default, 30,
 * overflows within a millisecond of a flood, and then drops good frames
 * with the bad: bench_flood) */
#define LCM_QUEUE 256
/* Fragmented messages reassembled at once (one per capture node sending) */
#define FRAG_SLOTS 4

/* A token bucket per sender and claimed camera id. */
struct bucket {
	double tokens;
	int64_t last;	/* recv_utime of the last refill, 0 never */
};

struct lcm_source {
	struct lcm_source_options o;
	lcm_t *lcm;		/* non-udpm URLs: liblcm */
	lcm_subscription_t *sub;
	struct lcm_rx *rx;	/* udpm: our own receiver (lcm_rx.h) */
	/* sender address per sender index, network order (0: injected) */
	uint32_t sender_addr[LCM_SOURCE_MAX_SENDERS];
	uint16_t sender_port[LCM_SOURCE_MAX_SENDERS];
	struct frame_buf *slot;	/* o.ring + 1: one is always free */
	int nslots, head, count;
	struct lcm_source_stats st;
	uint8_t slot_sender[LCM_SOURCE_MAX_RING + 1];	/* sender per slot */
	int read_sender;	/* sender of the frame read() handed out last */
	struct clock_offset off[MOCAP_MAX_CAMERAS];
	int64_t last_arrival[MOCAP_MAX_CAMERAS];
	struct bucket rate[LCM_SOURCE_MAX_SENDERS + 1][MOCAP_MAX_CAMERAS + 1];
	double rate_per_s;		/* fps x LCM_SOURCE_RATE_SLACK */
	int owner[MOCAP_MAX_CAMERAS];	/* sender bound to the camera, -1 */
	int64_t owner_last[MOCAP_MAX_CAMERAS];	/* its last accepted frame */
	char err[256];
};

static const char *const reason_names[LCM_DROP_NREASONS] = {
	"malformed", "non-finite", "unknown camera", "stale", "future",
	"wrong layout", "ring overflow", "rate", "impostor",
};


const char *lcm_drop_reason_name(int reason)
{
	if (reason < 0 || reason >= LCM_DROP_NREASONS)
		return "?";
	return reason_names[reason];
}

void lcm_source_options_default(struct lcm_source_options *o)
{
	memset(o, 0, sizeof(*o));
	snprintf(o->channel, sizeof(o->channel), "MOCAP_CAMERA(/.+)?");
	o->cameras = 4;
	o->fps = 30.0;
	o->stale_us = 500000;
	o->future_us = 100000;
	o->layout = 0;
	o->ring = 16;
	o->rate = -1.0;
}

static int bad(char *why, size_t whylen, const char *key, const char *value,
	       const char *expected)
{
	snprintf(why, whylen, "lcm source: %s = '%s', expected %s", key, value,
		 expected);
	return -EINVAL;
}

/* Numbers: util/num.h, the one parser. */
static int to_long(const char *value, long lo, long hi, long *out)
{
	int64_t v;

	if (num_int(value, lo, hi, &v) < 0)
		return -1;
	*out = (long)v;
	return 0;
}

int lcm_source_options_set(struct lcm_source_options *o, const char *key,
			   const char *value, char *why, size_t whylen)
{
	long v;

	if (!strcmp(key, "cameras")) {
		if (to_long(value, 1, MOCAP_MAX_CAMERAS, &v) < 0)
			return bad(why, whylen, key, value, "an integer 1..8");
		o->cameras = (int)v;
	} else if (!strcmp(key, "fps")) {
		double d;

		if (num_double(value, 1.0, 240.0, &d) < 0)
			return bad(why, whylen, key, value,
				   "a number 1..240");
		o->fps = d;
	} else if (!strcmp(key, "stale_ms") || !strcmp(key, "future_ms")) {
		if (to_long(value, 1, 3600000, &v) < 0)
			return bad(why, whylen, key, value,
				   "milliseconds 1..3600000");
		*(key[0] == 's' ? &o->stale_us : &o->future_us) =
			(int64_t)v * 1000;
	} else if (!strcmp(key, "layout")) {
		if (to_long(value, 0, 25, &v) < 0 ||
		    (v != 0 && v != 20 && v != 25))
			return bad(why, whylen, key, value,
				   "0 (any), 20 or 25");
		o->layout = (int)v;
	} else if (!strcmp(key, "ring")) {
		if (to_long(value, 2, LCM_SOURCE_MAX_RING, &v) < 0)
			return bad(why, whylen, key, value, "an integer 2..64");
		o->ring = (int)v;
	} else if (!strcmp(key, "rate")) {
		double d;

		if (num_double(value, 0.0, 10000.0, &d) < 0)
			return bad(why, whylen, key, value, "frames a second "
				   "0..10000 (0: no limit)");
		o->rate = d;
	} else if (!strcmp(key, "channel")) {
		if (!value[0] || strlen(value) >= sizeof(o->channel))
			return bad(why, whylen, key, value,
				   "a channel name or LCM channel regex of "
				   "1..63 characters");
		snprintf(o->channel, sizeof(o->channel), "%s", value);
	} else if (!strcmp(key, "url")) {
		if (strlen(value) >= sizeof(o->url))
			return bad(why, whylen, key, value,
				   "an LCM URL shorter than 256 bytes");
		snprintf(o->url, sizeof(o->url), "%s", value);
	} else {
		snprintf(why, whylen, "lcm source: unknown key '%s', expected "
			 "cameras, fps, stale_ms, future_ms, layout, ring, "
			 "rate, channel or url", key);
		return -ENOENT;
	}
	return 0;
}

int lcm_source_options_parse(struct lcm_source_options *o, const char *arg,
			     char *why, size_t whylen)
{
	const char *hash = strchr(arg, '#');
	size_t n = hash ? (size_t)(hash - arg) : strlen(arg);
	char frag[512], *save = NULL, *kv;

	lcm_source_options_default(o);
	if (n >= sizeof(o->url)) {
		snprintf(why, whylen, "lcm source: URL of %zu bytes, expected "
			 "< %zu", n, sizeof(o->url));
		return -EINVAL;
	}
	memcpy(o->url, arg, n);
	o->url[n] = '\0';
	if (!hash)
		return 0;
	if (strlen(hash + 1) >= sizeof(frag)) {
		snprintf(why, whylen, "lcm source: options after '#' too long");
		return -EINVAL;
	}
	snprintf(frag, sizeof(frag), "%s", hash + 1);
	for (kv = strtok_r(frag, ",", &save); kv; kv = strtok_r(NULL, ",", &save)) {
		char *eq = strchr(kv, '=');

		if (!eq) {
			snprintf(why, whylen, "lcm source: '%s', expected "
				 "KEY=VALUE", kv);
			return -EINVAL;
		}
		*eq = '\0';
		if (lcm_source_options_set(o, kv, eq + 1, why, whylen) < 0)
			return -EINVAL;
	}
	return 0;
}

/* Camera id a message claims (byte after fingerprint, utime, sequence). */
static int claimed_camera(const uint8_t *b, size_t len)
{
	if (len < 25 || (int8_t)b[24] < 0 || b[24] >= MOCAP_MAX_CAMERAS)
		return MOCAP_MAX_CAMERAS;
	return b[24];
}

/* A big-endian float of the wire format at offset off. */
static float be_float(const uint8_t *b, size_t off)
{
	uint32_t u = (uint32_t)b[off] << 24 | (uint32_t)b[off + 1] << 16 |
		     (uint32_t)b[off + 2] << 8 | b[off + 3];
	float f;

	memcpy(&f, &u, sizeof(f));
	return f;
}

static int malformed_reason(const uint8_t *b, size_t len, const char *why)
{
	if (strstr(why, "not finite"))
		return LCM_DROP_NONFINITE;
	/* intrinsics fx, fy, cx, cy follow the camera byte */
	if (len >= 41)
		for (int k = 0; k < 4; k++)
			if (!isfinite(be_float(b, 25 + 4 * (size_t)k)))
				return LCM_DROP_NONFINITE;
	return LCM_DROP_MALFORMED;
}

/* The sender's counters: a fixed table filled in order of first message,
 * no allocation; past LCM_SOURCE_MAX_SENDERS the shared "(other)". A
 * sender is a channel and the address it comes from (0 when injected or
 * heard through liblcm, which does not say): a forger of a node's channel
 * from another address is another sender, named CHANNEL@ADDR:PORT. The
 * name comes off the network and goes into logs: anything but printable
 * ASCII becomes '?'. */
static int sender_of(struct lcm_source *s, const char *channel,
		     uint32_t addr, uint16_t port)
{
	struct lcm_source_stats *st = &s->st;
	char name[LCM_SOURCE_CHANNEL_LEN];
	size_t n = 0;
	int same_name = 0;

	for (; channel[n] && n < sizeof(name) - 1; n++)
		name[n] = channel[n] >= 0x20 && channel[n] < 0x7f ? channel[n]
								  : '?';
	name[n] = '\0';
	for (int i = 0; i < st->nsenders; i++) {
		if (strncmp(st->sender[i].channel, name, n) ||
		    (st->sender[i].channel[n] && st->sender[i].channel[n] != '@'))
			continue;
		if (s->sender_addr[i] == addr && s->sender_port[i] == port)
			return i;
		same_name = 1;
	}
	if (st->nsenders < LCM_SOURCE_MAX_SENDERS) {
		int i = st->nsenders++;

		if (same_name) {
			char a[32];

			lcm_rx_addr_name(addr, port, a, sizeof(a));
			snprintf(st->sender[i].channel, LCM_SOURCE_CHANNEL_LEN,
				 "%.*s@%s", (int)(LCM_SOURCE_CHANNEL_LEN - 2 -
						 strlen(a)), name, a);
		} else {
			memcpy(st->sender[i].channel, name, n + 1);
		}
		s->sender_addr[i] = addr;
		s->sender_port[i] = port;
		return i;
	}
	return LCM_SOURCE_MAX_SENDERS;
}

/* One frame's worth from the bucket: 1 if there was one. */
static int take_token(const struct lcm_source *s, struct bucket *k,
		      int64_t now)
{
	int64_t dt = k->last ? sat_sub64(now, k->last) : 0;

	if (!k->last || dt < 0) {	/* first message, or the clock stepped */
		k->tokens = k->last ? k->tokens : LCM_SOURCE_RATE_BURST;
		k->last = now;
	} else if (dt > 0) {
		k->tokens += (double)dt * 1e-6 * s->rate_per_s;
		if (k->tokens > LCM_SOURCE_RATE_BURST)
			k->tokens = LCM_SOURCE_RATE_BURST;
		k->last = now;
	}
	if (k->tokens < 1.0)
		return 0;
	k->tokens -= 1.0;
	return 1;
}

static void drop(struct lcm_source *s, int sender, int camera, int reason,
		 const char *why)
{
	struct lcm_sender_stats *ss = &s->st.sender[sender];

	s->st.drops[camera][reason]++;
	s->st.dropped++;
	ss->drops[reason]++;
	ss->dropped++;
	snprintf(s->st.last_why, sizeof(s->st.last_why),
		 "%s: camera %d: %s: %s", ss->channel,
		 camera == MOCAP_MAX_CAMERAS ? -1 : camera,
		 reason_names[reason], why);
}

void lcm_source_inject(struct lcm_source *s, const void *data, size_t len,
		       int64_t recv_utime)
{
	lcm_source_inject_channel(s, "MOCAP_CAMERA", data, len, recv_utime);
}

void lcm_source_inject_channel(struct lcm_source *s, const char *channel,
			       const void *data, size_t len,
			       int64_t recv_utime)
{
	lcm_source_inject_from(s, channel, 0, 0, data, len, recv_utime);
}

void lcm_source_inject_from(struct lcm_source *s, const char *channel,
			    uint32_t addr, uint16_t port, const void *data,
			    size_t len, int64_t recv_utime)
{
	const uint8_t *b = data;
	const int slot = (s->head + s->count) % s->nslots;
	struct frame_buf *fb = &s->slot[slot];
	const int who = sender_of(s, channel ? channel : "", addr, port);
	char why[200];
	int c, rc;

	s->st.received++;
	s->st.sender[who].received++;
	why[0] = '\0';
	/* floods and impersonation, before the cost of decoding */
	c = claimed_camera(b, len);
	if (s->rate_per_s > 0 && !take_token(s, &s->rate[who][c], recv_utime)) {
		snprintf(why, sizeof(why), "more than %.0f frames a second "
			 "of one camera", s->rate_per_s);
		drop(s, who, c, LCM_DROP_RATE, why);
		return;
	}
	if (c < MOCAP_MAX_CAMERAS && s->owner[c] >= 0 && s->owner[c] != who &&
	    sat_sub64(recv_utime, s->owner_last[c]) < LCM_SOURCE_REBIND_US) {
		snprintf(why, sizeof(why), "camera %d belongs to %s", c,
			 s->st.sender[s->owner[c]].channel);
		drop(s, who, c, LCM_DROP_IMPOSTOR, why);
		return;
	}
	rc = camera_msg_decode(b, len, fb, why, sizeof(why));
	if (rc < 0) {
		c = claimed_camera(b, len);
		drop(s, who, c, rc == -ENOSPC ? LCM_DROP_MALFORMED
					 : malformed_reason(b, len, why),
		     rc == -ENOSPC ? "images larger than the buffers" : why);
		return;
	}
	c = fb->f.camera;
	if (c >= s->o.cameras) {
		snprintf(why, sizeof(why), "camera = %d, expected 0..%d", c,
			 s->o.cameras - 1);
		drop(s, who, c, LCM_DROP_CAMERA, why);
		return;
	}
	/* The offset is estimated before the window check, so a sender whose
	 * clock is off shows by how much even while all its frames drop. */
	clock_offset_add(&s->off[c], fb->f.utime, recv_utime);
	/* saturating: a utime from the network may be anything */
	if (sat_sub64(recv_utime, fb->f.utime) > s->o.stale_us) {
		snprintf(why, sizeof(why), "utime %lld is %lld ms behind the "
			 "host clock, expected at most %lld ms",
			 (long long)fb->f.utime,
			 (long long)(sat_sub64(recv_utime, fb->f.utime) /
				     1000),
			 (long long)(s->o.stale_us / 1000));
		drop(s, who, c, LCM_DROP_STALE, why);
		return;
	}
	if (sat_sub64(fb->f.utime, recv_utime) > s->o.future_us) {
		snprintf(why, sizeof(why), "utime %lld is %lld ms ahead of the "
			 "host clock, expected at most %lld ms",
			 (long long)fb->f.utime,
			 (long long)(sat_sub64(fb->f.utime, recv_utime) /
				     1000),
			 (long long)(s->o.future_us / 1000));
		drop(s, who, c, LCM_DROP_FUTURE, why);
		return;
	}
	/* layout 0 (no skeleton: a depth-only camera) passes any option */
	if (s->o.layout && fb->f.skel.layout &&
	    fb->f.skel.layout != s->o.layout) {
		snprintf(why, sizeof(why), "layout = %d, expected %d (or 0, no "
			 "skeleton)", fb->f.skel.layout, s->o.layout);
		drop(s, who, c, LCM_DROP_LAYOUT, why);
		return;
	}
	if (s->count == s->o.ring) {	/* the oldest goes, as in sync.c */
		int oc = s->slot[s->head].f.camera;

		drop(s, s->slot_sender[s->head], oc, LCM_DROP_OVERFLOW,
		     "reader too slow");
		s->head = (s->head + 1) % s->nslots;
		s->count--;
	}
	s->slot_sender[slot] = (uint8_t)who;
	s->count++;
	s->st.accepted++;
	s->st.sender[who].accepted++;
	s->last_arrival[c] = recv_utime;
	/* the first named sender accepted for a camera owns it (again, after
	 * its owner's silence); "(other)" never does */
	if (who < LCM_SOURCE_MAX_SENDERS &&
	    (s->owner[c] < 0 || s->owner[c] == who ||
	     sat_sub64(recv_utime, s->owner_last[c]) >= LCM_SOURCE_REBIND_US))
		s->owner[c] = who;
	if (s->owner[c] == who)
		s->owner_last[c] = recv_utime;
}

int lcm_source_camera_owner(const struct lcm_source *s, int camera)
{
	if (camera < 0 || camera >= MOCAP_MAX_CAMERAS)
		return -1;
	return s->owner[camera];
}

static void handler(const lcm_recv_buf_t *rbuf, const char *channel,
		    void *user)
{
	lcm_source_inject_channel(user, channel, rbuf->data, rbuf->data_size,
				  rbuf->recv_utime);
}

static void rx_handler(void *user, const struct lcm_rx_msg *m)
{
	lcm_source_inject_from(user, m->channel, m->addr, m->port, m->data,
			       m->len, m->recv_utime);
}

void lcm_source_close(struct lcm_source *s)
{
	if (!s)
		return;
	if (s->lcm) {
		if (s->sub)
			lcm_unsubscribe(s->lcm, s->sub);
		lcm_destroy(s->lcm);
	}
	lcm_rx_close(s->rx);
	for (int i = 0; s->slot && i < s->nslots; i++) {
		free(s->slot[i].depth_buf);
		free(s->slot[i].colour_buf);
	}
	free(s->slot);
	free(s);
}

struct lcm_source *lcm_source_open(const struct lcm_source_options *o,
				   int want_images, char *err, size_t errlen)
{
	struct lcm_source *s = calloc(1, sizeof(*s));
	size_t pixels = (size_t)MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
	char why[720];

	if (!s) {
		snprintf(err, errlen, "lcm source: out of memory");
		return NULL;
	}
	snprintf(s->st.sender[LCM_SOURCE_MAX_SENDERS].channel,
		 LCM_SOURCE_CHANNEL_LEN, "(other)");
	s->o = *o;
	s->rate_per_s = o->rate < 0 ? o->fps * LCM_SOURCE_RATE_SLACK : o->rate;
	for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
		s->owner[c] = -1;
	s->nslots = o->ring + 1;
	s->slot = calloc((size_t)s->nslots, sizeof(*s->slot));
	if (!s->slot)
		goto nomem;
	for (int i = 0; want_images && i < s->nslots; i++) {
		s->slot[i].depth_cap = pixels;
		s->slot[i].colour_cap = pixels * 3;
		s->slot[i].depth_buf = malloc(pixels * 2);
		s->slot[i].colour_buf = malloc(pixels * 3);
		if (!s->slot[i].depth_buf || !s->slot[i].colour_buf)
			goto nomem;
	}
	if (lcm_rx_url_supported(o->url)) {
		/* udpm: read the group ourselves, so that no channel name we
		 * do not want leaves a trace and a flood is refused per
		 * sender address before it is queued (lcm_rx.h) */
		struct lcm_rx_options ro = {
			.url = o->url,
			.channel = o->channel,
			.max_msg = CAMERA_MSG_MAX_SIZE,
			.frag_slots = FRAG_SLOTS,
			.peer_rate = s->rate_per_s * o->cameras,
			.peer_burst = LCM_SOURCE_RATE_BURST * o->cameras,
		};

		s->rx = lcm_rx_open(&ro, why, sizeof(why));
		if (!s->rx) {
			snprintf(err, errlen, "lcm source: %s", why);
			lcm_source_close(s);
			return NULL;
		}
		return s;
	}
	s->lcm = lcm_create(o->url[0] ? o->url : NULL);
	if (lcm_poll_usable(s->lcm, o->url[0] ? o->url : "(default)", why,
			    sizeof(why)) < 0) {
		snprintf(err, errlen, "lcm source: %s", why);
		lcm_source_close(s);
		return NULL;
	}
	s->sub = lcm_subscribe(s->lcm, o->channel, handler, s);
	if (!s->sub) {
		snprintf(err, errlen, "lcm source: cannot subscribe to '%s'",
			 o->channel);
		lcm_source_close(s);
		return NULL;
	}
	lcm_subscription_set_queue_capacity(s->sub, LCM_QUEUE);
	return s;
nomem:
	snprintf(err, errlen, "lcm source: out of memory for %d frame buffers",
		 o->ring + 1);
	lcm_source_close(s);
	return NULL;
}

int lcm_source_fileno(struct lcm_source *s)
{
	return s->rx ? lcm_rx_fileno(s->rx) : lcm_get_fileno(s->lcm);
}

int lcm_source_read(struct lcm_source *s, struct frame_buf *out)
{
	const struct frame_buf *in;
	size_t pixels;

	/* only what is readable now: poll(), never liblcm's select() */
	if (s->rx)
		lcm_rx_handle(s->rx, rx_handler, s, HANDLE_PER_READ);
	else
		lcm_poll_handle(s->lcm, HANDLE_PER_READ);
	if (!s->count)
		return 0;
	in = &s->slot[s->head];
	s->read_sender = s->slot_sender[s->head];
	s->head = (s->head + 1) % s->nslots;
	s->count--;
	pixels = (size_t)in->f.k.width * (size_t)in->f.k.height;
	out->f = in->f;
	out->f.depth = NULL;
	out->f.colour = NULL;
	if (in->f.depth) {
		if (!out->depth_buf || out->depth_cap < pixels)
			return -ENOSPC;
		memcpy(out->depth_buf, in->f.depth, pixels * 2);
		out->f.depth = out->depth_buf;
	}
	if (in->f.colour) {
		if (!out->colour_buf || out->colour_cap < pixels * 3)
			return -ENOSPC;
		memcpy(out->colour_buf, in->f.colour, pixels * 3);
		out->f.colour = out->colour_buf;
	}
	return 1;
}

void lcm_source_get_stats(const struct lcm_source *s,
			  struct lcm_source_stats *out)
{
	*out = s->st;
}

int lcm_source_clock_offset(const struct lcm_source *s, int camera,
			    int64_t *offset_us, int *samples)
{
	if (camera < 0 || camera >= MOCAP_MAX_CAMERAS)
		return -EINVAL;
	if (clock_offset_estimate(&s->off[camera], 1.0,
				  LCM_SOURCE_OFFSET_REJECT, offset_us) < 0)
		return -ENOENT;
	if (samples)
		*samples = clock_offset_samples(&s->off[camera]);
	return 0;
}

int64_t lcm_source_last_arrival(const struct lcm_source *s, int camera)
{
	if (camera < 0 || camera >= MOCAP_MAX_CAMERAS)
		return 0;
	return s->last_arrival[camera];
}

/* The provider. */

static int op_open(void **impl, const char *arg,
		   const struct source_options *opt, char *err, size_t errlen)
{
	struct lcm_source_options o;
	struct lcm_source *s;

	if (lcm_source_options_parse(&o, arg ? arg : "", err, errlen) < 0)
		return -EINVAL;
	/* "lcm" alone listens where this node publishes. */
	if (!o.url[0] && opt && opt->lcm_url && opt->lcm_url[0]) {
		if (strlen(opt->lcm_url) >= sizeof(o.url)) {
			snprintf(err, errlen, "lcm source: URL of %zu bytes, "
				 "expected < %zu", strlen(opt->lcm_url),
				 sizeof(o.url));
			return -EINVAL;
		}
		snprintf(o.url, sizeof(o.url), "%s", opt->lcm_url);
	}
	s = lcm_source_open(&o, !opt || opt->want_images, err, errlen);
	if (!s)
		return -EINVAL;
	*impl = s;
	return 0;
}

static void op_close(void *impl)
{
	lcm_source_close(impl);
}

static int op_ncameras(void *impl)
{
	return ((struct lcm_source *)impl)->o.cameras;
}

static int64_t op_period(void *impl)
{
	return (int64_t)(1e6 / ((struct lcm_source *)impl)->o.fps + 0.5);
}

static int op_fd(void *impl)
{
	return lcm_source_fileno(impl);
}

static int64_t op_next_due(void *impl)
{
	return ((struct lcm_source *)impl)->count ? 0 : -1;
}

static int op_read(void *impl, struct frame_buf *out)
{
	int rc = lcm_source_read(impl, out);

	/* a frame too big for the caller is a drop, not an end of stream */
	if (rc == -ENOSPC) {
		struct lcm_source *s = impl;

		drop(s, s->read_sender, out->f.camera, LCM_DROP_MALFORMED,
		     "images larger than the reader's buffers");
		return 0;
	}
	return rc;
}

static int64_t op_malformed(void *impl)
{
	return ((struct lcm_source *)impl)->st.dropped;
}

static const char *op_error(void *impl)
{
	return ((struct lcm_source *)impl)->err;
}

static int op_camera_status(void *impl, int camera,
			    struct source_camera_status *out)
{
	struct lcm_source *s = impl;
	int64_t off;
	int n;

	if (lcm_source_clock_offset(s, camera, &off, &n) == 0) {
		out->have_offset = 1;
		out->clock_offset_us = off;
	}
	for (int r = 0; r < LCM_DROP_NREASONS; r++)
		out->dropped += s->st.drops[camera][r];
	return 0;
}

/* What our udpm receiver refused before any frame was decoded (lcm_rx.h):
 * one more line in the sender list, "(udpm)". */
static int rx_status(const struct lcm_source *s,
		     struct source_sender_status *out)
{
	struct lcm_rx_stats rs;

	if (!s->rx)
		return -ENOENT;
	lcm_rx_get_stats(s->rx, &rs);
	if (!rs.datagrams)
		return -ENOENT;
	snprintf(out->name, sizeof(out->name), "(udpm)");
	out->received = rs.datagrams;
	out->accepted = rs.delivered;
	out->dropped = rs.other + rs.over_budget + rs.bad + rs.lost;
	snprintf(out->why, sizeof(out->why), "other channel %lld, over a "
		 "sender's budget %lld, not LCM %lld, fragments lost %lld",
		 (long long)rs.other, (long long)rs.over_budget,
		 (long long)rs.bad, (long long)rs.lost);
	return 0;
}

static int op_sender_status(void *impl, int i,
			    struct source_sender_status *out)
{
	const struct lcm_source *s = impl;
	const struct lcm_sender_stats *ss;
	size_t used = 0;
	/* the "(other)" bucket follows the named ones once it has traffic */
	const int other = s->st.nsenders == LCM_SOURCE_MAX_SENDERS &&
			  s->st.sender[LCM_SOURCE_MAX_SENDERS].received;

	if (i == s->st.nsenders + other)
		return rx_status(s, out);
	if (i < 0 || i > s->st.nsenders || (i == s->st.nsenders && !other))
		return -ENOENT;
	ss = &s->st.sender[i == s->st.nsenders ? LCM_SOURCE_MAX_SENDERS : i];
	snprintf(out->name, sizeof(out->name), "%s", ss->channel);
	out->received = ss->received;
	out->accepted = ss->accepted;
	out->dropped = ss->dropped;
	for (int r = 0; r < LCM_DROP_NREASONS && used < sizeof(out->why); r++)
		if (ss->drops[r])
			used += (size_t)snprintf(out->why + used,
						 sizeof(out->why) - used,
						 "%s%s %lld", used ? ", " : "",
						 reason_names[r],
						 (long long)ss->drops[r]);
	return 0;
}

const struct source_ops lcm_source_ops = {
	.scheme = "lcm",
	.open = op_open,
	.close = op_close,
	.ncameras = op_ncameras,
	.period_us = op_period,
	.fd = op_fd,
	.next_due = op_next_due,
	.read = op_read,
	.malformed = op_malformed,
	.error = op_error,
	.camera_status = op_camera_status,
	.sender_status = op_sender_status,
};
