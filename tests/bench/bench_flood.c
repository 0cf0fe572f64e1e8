/*
 * bench_flood.c - the good stream under a flood (issue 13): a real mocapd
 * fusion node (role = fuse, source = lcm, another process) fed four
 * cameras at 30 fps over udpm on loopback, as bench_fusenode.c feeds it,
 * first quiet, then while a third process sends 50 000 hostile messages in
 * 1 s, in each form the issue names:
 *   impostor  camera 0's frames from another channel (MOCAP_CAMERA/evil)
 *   same      camera 0's frames on the real node's own channel (forged)
 *   random    random bytes on MOCAP_CAMERA/junk
 *   channels  frames on 50 000 fresh channel names MOCAP_CAMERA/<n>
 * and a control, not judged:
 *   elsewhere the impostor's frames to another port of the group, which
 *             no socket of the node hears: the flooder's own CPU alone
 * A phase is 60 framesets (2 s), the flood in its first second. The six
 * phases are repeated BENCH_FLOOD_REPEATS times (default 8), interleaved
 * and in a rotated order each round, so that the machine's other load
 * falls on quiet and flood alike; 60 samples' p99 is their maximum, one
 * scheduling hiccup. Per form, over the pooled samples of its repeats: the
 * skeletons that came back for the framesets sent (target >= 95 %, in
 * every repeat), the median and p99 latency (the host's receipt of a
 * frameset's last camera frame -> of its MOCAP_SKELETON, both kernel
 * receive stamps) and its ratio to the quiet phases' pooled
 * p99 (target <= 2), for the whole phase and for its flooded first second
 * alone (against the quiet phases' first seconds); the spread of the
 * per-repeat p99; the node's CPU time per phase and its RSS change.
 *
 * The bench's own listeners (MOCAP_SKELETON, and its own camera frames
 * back, told from the "same" flood by their UDP port) read the group with
 * drivers/lcm_rx (kernel receive stamps, no per-channel table, the
 * flooder blocked in the kernel as in the node), so that what is measured
 * is the node: not liblcm in the bench drowning in the same flood, nor
 * the bench's own scheduling (stamped in user space after publishing, the
 * start gave negative latencies under load). The flooder paces itself
 * with sleeps, not a busy loop, and makes its random messages before its
 * clock starts: a hostile host on the LAN spends its own CPU, not the
 * node's; here it shares the node's two cores, so its sending cost is
 * still paid.
 */
#include <dirent.h>
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "drivers/camera_msg.h"
#include "drivers/clock.h"
#include "drivers/lcm_rx.h"
#include "drivers/sim/sim.h"
#include "fusion/fusion.h"
#include "mocap_skeleton_t.h"

#define URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
#define WARMUP 60	/* framesets before the first phase (bones learnt) */
#define PHASE 60	/* framesets per phase: 2 s, the flood in its 1st */
#define FLOODED 30	/* framesets sent during the flood's second */
#define FLOOD 50000
#define CAMS 4
#define NPHASES 6
#define CONTROL 5	/* the control form: not judged */
#define MAXREP 20
#define JUNK 1024	/* random messages the random flood cycles through */
#define NMAX (WARMUP + MAXREP * NPHASES * PHASE)

static const char *const phase_name[NPHASES] = {
	"quiet", "impostor", "same", "random", "channels", "elsewhere",
};
/* The control: the same flooder, frames to another port of the group,
 * which no socket of the node (nor the bench) is bound to: what the
 * flooder's own CPU, on the node's two cores here, does to the latency. */
#define URL_ELSEWHERE "udpm://239.255.76.67:7668?ttl=0"

struct bench {
	int64_t utime[NMAX];
	int64_t cam[NMAX];	/* kernel stamp of its last camera frame */
	int64_t skel[NMAX];	/* kernel stamp of its skeleton */
	int ncam[NMAX], got[NMAX];
	struct frame_buf fb;
	uint16_t own_port;	/* the bench's publisher (learnt in warm-up) */
	int have_port;
};

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

static void on_skeleton(void *u, const struct lcm_rx_msg *m)
{
	struct bench *b = u;
	mocap_skeleton_t s;

	if (mocap_skeleton_t_decode(m->data, 0, (int)m->len, &s) < 0)
		return;
	for (int i = NMAX - 1; i >= 0; i--)
		if (b->utime[i] == s.utime && !b->got[i]) {
			b->skel[i] = m->recv_utime;
			b->got[i] = 1;
			break;
		}
	mocap_skeleton_t_decode_cleanup(&s);
}

