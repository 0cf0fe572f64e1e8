/*
 * bench_recorder.c - what recording costs the frame loop: recorder_write()
 * per message (median, p99) for a skeleton-sized message (600 B), a camera
 * frame with a depth summary (64 KiB) and a raw 640x480 depth image
 * (600 KiB), against the baseline measured in the same run: a memcpy of
 * the same bytes into a preallocated ring of the queue's size, advancing
 * like the queue does (so cold in cache like it), the least any copying
 * queue can cost. Big messages are paced below the disk's drain rate, as
 * a 30 Hz loop would be; drops are reported. And the writer thread's
 * sustained drain rate to /tmp.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "daemon/recorder.h"

#define N 5000

static double now_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

static void stats(double *v, int n, double *med, double *p99)
{
	qsort(v, (size_t)n, sizeof(*v), cmp);
	*med = v[n / 2];
	*p99 = v[n * 99 / 100];
}

int main(void)
{
	static const size_t sizes[] = { 600, 64 << 10, 600 << 10 };
	static const int counts[] = { N, N, 500 };
	static const int pause_us[] = { 0, 200, 4000 };
	const size_t ring = 256u << 20;
	size_t doff = 0;
	static double tw[N], tb[N];
	char dir[] = "/tmp/mocap-bench-XXXXXX", err[256], cmd[128];
	struct recorder_config cfg = { 0 };
	struct recorder_status st;
	struct recorder *r;
	uint8_t *src, *dst;
	size_t k;

	if (!mkdtemp(dir))
		return 1;
	cfg.dir = dir;
	cfg.queue_bytes = 256u << 20;
	r = recorder_open(&cfg, err, sizeof(err));
	src = calloc(1, 600 << 10);
	dst = malloc(ring);
	if (dst)
		memset(dst, 1, ring);
	if (!r || !src || !dst) {
		printf("cannot open recorder: %s\n", err);
		return 1;
	}
	printf("recorder_write() per message vs memcpy of the same bytes, "
	       "writer draining to %s\n", dir);
	for (k = 0; k < sizeof(sizes) / sizeof(sizes[0]); k++) {
		size_t len = sizes[k];
		int i, drops = 0, ok = 0, n = counts[k];
		double mw, pw, mb, pb, t0, bytes;

		recorder_start(r, 1765000000000000LL, NULL);
		for (i = 0; i < n; i++) {
			double a, w;

			if (doff + len > ring)
				doff = 0;
			a = now_ns();
			memcpy(dst + doff, src, len);
			tb[i] = now_ns() - a;
			doff += (len + 31) & ~(size_t)7;
			__asm__ volatile("" ::: "memory");
			src[0] = (uint8_t)i;
			a = now_ns();
			if (recorder_write(r, "MOCAP_CAMERA", i, src, len) < 0) {
				drops++;
			} else {
				w = now_ns() - a;
				tw[ok++] = w;
			}
			if (pause_us[k])
				usleep((unsigned)pause_us[k]);
		}
		t0 = now_ns();
		recorder_stop(r);
		do {
			usleep(1000);
			recorder_status(r, &st);
		} while (st.events + st.drops < n && now_ns() - t0 < 60e9);
		bytes = (double)st.bytes;
		if (ok == 0) {
			printf("  %7zu B: every write dropped\n", len);
			continue;
		}
		stats(tw, ok, &mw, &pw);
		stats(tb, n, &mb, &pb);
		printf("  %7zu B x %d: recorder_write median %7.2f us p99 %7.2f us"
		       " | memcpy median %7.2f us p99 %7.2f us | ratio "
		       "memcpy/ours (median) %.2f | drops %d | %.0f MB in file\n",
		       len, n, mw / 1e3, pw / 1e3, mb / 1e3, pb / 1e3, mb / mw,
		       drops, bytes / 1e6);
	}
	/* Sustained drain: a burst the queue holds, timed to the last sync. */
	{
		size_t len = 600 << 10;
		int i, n = 300;
		double t0 = now_ns(), t1;

		recorder_start(r, 1765000000000000LL, NULL);
		for (i = 0; i < n; i++)
			while (recorder_write(r, "MOCAP_CAMERA", i, src, len) < 0)
				usleep(100);
		recorder_stop(r);
		do {
			usleep(1000);
			recorder_status(r, &st);
		} while (st.events < n && now_ns() - t0 < 60e9);
		t1 = now_ns();
		printf("  writer drain to %s: %.0f MB/s (%d x %zu B, stop "
		       "includes fdatasync)\n", dir,
		       (double)st.bytes / ((t1 - t0) / 1e9) / 1e6, n, len);
	}
	recorder_close(r);
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	if (system(cmd) != 0)
		return 1;
	free(src);
	free(dst);
	return 0;
}
