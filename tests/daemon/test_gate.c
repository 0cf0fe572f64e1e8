/*
 * test_gate.c - the plausibility gate (daemon/gate.h): joints outside the
 * sensor's range, beyond a sane lateral extent, on bones longer than a
 * human's or faster than a human are refused and counted by reason; a
 * skeleton mostly implausible is dropped whole; a corrupt time stamp costs
 * one frame, a clock step one frame and is then mapped; times from outside
 * at the ends of int64 never overflow (run under UBSan by make asan).
 */
#include <errno.h>
#include <stdint.h>
#include <string.h>

#include "daemon/gate.h"
#include "tests/harness.h"

#define P 33333
#define T0 1700000000000000LL

/* A standing body 2.5 m in front of the camera, every joint TRACKED:
 * joint j at its layout's place, so that bones are human. */
static void body(struct camera_frame *f, int cam, int64_t utime, float dz)
{
	const struct skeleton_layout *lay = skeleton_layout_get(20);

	memset(f, 0, sizeof(*f));
	f->camera = cam;
	f->utime = utime;
	f->skel.layout = 20;
	/* place each child 0.2 m below or beside its parent */
	f->skel.joint[0].pos[0] = 0.0f;
	f->skel.joint[0].pos[1] = 0.0f;
	f->skel.joint[0].pos[2] = 2.5f + dz;
	f->skel.joint[0].state = JOINT_TRACKED;
	for (int b = 0; b < lay->nbones; b++) {
		int pa = lay->bones[b].parent, ch = lay->bones[b].child;

		memcpy(f->skel.joint[ch].pos, f->skel.joint[pa].pos,
		       sizeof(f->skel.joint[ch].pos));
		f->skel.joint[ch].pos[b % 2] += (b % 3 == 0 ? -0.2f : 0.2f);
		f->skel.joint[ch].state = JOINT_TRACKED;
	}
}

static int tracked(const struct camera_frame *f)
{
	int n = 0;

	for (int j = 0; j < 20; j++)
		n += f->skel.joint[j].state != JOINT_NOT_TRACKED;
	return n;
}