/* The good cameras' frames as the node's host received them (the bench's
 * own publisher's port only: the "same" flood forges the channel), so a
 * latency is kernel stamp to kernel stamp, whatever delays the bench. */
static void on_camera(void *u, const struct lcm_rx_msg *m)
{
	struct bench *b = u;
	char why[128];

	if (!b->have_port) {
		b->own_port = m->port;
		b->have_port = 1;
	}
	if (m->port != b->own_port ||
	    camera_msg_decode(m->data, m->len, &b->fb, why, sizeof(why)) < 0)
		return;
	for (int i = NMAX - 1; i >= 0; i--)
		if (b->utime[i] == b->fb.f.utime) {
			if (m->recv_utime > b->cam[i])
				b->cam[i] = m->recv_utime;
			b->ncam[i]++;
			break;
		}
}

static void pump(struct lcm_rx *rx, struct lcm_rx *crx, struct bench *b,
		 int64_t until)
{
	for (;;) {
		int64_t left = until - real_us();
		struct pollfd p[2] = { { lcm_rx_fileno(rx), POLLIN, 0 },
				       { lcm_rx_fileno(crx), POLLIN, 0 } };

		if (left <= 0)
			return;
		if (poll(p, 2, (int)(left / 1000) + 1) > 0) {
			lcm_rx_handle(rx, on_skeleton, b, 1024);
			lcm_rx_handle(crx, on_camera, b, 1024);
		}
	}
}

/* CPU time a process's threads have run, ms: the scheduler's ns count
 * (/proc/PID/task/TID/schedstat), as /proc/PID/stat's ticks are 10 ms. */
static double cpu_ms(pid_t pid)
{
	char path[320];
	struct dirent *e;
	unsigned long long sum = 0, ns;
	DIR *d;

	snprintf(path, sizeof(path), "/proc/%d/task", (int)pid);
	d = opendir(path);
	if (!d)
		return -1;
	while ((e = readdir(d))) {
		FILE *f;

		if (e->d_name[0] == '.')
			continue;
		snprintf(path, sizeof(path), "/proc/%d/task/%s/schedstat",
			 (int)pid, e->d_name);
		f = fopen(path, "r");
		if (f && fscanf(f, "%llu", &ns) == 1)
			sum += ns;
		if (f)
			fclose(f);
	}
	closedir(d);
	return (double)sum / 1e6;
}

static long rss_kb(pid_t pid)
{
	char path[64], line[256];
	long kb = -1;
	FILE *f;

	snprintf(path, sizeof(path), "/proc/%d/status", (int)pid);
	f = fopen(path, "r");
	while (f && fgets(line, sizeof(line), f))
		if (sscanf(line, "VmRSS: %ld", &kb) == 1)
			break;
	if (f)
		fclose(f);
	return kb;
}

/* How many the flooder of each slot sent (shared with it). */
static long *sent;

/* The flooder: FLOOD messages of one form spread over 1 s; it stops at
 * 1.1 s whatever it has sent (on a loaded machine it may fall behind),
 * so that the good stream never waits for it. */
