/*
 * mocap-web - the box seen in a browser: subscribes to mocapd's LCM
 * channels (MOCAP_SKELETON, MOCAP_STATUS, MOCAP_CALIBRATION,
 * MOCAP_TRIGGER) and serves a page (web/page/, plain canvas, no build
 * step, nothing from the internet) that draws the unified skeleton in 3D
 * coloured by source camera, the cameras and their fields of view where
 * the calibration puts them, each camera's state, fps, drops and
 * residual, and the take. Texts are pushed over a WebSocket (subprotocol
 * "mocap", path /ws) at the rate skeletons arrive.
 *
 * usage: mocap-web [--config FILE] [--listen ADDR] [--port N]
 *                  [--lcm-url URL] [--root DIR] [--check-config] [--help]
 *
 * Read-only unless [web] controls = yes (web/webconf.h); controls beyond
 * loopback need the configured token; requests go out as MOCAP_TRIGGER
 * requests, signed with [web] command_key_file when mocapd wants that.
 * One thread: libwebsockets' loop, LCM's fd adopted into it.
 *
 * Why C and libwebsockets (Debian's libwebsockets-dev 4.1.6): the box's
 * other long-running processes are C with one poll loop and memory fixed
 * at start; lws is such a loop (HTTP/1.1 files, WebSocket framing, header
 * limits, ping/pong) in one small shared library, and our part keeps one
 * text per kind and per client only what was last sent, so RSS stays
 * flat whatever the clients do (docs/web.md).
 *
 * Exit 0 on SIGTERM/SIGINT, 1 on a runtime error (cannot bind, no LCM),
 * 2 on a bad argument or configuration.
 */
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <libwebsockets.h>
#include <lcm/lcm.h>

#include "daemon/cmdauth.h"
#include "model/skeleton.h"
#include "mocap_trigger_t.h"
#include "web/webconf.h"
#include "web/webmsg.h"
#include "web/webstate.h"

#if LWS_PRE > WEBSTATE_PRE
#error "webstate's headroom is smaller than libwebsockets' LWS_PRE"
#endif

static volatile sig_atomic_t g_stop;

#define REPLY_MAX 768
#define HELLO_MAX 4096
#define URI_MAX 1024
#define BAD_MAX 10	/* refused messages before a client is closed */

struct client {
	uint64_t sent[WEBSTATE_NKINDS + 1];	/* + the server heartbeat */
	int established, hello, loopback, bad, closing;
	char peer[64];
	char rx[WEBMSG_MAX];
	size_t rxlen;
	int rx_over, rx_binary;
	char reply[WEBSTATE_PRE + REPLY_MAX];
	size_t replylen;
};

struct app {
	struct webconf conf;
	struct webstate *ws;
	lcm_t *lcm;
	struct lws_context *ctx;
	const struct lws_protocols *proto_ws;
	lws_sorted_usec_list_t sul;
	int nclients;
	long clients_refused, msgs_refused, tokens_refused, lcm_msgs;
	int64_t lcm_last_us;
	char hello[WEBSTATE_PRE + HELLO_MAX];
	size_t hello_len;
	char beat[WEBSTATE_PRE + 512];	/* "sv": the server's own state */
	size_t beat_len;
	uint64_t beat_seq;
};

static void on_signal(int sig)
{
	(void)sig;
	g_stop = 1;
}