int main(void)
{
	struct gate *g = gate_create(4, P);
	struct gate_camera_stats st;
	struct camera_frame f;
	int64_t t = T0, now = 1000000;
	int rc;

	CHECK(g != NULL, "create a gate for 4 cameras");
	CHECK(gate_create(0, P) == NULL && gate_create(9, P) == NULL &&
	      gate_create(4, 0) == NULL, "0 or 9 cameras, period 0: refused");

	body(&f, 0, t, 0.0f);
	CHECK(gate_frame(g, &f, now) == 0 && tracked(&f) == 20,
	      "a plausible body passes whole (%d of 20 joints)", tracked(&f));

	/* depth */
	t += P;
	body(&f, 1, t, 0.0f);
	f.skel.joint[0].pos[2] = 200.0f;
	rc = gate_frame(g, &f, now);
	gate_camera_stats(g, 1, &st);
	CHECK(rc == 0 && f.skel.joint[0].state == JOINT_NOT_TRACKED &&
	      tracked(&f) == 19 && st.refused[GATE_DEPTH] == 1,
	      "a hip at 200 m: that joint refused (depth %lld), 19 others "
	      "pass (%d)", (long long)st.refused[GATE_DEPTH], tracked(&f));
	body(&f, 1, t, 0.0f);
	f.skel.joint[3].pos[2] = 0.05f;
	gate_frame(g, &f, now);
	gate_camera_stats(g, 1, &st);
	CHECK(f.skel.joint[3].state == JOINT_NOT_TRACKED &&
	      st.refused[GATE_DEPTH] == 2, "a head at 5 cm: refused (depth)");
	body(&f, 1, t, 0.0f);
	f.skel.joint[3].pos[2] = -2.0f;
	gate_frame(g, &f, now);
	CHECK(f.skel.joint[3].state == JOINT_NOT_TRACKED,
	      "a joint behind the sensor: refused");

	/* lateral */
	body(&f, 2, t, 0.0f);
	f.skel.joint[7].pos[0] = 50.0f;
	gate_frame(g, &f, now);
	gate_camera_stats(g, 2, &st);
	CHECK(f.skel.joint[7].state == JOINT_NOT_TRACKED &&
	      st.refused[GATE_LATERAL] == 1 && st.refused[GATE_DEPTH] == 0,
	      "a hand 50 m to the side: refused (lateral)");

	/* bones: a wrist 1.5 m from its elbow, in range */
	body(&f, 3, t, 0.0f);
	f.skel.joint[V1_HAND_LEFT].pos[1] += 1.5f;
	gate_frame(g, &f, now);
	gate_camera_stats(g, 3, &st);
	CHECK(f.skel.joint[V1_HAND_LEFT].state == JOINT_NOT_TRACKED &&
	      f.skel.joint[V1_WRIST_LEFT].state == JOINT_TRACKED &&
	      st.refused[GATE_BONE] == 1 && tracked(&f) == 19,
	      "a hand 1.5 m off its wrist: the hand refused, not the wrist "
	      "(bone %lld)", (long long)st.refused[GATE_BONE]);

	/* speed: the whole body 3 m further in one frame */
	t += P;
	body(&f, 0, t - 2 * P, 0.0f);
	gate_frame(g, &f, now);
	body(&f, 0, t, 3.0f);
	gate_frame(g, &f, now);
	gate_camera_stats(g, 0, &st);
	CHECK(tracked(&f) == 0 && st.refused[GATE_SPEED] == 20 &&
	      st.refused[GATE_SKELETON] == 1,
	      "a body 3 m further in 67 ms: refused for speed (%lld), the "
	      "skeleton dropped whole (%lld)",
	      (long long)st.refused[GATE_SPEED],
	      (long long)st.refused[GATE_SKELETON]);
	t += P;
	body(&f, 0, t, 3.0f);
	gate_frame(g, &f, now);
	CHECK(tracked(&f) == 20,
	      "the next frame there passes: a real move costs one frame");
	t += P;
	body(&f, 0, t, 3.25f);
	gate_frame(g, &f, now);
	CHECK(tracked(&f) == 20, "25 cm in a frame (a tracker's jump) passes");

	/* time: a corrupt stamp */
	t += P;
	body(&f, 1, t + 315360000LL * 1000000, 0.0f);
	rc = gate_frame(g, &f, now);
	gate_camera_stats(g, 1, &st);
	CHECK(rc == -ETIME && st.refused[GATE_TIME] == 1,
	      "a frame stamped 10 years ahead: refused (rc %d, time %lld)",
	      rc, (long long)st.refused[GATE_TIME]);
	t += P;
	body(&f, 1, t, 0.0f);
	CHECK(gate_frame(g, &f, now) == 0 && f.utime == t,
	      "the next frame, on time, passes unchanged");
	for (int c = 0; c < 4; c++) {
		body(&f, c, t, 0.0f);
		gate_frame(g, &f, now);
	}

	/* time: a live stream silent for 3 s comes back as it is */
	t += 3000000;
	now += 3000000;
	for (int c = 0; c < 4; c++) {
		body(&f, c, t, 0.0f);
		rc = gate_frame(g, &f, now);
		if (rc || f.utime != t)
			break;
	}
	CHECK(rc == 0 && f.utime == t, "every camera silent 3 s (by the "
	      "monotonic clock too): its frames pass, their times unchanged");
	body(&f, 0, t + 3000000, 0.0f);
	CHECK(gate_frame(g, &f, now + 33333) == -ETIME,
	      "but 3 s ahead after 33 ms: refused");

	/* time: every camera's clock steps back 10 s */
	{
		int64_t step = -10000000, first_ok = 0, prev = t;
		int refused = 0, back = 0;

		for (int k = 1; k <= 5; k++)
			for (int c = 0; c < 4; c++) {
				body(&f, c, t + k * P + step, 0.0f);
				if (gate_frame(g, &f, now) < 0) {
					refused++;
					continue;
				}
				if (!first_ok)
					first_ok = f.utime;
				back += f.utime < prev;
				prev = f.utime > prev ? f.utime : prev;
			}
		CHECK(refused == 4, "a 10 s step back of every clock: one "
		      "frame per camera refused (%d)", refused);
		CHECK(back == 0 && first_ok > t,
		      "after it, times are mapped on: never back (%d), "
		      "after the last frame before the step", back);
	}

	/* the ends of int64 */
	body(&f, 2, INT64_MAX, 0.0f);
	CHECK(gate_frame(g, &f, now) == -ETIME, "utime INT64_MAX: refused");
	body(&f, 2, INT64_MIN, 0.0f);
	CHECK(gate_frame(g, &f, now) == -ETIME,
	      "utime INT64_MIN just after it: refused, no overflow");
	body(&f, 2, INT64_MIN + 1, 0.0f);
	CHECK(gate_frame(g, &f, now) == -ETIME,
	      "INT64_MIN + 1, continuing from INT64_MIN: a step no "
	      "arithmetic maps, refused");

	body(&f, 9, t, 0.0f);
	CHECK(gate_frame(g, &f, now) == -EINVAL, "camera 9 of 4: -EINVAL");
	CHECK(gate_camera_stats(g, 4, &st) == -EINVAL,
	      "stats of camera 4 of 4: -EINVAL");
	CHECK(gate_refused(g) > 0, "gate_refused() sums them (%lld)",
	      (long long)gate_refused(g));
	CHECK(!strcmp(gate_reason_name(GATE_TIME), "time") &&
	      !strcmp(gate_reason_name(99), "?"), "reason names");
	gate_destroy(g);
	gate_destroy(NULL);
	return test_done();
}
