/* webstate.c - LCM messages as the page's JSON texts (webstate.h). */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../drivers/camera_msg.h"
#include "../drivers/status_msg.h"
#include "../model/skeleton.h"
#include "mocap_calibration_t.h"
#include "mocap_status_t.h"
#include "mocap_trigger_t.h"
#include "webstate.h"

struct text {
	char buf[WEBSTATE_PRE + WEBSTATE_TEXT_MAX];
	size_t len;
	uint64_t seq;
	int over;			/* rendering ran out of room */
};

struct webstate {
	struct text t[WEBSTATE_NKINDS];
	long malformed[WEBSTATE_NKINDS];
	int64_t calib_fused_us;		/* last fusion calibration heard */
	/* the take, as status and trigger events tell it */
	int take_state, take_number, have_take;
	char take_file[128];
	int64_t take_bytes, take_dropped;
	int64_t take_start_us, take_end_us;	/* monotonic, 0 unknown */
	int take_started_seen;		/* the START event was heard */
	int64_t status_us;		/* last status, monotonic */
};

struct webstate *webstate_create(void)
{
	struct webstate *w = calloc(1, sizeof(*w));

	if (!w)
		errno = ENOMEM;
	return w;
}

void webstate_destroy(struct webstate *w)
{
	free(w);
}

static void put(struct text *t, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));
static void put(struct text *t, const char *fmt, ...)
{
	char *p = t->buf + WEBSTATE_PRE + t->len;
	size_t room = WEBSTATE_TEXT_MAX - t->len;
	va_list ap;
	int n;

	if (t->over)
		return;
	va_start(ap, fmt);
	n = vsnprintf(p, room, fmt, ap);
	va_end(ap);
	if (n < 0 || (size_t)n >= room)
		t->over = 1;
	else
		t->len += (size_t)n;
}

/* A finite number, or null (JSON has no NaN). */
static void num(struct text *t, double v, int decimals)
{
	if (isfinite(v))
		put(t, "%.*f", decimals, v);
	else
		put(t, "null");
}

int webstate_json_string(const char *s, size_t n, char *out, size_t cap)
{
	size_t o = 0;

	if (cap < 3)
		return -1;
	out[o++] = '"';
	for (size_t i = 0; i < n && s[i]; i++) {
		unsigned char c = (unsigned char)s[i];

		if (c < 0x20 || c > 0x7e || c == '"' || c == '\\' || c == '<') {
			if (o + 6 + 2 > cap)
				return -1;
			snprintf(out + o, 7, "\\u%04x", c);
			o += 6;
		} else {
			if (o + 1 + 2 > cap)
				return -1;
			out[o++] = (char)c;
		}
	}
	out[o++] = '"';
	out[o] = '\0';
	return (int)o;
}

static void str(struct text *t, const char *s, size_t n)
{
	char tmp[6 * 130 + 3];

	if (n > 128)
		n = 128;
	if (webstate_json_string(s ? s : "", n, tmp, sizeof(tmp)) < 0)
		t->over = 1;
	else
		put(t, "%s", tmp);
}

static void begin(struct text *t)
{
	t->len = 0;
	t->over = 0;
}

/* A finished text gets a new sequence; one that overflowed keeps the old
 * text (cannot happen with these bounds, but never send half a text). */
static int finish(struct webstate *w, int kind, struct text *t)
{
	if (t->over) {
		w->malformed[kind]++;
		t->len = 0;
		return -EBADMSG;
	}
	t->seq++;
	return 1 << kind;
}

static int on_skeleton(struct webstate *w, const uint8_t *buf, size_t len)
{
	struct text *t = &w->t[WEBSTATE_SKELETON];
	struct skeleton s;
	float score[SKELETON_MAX_JOINTS];
	int8_t src[SKELETON_MAX_JOINTS];
	int64_t utime, frame;
	int camera;
	char why[160];

	if (skeleton_msg_decode(buf, len, &s, &utime, &frame, &camera, score,
				src, why, sizeof(why)) < 0) {
		w->malformed[WEBSTATE_SKELETON]++;
		return -EBADMSG;
	}
	begin(t);
	put(t, "{\"t\":\"sk\",\"f\":%lld,\"u\":%lld,\"l\":%d,\"j\":[",
	    (long long)frame, (long long)utime, s.layout);
	for (int j = 0; j < s.layout; j++) {
		const struct joint_sample *jt = &s.joint[j];

		put(t, "%s[", j ? "," : "");
		for (int k = 0; k < 3; k++) {
			num(t, jt->state ? jt->pos[k] : 0.0, 3);
			put(t, ",");
		}
		put(t, "%d,%d]", src[j], jt->state);
	}
	put(t, "]}");
	return finish(w, WEBSTATE_SKELETON, t);
}

