/*
 * bench_vmc.c - latency that mocap-vmc adds between MOCAP_SKELETON and the
 * VMC packet, against the LCM hop measured in the same run.
 *
 * As mocapd does it: publish a unified skeleton (MOCAP_SKELETON), build
 * its pose (model/pose.h) and publish it (MOCAP_POSE); the real mocap-vmc
 * process hears MOCAP_POSE and sends its OSC bundle to a UDP socket here.
 * Per frame: the LCM hop = MOCAP_SKELETON back at this process (it hears
 * its own multicast) minus the publish time; VMC = the bundle's arrival
 * minus the same publish time; added = VMC - LCM hop (the pose build and
 * publish, mocap-vmc's receive, decode, axes, serialise and send, and the
 * UDP hop). One frame in flight at a time, 100 Hz, 1500 frames after 100
 * of warm-up, the simulator's walking truth as the skeletons. Prints
 * medians and p99 of each, and whether the added p99 is within 1 ms.
 * Then, in this process, what the VMC path costs without any scheduling
 * between processes: pose_builder_step + pose_msg_encode (mocapd's part)
 * and vmc_out_handle (mocap-vmc's: decode, axes, serialise, send).
 */
#include <errno.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "daemon/vmc_out.h"
#include "drivers/camera_msg.h"
#include "drivers/pose_msg.h"
#include "drivers/sim/sim.h"
#include "model/pose.h"

#define WARM 100
#define N 1500

extern char **environ;