static int64_t mono_us(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int64_t real_us(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* The first text: access and the skeleton layouts' bones. */
static void make_hello(struct app *a)
{
	char *p = a->hello + WEBSTATE_PRE;
	size_t n = 0, cap = HELLO_MAX;

	n += (size_t)snprintf(p + n, cap - n,
			      "{\"t\":\"hello\",\"version\":1,\"controls\":%s,"
			      "\"token\":%s,\"bones\":{",
			      a->conf.controls ? "true" : "false",
			      a->conf.token[0] ? "true" : "false");
	for (int l = 0; l < 2; l++) {
		const struct skeleton_layout *lay =
			skeleton_layout_get(l ? 25 : 20);

		n += (size_t)snprintf(p + n, cap - n, "%s\"%d\":[", l ? "," : "",
				      lay->njoints);
		for (int b = 0; b < lay->nbones && n < cap; b++)
			n += (size_t)snprintf(p + n, cap - n, "%s[%d,%d]",
					      b ? "," : "", lay->bones[b].parent,
					      lay->bones[b].child);
		n += (size_t)snprintf(p + n, cap - n, "]");
	}
	n += (size_t)snprintf(p + n, cap - n, "}}");
	a->hello_len = n < cap ? n : 0;
}

static void make_beat(struct app *a, int64_t now)
{
	char *p = a->beat + WEBSTATE_PRE;
	double age = a->lcm_last_us ? (double)(now - a->lcm_last_us) / 1e6 : -1;
	int n = snprintf(p, 480, "{\"t\":\"sv\",\"clients\":%d,\"lcm_age_s\":"
			 "%.1f,\"lcm_msgs\":%ld,\"malformed\":%ld,"
			 "\"refused\":%ld}", a->nclients, age, a->lcm_msgs,
			 webstate_malformed(a->ws, WEBSTATE_SKELETON) +
			 webstate_malformed(a->ws, WEBSTATE_STATUS) +
			 webstate_malformed(a->ws, WEBSTATE_CALIBRATION) +
			 webstate_malformed(a->ws, WEBSTATE_TAKE),
			 a->msgs_refused);

	a->beat_len = n > 0 && n < 480 ? (size_t)n : 0;
	a->beat_seq++;
}

static void on_lcm(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
	struct app *a = user;
	int64_t now = mono_us();
	int mask = webstate_on(a->ws, channel, rb->data, rb->data_size, now);

	a->lcm_msgs++;
	a->lcm_last_us = now;
	if (mask > 0)
		lws_callback_on_writable_all_protocol(a->ctx, a->proto_ws);
}

static void tick(lws_sorted_usec_list_t *sul)
{
	struct app *a = lws_container_of(sul, struct app, sul);
	int64_t now = mono_us();

	if (g_stop) {
		lws_cancel_service(a->ctx);
		return;
	}
	webstate_tick(a->ws, now);
	make_beat(a, now);
	lws_callback_on_writable_all_protocol(a->ctx, a->proto_ws);
	lws_sul_schedule(a->ctx, 0, &a->sul, tick, 1000 * LWS_US_PER_MS);
}

static void reply(struct client *c, int ok, const char *what)
{
	char esc[6 * 200 + 3];

	if (webstate_json_string(what, strlen(what), esc, sizeof(esc)) < 0)
		snprintf(esc, sizeof(esc), "\"(reason too long)\"");
	c->replylen = (size_t)snprintf(c->reply + WEBSTATE_PRE, REPLY_MAX,
				       "{\"t\":\"reply\",\"ok\":%s,\"%s\":%s}",
				       ok ? "true" : "false",
				       ok ? "done" : "error", esc);
	if (c->replylen >= REPLY_MAX)
		c->replylen = REPLY_MAX - 1;
}

static int request_take(struct app *a, int action, char *why, size_t n)
{
	mocap_trigger_t req;
	uint8_t buf[128];
	int len;

	memset(&req, 0, sizeof(req));
	req.utime = real_us();
	req.kind = MOCAP_TRIGGER_T_KIND_REQUEST;
	req.source = MOCAP_TRIGGER_T_SOURCE_LCM;
	req.action = (int8_t)action;
	req.counter = req.utime;	/* grows: mocapd refuses replays */
	if (a->conf.command_key.set && cmdauth_sign(&a->conf.command_key,
						    &req) < 0) {
		snprintf(why, n, "cannot sign the request (libsodium)");
		return -EIO;
	}
	len = mocap_trigger_t_encode(buf, 0, (int)sizeof(buf), &req);
	if (len < 0 || lcm_publish(a->lcm, "MOCAP_TRIGGER", buf,
				   (unsigned)len) < 0) {
		snprintf(why, n, "cannot publish on MOCAP_TRIGGER");
		return -EIO;
	}
	return 0;
}

/* A whole message from a client: parsed, allowed or refused, answered. */
static void on_message(struct app *a, struct lws *wsi, struct client *c)
{
	struct webmsg m;
	char why[256];
	int rc;

	if (c->rx_binary) {
		snprintf(why, sizeof(why), "refused: binary message (expected "
			 "a JSON text)");
		rc = -EINVAL;
	} else if (c->rx_over) {
		snprintf(why, sizeof(why), "refused: message longer than %d "
			 "bytes", WEBMSG_MAX);
		rc = -EINVAL;
	} else {
		rc = webmsg_parse(c->rx, c->rxlen, &m, why, sizeof(why));
		if (rc == 0)
			rc = webmsg_allow(&m, a->conf.controls, a->conf.token,
					  c->loopback, why, sizeof(why));
		if (rc == -EPERM && m.has_token)
			a->tokens_refused++;
	}
	if (rc == 0 && m.cmd == WEBMSG_HELLO) {
		c->hello = 1;
		return;
	}
	if (rc == 0) {
		rc = request_take(a, m.cmd == WEBMSG_START ?
				  MOCAP_TRIGGER_T_ACTION_START :
				  MOCAP_TRIGGER_T_ACTION_STOP, why, sizeof(why));
		if (rc == 0) {
			lwsl_user("%s: take %s requested\n", c->peer,
				  m.cmd == WEBMSG_START ? "start" : "stop");
			reply(c, 1, m.cmd == WEBMSG_START ? "start requested" :
			      "stop requested");
			return;
		}
	}
	a->msgs_refused++;
	c->bad++;
	/* rate-limited by the client's own count: it is closed at BAD_MAX */
	if (c->bad <= 3)
		lwsl_warn("%s: %s\n", c->peer, why);
	reply(c, 0, why);
	if (c->bad >= BAD_MAX)
		c->closing = 1;
	(void)wsi;
}

static int send_text(struct lws *wsi, char *text, size_t len)
{
	if (!len)
		return 0;
	return lws_write(wsi, (unsigned char *)text, len, LWS_WRITE_TEXT) <
			       (int)len ? -1 : 0;
}

/* Host part of an Origin (scheme://host[:port]) equals the Host header. */
static int same_origin(struct lws *wsi)
{
	char origin[256], host[256];
	const char *o;

	if (lws_hdr_copy(wsi, origin, sizeof(origin), WSI_TOKEN_ORIGIN) <= 0)
		return 1;	/* not a browser: nothing to check */
	if (lws_hdr_copy(wsi, host, sizeof(host), WSI_TOKEN_HOST) <= 0)
		return 0;
	o = strstr(origin, "://");
	o = o ? o + 3 : origin;
	return !strcmp(o, host);
}

static int cb_ws(struct lws *wsi, enum lws_callback_reasons reason,
		 void *user, void *in, size_t len)
{
	struct app *a = lws_context_user(lws_get_context(wsi));
	struct client *c = user;

	switch (reason) {
	case LWS_CALLBACK_FILTER_PROTOCOL_CONNECTION:
		if (a->nclients >= a->conf.max_clients) {
			a->clients_refused++;
			lwsl_warn("WebSocket refused: %d clients already "
				  "(max_clients)\n", a->nclients);
			lws_return_http_status(wsi, HTTP_STATUS_SERVICE_UNAVAILABLE,
					       "too many viewers (max_clients)");
			return 1;
		}
		if (!same_origin(wsi)) {
			a->clients_refused++;
			lwsl_warn("WebSocket refused: Origin is not this "
				  "server (cross-site)\n");
			lws_return_http_status(wsi, HTTP_STATUS_FORBIDDEN,
					       "Origin is not this server");
			return 1;
		}
		return 0;
	case LWS_CALLBACK_ESTABLISHED:
		memset(c, 0, sizeof(*c));
		lws_get_peer_simple(wsi, c->peer, sizeof(c->peer));
		c->loopback = webconf_is_loopback(c->peer);
		c->established = 1;
		c->hello = 1;
		a->nclients++;
		lws_callback_on_writable(wsi);
		return 0;
	case LWS_CALLBACK_CLOSED:
		/* only what ESTABLISHED counted (lws zeroes a session's data) */
		if (c && c->established) {
			c->established = 0;
			a->nclients--;
		}
		return 0;
	case LWS_CALLBACK_RECEIVE:
		if (lws_is_first_fragment(wsi)) {
			c->rxlen = 0;
			c->rx_over = 0;
			c->rx_binary = lws_frame_is_binary(wsi);
		}
		if (c->rxlen + len > sizeof(c->rx))
			c->rx_over = 1;
		else {
			memcpy(c->rx + c->rxlen, in, len);
			c->rxlen += len;
		}
		if (lws_is_final_fragment(wsi) &&
		    !lws_remaining_packet_payload(wsi)) {
			on_message(a, wsi, c);
			lws_callback_on_writable(wsi);
		}
		return 0;
	case LWS_CALLBACK_SERVER_WRITEABLE: {
		char *text;
		size_t n;
		int k;

		if (c->replylen) {
			n = c->replylen;
			c->replylen = 0;
			if (send_text(wsi, c->reply + WEBSTATE_PRE, n) < 0)
				return -1;
			if (c->closing) {
				static char r[] = "too many refused "
							"messages";

				lws_close_reason(wsi,
						 LWS_CLOSE_STATUS_POLICY_VIOLATION,
						 (unsigned char *)r,
						 sizeof(r) - 1);
				return -1;
			}
			lws_callback_on_writable(wsi);
			return 0;
		}
		if (c->hello) {
			c->hello = 0;
			memset(c->sent, 0, sizeof(c->sent));
			if (send_text(wsi, a->hello + WEBSTATE_PRE,
				      a->hello_len) < 0)
				return -1;
			lws_callback_on_writable(wsi);
			return 0;
		}
		/* the rarer texts first, the skeleton last: one per call */
		for (k = WEBSTATE_NKINDS - 1; k >= 0; k--) {
			uint64_t seq = webstate_text(a->ws, k, &text, &n);

			if (seq && seq != c->sent[k] && n)
				break;
		}
		if (k < 0) {
			if (a->beat_seq && a->beat_seq !=
			    c->sent[WEBSTATE_NKINDS]) {
				c->sent[WEBSTATE_NKINDS] = a->beat_seq;
				return send_text(wsi, a->beat + WEBSTATE_PRE,
						 a->beat_len);
			}
			return 0;
		}
		c->sent[k] = webstate_text(a->ws, k, &text, &n);
		if (send_text(wsi, text, n) < 0)
			return -1;
		lws_callback_on_writable(wsi);
		return 0;
	}
	default:
		return 0;
	}
}

/* Plain HTTP: the page's files (lws' mount), a long URI refused with
 * its reason (headers past max_http_header_data lws closes unanswered). */
static int cb_http(struct lws *wsi, enum lws_callback_reasons reason,
		   void *user, void *in, size_t len)
{
	if (reason == LWS_CALLBACK_FILTER_HTTP_CONNECTION && in &&
	    strlen(in) > URI_MAX) {
		lwsl_warn("HTTP request refused: URI of %zu bytes\n",
			  strlen(in));
		lws_return_http_status(wsi, HTTP_STATUS_REQ_URI_TOO_LONG,
				       "URI longer than 1024 bytes");
		return 1;
	}
	return lws_callback_http_dummy(wsi, reason, user, in, len);
}

/* LCM's fd inside lws' loop: readable means messages are queued. */
static int cb_lcm(struct lws *wsi, enum lws_callback_reasons reason,
		  void *user, void *in, size_t len)
{
	struct app *a = lws_context_user(lws_get_context(wsi));

	switch (reason) {
	case LWS_CALLBACK_RAW_RX_FILE:
		if (lcm_handle(a->lcm) < 0) {
			lwsl_err("LCM: lcm_handle failed\n");
			g_stop = 1;
			return -1;
		}
		return 0;
	case LWS_CALLBACK_RAW_CLOSE_FILE:
		if (!g_stop) {
			lwsl_err("LCM: its fd closed\n");
			g_stop = 1;
		}
		return 0;
	default:
		return 0;
	}
}

static const struct lws_protocols protocols[] = {
	{ "http", cb_http, 0, 0, 0, NULL, 0 },
	{ "mocap", cb_ws, sizeof(struct client), WEBMSG_MAX, 0, NULL, 0 },
	{ "lcm-fd", cb_lcm, 0, 0, 0, NULL, 0 },
	{ NULL, NULL, 0, 0, 0, NULL, 0 }
};

static void usage(FILE *f)
{
	fprintf(f,
		"usage: mocap-web [options]\n"
		"  -c, --config FILE   [web] settings (web/webconf.h)\n"
		"  -l, --listen ADDR   bind address (default 127.0.0.1)\n"
		"  -p, --port N        TCP port (default 8080)\n"
		"  -u, --lcm-url URL   LCM provider\n"
		"  -r, --root DIR      the page's files\n"
		"      --check-config  check the configuration and exit\n"
		"  -h, --help\n");
}

int main(int argc, char **argv)
{
	static const struct option longopts[] = {
		{ "config", required_argument, NULL, 'c' },
		{ "listen", required_argument, NULL, 'l' },
		{ "port", required_argument, NULL, 'p' },
		{ "lcm-url", required_argument, NULL, 'u' },
		{ "root", required_argument, NULL, 'r' },
		{ "check-config", no_argument, NULL, 'C' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	static struct app a;	/* static: the text buffers are large */
	struct { const char *key, *val; } over[8];
	int nover = 0, check_only = 0, ch;
	const char *path = NULL;
	char err[1200], why[200];
	struct lws_context_creation_info info;
	struct lws_http_mount mount;
	struct sigaction sa;
	lws_sock_file_fd_type fd;

	webconf_default(&a.conf, MOCAP_PREFIX);
	while ((ch = getopt_long(argc, argv, "c:l:p:u:r:h", longopts, NULL)) !=
	       -1) {
		switch (ch) {
		case 'c': path = optarg; break;
		case 'l': over[nover].key = "listen"; goto set;
		case 'p': over[nover].key = "port"; goto set;
		case 'u': over[nover].key = "lcm_url"; goto set;
		case 'r': over[nover].key = "root";
		set:
			over[nover++].val = optarg;
			break;
		case 'C': check_only = 1; break;
		case 'h': usage(stdout); return 0;
		default: usage(stderr); return 2;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "mocap-web: unexpected argument '%s'\n",
			argv[optind]);
		return 2;
	}
	if (path && webconf_load(path, &a.conf, err, sizeof(err)) < 0) {
		fprintf(stderr, "mocap-web: %s\n", err);
		return 2;
	}
	for (int i = 0; i < nover; i++)
		if (webconf_set(&a.conf, over[i].key, over[i].val, why,
				sizeof(why)) < 0) {
			fprintf(stderr, "mocap-web: --%s '%s': expected %s\n",
				over[i].key, over[i].val, why);
			return 2;
		}
	if (webconf_check(&a.conf, err, sizeof(err)) < 0) {
		fprintf(stderr, "mocap-web: %s\n", err);
		return 2;
	}
	if (check_only) {
		printf("mocap-web: configuration ok: http://%s:%d/, %s, "
		       "controls %s\n", a.conf.listen, a.conf.port,
		       a.conf.root, !a.conf.controls ? "off (read-only)" :
		       a.conf.token[0] ? "with token" : "on (loopback)");
		return 0;
	}

	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = on_signal;	/* no SA_RESTART: poll returns */
	sigaction(SIGTERM, &sa, NULL);
	sigaction(SIGINT, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);
	lws_set_log_level(LLL_ERR | LLL_WARN | LLL_USER, NULL);

	a.ws = webstate_create();
	a.lcm = lcm_create(a.conf.lcm_url);
	if (!a.ws || !a.lcm || lcm_get_fileno(a.lcm) < 0) {
		fprintf(stderr, "mocap-web: cannot open LCM at '%s'\n",
			a.conf.lcm_url);
		return 1;
	}
	/* exact channels: the handler table grows per channel heard only
	 * for what we subscribe */
	lcm_subscribe(a.lcm, "MOCAP_SKELETON", on_lcm, &a);
	lcm_subscribe(a.lcm, "MOCAP_STATUS", on_lcm, &a);
	lcm_subscribe(a.lcm, "MOCAP_CALIBRATION", on_lcm, &a);
	lcm_subscribe(a.lcm, "MOCAP_TRIGGER", on_lcm, &a);
	make_hello(&a);

	memset(&mount, 0, sizeof(mount));
	mount.mountpoint = "/";
	mount.mountpoint_len = 1;
	mount.origin = a.conf.root;
	mount.def = "index.html";
	mount.origin_protocol = LWSMPRO_FILE;
	mount.cache_max_age = 0;

	memset(&info, 0, sizeof(info));
	info.port = a.conf.port;
	info.iface = a.conf.listen;
	info.protocols = protocols;
	info.mounts = &mount;
	info.user = &a;
	/* a request's headers past 4 KB are refused, not stored */
	info.max_http_header_data = 4096;
	info.max_http_header_pool = 64;
	info.timeout_secs = 10;
	info.fd_limit_per_thread = (unsigned)a.conf.max_clients * 2 + 32;
	info.options = LWS_SERVER_OPTION_VALIDATE_UTF8 |
		       LWS_SERVER_OPTION_DISABLE_IPV6;
	if (strchr(a.conf.listen, ':'))
		info.options &= ~(uint64_t)LWS_SERVER_OPTION_DISABLE_IPV6;
	a.ctx = lws_create_context(&info);
	if (!a.ctx) {
		fprintf(stderr, "mocap-web: cannot serve on %s:%d (in use, or "
			"not an address of this machine?)\n", a.conf.listen,
			a.conf.port);
		return 1;
	}
	a.proto_ws = &protocols[1];
	fd.filefd = lcm_get_fileno(a.lcm);
	if (!lws_adopt_descriptor_vhost(lws_get_vhost_by_name(a.ctx,
							      "default"),
					LWS_ADOPT_RAW_FILE_DESC, fd, "lcm-fd",
					NULL)) {
		fprintf(stderr, "mocap-web: cannot watch LCM's fd\n");
		return 1;
	}
	lws_sul_schedule(a.ctx, 0, &a.sul, tick, 1000 * LWS_US_PER_MS);
	lwsl_user("mocap-web: serving %s on http://%s:%d/ (%s), LCM %s\n",
		  a.conf.root, a.conf.listen, a.conf.port,
		  !a.conf.controls ? "read-only" :
		  a.conf.token[0] ? "controls with token" :
		  "controls on loopback", a.conf.lcm_url);
	while (!g_stop)
		if (lws_service(a.ctx, 0) < 0)
			break;
	lwsl_user("mocap-web: stopped: %ld LCM messages, %ld malformed "
		  "dropped, %ld client messages refused (%ld tokens), %ld "
		  "connections refused\n", a.lcm_msgs,
		  webstate_malformed(a.ws, 0) + webstate_malformed(a.ws, 1) +
		  webstate_malformed(a.ws, 2) + webstate_malformed(a.ws, 3),
		  a.msgs_refused, a.tokens_refused, a.clients_refused);
	lws_context_destroy(a.ctx);
	lcm_destroy(a.lcm);
	webstate_destroy(a.ws);
	return 0;
}