static const char *const take_names[] = { "idle", "recording", "error" };

static int render_take(struct webstate *w, int64_t now)
{
	struct text *t = &w->t[WEBSTATE_TAKE];
	double length = -1;

	if (!w->have_take)
		return 0;
	if (w->take_start_us)
		length = (double)((w->take_end_us ? w->take_end_us : now) -
				  w->take_start_us) / 1e6;
	begin(t);
	put(t, "{\"t\":\"tk\",\"state\":");
	str(t, take_names[w->take_state], 16);
	put(t, ",\"n\":%d,\"file\":", w->take_number);
	str(t, w->take_file, sizeof(w->take_file));
	put(t, ",\"bytes\":%lld,\"dropped\":%lld,\"length_s\":",
	    (long long)w->take_bytes, (long long)w->take_dropped);
	num(t, length, 2);
	/* started before mocap-web heard it: the length is a lower bound */
	put(t, ",\"since_heard\":%s}", w->take_started_seen ? "false" : "true");
	return finish(w, WEBSTATE_TAKE, t);
}

static void take_moves(struct webstate *w, int state, int number, int64_t now,
		       int from_event)
{
	int was = w->have_take && w->take_state == 1 &&
		  w->take_number == number;

	if (state == 1 && !was) {
		w->take_start_us = now;
		w->take_end_us = 0;
		w->take_started_seen = from_event;
		w->take_bytes = 0;
		w->take_dropped = 0;
		w->take_file[0] = '\0';
	} else if (state != 1 && w->have_take && w->take_state == 1) {
		w->take_end_us = now;
	}
	w->take_state = state;
	w->take_number = number;
	w->have_take = 1;
}

/* The generated status_t decoder trusts its strings' length fields (a
 * negative one crashes it: fuzz_webstate found that): drivers/status_msg.h
 * walks the bytes first. */
static int on_status(struct webstate *w, const uint8_t *buf, size_t len,
		     int64_t now)
{
	struct text *t = &w->t[WEBSTATE_STATUS];
	mocap_status_t m;
	const char *why;
	int rc;

	if (len > (size_t)INT32_MAX || status_msg_check(buf, len, &why) < 0) {
		w->malformed[WEBSTATE_STATUS]++;
		return -EBADMSG;
	}
	/* zeroed: cleanup frees only what decode set, also when it stopped
	 * half-way or left bytes over (its strings are allocated by then) */
	memset(&m, 0, sizeof(m));
	if (mocap_status_t_decode(buf, 0, (int)len, &m) != (int)len) {
		mocap_status_t_decode_cleanup(&m);
		w->malformed[WEBSTATE_STATUS]++;
		return -EBADMSG;
	}
	if (m.ncameras < 0 || m.ncameras > 8 || m.take_state < 0 ||
	    m.take_state > 2) {
		mocap_status_t_decode_cleanup(&m);
		w->malformed[WEBSTATE_STATUS]++;
		return -EBADMSG;
	}
	if (m.role == 1) {	/* a capture node's: fusion's tells the rig */
		mocap_status_t_decode_cleanup(&m);
		return 0;
	}
	w->status_us = now;
	begin(t);
	put(t, "{\"t\":\"st\",\"u\":%lld,\"framesets\":%lld,\"published\":%lld,"
	    "\"dropped\":%lld,\"malformed\":%lld,\"unfused\":%lld,\"p50\":",
	    (long long)m.utime, (long long)m.framesets, (long long)m.published,
	    (long long)m.dropped, (long long)m.malformed, (long long)m.unfused);
	num(t, m.fusion_p50_ms, 2);
	put(t, ",\"p99\":");
	num(t, m.fusion_p99_ms, 2);
	put(t, ",\"msg\":");
	str(t, m.message, 128);
	put(t, ",\"node\":");
	str(t, m.node, 32);
	put(t, ",\"cams\":[");
	for (int c = 0; c < m.ncameras; c++) {
		const mocap_camera_status_t *cs = &m.cameras[c];

		put(t, "%s{\"c\":%d,\"state\":%d,\"fps\":", c ? "," : "",
		    cs->camera, cs->state);
		num(t, cs->fps, 1);
		put(t, ",\"frames\":%lld,\"dropped\":%lld,\"tracker\":%d,"
		    "\"err\":", (long long)cs->frames, (long long)cs->dropped,
		    cs->tracker_state);
		str(t, cs->last_error, 128);
		put(t, "}");
	}
	put(t, "]}");
	take_moves(w, m.take_state, m.take_number, now, 0);
	snprintf(w->take_file, sizeof(w->take_file), "%s",
		 m.take_file ? m.take_file : "");
	w->take_bytes = m.take_bytes;
	w->take_dropped = m.take_dropped;
	mocap_status_t_decode_cleanup(&m);
	rc = finish(w, WEBSTATE_STATUS, t);
	if (rc < 0)
		return rc;
	return rc | render_take(w, now);
}

