/*
 * bench_loop.c - the frame loop's own costs, measured in one run:
 *  1. skeleton encode + lcm_publish into our buffer, against the
 *     generated mocap_skeleton_t_publish() (which mallocs) as baseline;
 *  2. per-frameset cost of the whole loop (simulated rig at 160x120 ->
 *     sync -> fusion without face detection -> encode -> publish), wall
 *     and CPU time, and the simulator's share measured alone;
 *  3. skeleton messages per second sustained over udpm on loopback, as a
 *     separate subscriber process receives them.
 * Run inside a private network namespace (tools/bench.sh does it).
 */
#include <lcm/lcm.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "daemon/conf.h"
#include "daemon/log.h"
#include "daemon/loop.h"
#include "drivers/camera_msg.h"
#include "drivers/sim/sim.h"
#include "mocap_skeleton_t.h"

#define URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
#define N 5000

static double now_s(clockid_t clk)
{
	struct timespec ts;

	clock_gettime(clk, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static void report(const char *what, double *v, int n, double *median)
{
	qsort(v, (size_t)n, sizeof(double), cmp);
	printf("  %-44s median %8.2f us   p99 %8.2f us\n", what,
	       v[n / 2] * 1e6, v[(n * 99) / 100] * 1e6);
	if (median)
		*median = v[n / 2];
}

static void fill(struct unified_skeleton *u, int i)
{
	memset(u, 0, sizeof(*u));
	u->utime = 1700000000000000LL + i;
	u->frame = i;
	u->layout = 20;
	for (int j = 0; j < 20; j++) {
		u->joint[j].pos[1] = (float)j * 0.1f;
		u->joint[j].state = 2;
		u->joint[j].camera = (int8_t)(j % 4);
	}
}

static void bench_publish(lcm_t *lcm)
{
	static double ours[N], gen[N];
	uint8_t buf[SKELETON_MSG_SIZE];
	struct unified_skeleton u;
	mocap_skeleton_t m;
	double mo, mg;

	printf("skeleton encode + publish (udpm loopback), %d messages each\n",
	       N);
	for (int i = 0; i < N; i++) {
		fill(&u, i);
		double t = now_s(CLOCK_MONOTONIC);
		int len = skeleton_msg_encode_unified(&u, buf, sizeof(buf));
		lcm_publish(lcm, "BENCH_OURS", buf, (unsigned)len);
		ours[i] = now_s(CLOCK_MONOTONIC) - t;
	}
	for (int i = 0; i < N; i++) {
		fill(&u, i);
		memset(&m, 0, sizeof(m));
		m.utime = u.utime;
		m.frame = u.frame;
		m.layout = 20;
		m.camera = -1;
		double t = now_s(CLOCK_MONOTONIC);
		mocap_skeleton_t_publish(lcm, "BENCH_GEN", &m);
		gen[i] = now_s(CLOCK_MONOTONIC) - t;
	}
	report("ours: _encode into owned buffer + publish", ours, N, &mo);
	report("baseline: generated _publish (mallocs)", gen, N, &mg);
	printf("  ratio baseline/ours (median): %.2f\n", mg / mo);
}

static void bench_loop(void)
{
	static double wall[N], cpu[N], simt[N];
	static struct conf c;
	static struct frameset fs;
	static struct skeleton truth;
	char err[512], why[128];
	struct loop *l;
	struct sim *sim;
	double mw, ms;

	conf_default(&c);
	snprintf(c.lcm_url, sizeof(c.lcm_url), "%s", URL);
	c.realtime = 0;
	sim_options_set(&c.sim, "width", "160", why, sizeof(why));
	sim_options_set(&c.sim, "height", "120", why, sizeof(why));
	c.fusion.face_detection = 0;
	l = loop_create(&c, err, sizeof(err));
	sim = sim_create(&c.sim, err, sizeof(err));
	if (!l || !sim) {
		printf("loop: %s\n", err);
		exit(1);
	}
	loop_run_framesets(l, 100);
	for (int i = 0; i < N; i++) {
		double t = now_s(CLOCK_MONOTONIC);
		double tc = now_s(CLOCK_THREAD_CPUTIME_ID);
		loop_run_framesets(l, 1);
		cpu[i] = now_s(CLOCK_THREAD_CPUTIME_ID) - tc;
		wall[i] = now_s(CLOCK_MONOTONIC) - t;
	}
	for (int i = 0; i < N; i++) {
		double t = now_s(CLOCK_MONOTONIC);
		sim_next(sim, &fs, &truth);
		simt[i] = now_s(CLOCK_MONOTONIC) - t;
	}
	printf("whole loop per frameset: 4 simulated cameras at 160x120, fusion "
	       "without face detection, %d framesets\n", N);
	report("loop (sim + sync + fusion + encode + publish) wall", wall, N,
	       &mw);
	report("loop CPU time (this thread)", cpu, N, NULL);
	report("of which the simulator alone (sim_next)", simt, N, &ms);
	printf("  loop without the simulator (median): %.2f us\n",
	       (mw - ms) * 1e6);
	sim_destroy(sim);
	loop_destroy(l);
}

static int received;

static void on_msg(const lcm_recv_buf_t *rbuf, const char *ch, void *u)
{
	received++;
}

static void bench_rate(void)
{
	int pfd[2];
	pid_t pid;
	uint8_t buf[SKELETON_MSG_SIZE];
	struct unified_skeleton u;
	long sent = 0;
	double t0, dt;

	if (pipe(pfd) < 0)
		return;
	pid = fork();
	if (pid == 0) {
		lcm_t *sub = lcm_create(URL);
		lcm_subscribe(sub, "BENCH_RATE", on_msg, NULL);
		if (write(pfd[1], "r", 1) != 1)
			_exit(1);
		double end = now_s(CLOCK_MONOTONIC) + 3.5;
		while (now_s(CLOCK_MONOTONIC) < end) {
			struct pollfd p = { lcm_get_fileno(sub), POLLIN, 0 };
			if (poll(&p, 1, 100) > 0)
				lcm_handle(sub);
		}
		if (write(pfd[1], &received, sizeof(received)) < 0)
			_exit(1);
		_exit(0);
	}
	char ready;
	if (read(pfd[0], &ready, 1) != 1)
		return;
	usleep(300000);
	lcm_t *pub = lcm_create(URL);
	t0 = now_s(CLOCK_MONOTONIC);
	while ((dt = now_s(CLOCK_MONOTONIC) - t0) < 2.0) {
		fill(&u, (int)sent);
		int len = skeleton_msg_encode_unified(&u, buf, sizeof(buf));
		lcm_publish(pub, "BENCH_RATE", buf, (unsigned)len);
		sent++;
	}
	int got = 0;
	if (read(pfd[0], &got, sizeof(got)) != sizeof(got))
		got = -1;
	waitpid(pid, NULL, 0);
	lcm_destroy(pub);
	printf("sustained skeleton_t rate, one publisher, one subscriber "
	       "process:\n  sent %.0f msg/s, received %.0f msg/s (%.1f %% "
	       "delivered; the stream needs 30 msg/s)\n",
	       (double)sent / dt, (double)got / dt,
	       sent ? 100.0 * got / (double)sent : 0.0);
}

int main(void)
{
	lcm_t *lcm;

	log_init("bench_loop", LOG_LEVEL_WARNING);
	bench_rate();
	lcm = lcm_create(URL);
	if (!lcm) {
		printf("cannot open %s (run inside tools/bench.sh)\n", URL);
		return 1;
	}
	bench_publish(lcm);
	lcm_destroy(lcm);
	bench_loop();
	return 0;
}
