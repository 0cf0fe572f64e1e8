/*
 * bench_tracker.c - the skeleton tracker's cost, and whether four cameras
 * at 30 Hz with tracker and fusion keep up on this machine.
 *
 * A depth-only recording first, held in memory: N framesets (default 150,
 * BENCH_TRACKER_FRAMES) of the simulator's four cameras at 640x480,
 * [sim] sensor_skeleton = no (a Kinect on Linux: depth and colour, no
 * skeleton), surface_detail = yes, the walk scenario; the simulator's
 * rendering is done before anything is timed and not counted.
 *
 *  1. tracker_step() per camera frame, one tracker per camera, every frame
 *     of the recording: thread CPU time (the tracker's own report) and
 *     wall time, median and p99, over all frames and over the frames in
 *     which it tracks; as shipped ([tracker] defaults: a 160-pixel working
 *     image, 400 fit points) and, measured in the same run, a naive
 *     variant: the same tracker with work_width = 320 and max_points =
 *     4000 (a working image twice as wide, ten times the points: what
 *     a straightforward fit at higher resolution costs). Ratios.
 *  2. Four cameras at 30 Hz through tracker + fusion (the loop's order, on
 *     one thread as in the daemon: each camera frame through the tracker,
 *     then fusion_step() on the frameset with the [fusion] keys of
 *     etc/mocapd.conf as shipped, face test on), the framesets fed at
 *     their 33.3 ms deadlines for 2 N framesets (the recording played
 *     twice): framesets per second achieved, per-frameset wall and CPU
 *     time (median, p99), deadlines missed, and whether it keeps up; the
 *     naive tracker the same way. Ratios.
 * Benchmarks print, they do not assert.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "daemon/conf.h"
#include "drivers/sim/sim.h"
#include "fusion/fusion.h"
#include "tracker/tracker.h"

#define NCAM 4
#define W 640
#define H 480
#define PERIOD_NS 33333333LL

static double now_ms(clockid_t clk)
{
	struct timespec ts;

	clock_gettime(clk, &ts);
	return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/* Median and p99 of v[0..n) (sorted in place). */
static void pct(double *v, int n, double *med, double *p99)
{
	*med = *p99 = 0;
	if (n <= 0)
		return;
	qsort(v, (size_t)n, sizeof(double), cmp);
	*med = v[n / 2];
	*p99 = v[(n * 99) / 100 < n ? (n * 99) / 100 : n - 1];
}

struct rec {
	int n;
	struct frameset *fs;	/* n framesets, images below */
	uint16_t *depth;	/* n * NCAM * W * H */
	uint8_t *colour;	/* n * NCAM * W * H * 3 */
	struct pose ext[NCAM];
};

static int record(struct rec *r, int n)
{
	struct sim_options o;
	struct skeleton truth;
	struct sim *s;
	char err[256], why[64];
	size_t px = (size_t)W * H;
	double t0 = now_ms(CLOCK_MONOTONIC);

	sim_options_default(&o);
	sim_options_set(&o, "sensor_skeleton", "no", why, sizeof(why));
	sim_options_set(&o, "surface_detail", "yes", why, sizeof(why));
	snprintf(o.face_image, sizeof(o.face_image), "%s/share/face.ppm",
		 getenv("BUILD") ? getenv("BUILD") : "build");
	s = sim_create(&o, err, sizeof(err));
	if (!s) {
		printf("sim: %s\n", err);
		return -1;
	}
	r->n = n;
	r->fs = calloc((size_t)n, sizeof(*r->fs));
	r->depth = malloc((size_t)n * NCAM * px * 2);
	r->colour = malloc((size_t)n * NCAM * px * 3);
	if (!r->fs || !r->depth || !r->colour) {
		printf("out of memory for %d framesets\n", n);
		return -1;
	}
	for (int c = 0; c < NCAM; c++)
		sim_extrinsics(s, c, &r->ext[c]);
	for (int i = 0; i < n; i++) {
		struct frameset *fs = &r->fs[i];

		sim_next(s, fs, &truth);
		for (int c = 0; c < NCAM; c++) {
			size_t at = ((size_t)i * NCAM + (size_t)c) * px;

			if (!fs->present[c])
				continue;
			memcpy(r->depth + at, fs->cam[c].depth, px * 2);
			memcpy(r->colour + at * 3, fs->cam[c].colour, px * 3);
			fs->cam[c].depth = r->depth + at;
			fs->cam[c].colour = r->colour + at * 3;
		}
	}
	sim_destroy(s);
	printf("depth-only recording: %d framesets x %d cameras at %dx%d "
	       "(sensor_skeleton = no, surface_detail), %.0f MB in memory, "
	       "rendered in %.1f s (not counted)\n", n, NCAM, W, H,
	       (double)n * NCAM * (double)px * 5 / 1e6,
	       (now_ms(CLOCK_MONOTONIC) - t0) / 1e3);
	return 0;
}

