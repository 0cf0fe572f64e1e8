/*
 * mocap-watch - an independent LCM subscriber: what arrives on
 * MOCAP_SKELETON (rate, latency, continuity, one skeleton).
 *
 * usage: mocap-watch [--lcm-url URL] [--duration S] [--count N] [--quiet]
 *        [--channel NAME] [--summary] [--help]
 * Prints a summary at the end; with --summary a machine-readable line
 *   summary received=N rate_hz=R frame_gaps=G nonmonotonic=M nonfinite=F
 *           malformed=B latency_ms_p50=L latency_ms_max=X first_frame=A
 *           last_frame=Z
 * Exits 0 if at least one valid skeleton arrived (or with --help), 1
 * otherwise, 2 on a bad argument.
 */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "drivers/camera_msg.h"
#include "util/num.h"

#define MAX_LAT 100000

struct watch {
	long received, malformed, gaps, nonmono, nonfinite;
	int64_t first_frame, last_frame, last_utime;
	int64_t t_first, t_last;	/* arrival, µs realtime */
	double *lat;			/* ms, one per message */
	long nlat;
	struct skeleton sample;
	float score[SKELETON_MAX_JOINTS];
	int8_t src[SKELETON_MAX_JOINTS];
	int have_sample;
	int quiet;
};