static void flood(int slot, int form, const uint8_t *frame, int len)
{
	lcm_t *lcm = lcm_create(form == CONTROL ? URL_ELSEWHERE : URL);
	/* random messages made before the clock starts: drawn per byte in
	 * the loop, they cost the flooder more CPU than the node spends on
	 * them (it fell short of 50 000 in the second) and, sharing the
	 * node's two cores here, that was the latency measured */
	static uint8_t junk[JUNK][600];
	static unsigned junk_len[JUNK];
	char ch[64];
	unsigned seed = 12345u + (unsigned)slot;
	int64_t t0;

	if (!lcm)
		_exit(1);
	for (int j = 0; form == 3 && j < JUNK; j++) {
		for (size_t k = 0; k < sizeof(junk[j]); k++)
			junk[j][k] = (uint8_t)(rand_r(&seed) >> 7);
		junk_len[j] = 64 + (unsigned)rand_r(&seed) % 500;
	}
	t0 = real_us();
	for (int i = 0; i < FLOOD; i++) {
		if ((i & 63) == 0 && real_us() > t0 + 1100000)
			break;
		sent[slot] = i + 1;
		switch (form) {
		case 1:
			lcm_publish(lcm, "MOCAP_CAMERA/evil", frame,
				    (unsigned)len);
			break;
		case 2:
			lcm_publish(lcm, "MOCAP_CAMERA/bench", frame,
				    (unsigned)len);
			break;
		case 3:
			lcm_publish(lcm, "MOCAP_CAMERA/junk", junk[i % JUNK],
				    junk_len[i % JUNK]);
			break;
		case 4:
			snprintf(ch, sizeof(ch), "MOCAP_CAMERA/%d", i);
			lcm_publish(lcm, ch, frame, (unsigned)len);
			break;
		case CONTROL:
			lcm_publish(lcm, "MOCAP_CAMERA/evil", frame,
				    (unsigned)len);
			break;
		}
		if ((i & 63) == 63) {
			int64_t due = t0 + (int64_t)(i + 1) * 1000000 / FLOOD,
				now = real_us();

			if (due > now)
				usleep((useconds_t)(due - now));
		}
	}
	lcm_destroy(lcm);
	_exit(0);
}

/* p99 and median of v[0..n) (sorted in place), ms; 0 when empty. */
static void stats(double *v, int n, double *p50, double *p99)
{
	qsort(v, (size_t)n, sizeof(*v), cmp);
	*p50 = n ? v[n / 2] / 1000 : 0;
	*p99 = n ? v[n * 99 / 100] / 1000 : 0;
}

/* The form of slot k: round k / NPHASES, each round rotated by one. */
static int form_of(int k)
{
	return (k % NPHASES + k / NPHASES) % NPHASES;
}