struct step_stats {
	double cpu_med, cpu_p99, wall_med, wall_p99;	/* all frames, ms */
	double trk_cpu_med, trk_cpu_p99;		/* tracking frames */
	int frames, tracking;
};

/* Part 1: every camera frame of the recording through one tracker per
 * camera, timed per call. */
static int bench_steps(const struct rec *r, const struct tracker_config *tc,
		       struct step_stats *st)
{
	int n = r->n * NCAM, k = 0, kt = 0;
	double *cpu = malloc(sizeof(double) * (size_t)n);
	double *wall = malloc(sizeof(double) * (size_t)n);
	double *tcpu = malloc(sizeof(double) * (size_t)n);
	struct tracker *t[NCAM];
	char err[256];

	for (int c = 0; c < NCAM; c++) {
		t[c] = tracker_create(tc, err, sizeof(err));
		if (!t[c]) {
			printf("tracker: %s\n", err);
			return -1;
		}
	}
	for (int i = 0; i < r->n; i++) {
		for (int c = 0; c < NCAM; c++) {
			struct tracker_report rep;
			struct skeleton out;
			double w0;

			if (!r->fs[i].present[c])
				continue;
			w0 = now_ms(CLOCK_MONOTONIC);
			tracker_step(t[c], &r->fs[i].cam[c], &out, &rep);
			wall[k] = now_ms(CLOCK_MONOTONIC) - w0;
			cpu[k++] = (double)rep.cost_us / 1e3;
			if (rep.state == TRACKER_TRACKING)
				tcpu[kt++] = (double)rep.cost_us / 1e3;
		}
	}
	st->frames = k;
	st->tracking = kt;
	pct(cpu, k, &st->cpu_med, &st->cpu_p99);
	pct(wall, k, &st->wall_med, &st->wall_p99);
	pct(tcpu, kt, &st->trk_cpu_med, &st->trk_cpu_p99);
	for (int c = 0; c < NCAM; c++)
		tracker_destroy(t[c]);
	free(cpu);
	free(wall);
	free(tcpu);
	return 0;
}

struct rate_stats {
	double fps, wall_med, wall_p99, cpu_med, cpu_p99, track_med;
	int framesets, missed, fused;
};

/*
 * Part 2: framesets at their 30 Hz deadlines, through tracker + fusion
 * on this thread. A frameset starts at its deadline or, when the last ran
 * late, at once (as the loop would: frames queue in the sync).
 */
static int bench_rate(const struct rec *r, const struct tracker_config *tc,
		      const struct fusion_config *fcfg, struct rate_stats *st)
{
	static struct frameset fs;
	int n = 2 * r->n, k = 0;
	double *wall = malloc(sizeof(double) * (size_t)n);
	double *cpu = malloc(sizeof(double) * (size_t)n);
	double *trk = malloc(sizeof(double) * (size_t)n);
	struct tracker *t[NCAM];
	struct fusion *fu;
	struct unified_skeleton u;
	struct fusion_config fc = *fcfg;
	struct timespec due;
	char err[256];
	double t0;

	fc.ncameras = NCAM;
	fu = fusion_create(&fc, err, sizeof(err));
	if (!fu) {
		printf("fusion: %s\n", err);
		return -1;
	}
	for (int c = 0; c < NCAM; c++) {
		fusion_set_extrinsics(fu, c, &r->ext[c]);
		t[c] = tracker_create(tc, err, sizeof(err));
		if (!t[c]) {
			printf("tracker: %s\n", err);
			return -1;
		}
	}
	memset(st, 0, sizeof(*st));
	clock_gettime(CLOCK_MONOTONIC, &due);
	t0 = now_ms(CLOCK_MONOTONIC);
	for (int i = 0; i < n; i++) {
		double w0, c0, tr = 0;
		struct timespec now;

		clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &due, NULL);
		w0 = now_ms(CLOCK_MONOTONIC);
		c0 = now_ms(CLOCK_THREAD_CPUTIME_ID);
		fs = r->fs[i % r->n];	/* the recording, played twice */
		fs.frame = i;
		fs.utime += (int64_t)(i / r->n) * r->n * 33333;
		for (int c = 0; c < NCAM; c++) {
			struct tracker_report rep;

			if (!fs.present[c])
				continue;
			tracker_step(t[c], &fs.cam[c], &fs.cam[c].skel, &rep);
			tr += (double)rep.cost_us / 1e3;
		}
		st->fused += fusion_step(fu, &fs, &u) == 0;
		wall[k] = now_ms(CLOCK_MONOTONIC) - w0;
		cpu[k] = now_ms(CLOCK_THREAD_CPUTIME_ID) - c0;
		trk[k++] = tr;
		/* the next deadline; a late frameset makes the next start at
		 * once, and counts as missed */
		due.tv_nsec += PERIOD_NS;
		while (due.tv_nsec >= 1000000000L) {
			due.tv_nsec -= 1000000000L;
			due.tv_sec++;
		}
		clock_gettime(CLOCK_MONOTONIC, &now);
		if (now.tv_sec > due.tv_sec ||
		    (now.tv_sec == due.tv_sec && now.tv_nsec > due.tv_nsec))
			st->missed++;
	}
	st->framesets = k;
	st->fps = k / ((now_ms(CLOCK_MONOTONIC) - t0) / 1e3);
	pct(wall, k, &st->wall_med, &st->wall_p99);
	pct(cpu, k, &st->cpu_med, &st->cpu_p99);
	{
		double p99;

		pct(trk, k, &st->track_med, &p99);
	}
	for (int c = 0; c < NCAM; c++)
		tracker_destroy(t[c]);
	fusion_destroy(fu);
	free(wall);
	free(cpu);
	free(trk);
	return 0;
}

