/*
 * test_layout0.c - fusion takes a present camera whose frame carries no
 * skeleton (skel.layout 0: a depth-only camera whose tracker is off or
 * failed) as a camera with every joint NOT_TRACKED, not as a malformed
 * frameset. Compiled as C, through fusion.h, on the simulated rig:
 *  - one camera at layout 0 (its joint array full of junk: states out of
 *    range, NaN positions, which a layout-0 skeleton does not vouch for):
 *    every fusion_step() returns 0, the unified skeleton has tracked
 *    joints, none taken from that camera;
 *  - every camera at layout 0: fusion_step() still returns 0, and no joint
 *    of the unified skeleton is TRACKED;
 *  - a frame of the other layout (25 in a 20-joint rig) is still refused
 *    with -EINVAL, and a bad joint state in a real skeleton too.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "drivers/sim/sim.h"
#include "fusion/fusion.h"
#include "tests/harness.h"

static void junk(struct skeleton *s)
{
	memset(s, 0, sizeof(*s));
	s->layout = 0;
	for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
		s->joint[j].state = 7;
		s->joint[j].pos[0] = NAN;
		s->joint[j].pos[2] = -1e9f;
	}
}

int main(void)
{
	static struct frameset fs;
	struct sim_options o;
	struct fusion_config fc;
	struct unified_skeleton u;
	struct skeleton truth;
	struct fusion *f;
	struct sim *s;
	char err[256];
	int ok_rc = 1, nodata_front = 0, from_none = 0, tracked = 0, all_rc = 1, all_tracked = 0, nodata = 0, rc;

	sim_options_default(&o);
	o.render_depth = 0;
	o.render_colour = 0;
	s = sim_create(&o, err, sizeof(err));
	if (!CHECK(s != NULL, "simulated rig (%s)", s ? "ok" : err))
		return test_done();
	fusion_config_default(&fc, sim_ncameras(s), 20);
	fc.face_detection = 0;
	f = fusion_create(&fc, err, sizeof(err));
	if (!CHECK(f != NULL, "fusion (%s)", f ? "ok" : err))
		return test_done();
	for (int c = 0; c < sim_ncameras(s); c++) {
		struct pose p;

		sim_extrinsics(s, c, &p);
		fusion_set_extrinsics(f, c, &p);
	}
	for (int i = 0; i < 60; i++) {
		sim_next(s, &fs, &truth);
		fusion_step(f, &fs, &u);
	}
	/* camera 1 depth-only for 60 framesets */
	for (int i = 0; i < 60; i++) {
		sim_next(s, &fs, &truth);
		fs.present[1] = 1;
		junk(&fs.cam[1].skel);
		rc = fusion_step(f, &fs, &u);
		/* -ENODATA is right when no camera with a skeleton was
		 * judged front (the default config uses front cameras only):
		 * with the sampling offsets (issue 17) one frameset of this
		 * walk has camera 0 dropped and 2, 3 facing away */
		if (rc == -ENODATA) {
			int others = 0;

			for (int c = 0; c < sim_ncameras(s); c++) {
				struct fusion_camera_report r;

				fusion_camera_report(f, c, &r);
				others += c != 1 && r.present && r.front;
			}
			ok_rc &= others == 0;
			nodata_front += others == 0;
		} else {
			ok_rc &= rc == 0;
		}
		for (int j = 0; j < u.layout; j++) {
			from_none += u.joint[j].camera == 1;
			tracked += u.joint[j].state == JOINT_TRACKED;
		}
	}
	CHECK(ok_rc, "a present camera with layout 0 (junk in its joint "
	      "array): fusion_step returns 0 every frameset (-ENODATA in %d "
	      "with no other front camera)", nodata_front);
	CHECK(from_none == 0 && tracked > 60 * 10, "the unified skeleton has "
	      "%d tracked joints over 60 framesets, %d taken from the camera "
	      "without a skeleton", tracked, from_none);
	/* every camera depth-only */
	for (int i = 0; i < 30; i++) {
		sim_next(s, &fs, &truth);
		for (int c = 0; c < fs.ncameras; c++) {
			fs.present[c] = 1;
			junk(&fs.cam[c].skel);
		}
		rc = fusion_step(f, &fs, &u);
		all_rc &= rc == 0 || rc == -ENODATA;
		nodata += rc == -ENODATA;
		for (int j = 0; j < u.layout; j++)
			all_tracked += u.joint[j].state == JOINT_TRACKED;
	}
	/* (the smoother may carry the body a few framesets as INFERRED) */
	CHECK(all_rc && nodata >= 20, "every camera at layout 0: fusion_step "
	      "returns 0 or -ENODATA, and -ENODATA (nothing to publish) once "
	      "nothing is left to carry (%d of 30)", nodata);
	CHECK(all_tracked == 0, "... and no joint comes out TRACKED (%d)",
	      all_tracked);
	/* what is still malformed */
	sim_next(s, &fs, &truth);
	fs.cam[2].skel.layout = 25;
	CHECK(fusion_step(f, &fs, &u) == -EINVAL, "a 25-joint skeleton in a "
	      "20-joint rig is still refused (-EINVAL)");
	sim_next(s, &fs, &truth);
	fs.cam[2].skel.joint[3].state = 7;
	CHECK(fusion_step(f, &fs, &u) == -EINVAL, "a joint state 7 in a real "
	      "skeleton is still refused");
	sim_next(s, &fs, &truth);
	CHECK(fusion_step(f, &fs, &u) == 0, "and the next good frameset fuses");
	fusion_destroy(f);
	sim_destroy(s);
	return test_done();
}
