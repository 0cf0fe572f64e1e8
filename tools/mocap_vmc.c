/*
 * mocap-vmc - mocapd's poses (MOCAP_POSE) as the VMC protocol over OSC/UDP,
 * for VMC receivers: Unity's EVMC4U, VSeeFace, Warudo, Blender's VMC
 * add-ons, examples/godot (docs/lcm.md, "VMC").
 *
 * usage: mocap-vmc [--lcm-url URL] [--to HOST:PORT] [--duration S]
 *                  [--quiet] [--help]
 * --to defaults to 127.0.0.1:39539 (the VMC receivers' usual port). One
 * OSC bundle per MOCAP_POSE message, so at the fused rate. A separate
 * process, not a role of mocapd: any machine that hears the LCM stream
 * can run it next to the engine, one per receiver, and nothing it does
 * (a receiver's host that does not resolve, a full socket) can touch
 * capture. Malformed MOCAP_POSE messages are dropped and counted, the
 * first few logged. On SIGINT/SIGTERM or after --duration it prints
 * "mocap-vmc: N bundles sent, N malformed dropped, N send errors".
 * Exit 0; 1 on a runtime error; 2 on a bad argument.
 */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "daemon/vmc_out.h"
#include "drivers/lcm_poll.h"
#include "drivers/pose_msg.h"

static volatile sig_atomic_t g_stop;

struct relay {
	char host[256];
	int port;
	struct vmc_out *vmc;
	int failed;
	int quiet;
	long logged;
	long early;	/* malformed before the first good pose */
	char err[256];
};

static void on_signal(int sig)
{
	(void)sig;
	g_stop = 1;
}

static double mono_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void on_pose(const lcm_recv_buf_t *rbuf, const char *channel,
		    void *user)
{
	struct relay *r = user;
	char why[192];
	int rc;

	(void)channel;
	if (!r->vmc) {
		/* the first good pose says the layout */
		struct body_pose p;

		if (pose_msg_decode(rbuf->data, rbuf->data_size, &p, why,
				    sizeof(why)) < 0) {
			r->early++;
			if (r->logged++ < 5)
				fprintf(stderr, "mocap-vmc: MOCAP_POSE "
					"dropped: %s\n", why);
			return;
		}
		r->vmc = vmc_out_open(r->host, r->port, p.layout, r->err,
				      sizeof(r->err));
		if (!r->vmc) {
			r->failed = 1;
			g_stop = 1;
			return;
		}
		if (!r->quiet)
			fprintf(stderr, "mocap-vmc: sending layout %d poses "
				"to %s:%d\n", p.layout, r->host, r->port);
	}
	rc = vmc_out_handle(r->vmc, rbuf->data, rbuf->data_size, why,
			    sizeof(why));
	if (rc == -EBADMSG && r->logged++ < 5)
		fprintf(stderr, "mocap-vmc: MOCAP_POSE dropped: %s\n", why);
	else if (rc < 0 && rc != -EBADMSG && r->logged++ < 5)
		fprintf(stderr, "mocap-vmc: send to %s:%d: %s\n", r->host,
			r->port, strerror(-rc));
}

static void usage(FILE *f)
{
	fprintf(f, "usage: mocap-vmc [--lcm-url URL] [--to HOST:PORT] "
		"[--duration S] [--quiet] [--help]\n");
}

int main(int argc, char **argv)
{
	const char *url = "udpm://239.255.76.67:7667?ttl=0";
	const char *to = "127.0.0.1:39539";
	double duration = 0, t0;
	struct relay r;
	lcm_t *lcm;
	struct sigaction sa;
	const char *colon;
	char *end;
	long port;

	memset(&r, 0, sizeof(r));
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];

		if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
			usage(stdout);
			return 0;
		} else if (!strcmp(a, "--quiet")) {
			r.quiet = 1;
		} else if (i + 1 < argc && !strcmp(a, "--lcm-url")) {
			url = argv[++i];
		} else if (i + 1 < argc && !strcmp(a, "--to")) {
			to = argv[++i];
		} else if (i + 1 < argc && !strcmp(a, "--duration")) {
			duration = strtod(argv[++i], &end);
			if (*end || !(duration > 0)) {
				fprintf(stderr, "mocap-vmc: --duration '%s': "
					"expected seconds > 0\n", argv[i]);
				return 2;
			}
		} else {
			fprintf(stderr, "mocap-vmc: unexpected argument '%s'\n",
				a);
			usage(stderr);
			return 2;
		}
	}
	colon = strrchr(to, ':');
	port = colon ? strtol(colon + 1, &end, 10) : 0;
	if (!colon || colon == to || (size_t)(colon - to) >= sizeof(r.host) ||
	    *end || port < 1 || port > 65535) {
		fprintf(stderr, "mocap-vmc: --to '%s': expected HOST:PORT, "
			"port 1..65535\n", to);
		return 2;
	}
	memcpy(r.host, to, (size_t)(colon - to));
	r.port = (int)port;
	{
		/* the host must resolve now, not at the first pose */
		struct vmc_out *probe = vmc_out_open(r.host, r.port, 20, r.err,
						     sizeof(r.err));

		if (!probe) {
			fprintf(stderr, "mocap-vmc: --to '%s': %s\n", to, r.err);
			return 2;
		}
		vmc_out_close(probe);
	}
	lcm = lcm_create(url);
	if (lcm_poll_usable(lcm, url, r.err, sizeof(r.err)) < 0) {
		fprintf(stderr, "mocap-vmc: %s\n", r.err);
		if (lcm)
			lcm_destroy(lcm);
		return 1;
	}
	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = on_signal;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	lcm_subscribe(lcm, "MOCAP_POSE", on_pose, &r);
	t0 = mono_s();
	while (!g_stop) {
		struct pollfd pfd = { .fd = lcm_get_fileno(lcm), .events = POLLIN };
		int ms = 200;

		if (duration > 0) {
			double left = duration - (mono_s() - t0);

			if (left <= 0)
				break;
			ms = left < 0.2 ? (int)(left * 1000) + 1 : 200;
		}
		if (poll(&pfd, 1, ms) > 0 && (pfd.revents & POLLIN) &&
		    lcm_poll_handle(lcm, 64) < 0) {
			fprintf(stderr, "mocap-vmc: lcm: receive failed\n");
			r.failed = 1;
			break;
		}
	}
	if (r.failed && r.err[0])
		fprintf(stderr, "mocap-vmc: %s\n", r.err);
	fprintf(stderr, "mocap-vmc: %lld bundles sent, %lld malformed dropped, "
		"%lld send errors\n",
		(long long)(r.vmc ? vmc_out_sent(r.vmc) : 0),
		(long long)((r.vmc ? vmc_out_malformed(r.vmc) : 0) + r.early),
		(long long)(r.vmc ? vmc_out_errors(r.vmc) : 0));
	vmc_out_close(r.vmc);
	lcm_destroy(lcm);
	return r.failed;
}