static int64_t now_us(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void on_skeleton(const lcm_recv_buf_t *rbuf, const char *channel,
			void *user)
{
	struct watch *w = user;
	struct skeleton s;
	float score[SKELETON_MAX_JOINTS];
	int8_t src[SKELETON_MAX_JOINTS];
	int64_t utime, frame, t = now_us();
	int camera;
	char why[160];

	if (skeleton_msg_decode(rbuf->data, rbuf->data_size, &s, &utime,
				&frame, &camera, score, src, why,
				sizeof(why)) < 0) {
		w->malformed++;
		if (!w->quiet)
			fprintf(stderr, "mocap-watch: %s: dropped: %s\n",
				channel, why);
		return;
	}
	for (int j = 0; j < s.layout; j++)
		if (!isfinite(s.joint[j].pos[0]) ||
		    !isfinite(s.joint[j].pos[1]) ||
		    !isfinite(s.joint[j].pos[2]))
			w->nonfinite++;
	if (w->received) {
		if (frame != w->last_frame + 1)
			w->gaps++;
		if (utime <= w->last_utime)
			w->nonmono++;
	} else {
		w->first_frame = frame;
		w->t_first = t;
	}
	w->last_frame = frame;
	w->last_utime = utime;
	w->t_last = t;
	if (w->nlat < MAX_LAT)
		w->lat[w->nlat++] = (double)(t - utime) / 1000.0;
	w->received++;
	if (w->received == 30 || !w->have_sample) {
		w->sample = s;
		memcpy(w->score, score, sizeof(score));
		memcpy(w->src, src, sizeof(src));
		w->have_sample = 1;
	}
}

static void usage(FILE *f)
{
	fprintf(f,
		"usage: mocap-watch [options]\n"
		"  -u, --lcm-url URL   LCM provider URL (default: LCM's)\n"
		"  -t, --duration S    listen this long (default 10 s)\n"
		"  -c, --count N       stop after N skeletons (0: no limit)\n"
		"  -C, --channel NAME  the channel (default MOCAP_SKELETON)\n"
		"  -q, --quiet         no skeleton printed\n"
		"  -s, --summary       a machine-readable summary line\n"
		"  -h, --help\n"
		"Exits 0 when a valid skeleton arrived, 1 otherwise, 2 on a bad "
		"argument.\n");
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
	static const struct option longopts[] = {
		{ "lcm-url", required_argument, NULL, 'u' },
		{ "duration", required_argument, NULL, 't' },
		{ "count", required_argument, NULL, 'c' },
		{ "channel", required_argument, NULL, 'C' },
		{ "quiet", no_argument, NULL, 'q' },
		{ "summary", no_argument, NULL, 's' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	const char *url = NULL, *channel = "MOCAP_SKELETON";
	double duration = 10.0;
	long count = 0;
	int summary = 0, ch;
	struct watch w = { 0 };
	lcm_t *lcm;
	int64_t end;

	while ((ch = getopt_long(argc, argv, "u:t:c:C:qsh", longopts, NULL)) !=
	       -1) {
		int64_t v;

		switch (ch) {
		case 'u': url = optarg; break;
		case 't':
			if (num_double(optarg, 0.001, 1e6, &duration) < 0) {
				fprintf(stderr, "mocap-watch: --duration '%s': "
					"expected seconds > 0\n", optarg);
				return 2;
			}
			break;
		case 'c':
			if (num_int(optarg, 0, INT32_MAX, &v) < 0) {
				fprintf(stderr, "mocap-watch: --count '%s': "
					"expected a count >= 0\n", optarg);
				return 2;
			}
			count = (long)v;
			break;
		case 'C': channel = optarg; break;
		case 'q': w.quiet = 1; break;
		case 's': summary = 1; break;
		case 'h':
			usage(stdout);
			return 0;
		default:
			usage(stderr);
			return 2;
		}
	}
	w.lat = calloc(MAX_LAT, sizeof(double));
	lcm = lcm_create(url);
	if (!lcm || !w.lat) {
		fprintf(stderr, "mocap-watch: cannot open LCM '%s'\n",
			url ? url : "(default)");
		return 1;
	}
	lcm_subscribe(lcm, channel, on_skeleton, &w);
	if (!w.quiet)
		printf("mocap-watch: listening on %s for %.1f s\n", channel,
		       duration);
	end = now_us() + (int64_t)(duration * 1e6);
	while (now_us() < end && (!count || w.received < count)) {
		struct pollfd pfd = { lcm_get_fileno(lcm), POLLIN, 0 };
		int ms = (int)((end - now_us()) / 1000);

		if (poll(&pfd, 1, ms > 200 ? 200 : (ms > 0 ? ms : 0)) > 0)
			lcm_handle(lcm);
	}
	double rate = 0.0, p50 = 0.0;
	if (w.received > 1 && w.t_last > w.t_first)
		rate = (double)(w.received - 1) * 1e6 /
		       (double)(w.t_last - w.t_first);
	if (w.nlat) {
		qsort(w.lat, (size_t)w.nlat, sizeof(double), cmp_double);
		p50 = w.lat[w.nlat / 2];
	}
	if (!w.quiet) {
		printf("received %ld skeletons at %.1f Hz, frames %lld..%lld, "
		       "%ld gaps, latency capture->here median %.2f ms\n",
		       w.received, rate, (long long)w.first_frame,
		       (long long)w.last_frame, w.gaps, p50);
		if (w.have_sample) {
			const struct skeleton_layout *lay =
				skeleton_layout_get(w.sample.layout);
			printf("one unified skeleton (world frame, metres):\n");
			for (int j = 0; lay && j < lay->njoints; j++)
				printf("  %-15s %7.3f %7.3f %7.3f  state %d  "
				       "camera %2d  score %.2f\n",
				       lay->joint_names[j],
				       (double)w.sample.joint[j].pos[0],
				       (double)w.sample.joint[j].pos[1],
				       (double)w.sample.joint[j].pos[2],
				       w.sample.joint[j].state, w.src[j],
				       (double)w.score[j]);
		}
	}
	if (summary)
		printf("summary received=%ld rate_hz=%.2f frame_gaps=%ld "
		       "nonmonotonic=%ld nonfinite=%ld malformed=%ld "
		       "latency_ms_p50=%.3f latency_ms_max=%.3f first_frame=%lld "
		       "last_frame=%lld\n",
		       w.received, rate, w.gaps, w.nonmono, w.nonfinite,
		       w.malformed, p50, w.nlat ? w.lat[w.nlat - 1] : 0.0,
		       (long long)w.first_frame,
		       (long long)w.last_frame);
	lcm_destroy(lcm);
	free(w.lat);
	return w.received > 0 ? 0 : 1;
}