static int on_calibration(struct webstate *w, const uint8_t *buf, size_t len,
			  int64_t now)
{
	struct text *t = &w->t[WEBSTATE_CALIBRATION];
	mocap_calibration_t m;

	if (len > (size_t)INT32_MAX ||
	    mocap_calibration_t_decode(buf, 0, (int)len, &m) != (int)len ||
	    m.ncameras < 0 || m.ncameras > 8) {
		w->malformed[WEBSTATE_CALIBRATION]++;
		return -EBADMSG;
	}
	/* the simulator's truth only while fusion says nothing */
	if (m.source == MOCAP_CALIBRATION_T_SOURCE_TRUTH) {
		if (w->calib_fused_us && now - w->calib_fused_us < 3000000)
			return 0;
	} else {
		w->calib_fused_us = now;
	}
	begin(t);
	put(t, "{\"t\":\"ca\",\"source\":%d,\"reference\":%d,\"cams\":[",
	    m.source, m.reference);
	for (int c = 0; c < m.ncameras; c++) {
		const mocap_camera_pose_t *p = &m.cameras[c];

		put(t, "%s{\"c\":%d,\"valid\":%d,\"state\":%d,\"R\":[",
		    c ? "," : "", p->camera, p->valid, p->state);
		for (int k = 0; k < 9; k++) {
			put(t, k ? "," : "");
			num(t, p->rotation[k], 5);
		}
		put(t, "],\"T\":[");
		for (int k = 0; k < 3; k++) {
			put(t, k ? "," : "");
			num(t, p->translation[k], 4);
		}
		put(t, "],\"res\":");
		num(t, p->residual_m, 4);
		put(t, ",\"used\":%d}", p->joints_used);
	}
	put(t, "]}");
	return finish(w, WEBSTATE_CALIBRATION, t);
}

static int on_trigger(struct webstate *w, const uint8_t *buf, size_t len,
		      int64_t now)
{
	mocap_trigger_t m;

	if (len > (size_t)INT32_MAX ||
	    mocap_trigger_t_decode(buf, 0, (int)len, &m) != (int)len) {
		w->malformed[WEBSTATE_TAKE]++;
		return -EBADMSG;
	}
	if (m.kind != MOCAP_TRIGGER_T_KIND_EVENT)
		return 0;	/* a request: only mocapd's answer counts */
	if (m.action == MOCAP_TRIGGER_T_ACTION_START)
		take_moves(w, 1, m.take, now, 1);
	else if (m.action == MOCAP_TRIGGER_T_ACTION_STOP)
		take_moves(w, 0, m.take, now, 1);
	else
		return 0;
	return render_take(w, now);
}

int webstate_on(struct webstate *w, const char *channel, const uint8_t *buf,
		size_t len, int64_t now_us)
{
	if (!strcmp(channel, "MOCAP_SKELETON"))
		return on_skeleton(w, buf, len);
	if (!strcmp(channel, "MOCAP_STATUS"))
		return on_status(w, buf, len, now_us);
	if (!strcmp(channel, "MOCAP_CALIBRATION"))
		return on_calibration(w, buf, len, now_us);
	if (!strcmp(channel, "MOCAP_TRIGGER"))
		return on_trigger(w, buf, len, now_us);
	return -ENOENT;
}

int webstate_tick(struct webstate *w, int64_t now_us)
{
	if (!w->have_take || w->take_state != 1)
		return 0;
	return render_take(w, now_us);
}

uint64_t webstate_text(struct webstate *w, int kind, char **text,
		       size_t *len)
{
	struct text *t = &w->t[kind];

	*text = t->buf + WEBSTATE_PRE;
	*len = t->len;
	return t->seq;
}

long webstate_malformed(const struct webstate *w, int kind)
{
	return w->malformed[kind];
}
