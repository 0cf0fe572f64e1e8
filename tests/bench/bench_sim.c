/*
 * bench_sim.c - framesets rendered per second by the simulator, 4 cameras
 * at 640x480 and 320x240 (walk scenario, depth + colour), median and p99
 * per frameset in wall-clock and thread CPU time; the baseline measured in
 * the same run is the obvious renderer (every pixel ray-cast against the
 * room and every body primitive, nothing cached: sim_set_naive_render), and
 * the skeleton-only path is shown beside them.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "drivers/sim/sim.h"

static double now(clockid_t id)
{
	struct timespec t;

	clock_gettime(id, &t);
	return (double)t.tv_sec * 1e3 + (double)t.tv_nsec * 1e-6;
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

struct result {
	double med, p99, cpu_med, cpu_p99, rate;
};

/* extra: 1 surface_detail, 2 surface_detail and a bystander (the rig of
 * the tracker's tests) */
static int run(int w, int h, int naive, int images, int n, int extra,
	       struct result *r)
{
	struct sim_options o;
	char err[256];
	const char *b = getenv("BUILD");
	struct sim *s;
	struct frameset fs;
	struct skeleton t;
	double *wall = calloc((size_t)n, sizeof(double));
	double *cpu = calloc((size_t)n, sizeof(double));
	double total = 0;

	sim_options_default(&o);
	snprintf(o.face_image, sizeof(o.face_image), "%s/share/face.ppm",
		 b ? b : "build");
	o.width = w;
	o.height = h;
	o.start_utime = 1;
	o.drop_rate = 0;
	o.render_depth = o.render_colour = images;
	o.surface_detail = extra >= 1;
	o.bystander = extra >= 2;
	s = sim_create(&o, err, sizeof(err));
	if (!s || !wall || !cpu) {
		fprintf(stderr, "bench_sim: %s\n", s ? "out of memory" : err);
		free(wall);
		free(cpu);
		sim_destroy(s);
		return -1;
	}
	sim_set_naive_render(s, naive);
	for (int i = 0; i < 5; i++)	/* warm-up */
		sim_next(s, &fs, &t);
	for (int i = 0; i < n; i++) {
		double w0 = now(CLOCK_MONOTONIC);
		double c0 = now(CLOCK_THREAD_CPUTIME_ID);

		sim_next(s, &fs, &t);
		cpu[i] = now(CLOCK_THREAD_CPUTIME_ID) - c0;
		wall[i] = now(CLOCK_MONOTONIC) - w0;
		total += wall[i];
	}
	qsort(wall, (size_t)n, sizeof(double), cmp);
	qsort(cpu, (size_t)n, sizeof(double), cmp);
	r->med = wall[n / 2];
	r->p99 = wall[(n * 99) / 100 < n ? (n * 99) / 100 : n - 1];
	r->cpu_med = cpu[n / 2];
	r->cpu_p99 = cpu[(n * 99) / 100 < n ? (n * 99) / 100 : n - 1];
	r->rate = 1000.0 * n / total;
	free(wall);
	free(cpu);
	sim_destroy(s);
	return 0;
}

static void show(const char *what, const struct result *r)
{
	printf("%-34s %8.3f %8.3f %8.3f %8.3f %9.1f\n", what, r->med, r->p99,
	       r->cpu_med, r->cpu_p99, r->rate);
}

int main(void)
{
	struct result f640, n640, f320, n320, skel, x640, xby, xskel;
	int frames = getenv("BENCH_FRAMES") ? atoi(getenv("BENCH_FRAMES")) :
					      300;

	if (frames < 20)
		frames = 20;
	if (run(640, 480, 0, 1, frames, 0, &f640) ||
	    run(640, 480, 1, 1, 30, 0, &n640) ||
	    run(320, 240, 0, 1, frames, 0, &f320) ||
	    run(320, 240, 1, 1, 60, 0, &n320) ||
	    run(640, 480, 0, 0, frames * 10, 0, &skel) ||
	    run(640, 480, 0, 1, frames, 1, &x640) ||
	    run(640, 480, 0, 1, 450, 2, &xby) ||
	    run(640, 480, 0, 0, frames * 10, 2, &xskel))
		return 1;
	printf("bench_sim: 4 cameras, walk, per frameset (ms)\n");
	printf("%-34s %8s %8s %8s %8s %9s\n", "path", "median", "p99",
	       "cpu med", "cpu p99", "fsets/s");
	show("640x480 depth+colour", &f640);
	show("640x480 naive ray-cast (baseline)", &n640);
	show("320x240 depth+colour", &f320);
	show("320x240 naive ray-cast (baseline)", &n320);
	show("skeletons only", &skel);
	show("640x480 surface_detail", &x640);
	show("640x480 detail+bystander, 15 s", &xby);
	show("skeletons only, detail+bystander", &xskel);
	printf("ratio naive/ours, median: 640x480 %.1fx, 320x240 %.1fx\n",
	       n640.med / f640.med, n320.med / f320.med);
	printf("at 640x480, median: surface_detail x%.2f, with the bystander "
	       "(15 s, one crossing) x%.2f\n", x640.med / f640.med,
	       xby.med / f640.med);
	printf("real time at 30 fps on one core (640x480): %s (%.0f%% of "
	       "the 33.3 ms budget at p99)\n", f640.p99 < 33.3 ? "yes" : "NO",
	       100 * f640.p99 / 33.3);
	return 0;
}
