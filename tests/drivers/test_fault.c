/*
 * test_fault.c - the "faulty:" source (drivers/fault.c) around the real
 * simulator: a camera that disappears for exactly the configured frames
 * and comes back, a stalled camera whose frames come out late by the
 * configured time, option errors, and that the other cameras never miss a
 * frame meanwhile.
 */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "drivers/clock.h"
#include "drivers/fault.h"
#include "drivers/sim/sim.h"
#include "drivers/source.h"
#include "tests/harness.h"

int main(void)
{
	struct sim_options so;
	struct source_options opt = { 0 };
	struct frame_buf fb = { 0 };
	struct fault_options fo;
	struct fault_stats st;
	char err[512], why[256];
	void *impl = NULL;
	int64_t count[MOCAP_MAX_CAMERAS] = { 0 }, gap_at = -1, back_at = -1;
	int64_t last_seq2 = -1, n = 0;
	int lost_msg = 0, rc;

	sim_options_default(&so);
	so.width = 160;
	so.height = 120;
	so.frames = 300;
	so.drop_rate = 0;
	so.render_depth = so.render_colour = 0;
	opt.sim = &so;

	rc = fault_options_parse(&fo, "lose_camera=9", why, sizeof(why));
	CHECK(rc == -EINVAL && strstr(why, "lose_camera") && strstr(why, "'9'"),
	      "lose_camera=9 rejected: %s", why);
	rc = fault_options_parse(&fo, "stall=1", why, sizeof(why));
	CHECK(rc == -EINVAL && strstr(why, "unknown key 'stall'"),
	      "unknown key rejected: %s", why);
	rc = fault_options_parse(&fo, "lose_camera=2,lose_at=100,"
				 "lose_frames=60;sim:box", why, sizeof(why));
	CHECK(rc == 0 && fo.lose_camera == 2 && fo.lose_at == 100 &&
	      fo.lose_frames == 60 && !strcmp(fo.inner, "sim:box"),
	      "options and the inner URL parse");
	CHECK(source_known("faulty:lose_camera=1"), "source_known(faulty:)");

	rc = fault_source_ops.open(&impl, "lose_camera=2,lose_at=100,"
				   "lose_frames=60;sim", &opt, err,
				   sizeof(err));
	CHECK(rc == 0, "open around sim (%s)", rc ? err : "ok");
	if (rc)
		return test_done();
	CHECK(fault_source_ops.ncameras(impl) == 4,
	      "the rig keeps its 4 cameras");
	while ((rc = fault_source_ops.read(impl, &fb)) != -ENODATA) {
		int c = fb.f.camera;

		if (rc <= 0)
			continue;
		n++;
		count[c]++;
		if (c == 2) {
			/* sequence numbers of camera 2 jump over the loss */
			if (last_seq2 >= 0 && fb.f.sequence != last_seq2 + 1) {
				gap_at = last_seq2 + 1;
				back_at = fb.f.sequence;
			}
			last_seq2 = fb.f.sequence;
		}
		if (c == 0 && count[2] == 100 &&
		    strstr(fault_source_ops.error(impl), "camera 2 lost"))
			lost_msg = 1;
	}
	fault_source_stats(impl, &st);
	CHECK(count[0] == 300 && count[1] == 300 && count[3] == 300,
	      "cameras 0, 1, 3 give all 300 frames meanwhile");
	CHECK(count[2] == 240 && st.lost == 60, "camera 2 gives 240: 60 lost "
	      "(%lld, %lld)", (long long)count[2], (long long)st.lost);
	CHECK(gap_at == 100 && back_at == 160, "it disappears at its frame 100"
	      " and is back at 160 (%lld..%lld)", (long long)gap_at,
	      (long long)back_at);
	CHECK(lost_msg, "while lost, error() names camera 2");
	CHECK(fault_source_ops.error(impl)[0] == '\0',
	      "once back, error() is empty again");
	fault_source_ops.close(impl);

	/* a stall of 100 ms on camera 1, frames 20..29, paced in real time */
	so.frames = 60;
	opt.realtime = 1;
	rc = fault_source_ops.open(&impl, "stall_camera=1,stall_at=20,"
				   "stall_frames=10,stall_ms=100;sim", &opt,
				   err, sizeof(err));
	CHECK(rc == 0, "open a stalled-camera rig (%s)", rc ? err : "ok");
	if (rc)
		return test_done();
	int64_t late_min = INT64_MAX, late_max = 0, t_first = 0;
	int ontime = 1, got1 = 0;
	int64_t first_utime = 0;
	for (;;) {
		int64_t due = fault_source_ops.next_due(impl), now = mono_us();

		if (due > now) {
			struct timespec ts = { 0, (due - now) * 1000 };
			nanosleep(&ts, NULL);
		}
		rc = fault_source_ops.read(impl, &fb);
		if (rc == -ENODATA)
			break;
		if (rc <= 0)
			continue;
		now = mono_us();
		if (!t_first) {
			t_first = now;
			first_utime = fb.f.sequence;
		}
		/* how late vs. when the sim's pacing made it available: its
		 * frameset's due time (the frame's utime also carries the
		 * camera's sampling offset, issue 17, which pacing does not) */
		int64_t lateness = (now - t_first) -
				   (fb.f.sequence - first_utime) * 33333;
		if (fb.f.camera == 1 && fb.f.sequence >= 20 &&
		    fb.f.sequence < 30) {
			got1++;
			if (lateness < late_min)
				late_min = lateness;
			if (lateness > late_max)
				late_max = lateness;
		} else if (lateness > 40000) {
			ontime = 0;
		}
	}
	fault_source_stats(impl, &st);
	CHECK(got1 == 10 && st.delayed == 10 && st.hold_dropped == 0,
	      "the 10 stalled frames all come out (%d)", got1);
	CHECK(late_min >= 95000 && late_max < 160000, "each about 100 ms late "
	      "(%.0f..%.0f ms)", late_min / 1e3, late_max / 1e3);
	CHECK(ontime, "every other frame on time (< 40 ms)");
	fault_source_ops.close(impl);
	return test_done();
}
