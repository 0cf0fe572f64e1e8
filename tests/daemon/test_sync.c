/*
 * test_sync.c - framesets by capture time: offsets, drops, late frames,
 * a stalled camera and the deadline, overflow.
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
	return test_done();
}
