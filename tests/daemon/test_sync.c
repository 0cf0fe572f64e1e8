/*
 * test_sync.c - framesets by capture time: offsets, drops, late frames,
 * a stalled camera and the deadline, overflow; free-running cameras
 * sampling anywhere in the period, with jitter, a clock that drifts, and
 * a camera back at a new phase.
 */
#include <errno.h>
#include <string.h>

#include "daemon/sync.h"
#include "tests/harness.h"

#define P 33333

static struct sync *s;

static void push(int cam, int64_t utime, int64_t now)
{
	struct frame_buf *fb = sync_slot(s);

	memset(&fb->f, 0, sizeof(fb->f));
	fb->f.camera = cam;
	fb->f.utime = utime;
	fb->f.sequence = utime / P;
	fb->f.skel.layout = 20;
	sync_push(s, now);
}

/* Deterministic jitter, -1000..+1000 µs (fixed seed). */
static uint32_t rng = 20261217;
static int64_t jitter(void)
{
	rng = rng * 1664525u + 1013904223u;
	return (int64_t)(rng >> 8) % 2001 - 1000;
}

/*
 * ncam free-running cameras: camera c samples instant i at
 * base + i * period[c] + phase[c] + jitter, and its frames arrive in time
 * order with the others'. Counts framesets, those with every camera, the
 * largest distance of a member's stamp from its frameset's utime, and the
 * late and missing frames per camera after the first `warm` framesets.
 */
struct run {
	int framesets, complete;
	int64_t worst_shift;
	int64_t late[4], missing[4];
};

static void free_running(int ncam, const int64_t *period, const int64_t *phase,
			 int instants, int warm, struct run *r)
{
	struct frameset fs;
	struct sync_camera_stats st;
	int next[4] = { 0 };
	int64_t base = 7000000, late0[4] = { 0 }, miss0[4] = { 0 };

	memset(r, 0, sizeof(*r));
	s = sync_create(ncam, P, 50000, 0, 0);
	for (;;) {
		int c = -1;
		int64_t best = 0;

		for (int k = 0; k < ncam; k++) {
			int64_t u = base + next[k] * period[k] + phase[k];
			if (next[k] < instants && (c < 0 || u < best)) {
				c = k;
				best = u;
			}
		}
		if (c < 0)
			break;
		push(c, best + jitter(), best - base);
		next[c]++;
		while (sync_pop(s, best - base, 0, &fs) == 1) {
			int all = 1;

			if (r->framesets == warm)
				for (int k = 0; k < ncam; k++) {
					sync_camera_stats(s, k, &st);
					late0[k] = st.late;
					miss0[k] = st.missing;
				}
			r->framesets++;
			for (int k = 0; k < ncam; k++) {
				int64_t d;

				if (!fs.present[k]) {
					all = 0;
					continue;
				}
				d = fs.cam[k].utime - fs.utime;
				d = d < 0 ? -d : d;
				if (r->framesets > warm && d > r->worst_shift)
					r->worst_shift = d;
			}
			if (r->framesets > warm)
				r->complete += all;
		}
	}
	/* (what is still pending, the rig's last instant, is not counted) */
	for (int k = 0; k < ncam; k++) {
		sync_camera_stats(s, k, &st);
		r->late[k] = st.late - late0[k];
		r->missing[k] = st.missing - miss0[k];
	}
	sync_destroy(s);
}

