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
 * Per phase: the skeletons that came back for the framesets sent (target
 * >= 95 %), the median and p99 latency (last camera frame published ->
 * MOCAP_SKELETON received) and its ratio to the quiet phase's p99, measured
 * in the same run (target <= 2), and the node's RSS before and after.
 *
 * The bench's own listener for MOCAP_SKELETON reads the group with
 * drivers/lcm_rx (kernel receive stamps, no per-channel table), so that
 * what is measured is the node, not liblcm in the bench drowning in the
 * same flood. The flooder paces itself with sleeps, not a busy loop: a
 * hostile host on the LAN spends its own CPU, not the node's; here it
 * shares the node's two cores, so its sending cost is still paid.
 */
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
#define WARMUP 60	/* framesets before the quiet phase (bones learnt) */
#define PHASE 60	/* framesets per phase: 2 s, the flood in its 1st */
#define FLOOD 50000
#define CAMS 4
#define NPHASES 5
#define NMAX (WARMUP + NPHASES * PHASE)

static const char *const phase_name[NPHASES] = {
	"quiet", "impostor", "same", "random", "channels",
};

struct bench {
	int64_t utime[NMAX], last[NMAX];
	double lat[NMAX];
	int got[NMAX];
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
	for (int i = 0; i < NMAX; i++)
		if (b->utime[i] == s.utime && b->last[i] && !b->got[i]) {
			b->lat[i] = (double)(m->recv_utime - b->last[i]);
			b->got[i] = 1;
			break;
		}
	mocap_skeleton_t_decode_cleanup(&s);
}

static void pump(struct lcm_rx *rx, struct bench *b, int64_t until)
{
	for (;;) {
		int64_t left = until - real_us();
		struct pollfd p = { lcm_rx_fileno(rx), POLLIN, 0 };

		if (left <= 0)
			return;
		if (poll(&p, 1, (int)(left / 1000) + 1) > 0)
			lcm_rx_handle(rx, on_skeleton, b, 1024);
	}
}

/* CPU time (user + system) a process has used, ms. */
static double cpu_ms(pid_t pid)
{
	char path[64], buf[1024], *p;
	unsigned long ut = 0, st = 0;
	FILE *f;
	size_t n;

	snprintf(path, sizeof(path), "/proc/%d/stat", (int)pid);
	f = fopen(path, "r");
	if (!f)
		return -1;
	n = fread(buf, 1, sizeof(buf) - 1, f);
	fclose(f);
	buf[n] = '\0';
	p = strrchr(buf, ')');	/* after the command name */
	if (!p || sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u "
			 "%lu %lu", &ut, &st) != 2)
		return -1;
	return (double)(ut + st) * 1000.0 / (double)sysconf(_SC_CLK_TCK);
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

/* The flooder: FLOOD messages of one form spread over 1 s. */
/* How many the flooder of each phase sent (shared with it). */
static long *sent;

/* The flooder: FLOOD messages of one form spread over 1 s; it stops at
 * 1.1 s whatever it has sent (on a loaded machine it may fall behind),
 * so that the good stream never waits for it. */