int main(void)
{
	static struct bench b;
	static struct frameset fs;
	static uint8_t msg[64 * 1024], evil[64 * 1024];
	static double pool[NPHASES][MAXREP * PHASE], pool1[NPHASES][MAXREP * PHASE];
	static long rss[MAXREP * NPHASES + 1];
	static double cpu[MAXREP * NPHASES + 1];
	struct sim_options so;
	struct fusion_config fc;
	struct skeleton truth;
	char err[256], why[128], dir[] = "/tmp/bench_flood.XXXXXX";
	char conf[320], calib[320], bin[320];
	const char *build = getenv("BUILD") ? getenv("BUILD") : "build";
	const char *rep_env = getenv("BENCH_FLOOD_REPEATS");
	const int reps = rep_env && atoi(rep_env) >= 1 && atoi(rep_env) <= MAXREP
				 ? atoi(rep_env) : 8;
	const int slots = reps * NPHASES, nfs = WARMUP + slots * PHASE;
	struct sim *sim;
	struct fusion *fu;
	lcm_t *lcm;
	struct lcm_rx *rx;
	struct lcm_rx_options ro = { .url = URL, .channel = "MOCAP_SKELETON",
				     .max_msg = 65536, .frag_slots = 1 };
	/* a budget, so that the "same" flood is blocked in the kernel for
	 * the bench as for the node (its own 120 frames a second pass) */
	struct lcm_rx_options co = { .url = URL,
				     .channel = "MOCAP_CAMERA/bench",
				     .max_msg = sizeof(msg), .frag_slots = 4,
				     .peer_rate = 400, .peer_burst = 400 };
	struct lcm_rx *crx;
	int unstamped[NPHASES] = { 0 };
	pid_t pid, fl = -1;
	FILE *f;
	int64_t t0;
	int evil_len = 0, fail = 0;
	double quiet_p99 = 0, quiet1_p99 = 0;

	if (!mkdtemp(dir))
		return 1;
	sent = mmap(NULL, sizeof(long) * (size_t)slots, PROT_READ | PROT_WRITE,
		    MAP_SHARED | MAP_ANONYMOUS, -1, 0);
	if (sent == MAP_FAILED)
		return 1;
	sim_options_default(&so);
	sim_options_set(&so, "resolution", "320x240", why, sizeof(why));
	so.render_colour = 0;
	so.start_utime = 1;
	so.drop_rate = 0;
	sim = sim_create(&so, err, sizeof(err));
	fusion_config_default(&fc, CAMS, 20);
	fu = sim ? fusion_create(&fc, err, sizeof(err)) : NULL;
	if (!sim || !fu) {
		printf("setup: %s\n", err);
		return 1;
	}
	for (int c = 0; c < CAMS; c++) {
		struct pose p;

		sim_extrinsics(sim, c, &p);
		fusion_set_extrinsics(fu, c, &p);
	}
	snprintf(calib, sizeof(calib), "%s/calib.txt", dir);
	snprintf(conf, sizeof(conf), "%s/fuse.conf", dir);
	snprintf(bin, sizeof(bin), "%s/bin/mocapd", build);
	if (fusion_save_calibration(fu, calib, err, sizeof(err)) < 0)
		return 1;
	fusion_destroy(fu);
	f = fopen(conf, "w");
	if (!f)
		return 1;
	fprintf(f, "[mocapd]\nrole = fuse\nsource = lcm#cameras=4\n"
		"lcm_url = %s\ncalibration_file = %s\nlog_level = warning\n"
		"[fusion]\ncalibration = fixed\n", URL, calib);
	fclose(f);
	lcm = lcm_create(URL);
	if (!lcm) {
		printf("cannot open %s (run inside tools/bench.sh)\n", URL);
		return 1;
	}
	rx = lcm_rx_open(&ro, err, sizeof(err));
	crx = rx ? lcm_rx_open(&co, err, sizeof(err)) : NULL;
	if (!crx) {
		printf("%s\n", err);
		return 1;
	}
	b.fb.depth_cap = MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
	b.fb.colour_cap = b.fb.depth_cap * 3;
	b.fb.depth_buf = malloc(b.fb.depth_cap * 2);
	b.fb.colour_buf = malloc(b.fb.colour_cap);
	if (!b.fb.depth_buf || !b.fb.colour_buf)
		return 1;
	pid = fork();
	if (pid == 0) {
		execl(bin, bin, "--foreground", "--config", conf, (char *)NULL);
		_exit(127);
	}
	pump(rx, crx, &b, real_us() + 1500000);

	t0 = real_us();
	for (int i = 0; i < nfs; i++) {
		int64_t now;
		int k = i < WARMUP ? -1 : (i - WARMUP) / PHASE;

		if (i >= WARMUP && (i - WARMUP) % PHASE == 0) {
			if (fl > 0 && waitpid(fl, NULL, WNOHANG) == 0) {
				kill(fl, SIGKILL);	/* never happens: it
							   stops at 1.1 s */
				waitpid(fl, NULL, 0);
			}
			fl = -1;
			rss[k] = rss_kb(pid);
			cpu[k] = cpu_ms(pid);
			if (form_of(k) > 0) {
				fl = fork();
				if (fl == 0)
					flood(k, form_of(k), evil, evil_len);
			}
		}
		if (sim_next(sim, &fs, &truth) < 0)
			break;
		now = real_us();
		b.utime[i] = now;
		for (int c = 0; c < CAMS; c++) {
			int len;

			fs.cam[c].utime = now;
			len = camera_msg_encode(&fs.cam[c], CAMERA_MSG_PATCHES,
						msg, sizeof(msg));
			if (len > 0)
				lcm_publish(lcm, "MOCAP_CAMERA/bench", msg,
					    (unsigned)len);
			if (c == 0 && !evil_len) {
				/* the hostile copy: camera 0, skeleton only,
				 * a hip at 200 m */
				struct camera_frame e = fs.cam[0];

				e.skel.joint[0].pos[2] = 200.0f;
				evil_len = camera_msg_encode(&e, 0, evil,
							     sizeof(evil));
			}
		}
		pump(rx, crx, &b, t0 + (int64_t)(i + 1) * 33333);
	}
	if (fl > 0)
		waitpid(fl, NULL, 0);
	pump(rx, crx, &b, real_us() + 300000);
	rss[slots] = rss_kb(pid);
	cpu[slots] = cpu_ms(pid);
	kill(pid, SIGTERM);
	waitpid(pid, NULL, 0);
	lcm_destroy(lcm);
	lcm_rx_close(rx);
	lcm_rx_close(crx);
	sim_destroy(sim);
	unlink(calib);
	unlink(conf);
	rmdir(dir);

	printf("fusion node under a flood of %d hostile messages in 1 s "
	       "(4 cameras at 30 fps; %d repeats of each phase of %d "
	       "framesets, interleaved; p99 over the pooled samples, "
	       "\"1st s\" = the flooded second only):\n", FLOOD, reps, PHASE);
	for (int p = 0; p < NPHASES; p++) {
		double rp99[MAXREP], rcpu[MAXREP], v[PHASE], p50, p99, p50_1,
		       p99_1, lo, hi, cpu_med, cpu_max;
		int n = 0, n1 = 0, worst = PHASE, r = 0, ngot = 0;
		long drss = 0, sent_min = FLOOD;

		for (int k = 0; k < slots; k++) {
			int m = 0, got = 0;

			if (form_of(k) != p)
				continue;
			for (int j = 0; j < PHASE; j++) {
				int i = WARMUP + k * PHASE + j;

				double lat = (double)(b.skel[i] - b.cam[i]);

				if (!b.got[i])
					continue;
				got++;
				if (b.ncam[i] != CAMS) {
					unstamped[p]++;
					continue;
				}
				v[m++] = lat;
				pool[p][n++] = lat;
				if (j < FLOODED)
					pool1[p][n1++] = lat;
			}
			if (getenv("BENCH_FLOOD_DUMP")) {
				printf("  %s #%d:", phase_name[p], r);
				for (int j = 0; j < PHASE; j++) {
					int i = WARMUP + k * PHASE + j;

					printf(" %.2f", !b.got[i] ? -1 :
					       b.ncam[i] != CAMS ? -2 :
					       (double)(b.skel[i] - b.cam[i]) /
						       1000);
				}
				printf("\n");
			}
			if (got < worst)
				worst = got;
			ngot += got;
			stats(v, m, &p50, &rp99[r]);
			if (rss[k + 1] - rss[k] > drss)
				drss = rss[k + 1] - rss[k];
			rcpu[r] = cpu[k + 1] - cpu[k];
			if (p && sent[k] < sent_min)
				sent_min = sent[k];
			r++;
		}
		lo = hi = r ? rp99[0] : 0;
		for (int j = 1; j < r; j++) {
			lo = rp99[j] < lo ? rp99[j] : lo;
			hi = rp99[j] > hi ? rp99[j] : hi;
		}
		stats(pool[p], n, &p50, &p99);
		stats(pool1[p], n1, &p50_1, &p99_1);
		qsort(rcpu, (size_t)r, sizeof(*rcpu), cmp);
		cpu_med = r ? rcpu[r / 2] : 0;
		cpu_max = r ? rcpu[r - 1] : 0;
		if (!p) {
			quiet_p99 = p99;
			quiet1_p99 = p99_1;
		}
		printf("  %-9s skeletons %5.1f %% (worst repeat %d of %d)  "
		       "median %6.3f ms  p99 %6.3f ms (x%.2f)  1st s: p99 "
		       "%6.3f ms (x%.2f)  per-repeat p99 %.3f-%.3f ms  node "
		       "CPU %5.1f ms (max %5.1f) a phase, RSS +%ld kB a phase  flood sent >= "
		       "%ld\n", phase_name[p], 100.0 * ngot / (r * PHASE), worst,
		       PHASE, p50, p99, quiet_p99 > 0 ? p99 / quiet_p99 : 0,
		       p99_1, quiet1_p99 > 0 ? p99_1 / quiet1_p99 : 0, lo, hi,
		       cpu_med, cpu_max, drss, p ? sent_min : 0);
		if (p == CONTROL)
			continue;
		fail |= worst < PHASE * 95 / 100 ||
			(quiet_p99 > 0 && p99 > 2 * quiet_p99) ||
			(quiet1_p99 > 0 && p99_1 > 2 * quiet1_p99);
	}
	printf("  node RSS %ld kB at the first phase, %ld kB after the last; "
	       "skeletons without all 4 camera stamps (no latency): quiet %d, "
	       "impostor %d, same %d, random %d, channels %d, elsewhere %d\n",
	       rss[0], rss[slots], unstamped[0], unstamped[1], unstamped[2],
	       unstamped[3], unstamped[4], unstamped[5]);
	printf("  targets (the hostile forms; \"elsewhere\" is the control, "
	       "the flooder's own CPU): >= 95 %% of skeletons in every "
	       "repeat, pooled p99 <= 2 x quiet's (whole phase and 1st s): "
	       "%s\n", fail ? "NOT MET" : "met");
	return 0;
}