static void print_steps(const char *what, const struct step_stats *s)
{
	printf("  %-30s CPU median %6.2f ms  p99 %6.2f ms | wall median "
	       "%6.2f ms  p99 %6.2f ms | tracking frames (%d of %d): CPU "
	       "median %6.2f  p99 %6.2f ms\n", what, s->cpu_med, s->cpu_p99,
	       s->wall_med, s->wall_p99, s->tracking, s->frames,
	       s->trk_cpu_med, s->trk_cpu_p99);
}

static void print_rate(const char *what, const struct rate_stats *s)
{
	int keeps = s->fps >= 29.5 && s->wall_p99 < 33.3;

	printf("  %-30s %5.1f framesets/s (%d framesets, %d fused), per "
	       "frameset wall median %6.2f ms p99 %6.2f ms, CPU median %6.2f "
	       "ms p99 %6.2f ms (tracker %5.2f ms of it), %d of %d deadlines "
	       "missed: %s\n", what, s->fps, s->framesets, s->fused,
	       s->wall_med, s->wall_p99, s->cpu_med, s->cpu_p99, s->track_med,
	       s->missed, s->framesets, keeps ? "KEEPS UP at 30 Hz"
					      : "does NOT keep up at 30 Hz");
}

int main(void)
{
	static struct conf shipped;
	struct tracker_config tc, naive;
	struct step_stats s_ship, s_naive;
	struct rate_stats r_ship, r_naive;
	struct rec r;
	const char *e = getenv("BENCH_TRACKER_FRAMES");
	int n = e ? atoi(e) : 150;
	char err[512], why[128];

	if (n < 10 || n > 1000)
		n = 150;
	if (conf_load(&shipped, "etc/mocapd.conf", err, sizeof(err)) < 0) {
		printf("etc/mocapd.conf: %s\n", err);
		return 1;
	}
	tc = shipped.tracker;	/* [tracker] as shipped: the defaults */
	naive = tc;
	tracker_config_set(&naive, "work_width", "320", why, sizeof(why));
	tracker_config_set(&naive, "max_points", "4000", why, sizeof(why));
	if (record(&r, n) < 0)
		return 1;

	printf("1. tracker_step() per camera frame (640x480 in), %d frames\n",
	       n * NCAM);
	if (bench_steps(&r, &tc, &s_ship) < 0 ||
	    bench_steps(&r, &naive, &s_naive) < 0)
		return 1;
	print_steps("as shipped (160 px, 400 pts)", &s_ship);
	print_steps("naive (320 px, 4000 pts)", &s_naive);
	printf("  ratio naive/shipped: CPU median %.2f, CPU p99 %.2f, wall "
	       "p99 %.2f\n", s_naive.cpu_med / s_ship.cpu_med,
	       s_naive.cpu_p99 / s_ship.cpu_p99,
	       s_naive.wall_p99 / s_ship.wall_p99);

	printf("2. 4 cameras at 30 Hz, tracker + fusion ([fusion] of "
	       "etc/mocapd.conf, face test on), one thread, %d framesets\n",
	       2 * n);
	if (bench_rate(&r, &tc, &shipped.fusion, &r_ship) < 0 ||
	    bench_rate(&r, &naive, &shipped.fusion, &r_naive) < 0)
		return 1;
	print_rate("as shipped", &r_ship);
	print_rate("naive tracker", &r_naive);
	printf("  ratio naive/shipped: per-frameset wall p99 %.2f, CPU "
	       "median %.2f; framesets/s %.2f\n",
	       r_naive.wall_p99 / r_ship.wall_p99,
	       r_naive.cpu_med / r_ship.cpu_med, r_naive.fps / r_ship.fps);
	free(r.fs);
	free(r.depth);
	free(r.colour);
	return 0;
}