static void flood(int form, const uint8_t *frame, int len)
{
	lcm_t *lcm = lcm_create(URL);
	static uint8_t junk[600];
	char ch[64];
	int64_t t0 = real_us();
	unsigned seed = 12345;

	if (!lcm)
		_exit(1);
	for (int i = 0; i < FLOOD; i++) {
		if ((i & 63) == 0 && real_us() > t0 + 1100000)
			break;
		sent[form] = i + 1;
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
			for (size_t k = 0; k < sizeof(junk); k++)
				junk[k] = (uint8_t)(rand_r(&seed) >> 7);
			lcm_publish(lcm, "MOCAP_CAMERA/junk", junk,
				    (unsigned)(64 + rand_r(&seed) % 500));
			break;
		case 4:
			snprintf(ch, sizeof(ch), "MOCAP_CAMERA/%d", i);
			lcm_publish(lcm, ch, frame, (unsigned)len);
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

int main(void)
{
	static struct bench b;
	static struct frameset fs;
	static uint8_t msg[64 * 1024], evil[64 * 1024];
	struct sim_options so;
	struct fusion_config fc;
	struct skeleton truth;
	char err[256], why[128], dir[] = "/tmp/bench_flood.XXXXXX";
	char conf[320], calib[320], bin[320];
	const char *build = getenv("BUILD") ? getenv("BUILD") : "build";
	struct sim *sim;
	struct fusion *fu;
	lcm_t *lcm;
	struct lcm_rx *rx;
	struct lcm_rx_options ro = { .url = URL, .channel = "MOCAP_SKELETON",
				     .max_msg = 65536, .frag_slots = 1 };
	pid_t pid, fl = -1;
	FILE *f;
	int64_t t0;
	int evil_len = 0, fail = 0;
	long rss[NPHASES + 1];
	double cpu[NPHASES + 1];
	double quiet_p99 = 0;

	if (!mkdtemp(dir))
		return 1;
	sent = mmap(NULL, sizeof(long) * NPHASES, PROT_READ | PROT_WRITE,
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
	if (!rx) {
		printf("%s\n", err);
		return 1;
	}
	pid = fork();
	if (pid == 0) {
		execl(bin, bin, "--foreground", "--config", conf, (char *)NULL);
		_exit(127);
	}
	pump(rx, &b, real_us() + 1500000);

	t0 = real_us();
	for (int i = 0; i < NMAX; i++) {
		int64_t now;
		int phase = i < WARMUP ? -1 : (i - WARMUP) / PHASE;

		if (i >= WARMUP && (i - WARMUP) % PHASE == 0) {
			if (fl > 0 && waitpid(fl, NULL, WNOHANG) == 0) {
				kill(fl, SIGKILL);	/* never happens: it
							   stops at 1.1 s */
				waitpid(fl, NULL, 0);
			}
			fl = -1;
			rss[phase] = rss_kb(pid);
			cpu[phase] = cpu_ms(pid);
			if (phase > 0) {
				fl = fork();
				if (fl == 0)
					flood(phase, evil, evil_len);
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
		b.last[i] = real_us();
		pump(rx, &b, t0 + (int64_t)(i + 1) * 33333);
	}
	if (fl > 0)
		waitpid(fl, NULL, 0);
	pump(rx, &b, real_us() + 300000);
	rss[NPHASES] = rss_kb(pid);
	cpu[NPHASES] = cpu_ms(pid);
	kill(pid, SIGTERM);
	waitpid(pid, NULL, 0);
	lcm_destroy(lcm);
	lcm_rx_close(rx);
	sim_destroy(sim);
	unlink(calib);
	unlink(conf);
	rmdir(dir);

	printf("fusion node under a flood of %d hostile messages in 1 s "
	       "(4 cameras at 30 fps, %d framesets a phase):\n", FLOOD, PHASE);
	for (int p = 0; p < NPHASES; p++) {
		double v[PHASE], p50, p99;
		int n = 0;

		for (int i = WARMUP + p * PHASE; i < WARMUP + (p + 1) * PHASE;
		     i++)
			if (b.got[i])
				v[n++] = b.lat[i];
		if (getenv("BENCH_FLOOD_DUMP")) {
			printf("  %s:", phase_name[p]);
			for (int i = WARMUP + p * PHASE;
			     i < WARMUP + (p + 1) * PHASE; i++)
				printf(" %.1f", b.got[i] ? b.lat[i] / 1000 : -1);
			printf("\n");
		}
		qsort(v, (size_t)n, sizeof(*v), cmp);
		p50 = n ? v[n / 2] / 1000 : 0;
		p99 = n ? v[n * 99 / 100] / 1000 : 0;
		if (!p)
			quiet_p99 = p99;
		printf("  %-9s skeletons %3d of %d (%5.1f %%)  median %7.3f ms "
		       " p99 %7.3f ms  p99 / quiet %5.2f  node RSS %ld -> %ld "
		       "kB  node CPU %4.0f ms  flood sent %ld\n",
		       phase_name[p], n, PHASE,
		       100.0 * n / PHASE, p50, p99,
		       quiet_p99 > 0 ? p99 / quiet_p99 : 0, rss[p],
		       rss[p + 1], cpu[p + 1] - cpu[p], sent[p]);
		fail |= n < PHASE * 95 / 100 ||
			(quiet_p99 > 0 && p99 > 2 * quiet_p99);
	}
	printf("  targets: >= 95 %% of skeletons, p99 <= 2 x quiet: %s\n",
	       fail ? "NOT MET" : "met");
	return 0;
}