int main(void)
{
	struct frameset fs;
	struct sync_camera_stats st;
	int64_t offs[4] = { 0, 4000, -3000, 9000 };
	int ok = 1, n = 0;

	s = sync_create(4, P, 50000, 0, 0);
	CHECK(s != NULL, "create a 4-camera sync");
	CHECK(sync_create(0, P, 50000, 0, 0) == NULL &&
	      sync_create(9, P, 50000, 0, 0) == NULL,
	      "0 or 9 cameras are refused");

	/* 10 instants, clock offsets up to 9 ms, in camera order. */
	for (int i = 0; i < 10; i++) {
		for (int c = 0; c < 4; c++) {
			push(c, 1000000 + i * P + offs[c], i * P);
			while (sync_pop(s, i * P, 0, &fs) == 1) {
				if (fs.frame != n || fs.ncameras != 4)
					ok = 0;
				for (int k = 0; k < 4; k++)
					if (!fs.present[k] || fs.cam[k].utime !=
					    1000000 + n * P + offs[k])
						ok = 0;
				n++;
			}
		}
	}
	CHECK(ok && n == 10, "10 complete framesets, each with the right "
	      "frame of every camera (%d)", n);

	/* Camera 2 drops instant 10: the frameset goes out without it as
	 * soon as camera 2's next frame shows it has none. */
	int64_t t = 1000000 + 10 * P;
	push(0, t, 10 * P);
	push(1, t + 4000, 10 * P);
	push(3, t + 9000, 10 * P);
	CHECK(sync_pop(s, 10 * P + 1000, 0, &fs) == 0,
	      "incomplete frameset waits (camera 2 may still come)");
	push(2, t + P - 3000, 11 * P);
	CHECK(sync_pop(s, 11 * P, 0, &fs) == 1 && !fs.present[2] &&
	      fs.present[0] && fs.present[3] && fs.frame == 10,
	      "frameset 10 completes without camera 2 once its next frame "
	      "arrives");
	sync_camera_stats(s, 2, &st);
	CHECK(st.missing == 1, "camera 2 counted missing once (%lld)",
	      (long long)st.missing);

	/* A late frame (older than the last frameset) is dropped. */
	push(0, t + 1000, 11 * P);
	sync_camera_stats(s, 0, &st);
	CHECK(st.late == 1, "a late frame is dropped and counted");

	/* Camera 3 stalls: the deadline (50 ms after the first frame of the
	 * instant arrived) releases the frameset. */
	t = 1000000 + 11 * P;
	int64_t now = 11 * P;
	push(0, t, now);
	push(1, t + 4000, now);
	/* camera 2's frame for 11 is already pending from above */
	CHECK(sync_pop(s, now + 20000, 0, &fs) == 0,
	      "before the deadline the frameset waits for camera 3");
	CHECK(sync_deadline(s) == now + 50000, "deadline is first arrival "
	      "+ 50 ms");
	CHECK(sync_pop(s, now + 50000, 0, &fs) == 1 && !fs.present[3] &&
	      fs.present[0] && fs.present[1] && fs.present[2],
	      "at the deadline it goes out with the three live cameras");

	/* Flush at the end of the source. */
	push(0, t + P, now + 60000);
	CHECK(sync_pop(s, now + 60000, 1, &fs) == 1 && fs.present[0] &&
	      !fs.present[1], "flush completes what is pending");
	CHECK(sync_pop(s, now + 60000, 1, &fs) == 0, "then nothing is left");

	/* A camera id outside the rig. */
	struct frame_buf *fb = sync_slot(s);
	fb->f.camera = 5;
	CHECK(sync_push(s, now) == -EINVAL, "camera 5 of 4 is refused");

	/* Overflow: camera 0 runs 6 frames ahead of a silent rig. */
	struct sync *s2 = s;
	s = sync_create(2, P, 10 * P, 0, 0);
	for (int i = 0; i < 6; i++)
		push(0, 5000000 + i * P, 0);
	sync_camera_stats(s, 0, &st);
	CHECK(st.overflow == 2 && st.frames == 6, "ring of 4: two oldest "
	      "frames overwritten and counted (%lld)", (long long)st.overflow);
	sync_destroy(s);
	sync_destroy(s2);

	/* Four Kinects on their own clocks, sampling a quarter period
	 * apart (no window from one camera's stamp holds them all), 1 ms of
	 * jitter: after a settling second every frameset holds every camera,
	 * none is late or missing, and no camera is more than its share of
	 * the spread (3/8 period) plus the jitter from the frameset's
	 * instant. */
	struct run r;
	const int64_t same[4] = { P, P, P, P };
	const int64_t quarter[4] = { 0, P / 4, P / 2, 3 * P / 4 };
	free_running(4, same, quarter, 600, 30, &r);
	CHECK(r.complete == r.framesets - 30 && r.framesets == 600,
	      "free-running, a quarter period apart: %d of %d framesets after "
	      "the first 30 hold all four cameras (600 instants)", r.complete,
	      r.framesets - 30);
	CHECK(r.late[0] + r.late[1] + r.late[2] + r.late[3] == 0 &&
	      r.missing[0] + r.missing[1] + r.missing[2] + r.missing[3] == 0,
	      "... no frame late or missing (late %lld %lld %lld %lld)",
	      (long long)r.late[0], (long long)r.late[1],
	      (long long)r.late[2], (long long)r.late[3]);
	CHECK(r.worst_shift <= 3 * P / 8 + P / 16 + 1000,
	      "... each camera within 3/8 period + sync's margin (1/16) + "
	      "jitter of the frameset's instant (worst %.1f ms)",
	      r.worst_shift / 1000.0);

	/* The same rig, camera 3's clock 0.2 % fast: it gains a whole period
	 * every 500 frames. Its phase follows; each time it wraps one of its
	 * frames has no frameset of its own (late) and nothing else is
	 * lost. */
	const int64_t fast[4] = { P, P, P, P - P / 500 };
	free_running(4, fast, quarter, 1500, 30, &r);
	CHECK(r.missing[0] + r.missing[1] + r.missing[2] == 0 &&
	      r.late[0] + r.late[1] + r.late[2] == 0,
	      "camera 3 drifting: cameras 0-2 never late or missing (%lld "
	      "%lld %lld)", (long long)r.missing[0], (long long)r.missing[1],
	      (long long)r.missing[2]);
	CHECK(r.late[3] >= 2 && r.late[3] <= 4 && r.missing[3] <= 2,
	      "... camera 3 loses only the frames it gained (3 periods over "
	      "1500 frames: late %lld, missing %lld)", (long long)r.late[3],
	      (long long)r.missing[3]);
	CHECK(r.worst_shift <= P / 2 + P / 16 + 1000 + 8 * (P / 500),
	      "... and every member stays within half a period + the margin "
	      "+ jitter + its phase's lag (8 frames of drift) of its "
	      "frameset (worst %.1f ms)", r.worst_shift / 1000.0);

	/* Camera 1 is unplugged for 2 s and comes back sampling half a
	 * period later: it is placed anew, not split across framesets. */
	s = sync_create(2, P, 50000, 0, 0);
	int n2 = 0, both = 0;
	for (int i = 0; i < 300; i++) {
		int64_t u = 9000000 + (int64_t)i * P;
		int64_t ph = i < 100 ? 2000 : 2000 + P / 2;

		push(0, u + jitter(), (int64_t)i * P);
		if (i < 40 || i >= 100)
			push(1, u + ph + jitter(), (int64_t)i * P + 1);
		while (sync_pop(s, (int64_t)i * P + 1, 0, &fs) == 1) {
			n2++;
			both += i >= 110 && fs.present[0] && fs.present[1];
		}
	}
	CHECK(both >= 185, "a camera back at a new phase is in every "
	      "frameset again within 10 framesets (%d of the last 190, %d "
	      "framesets)", both, n2);
	sync_destroy(s);
	return test_done();
}