static double now_us(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

static double g_skel_at;

static void on_skel(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
	(void)rb;
	(void)ch;
	(void)u;
	g_skel_at = now_us();
}

static int cmpd(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static void stats(const char *what, double *v, int n)
{
	qsort(v, (size_t)n, sizeof(*v), cmpd);
	printf("%-34s median %8.1f us   p99 %8.1f us   max %8.1f us\n", what,
	       v[n / 2], v[(int)(0.99 * (n - 1))], v[n - 1]);
}

int main(void)
{
	static char url[] = "udpm://239.255.76.67:7667?ttl=0";
	const char *bin = getenv("BIN") ? getenv("BIN") : "build/bin";
	static double hop[N], vmc[N], added[N];
	static struct unified_skeleton sk[600];
	char path[512], to[64], err[256];
	uint8_t sbuf[SKELETON_MSG_SIZE], pbuf[POSE_MSG_SIZE], rx[16384];
	struct sockaddr_in a;
	socklen_t al = sizeof(a);
	struct sim_options so;
	struct sim *sm;
	struct frameset *fs;
	struct skeleton truth;
	struct pose_builder *pb;
	lcm_t *lcm;
	pid_t pid;
	int fd, n = 0, lost = 0;
	char *argv[8];
	static char arg_url[] = "--lcm-url", arg_to[] = "--to",
		    arg_quiet[] = "--quiet";

	fd = socket(AF_INET, SOCK_DGRAM, 0);
	memset(&a, 0, sizeof(a));
	a.sin_family = AF_INET;
	a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
	if (bind(fd, (struct sockaddr *)&a, sizeof(a)) < 0 ||
	    getsockname(fd, (struct sockaddr *)&a, &al) < 0) {
		perror("bench_vmc: socket");
		return 1;
	}
	sim_options_default(&so);
	so.width = 64;
	so.height = 48;
	so.render_depth = 0;
	so.render_colour = 0;
	so.ncameras = 1;
	snprintf(so.face_image, sizeof(so.face_image), "%s/share/face.ppm",
		 getenv("BUILD") ? getenv("BUILD") : "build");
	sm = sim_create(&so, err, sizeof(err));
	fs = calloc(1, sizeof(*fs));
	pb = pose_builder_create(20, err, sizeof(err));
	if (!sm || !fs || !pb) {
		fprintf(stderr, "bench_vmc: %s\n", err);
		return 1;
	}
	for (int i = 0; i < 600 && sim_next(sm, fs, &truth) == 0; i++) {
		sk[i].layout = 20;
		for (int j = 0; j < 20; j++) {
			memcpy(sk[i].joint[j].pos, truth.joint[j].pos,
			       sizeof(sk[i].joint[j].pos));
			sk[i].joint[j].state = JOINT_TRACKED;
			sk[i].joint[j].camera = 0;
		}
	}
	lcm = lcm_create(url);
	if (!lcm) {
		fprintf(stderr, "bench_vmc: lcm %s\n", url);
		return 1;
	}
	lcm_subscribe(lcm, "MOCAP_SKELETON", on_skel, NULL);
	snprintf(path, sizeof(path), "%s/mocap-vmc", bin);
	snprintf(to, sizeof(to), "127.0.0.1:%d", ntohs(a.sin_port));
	argv[0] = path;
	argv[1] = arg_url;
	argv[2] = url;
	argv[3] = arg_to;
	argv[4] = to;
	argv[5] = arg_quiet;
	argv[6] = NULL;
	if (posix_spawn(&pid, path, NULL, NULL, argv, environ)) {
		fprintf(stderr, "bench_vmc: cannot start %s\n", path);
		return 1;
	}
	usleep(300000);
	for (int i = 0; i < WARM + N; i++) {
		struct unified_skeleton *u = &sk[i % 600];
		struct body_pose p;
		double t0, t_end, t_udp = 0;
		int len;

		u->frame = i;
		u->utime = 1577836800000000LL + (int64_t)i * 10000;
		g_skel_at = 0;
		t0 = now_us();
		len = skeleton_msg_encode_unified(u, sbuf, sizeof(sbuf));
		lcm_publish(lcm, "MOCAP_SKELETON", sbuf, (unsigned)len);
		if (pose_builder_step(pb, u, &p) == 0) {
			len = pose_msg_encode(&p, pbuf, sizeof(pbuf));
			lcm_publish(lcm, "MOCAP_POSE", pbuf, (unsigned)len);
		}
		t_end = t0 + 50000;	/* 50 ms: counted lost */
		while ((g_skel_at == 0 || t_udp == 0) && now_us() < t_end) {
			struct pollfd pf[2] = {
				{ .fd = lcm_get_fileno(lcm), .events = POLLIN },
				{ .fd = fd, .events = POLLIN },
			};
			int ms = (int)((t_end - now_us()) / 1000) + 1;

			if (poll(pf, 2, ms) <= 0)
				continue;
			if (pf[0].revents & POLLIN)
				lcm_handle(lcm);
			if ((pf[1].revents & POLLIN) &&
			    recv(fd, rx, sizeof(rx), 0) > 0 && t_udp == 0)
				t_udp = now_us();
		}
		if (g_skel_at == 0 || t_udp == 0) {
			lost += i >= WARM;
		} else if (i >= WARM) {
			hop[n] = g_skel_at - t0;
			vmc[n] = t_udp - t0;
			added[n] = vmc[n] - hop[n];
			n++;
		}
		/* drain anything late, then pace at 100 Hz */
		while (recv(fd, rx, sizeof(rx), MSG_DONTWAIT) > 0)
			;
		while (now_us() < t0 + 10000)
			usleep(200);
	}
	kill(pid, SIGTERM);
	waitpid(pid, NULL, 0);
	if (n < N / 2) {
		printf("bench_vmc: only %d of %d frames measured (%d lost)\n",
		       n, N, lost);
		return 1;
	}
	printf("bench_vmc: %d frames (%d lost), 100 Hz, one in flight\n", n,
	       lost);
	stats("LCM hop (MOCAP_SKELETON)", hop, n);
	stats("MOCAP_SKELETON -> VMC packet", vmc, n);
	stats("added by the VMC path", added, n);
	{
		int k = (int)(0.99 * (n - 1));

		printf("ratio VMC p99 / LCM hop p99: %.2f; VMC p99 - LCM hop "
		       "p99: %.1f us\n", vmc[k] / hop[k], vmc[k] - hop[k]);
		/* two readings of "p99 added": per frame, and of the two
		 * distributions */
		printf("target: added p99 <= 1000 us: per frame %s, p99 "
		       "against p99 %s\n", added[k] <= 1000 ? "met" : "NOT met",
		       vmc[k] - hop[k] <= 1000 ? "met" : "NOT met");
	}
	{
		/* the same work in one process, timed call by call */
		static double build[N], send_us[N];
		struct vmc_out *v = vmc_out_open("127.0.0.1", ntohs(a.sin_port),
						 20, err, sizeof(err));
		char why[160];

		if (!v) {
			fprintf(stderr, "bench_vmc: %s\n", err);
			return 1;
		}
		pose_builder_reset(pb);
		for (int i = 0; i < N; i++) {
			struct body_pose p;
			double t0 = now_us(), t1, t2;

			pose_builder_step(pb, &sk[i % 600], &p);
			pose_msg_encode(&p, pbuf, sizeof(pbuf));
			t1 = now_us();
			vmc_out_handle(v, pbuf, sizeof(pbuf), why, sizeof(why));
			t2 = now_us();
			build[i] = t1 - t0;
			send_us[i] = t2 - t1;
			while (recv(fd, rx, sizeof(rx), MSG_DONTWAIT) > 0)
				;
		}
		stats("in process: pose build + encode", build, N);
		stats("in process: vmc_out_handle", send_us, N);
		vmc_out_close(v);
	}
	pose_builder_destroy(pb);
	sim_destroy(sm);
	free(fs);
	lcm_destroy(lcm);
	close(fd);
	return 0;
}
