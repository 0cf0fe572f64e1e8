/*
 * test_sim_model.c - the virtual Kinects' error model measured against the
 * simulator's own ground truth: jitter when faced, left/right swapped from
 * behind, INFERRED far-side joints, NOT_TRACKED out of view, tracking
 * failures (more under fast motion), and depth at each visible joint equal
 * to the rendered surface within the noise model; and the world the
 * depth-only tracker is tested in: body presets, the newer scenarios
 * within human joint limits, leave, surface detail and the bystander.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/sim/sim.h"
/* the bystander's place, for the closest-approach check only */
#include "drivers/sim/sim_internal.h"
#include "tests/harness.h"

static struct sim *make2(const char *scenario, uint64_t seed, int frames,
			 int images, const char *extra_key, const char *extra,
			 const char *key2, const char *val2);

static struct sim *make(const char *scenario, uint64_t seed, int frames,
			int images, const char *extra_key, const char *extra)
{
	return make2(scenario, seed, frames, images, extra_key, extra, NULL,
		     NULL);
}

static struct sim *make2(const char *scenario, uint64_t seed, int frames,
			 int images, const char *extra_key, const char *extra,
			 const char *key2, const char *val2)
{
	struct sim_options o;
	char err[256], why[128];
	struct sim *s;

	sim_options_default(&o);
	sim_options_set(&o, "scenario", scenario, why, sizeof(why));
	o.seed = seed;
	o.frames = frames;
	o.start_utime = 1;
	o.jitter_m = 0.01;
	o.render_depth = images;
	o.render_colour = 0;
	if (extra_key && sim_options_set(&o, extra_key, extra, why,
					 sizeof(why)) < 0)
		printf("# bad %s: %s\n", extra_key, why);
	if (key2 && sim_options_set(&o, key2, val2, why, sizeof(why)) < 0)
		printf("# bad %s: %s\n", key2, why);
	s = sim_create(&o, err, sizeof(err));
	if (!s)
		printf("# sim_create: %s\n", err);
	return s;
}

/* A rig with three more key = value options (depth images only). */
static struct sim *make_kv(const char *scenario, uint64_t seed, int frames,
			   int images, const char *k1, const char *v1,
			   const char *k2, const char *v2, const char *k3,
			   const char *v3)
{
	struct sim_options o;
	char err[256], why[128];
	const char *kv[6] = {k1, v1, k2, v2, k3, v3};
	struct sim *s;

	sim_options_default(&o);
	sim_options_set(&o, "scenario", scenario, why, sizeof(why));
	o.seed = seed;
	o.frames = frames;
	o.start_utime = 1;
	o.jitter_m = 0.01;
	o.render_depth = images;
	o.render_colour = 0;
	for (int i = 0; i < 6; i += 2)
		if (kv[i] && sim_options_set(&o, kv[i], kv[i + 1], why,
					     sizeof(why)) < 0)
			printf("# bad %s: %s\n", kv[i], why);
	s = sim_create(&o, err, sizeof(err));
	if (!s)
		printf("# sim_create: %s\n", err);
	return s;
}

static void to_world(const struct sim *s, int c, const float *p, float *w)
{
	struct pose e;

	sim_extrinsics(s, c, &e);
	pose_apply(&e, p, w);
}

static float dist(const float *a, const float *b)
{
	float d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};

	return sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

static const struct skeleton_layout *L;

/*
 * Jitter of camera 0's TRACKED joints while the actor's facing is within
 * [lo, hi) degrees, normalised by the model's sigma: jitter_m x (1 + v/2)
 * x the view factor (1 + view_noise sin^2(facing)). Returns the normalised
 * rms; *raw the rms in metres.
 */
static double jitter_rms(const char *scenario, uint64_t seed, double lo,
			 double hi, double *raw, long *frames, double *mean,
			 long *big, long *samples)
{
	struct sim *s = make(scenario, seed, 600, 0, "failure_rate", "0");
	struct frameset fs;
	struct skeleton t;
	double sum2 = 0, sum = 0, raw2 = 0;
	long n = 0;

	*frames = *big = 0;
	if (!CHECK(s, "%s rig created", scenario))
		return NAN;
	while (sim_next(s, &fs, &t) == 0) {
		struct sim_cam_truth ct;

		sim_camera_truth(s, 0, &ct);
		if (!fs.present[0] || ct.facing_deg < lo || ct.facing_deg >= hi)
			continue;
		(*frames)++;
		for (int j = 0; j < L->njoints; j++) {
			float w[3];
			double sig = 0.01 * (1 + ct.joint_speed_mps[j] / 2) *
				     ct.view_factor;

			if (fs.cam[0].skel.joint[j].state != JOINT_TRACKED)
				continue;
			to_world(s, 0, fs.cam[0].skel.joint[j].pos, w);
			for (int i = 0; i < 3; i++) {
				double d = w[i] - t.joint[j].pos[i], e = d / sig;

				sum += e;
				sum2 += e * e;
				raw2 += d * d;
				n++;
				*big += fabs(e) > 5;
			}
		}
	}
	sim_destroy(s);
	*samples = n;
	*mean = sum / (n ? n : 1);
	*raw = sqrt(raw2 / (n ? n : 1));
	return sqrt(sum2 / (n ? n : 1));
}

/* Faced: N(0, sigma). Side views: the same law at the view factor's
 * sigma, so in metres clearly noisier than faced. */
static void test_front_jitter(uint64_t seed)
{
	double raw_f, raw_s, mean, rms;
	long faced, side, big, n;

	rms = jitter_rms("idle", seed, 0, 30, &raw_f, &faced, &mean, &big, &n);
	printf("# front camera: normalised error rms %.3f, mean %.3f, %.1f mm\n",
	       rms, mean, 1000 * raw_f);
	CHECK(faced > 500, "idle actor faces camera 0 (%ld frames)", faced);
	CHECK(n > 20000, "tracked joints measured (%ld samples)", n);
	CHECK(rms > 0.85 && rms < 1.2, "front sensor error within the "
	      "configured jitter: rms %.3f sigma (want 0.85..1.2)", rms);
	CHECK(fabs(mean) < 0.05, "front sensor unbiased (mean %.3f sigma)", mean);
	CHECK(big <= n / 10000 + 2, "no error beyond 5 sigma (%ld)", big);

	rms = jitter_rms("walk", seed, 55, 90, &raw_s, &side, &mean, &big, &n);
	printf("# side view (55-90 deg): normalised rms %.3f, %.1f mm\n", rms,
	       1000 * raw_s);
	CHECK(side > 60 && n > 2000, "walk: camera 0 sees the actor side-on "
	      "(%ld frames, %ld samples)", side, n);
	CHECK(rms > 0.85 && rms < 1.2, "side-view error follows the view "
	      "factor: rms %.3f sigma (want 0.85..1.2)", rms);
	CHECK(raw_s > 1.3 * raw_f, "side views are noisier than faced ones: "
	      "%.1f mm vs %.1f mm (view_noise 1: about 1.6x)", 1000 * raw_s,
	      1000 * raw_f);
}

/* Walk a full circle: every camera sees the front, the side and the back. */
static void test_walk_views(uint64_t seed)
{
	struct sim *s = make("walk", seed, 600, 0, NULL, NULL);
	struct frameset fs;
	struct skeleton t;
	long back = 0, back_swapped = 0, back_tracked = 0, back_joints = 0;
	long front = 0, front_swapped = 0, side = 0, side_inferred = 0;
	long front_n = 0;
	double front_err = 0;
	int sl = L->shoulder_left, sr = L->shoulder_right;
	int hl = L->hip_left, hr = L->hip_right;

	if (!CHECK(s, "walk rig created"))
		return;
	while (sim_next(s, &fs, &t) == 0) {
		for (int c = 0; c < fs.ncameras; c++) {
			struct sim_cam_truth ct;
			const struct skeleton *k = &fs.cam[c].skel;
			float wsl[3], wsr[3], whl[3], whr[3];
			int swapped;

			if (!fs.present[c])
				continue;
			sim_camera_truth(s, c, &ct);
			if (k->joint[sl].state == JOINT_NOT_TRACKED)
				continue;
			to_world(s, c, k->joint[sl].pos, wsl);
			to_world(s, c, k->joint[sr].pos, wsr);
			to_world(s, c, k->joint[hl].pos, whl);
			to_world(s, c, k->joint[hr].pos, whr);
			/* reported left nearer the true right, and vice versa */
			swapped = dist(wsl, t.joint[sr].pos) +
				  dist(wsr, t.joint[sl].pos) +
				  dist(whl, t.joint[hr].pos) +
				  dist(whr, t.joint[hl].pos) <
				  dist(wsl, t.joint[sl].pos) +
				  dist(wsr, t.joint[sr].pos) +
				  dist(whl, t.joint[hl].pos) +
				  dist(whr, t.joint[hr].pos);
			if (ct.facing_deg > 150) {
				back++;
				back_swapped += swapped;
				for (int j = 0; j < L->njoints; j++) {
					back_joints++;
					back_tracked += k->joint[j].state ==
							JOINT_TRACKED;
				}
			} else if (ct.facing_deg < 30) {
				front++;
				front_swapped += swapped;
				for (int j = 0; j < L->njoints; j++) {
					float w[3];

					if (k->joint[j].state != JOINT_TRACKED)
						continue;
					to_world(s, c, k->joint[j].pos, w);
					front_err += dist(w, t.joint[j].pos);
					front_n++;
				}
			} else if (ct.facing_deg > 75 && ct.facing_deg < 105) {
				side++;
				for (int j = 0; j < L->njoints; j++)
					side_inferred += k->joint[j].state ==
							 JOINT_INFERRED;
			}
		}
	}
	sim_destroy(s);
	printf("# walk: back %ld (swapped %ld, tracked %.0f%%), front %ld "
	       "(swapped %ld, mean err %.1f mm), side %ld (%.1f inferred "
	       "joints/frame)\n", back, back_swapped,
	       100.0 * back_tracked / (back_joints ? back_joints : 1), front,
	       front_swapped, 1000 * front_err / (front_n ? front_n : 1), side,
	       (double)side_inferred / (side ? side : 1));
	CHECK(back > 200 && front > 200 && side > 100,
	      "the walk shows every camera front, side and back");
	CHECK(back_swapped >= back * 0.98, "back-facing sensor's skeleton has "
	      "left and right swapped relative to the truth (%ld/%ld)",
	      back_swapped, back);
	CHECK(back_tracked >= back_joints * 0.6, "back-facing skeleton is "
	      "mostly TRACKED (%ld/%ld joints)", back_tracked, back_joints);
	CHECK(front_swapped <= front / 100, "front sensor's skeleton is not "
	      "swapped (%ld/%ld)", front_swapped, front);
	CHECK(front_err / (front_n ? front_n : 1) < 0.06, "front tracked "
	      "joints within 6 cm on average while walking (%.1f mm)",
	      1000 * front_err / (front_n ? front_n : 1));
	CHECK(side_inferred >= side, "side views have far-side joints "
	      "INFERRED (%.1f per frame)", (double)side_inferred /
	      (side ? side : 1));
}

/* A camera close to the actor: joints leaving the image are NOT_TRACKED. */
static void test_out_of_view(uint64_t seed)
{
	struct sim *s = make("crouch", seed, 300, 0, "rig_radius", "1.2");
	struct frameset fs;
	struct skeleton t;
	struct intrinsics k;
	long out = 0, out_ok = 0, in = 0, in_ok = 0;

	if (!CHECK(s, "close rig created"))
		return;
	k = sim_intrinsics(s);
	while (sim_next(s, &fs, &t) == 0) {
		for (int c = 0; c < fs.ncameras; c++) {
			struct sim_cam_truth ct;
			struct pose e;

			if (!fs.present[c])
				continue;
			sim_camera_truth(s, c, &ct);
			if (ct.back_facing)
				continue;
			sim_extrinsics(s, c, &e);
			for (int j = 0; j < L->njoints; j++) {
				float p[3], u, v;
				int st = fs.cam[c].skel.joint[j].state;
				int vis;

				pose_apply_inverse(&e, t.joint[j].pos, p);
				vis = camera_project(&k, p, &u, &v) == 0 &&
				      u > 10 && v > 10 && u < k.width - 10 &&
				      v < k.height - 10 && p[2] > 0.6f;
				if (!vis && !(camera_project(&k, p, &u, &v) ==
					      0 && u > -10 && v > -10 &&
					      u < k.width + 10 &&
					      v < k.height + 10)) {
					out++;
					out_ok += st == JOINT_NOT_TRACKED;
				} else if (vis) {
					in++;
					in_ok += st != JOINT_NOT_TRACKED;
				}
			}
		}
	}
	sim_destroy(s);
	printf("# close rig: %ld joints out of view (%ld NOT_TRACKED), %ld "
	       "in view (%ld reported)\n", out, out_ok, in, in_ok);
	CHECK(out > 100, "a 1.2 m rig loses joints out of the image (%ld)",
	      out);
	CHECK(out_ok == out, "every joint out of view is NOT_TRACKED");
	CHECK(in_ok >= in * 0.95, "joints well inside the view are reported "
	      "(%ld/%ld)", in_ok, in);
}

/* Tracking failures: a limb jumps while TRACKED; faster motion, more. */
static void test_failures(uint64_t seed)
{
	long onsets[2] = {0, 0}, jumped = 0, jumped_tracked = 0;
	const char *sc[2] = {"idle", "box"};

	for (int k = 0; k < 2; k++) {
		/* view_noise 0: the motion's effect alone (side views fail
		 * more often too, and idle and box face the rig differently) */
		struct sim *s = make2(sc[k], seed, 900, 0, "failure_rate", "1",
				      "view_noise", "0");
		struct frameset fs;
		struct skeleton t;
		int prev[MOCAP_MAX_CAMERAS];

		if (!CHECK(s, "%s rig created", sc[k]))
			return;
		for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
			prev[c] = -1;
		while (sim_next(s, &fs, &t) == 0) {
			for (int c = 0; c < fs.ncameras; c++) {
				struct sim_cam_truth ct;
				static const char *tip[4] = {
					"hand_left", "hand_right",
					"foot_left", "foot_right",
				};
				int j;
				float w[3];

				sim_camera_truth(s, c, &ct);
				if (ct.failure_limb >= 0 && prev[c] < 0)
					onsets[k]++;
				prev[c] = ct.failure_limb;
				if (ct.failure_limb < 0 || ct.back_facing ||
				    !fs.present[c] || k != 1)
					continue;
				j = skeleton_joint_index(L,
							 tip[ct.failure_limb]);
				if (fs.cam[c].skel.joint[j].state ==
				    JOINT_NOT_TRACKED)
					continue;
				to_world(s, c, fs.cam[c].skel.joint[j].pos, w);
				if (dist(w, t.joint[j].pos) > 0.15f) {
					jumped++;
					jumped_tracked += fs.cam[c].skel
						.joint[j].state ==
						JOINT_TRACKED;
				}
			}
		}
		sim_destroy(s);
	}
	printf("# failures at 1/s/camera: idle %ld, box %ld onsets; %ld "
	       "jumped limb frames, %ld TRACKED\n", onsets[0], onsets[1],
	       jumped, jumped_tracked);
	CHECK(onsets[0] > 20, "failures happen at rest (%ld)", onsets[0]);
	CHECK(onsets[1] > 1.5 * onsets[0], "more failures under fast motion "
	      "(box %ld vs idle %ld)", onsets[1], onsets[0]);
	CHECK(jumped > 50, "failed limbs jump > 15 cm (%ld frames)", jumped);
	CHECK(jumped_tracked >= jumped * 0.5, "jumped limbs still mostly "
	      "TRACKED (%ld/%ld)", jumped_tracked, jumped);
}

/* Depth at each visible joint is the rendered surface, within the noise. */
static void test_depth(uint64_t seed, int detail)
{
	/* simultaneous sampling: the truth is of the frameset's instant, the
	 * depth of each camera's own (issue 17's offsets) */
	struct sim *s = make_kv("walk", seed, 120, 1, "surface_detail",
				detail ? "yes" : "no", "sample_offsets_us", "0",
				"sample_jitter_us", "0");
	struct frameset fs;
	struct skeleton t;
	struct intrinsics k;
	long n = 0, zero = 0, within = 0, front_of_joint = 0;
	double sum = 0, sum2 = 0;

	if (!CHECK(s, "walk rig with depth created"))
		return;
	k = sim_intrinsics(s);
	while (sim_next(s, &fs, &t) == 0) {
		if (fs.frame % 4)
			continue;
		for (int c = 0; c < fs.ncameras; c++) {
			struct pose e;
			struct sim_cam_truth ct;

			sim_camera_truth(s, c, &ct);
			if (!fs.present[c] || ct.back_facing)
				continue;	/* its joints are the mirror's */
			sim_extrinsics(s, c, &e);
			for (int j = 0; j < L->njoints; j++) {
				float p[3], u, v, z;
				int body, x, y;
				uint16_t mm;
				double sig, step, err;

				if (fs.cam[c].skel.joint[j].state !=
				    JOINT_TRACKED)
					continue;
				pose_apply_inverse(&e, t.joint[j].pos, p);
				if (camera_project(&k, p, &u, &v))
					continue;
				x = (int)lrintf(u);
				y = (int)lrintf(v);
				if (x < 0 || y < 0 || x >= k.width ||
				    y >= k.height)
					continue;
				sim_surface_z(s, c, (float)x, (float)y, &z,
					      &body);
				if (!body)
					continue;	/* joint seen past an edge */
				n++;
				front_of_joint += z <= p[2] + 0.005f &&
						  z > p[2] - 0.2f;
				mm = fs.cam[c].depth[(size_t)y * k.width + x];
				if (!mm) {
					zero++;
					continue;
				}
				sig = sim_depth_sigma_m(s, z);
				step = sim_depth_step_m(s, z);
				err = mm / 1000.0 - z;
				sum += err / sig;
				sum2 += err * err / (sig * sig + step * step /
						     12);
				within += fabs(err) <= 4 * sig + step;
			}
		}
	}
	sim_destroy(s);
	{
		long got = n - zero;
		double rms = sqrt(sum2 / (got ? got : 1));

		printf("# depth at %ld visible joints%s: %ld missing, %ld "
		       "within 4 sigma + step, normalised rms %.2f, mean "
		       "%.3f\n", n, detail ? " (surface detail)" : "", zero,
		       within, rms, sum / (got ? got : 1));
		CHECK(n > 500, "visible joints measured (%ld)", n);
		CHECK(front_of_joint >= n * 0.98, "surface point lies in front "
		      "of the true joint, within 20 cm (%ld/%ld)",
		      front_of_joint, n);
		CHECK(zero <= n * 0.15, "few readings missing at joints (%ld)",
		      zero);
		CHECK(within >= got * 0.99, "depth at each visible joint equals "
		      "the rendered surface within the noise model (%ld/%ld)",
		      within, got);
		CHECK(rms > 0.7 && rms < 1.3, "depth error has the model's "
		      "spread (normalised rms %.2f)", rms);
	}
}

/* Surface detail against the rig without it, pixel by pixel. */
struct detail_stats {
	long body, moved, over, sil, room, room_diff, lab_bad;
	long both, both_ok, got, got_ok;
	double max_dz;
};

static void detail_pixel(struct sim *a, struct sim *b, int c, int x, int y,
			 const struct pose *e, const struct intrinsics *k,
			 const float head[3], uint16_t da, uint16_t db,
			 int label, struct detail_stats *st)
{
	float za, zb, pc[3], pw[3];
	int ba, bb;

	sim_surface_z(a, c, (float)x, (float)y, &za, &ba);
	sim_surface_z(b, c, (float)x, (float)y, &zb, &bb);
	st->lab_bad += label != ba;
	if (!ba && !bb) {
		st->room++;
		st->room_diff += za != zb || da != db;
		return;
	}
	/* away from the head and its hair */
	pc[2] = ba ? za : zb;
	pc[0] = (k->cx - x) / k->fx * pc[2];
	pc[1] = (k->cy - y) / k->fy * pc[2];
	pose_apply(e, pc, pw);
	if (dist(pw, head) < 0.25f)
		return;
	if (ba != bb) {
		st->sil++;
		return;
	}
	st->body++;
	st->moved += fabsf(za - zb) > 0.001f;
	st->over += fabsf(za - zb) > 0.02f;
	st->max_dz = fmax(st->max_dz, fabsf(za - zb));
	if (da && db) {
		st->both++;
		st->both_ok += fabs((da - db) / 1000.0) <=
			       0.02 + sim_depth_step_m(a, za) + 0.002;
	}
	if (da) {
		st->got++;
		st->got_ok += fabs(da / 1000.0 - za) <=
			      4 * sim_depth_sigma_m(a, za) +
			      sim_depth_step_m(a, za);
	}
}

/*
 * Surface detail against the same rig without it: the folds move the
 * noise-free body surface by at most 2 cm on most of the body, the room
 * does not change by a byte, the hair stands 2-4 cm off the back of the
 * head and not on the face, and labels, surface queries and the noisy
 * depth agree with each other.
 */
static void test_surface_detail(uint64_t seed)
{
	enum { W = 320, H = 240 };
	struct sim *a = make_kv("walk", seed, 176, 1, "surface_detail", "yes",
				"resolution", "320x240", "drop_rate", "0");
	struct sim *b = make_kv("walk", seed, 176, 1, "surface_detail", "no",
				"resolution", "320x240", "drop_rate", "0");
	static uint8_t lab[W * H];
	struct frameset fa, fb;
	struct skeleton ta, tb;
	struct intrinsics k;
	struct detail_stats st;
	long truth_same = 0, frames = 0, backs = 0, backs_ok = 0, fronts = 0;
	long fronts_ok = 0;
	double hair_lo = 1, hair_hi = 0;

	memset(&st, 0, sizeof(st));
	if (!CHECK(a && b, "rigs with and without surface detail")) {
		sim_destroy(a);
		sim_destroy(b);
		return;
	}
	k = sim_intrinsics(a);
	while (sim_next(a, &fa, &ta) == 0 && sim_next(b, &fb, &tb) == 0) {
		frames++;
		truth_same += !memcmp(&ta, &tb, sizeof(ta));
		if (fa.frame % 16)
			continue;
		for (int c = 0; c < fa.ncameras; c++) {
			struct sim_cam_truth ct;
			struct pose e;
			float hc[3], u, v, za, zb;
			int ba, bb, y0 = (int)(fa.frame / 16) & 1;

			sim_extrinsics(a, c, &e);
			sim_label_image(a, c, lab, sizeof(lab));
			/* a quarter of the pixels, interleaved over frames */
			for (int y = y0; y < H; y += 2)
				for (int x = y & 2; x < W; x += 4)
					detail_pixel(a, b, c, x, y, &e, &k,
						     ta.joint[V1_HEAD].pos,
						     fa.cam[c].depth[y * W + x],
						     fb.cam[c].depth[y * W + x],
						     lab[y * W + x], &st);
			/* hair: at the head joint's pixel, from behind and
			 * from the front */
			sim_camera_truth(a, c, &ct);
			pose_apply_inverse(&e, ta.joint[V1_HEAD].pos, hc);
			if (camera_project(&k, hc, &u, &v) || u < 0 || v < 0 ||
			    u >= W || v >= H)
				continue;
			sim_surface_z(a, c, roundf(u), roundf(v), &za, &ba);
			sim_surface_z(b, c, roundf(u), roundf(v), &zb, &bb);
			if (ba && bb && ct.facing_deg > 160) {
				backs++;
				backs_ok += zb - za >= 0.02f && zb - za <= 0.04f;
				hair_lo = fmin(hair_lo, zb - za);
				hair_hi = fmax(hair_hi, zb - za);
			} else if (ba && bb && ct.facing_deg < 20) {
				fronts++;
				fronts_ok += fabsf(za - zb) < 1e-4f;
			}
		}
	}
	sim_destroy(a);
	sim_destroy(b);
	printf("# surface detail: %ld body pixels, %.0f%% moved, largest "
	       "%.1f mm, %ld over 2 cm, %ld silhouette changes; hair "
	       "%.1f..%.1f cm at the back (%ld views)\n", st.body,
	       100.0 * st.moved / (st.body ? st.body : 1), 1000 * st.max_dz,
	       st.over, st.sil, 100 * hair_lo, 100 * hair_hi, backs);
	CHECK(truth_same == frames, "surface detail leaves the truth alone");
	CHECK(st.body > 5000 && st.over == 0 && st.moved > st.body * 0.5,
	      "folds move the body surface on %.0f%% of its pixels, by at "
	      "most %.1f mm (<= 20)", 100.0 * st.moved /
	      (st.body ? st.body : 1), 1000 * st.max_dz);
	CHECK(st.sil <= st.body / 2000, "the silhouette stays the capsules' "
	      "(%ld pixels differ)", st.sil);
	CHECK(st.room > 20000 && st.room_diff == 0, "the room is unchanged, "
	      "noise-free and rendered (%ld pixels, %ld differ)", st.room,
	      st.room_diff);
	CHECK(st.both_ok >= st.both * 0.99, "rendered body depth moves by at "
	      "most 2 cm + a step (%ld/%ld)", st.both_ok, st.both);
	CHECK(st.got_ok >= st.got * 0.99, "rendered depth is sim_surface_z() "
	      "with the folds, within the noise model (%ld/%ld)", st.got_ok,
	      st.got);
	CHECK(st.lab_bad == 0, "labels and sim_surface_z() agree on every "
	      "pixel");
	CHECK(backs >= 4 && backs_ok == backs, "hair stands 2-4 cm off the "
	      "back of the head (%.1f..%.1f cm, %ld views)", 100 * hair_lo,
	      100 * hair_hi, backs);
	CHECK(fronts >= 4 && fronts_ok == fronts, "and leaves the face as it "
	      "was (%ld/%ld views)", fronts_ok, fronts);
}

/* Silhouette width (m) of camera c's body pixels along the image row
 * through world point w, contiguous around its projection. */
static double body_width(const struct sim *s, int c, const float w[3])
{
	struct intrinsics k = sim_intrinsics(s);
	struct pose e;
	float p[3], u, v, z, zsum = 0;
	int body, x0, x1, n = 0;

	sim_extrinsics(s, c, &e);
	pose_apply_inverse(&e, w, p);
	if (camera_project(&k, p, &u, &v))
		return 0;
	for (x0 = (int)lrintf(u); x0 > 0; x0--) {
		sim_surface_z(s, c, (float)(x0 - 1), roundf(v), &z, &body);
		if (!body)
			break;
	}
	for (x1 = (int)lrintf(u); x1 < k.width - 1; x1++) {
		sim_surface_z(s, c, (float)(x1 + 1), roundf(v), &z, &body);
		if (!body)
			break;
		zsum += z;
		n++;
	}
	return n ? (x1 - x0 + 1) * (zsum / n) / k.fx : 0;
}

static float seglen(const struct skeleton *t, int a, int b)
{
	return dist(t->joint[a].pos, t->joint[b].pos);
}

/*
 * Body presets: height, limb proportions and girth measured on the truth
 * skeleton and the rendered surface, against the average actor; keys
 * after `body` override it.
 */
static void test_body_presets(void)
{
	static const struct {
		const char *name;
		double h, g, leg, arm;
	} pre[] = {
		{"average", 1.75, 1.0, 1.0, 1.0},
		{"petite", 1.55, 0.85, 0.97, 0.98},
		{"slim", 1.85, 0.78, 1.04, 1.03},
		{"broad", 1.95, 1.3, 0.96, 1.0},
	};
	double ref_spine = 0, ref_thigh = 0, ref_fore = 0, ref_head = 0;
	double ref_w = 0;
	struct sim_options o;
	char why[128];

	for (size_t i = 0; i < sizeof(pre) / sizeof(pre[0]); i++) {
		struct sim *s = make("idle", 1, 1, 0, "body", pre[i].name);
		struct frameset fs;
		struct skeleton t;
		double spine, thigh, fore, head, w, sc;
		float mid[3];

		if (!CHECK(s && sim_next(s, &fs, &t) == 0, "body = %s rig",
			   pre[i].name)) {
			sim_destroy(s);
			continue;
		}
		spine = seglen(&t, V1_HIP_CENTER, V1_SHOULDER_CENTER);
		thigh = (seglen(&t, V1_HIP_LEFT, V1_KNEE_LEFT) +
			 seglen(&t, V1_KNEE_LEFT, V1_ANKLE_LEFT)) / 2;
		fore = (seglen(&t, V1_SHOULDER_LEFT, V1_ELBOW_LEFT) +
			seglen(&t, V1_ELBOW_LEFT, V1_WRIST_LEFT)) / 2;
		head = t.joint[V1_HEAD].pos[1];
		for (int k = 0; k < 3; k++)
			mid[k] = (t.joint[V1_HIP_LEFT].pos[k] +
				  t.joint[V1_KNEE_LEFT].pos[k]) / 2;
		w = body_width(s, 0, mid);
		sim_destroy(s);
		if (i == 0) {
			ref_spine = spine, ref_thigh = thigh, ref_fore = fore;
			ref_head = head, ref_w = w;
		}
		sc = pre[i].h / 1.75;
		printf("# body %-7s: head at %.3f m, spine %.3f, leg bones "
		       "%.3f, arm bones %.3f, thigh width %.3f m\n",
		       pre[i].name, head, spine, thigh, fore, w);
		CHECK(fabs(spine / ref_spine - sc) < 0.005 &&
		      fabs(thigh / ref_thigh - sc * pre[i].leg) < 0.005 &&
		      fabs(fore / ref_fore - sc * pre[i].arm) < 0.005,
		      "body = %s: truth bone lengths scale as configured "
		      "(spine %.3f, legs %.3f, arms %.3f of average's; want "
		      "%.3f, %.3f, %.3f)", pre[i].name, spine / ref_spine,
		      thigh / ref_thigh, fore / ref_fore, sc, sc * pre[i].leg,
		      sc * pre[i].arm);
		CHECK(fabs(head / ref_head - sc) < 0.04, "body = %s: truth "
		      "head height %.3f m, %.3f of average's (height ratio "
		      "%.3f)", pre[i].name, head, head / ref_head, sc);
		CHECK(w > 0 && fabs(w / ref_w - sc * pre[i].g) < 0.08 * sc *
		      pre[i].g, "body = %s: rendered thigh %.1f cm wide, %.2f "
		      "of average's (height x girth %.2f)", pre[i].name,
		      100 * w, w / ref_w, sc * pre[i].g);
	}
	sim_options_default(&o);
	CHECK(sim_options_set(&o, "body", "broad", why, sizeof(why)) == 0 &&
	      sim_options_set(&o, "actor_height", "1.8", why,
			      sizeof(why)) == 0 &&
	      o.actor_height_m == 1.8 && o.girth == 1.3 && o.leg_ratio == 0.96,
	      "a key after body overrides the preset's value");
	CHECK(sim_options_set(&o, "girth", "1.1", why, sizeof(why)) == 0 &&
	      sim_options_set(&o, "body", "petite", why, sizeof(why)) == 0 &&
	      o.actor_height_m == 1.55 && o.girth == 0.85,
	      "body after a key sets every shape key");
	CHECK(sim_options_set(&o, "body", "giant", why, sizeof(why)) ==
	      -EINVAL && strstr(why, "average, petite, slim, broad"),
	      "unknown body rejected: %s", why);
	CHECK(sim_options_set(&o, "girth", "2", why, sizeof(why)) == -EINVAL,
	      "girth 2 rejected: %s", why);
}

static void sub3(float *o, const float *a, const float *b)
{
	for (int i = 0; i < 3; i++)
		o[i] = a[i] - b[i];
}

static float dot3(const float *a, const float *b)
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(float *o, const float *a, const float *b)
{
	o[0] = a[1] * b[2] - a[2] * b[1];
	o[1] = a[2] * b[0] - a[0] * b[2];
	o[2] = a[0] * b[1] - a[1] * b[0];
}

static void unit3(float *v)
{
	float n = sqrtf(dot3(v, v));

	for (int i = 0; i < 3; i++)
		v[i] /= n > 0 ? n : 1;
}

/* What one scenario's truth does, frame after frame. */
struct pose_stats {
	long frames, elbows, bad_knee_dir, bad_elbow_dir, bad_angle;
	long no_foot, below_floor, bad_bone;
	double max_knee, max_elbow, max_lean, max_speed, max_yaw_rate;
	double min_hand_rel, max_hand_rel;	/* hand y - head y, m */
	double min_hand_y;			/* above the floor, m */
	double max_reach;			/* hand ahead of the chest, m */
	double min_x, max_x, min_z, max_z;	/* root path */
	int turned_left, turned_right;
	long paused;				/* frames under 30 deg/s */
};

/*
 * Human joint limits on the truth: knees and elbows bend one way only
 * and at most 150 deg, the trunk leans under 80 deg, the lower ankle
 * stands on the floor, bones keep their length.
 */
static void pose_stats(const char *scenario, uint64_t seed, int frames,
		       struct pose_stats *st)
{
	struct sim *s = make(scenario, seed, frames, 0, NULL, NULL);
	struct frameset fs;
	struct skeleton t;
	float bone0[SKELETON_MAX_BONES], prev_left[3] = {0, 0, 0};
	float prev_root[3] = {0, 0, 0};
	double prev_head = 0;

	memset(st, 0, sizeof(*st));
	st->min_hand_rel = st->min_x = st->min_z = st->min_hand_y = 1e9;
	st->max_hand_rel = st->max_x = st->max_z = -1e9;
	if (!CHECK(s, "%s rig created", scenario))
		return;
	while (sim_next(s, &fs, &t) == 0) {
		const float *J[SKELETON_MAX_JOINTS];
		float Lh[3], up[3], F[3], ank;
		struct sim_cam_truth ct;
		double head;

		for (int j = 0; j < L->njoints; j++)
			J[j] = t.joint[j].pos;
		sub3(Lh, J[V1_HIP_LEFT], J[V1_HIP_RIGHT]);
		unit3(Lh);
		sub3(up, J[V1_SHOULDER_CENTER], J[V1_HIP_CENTER]);
		unit3(up);
		cross3(F, Lh, up);
		st->max_lean = fmax(st->max_lean, acos(up[1]) * 180 / M_PI);
		for (int sd = 0; sd < 2; sd++) {
			int hip = sd ? V1_HIP_RIGHT : V1_HIP_LEFT;
			int sh = sd ? V1_SHOULDER_RIGHT : V1_SHOULDER_LEFT;
			float T[3], S[3], c[3], U[3], Fo[3], v[3], u1[3], H[3];
			float out[3], ref[3], k, e;

			sub3(T, J[hip + 1], J[hip]);
			sub3(S, J[hip + 2], J[hip + 1]);
			unit3(T);
			unit3(S);
			cross3(c, T, S);
			k = acosf(fminf(1, dot3(T, S))) * 180 / (float)M_PI;
			st->max_knee = fmax(st->max_knee, k);
			st->bad_knee_dir += dot3(c, Lh) < -0.02f;
			/* the elbow's hinge from the shoulder's abduction
			 * plane: the upper arm's part across the forward
			 * axis, signed outward (and a little down) */
			sub3(U, J[sh + 1], J[sh]);
			sub3(Fo, J[sh + 2], J[sh + 1]);
			unit3(U);
			unit3(Fo);
			e = acosf(fminf(1, dot3(U, Fo))) * 180 / (float)M_PI;
			st->max_elbow = fmax(st->max_elbow, e);
			st->bad_angle += k > 150 || e > 150;
			for (int i = 0; i < 3; i++) {
				v[i] = U[i] - dot3(U, F) * F[i];
				out[i] = (sd ? -Lh[i] : Lh[i]);
				ref[i] = out[i] - 0.2f * up[i];
			}
			if (sqrtf(dot3(v, v)) < 0.25f)
				continue;	/* the arm points forward */
			memcpy(u1, v, sizeof(u1));
			unit3(u1);
			if (dot3(u1, ref) < 0)
				for (int i = 0; i < 3; i++)
					u1[i] = -u1[i];
			cross3(H, u1, F);
			cross3(c, U, Fo);
			st->elbows++;
			st->bad_elbow_dir += dot3(c, H) < -0.02f;
		}
		ank = fminf(J[V1_ANKLE_LEFT][1], J[V1_ANKLE_RIGHT][1]);
		st->no_foot += fabsf(ank - 0.075f) > 0.002f;
		for (int j = 0; j < L->njoints; j++)
			st->below_floor += J[j][1] < 0;
		for (int b = 0; b < L->nbones; b++) {
			float len = dist(J[L->bones[b].parent],
					 J[L->bones[b].child]);

			if (!st->frames)
				bone0[b] = len;
			st->bad_bone += fabsf(len - bone0[b]) > 0.001f;
		}
		sim_camera_truth(s, 0, &ct);
		for (int j = 0; j < L->njoints; j++)
			st->max_speed = fmax(st->max_speed,
					     ct.joint_speed_mps[j]);
		head = J[V1_HEAD][1];
		for (int sd = 0; sd < 2; sd++) {
			const float *h = J[sd ? V1_HAND_RIGHT : V1_HAND_LEFT];
			float d[3];

			st->min_hand_rel = fmin(st->min_hand_rel, h[1] - head);
			st->max_hand_rel = fmax(st->max_hand_rel, h[1] - head);
			st->min_hand_y = fmin(st->min_hand_y, h[1]);
			sub3(d, h, J[V1_SHOULDER_CENTER]);
			d[1] = 0;
			st->max_reach = fmax(st->max_reach, dot3(d, F) /
					     sqrtf(F[0] * F[0] + F[2] * F[2]));
		}
		st->min_x = fmin(st->min_x, J[0][0]);
		st->max_x = fmax(st->max_x, J[0][0]);
		st->min_z = fmin(st->min_z, J[0][2]);
		st->max_z = fmax(st->max_z, J[0][2]);
		if (st->frames) {
			/* yaw rate from the hips' left-right axis */
			float cr = prev_left[2] * Lh[0] - prev_left[0] * Lh[2];
			float cd = prev_left[0] * Lh[0] + prev_left[2] * Lh[2];
			double rate = fabs(atan2(cr, cd)) * 30 * 180 / M_PI;

			st->max_yaw_rate = fmax(st->max_yaw_rate, rate);
			st->paused += rate < 30;
			if (st->frames > 1) {
				st->turned_left += cr > 0.002f;
				st->turned_right += cr < -0.002f;
			}
		}
		memcpy(prev_left, Lh, sizeof(prev_left));
		memcpy(prev_root, J[0], sizeof(prev_root));
		prev_head = head;
		st->frames++;
	}
	(void)prev_head;
	sim_destroy(s);
}

/*
 * The scenarios added for the tracker: natural motion within human joint
 * limits, a foot on the floor, and each doing what its name says.
 */
static void test_new_scenarios(uint64_t seed)
{
	static const char *const sc[] = {
		"spin", "figure8", "dance", "reach", "leave",
	};
	struct pose_stats st[5];

	for (int i = 0; i < 5; i++) {
		struct pose_stats *p = &st[i];

		pose_stats(sc[i], seed, 900, p);
		printf("# %-7s: knee <= %.0f deg, elbow <= %.0f deg (%ld "
		       "hinges checked), lean <= %.0f deg, joints <= %.1f m/s, "
		       "yaw rate <= %.0f deg/s, hands %.2f..%.2f m from the "
		       "head, %.2f m off the floor, reach %.2f m, root x "
		       "%.2f..%.2f z %.2f..%.2f\n",
		       sc[i], p->max_knee, p->max_elbow, p->elbows,
		       p->max_lean, p->max_speed, p->max_yaw_rate,
		       p->min_hand_rel, p->max_hand_rel, p->min_hand_y,
		       p->max_reach,
		       p->min_x, p->max_x, p->min_z, p->max_z);
		CHECK(p->frames == 900 && p->bad_knee_dir == 0 &&
		      p->bad_elbow_dir == 0 && p->elbows > 900,
		      "%s: knees and elbows bend one way only (%ld, %ld bad)",
		      sc[i], p->bad_knee_dir, p->bad_elbow_dir);
		CHECK(p->bad_angle == 0 && p->max_lean < 80, "%s: knee and "
		      "elbow within 150 deg, trunk lean under 80 deg",
		      sc[i]);
		CHECK(p->no_foot == 0 && p->below_floor == 0, "%s: a foot on "
		      "the floor in every frame, no joint below it (%ld, %ld)",
		      sc[i], p->no_foot, p->below_floor);
		CHECK(p->bad_bone == 0, "%s: bones keep their lengths",
		      sc[i]);
		CHECK(p->max_speed < 8, "%s: no joint jumps (fastest %.1f "
		      "m/s)", sc[i], p->max_speed);
	}
	CHECK(st[0].max_yaw_rate > 330 && st[0].max_yaw_rate < 700 &&
	      st[0].paused > 200, "spin: bursts of %.0f deg/s at the peak, "
	      "paused in %ld frames", st[0].max_yaw_rate, st[0].paused);
	CHECK(st[1].turned_left > 200 && st[1].turned_right > 200 &&
	      st[1].max_x - st[1].min_x > 1.0 &&
	      st[1].max_speed < 4, "figure8: turns both ways (%d, %d "
	      "frames) over %.1f x %.1f m", st[1].turned_left,
	      st[1].turned_right, st[1].max_x - st[1].min_x,
	      st[1].max_z - st[1].min_z);
	CHECK(st[2].max_hand_rel > 0.1 && st[2].max_yaw_rate > 60 &&
	      fmax(st[2].max_x - st[2].min_x, st[2].max_z - st[2].min_z) >
	      0.3, "dance: hands up over the head (%.2f m), turning, "
	      "stepping side to side", st[2].max_hand_rel);
	CHECK(st[3].max_hand_rel > 0.25 && st[3].min_hand_y < 0.5 &&
	      st[3].max_reach > 0.5 && st[3].max_lean > 45,
	      "reach: up (%.2f m over the head), forward (%.2f m ahead), "
	      "down (%.2f m off the floor), bending at the waist (%.0f deg)",
	      st[3].max_hand_rel, st[3].max_reach, st[3].min_hand_y,
	      st[3].max_lean);
}

/* Body pixels camera c could show at the last frameset (every pixel's
 * noise-free surface), at the rig's resolution. */
static long body_pixels(const struct sim *s, int c)
{
	struct intrinsics k = sim_intrinsics(s);
	long n = 0;

	for (int y = 0; y < k.height; y++)
		for (int x = 0; x < k.width; x++) {
			float z;
			int body;

			sim_surface_z(s, c, (float)x, (float)y, &z, &body);
			n += body != 0;
		}
	return n;
}

/*
 * leave: out through the door and back, walking. While away the truth and
 * every Kinect-like skeleton are NOT_TRACKED and no camera shows a body
 * pixel; the walk out and in is continuous and goes through the door.
 */
static void test_leave(uint64_t seed)
{
	struct sim *s = make2("leave", seed, 1200, 0, "resolution", "160x120",
			      NULL, NULL);
	struct frameset fs;
	struct skeleton t, k;
	long away = 0, away_truth_ok = 0, away_kin_ok = 0, checked = 0;
	long shown = 0, inside_ok = 0, inside = 0, bad_door = 0;
	long crossings = 0, run[64][2];
	double max_root = 0, max_joint = 0, gap_min = 1e9, gap_max = 0;
	int nrun = 0, nabs = 0, was = 1;	/* was: present last frame */
	float prev[3] = {0, 0, 0};

	if (!CHECK(s, "leave rig created"))
		return;
	while (sim_next(s, &fs, &t) == 0) {
		struct sim_cam_truth ct;
		int here = sim_actor_present(s), tracked = 0;

		for (int j = 0; j < L->njoints; j++)
			tracked += t.joint[j].state == JOINT_TRACKED;
		sim_camera_truth(s, 0, &ct);
		for (int j = 0; j < L->njoints; j++)
			max_joint = fmax(max_joint, ct.joint_speed_mps[j]);
		max_root = fmax(max_root, ct.joint_speed_mps[0]);
		/* the root through a wall: where along it? */
		for (int i = 0; fs.frame && i < 3; i += 2) {
			if ((fabsf(prev[i]) < 3.5f) !=
			    (fabsf(t.joint[0].pos[i]) < 3.5f)) {
				float along = t.joint[0].pos[2 - i];

				crossings++;
				bad_door += along < 0.8f || along > 1.7f;
			}
		}
		memcpy(prev, t.joint[0].pos, sizeof(prev));
		if (fabsf(t.joint[0].pos[0]) < 3.0f &&
		    fabsf(t.joint[0].pos[2]) < 3.0f) {
			inside++;
			inside_ok += here && tracked == L->njoints;
		}
		if (here) {
			was = 1;
			continue;
		}
		if (was && nrun < 64)
			run[nrun++][0] = fs.frame;
		if (nrun)
			run[nrun - 1][1] = fs.frame;
		was = 0;
		away++;
		away_truth_ok += tracked == 0;
		{
			int kin = 1;

			for (int c = 0; c < fs.ncameras; c++) {
				sim_kinect_skeleton(s, c, &k);
				for (int j = 0; j < L->njoints; j++)
					kin &= k.joint[j].state ==
					       JOINT_NOT_TRACKED;
			}
			away_kin_ok += kin;
		}
		if (away % 20 == 1) {
			for (int c = 0; c < fs.ncameras; c++)
				shown += body_pixels(s, c);
			checked++;
		}
	}
	sim_destroy(s);
	/* a foot swinging back over the threshold for a moment belongs to
	 * the same absence: merge runs under a second apart */
	for (int i = 0; i < nrun; i++) {
		long start = run[i][0], end = run[i][1];
		double len;

		while (i + 1 < nrun && run[i + 1][0] - end < 30)
			end = run[++i][1];
		len = (end - start + 1) / 30.0;
		if (end >= 1199)
			continue;	/* still away at the end */
		nabs++;
		gap_min = fmin(gap_min, len);
		gap_max = fmax(gap_max, len);
	}
	printf("# leave: %d absences (%.1f..%.1f s), %ld frames away; root "
	       "<= %.2f m/s, joints <= %.2f m/s; %ld wall crossings\n", nabs,
	       gap_min, gap_max, away, max_root, max_joint, crossings);
	CHECK(nabs >= 2 && gap_min > 2.5 && gap_max < 6, "leave: away and "
	      "back %d times, for %.1f..%.1f s", nabs, gap_min, gap_max);
	CHECK(away_truth_ok == away, "away: truth all NOT_TRACKED (%ld/%ld)",
	      away_truth_ok, away);
	CHECK(away_kin_ok == away, "away: every camera's Kinect-like skeleton "
	      "all NOT_TRACKED (%ld/%ld)", away_kin_ok, away);
	CHECK(checked > 5 && shown == 0, "away: no body pixel in any camera "
	      "(%ld frames checked)", checked);
	CHECK(inside_ok == inside && inside > 600, "back in the room: present "
	      "and every truth joint TRACKED (%ld/%ld)", inside_ok, inside);
	CHECK(crossings >= 4 && bad_door == 0, "out and in through the door "
	      "(%ld wall crossings, %ld elsewhere)", crossings, bad_door);
	CHECK(max_root < 1.5 && max_joint < 4, "walking out and in, no jump: "
	      "root <= %.2f m/s, every joint <= %.2f m/s (the walk's feet "
	      "swing at 3.4)", max_root, max_joint);
}

/*
 * The bystander: in depth exactly where the labels say (the same rig
 * without it renders the same bytes everywhere else), never in the truth,
 * walking past the actor 0.6-0.9 m away, and hiding its joints from the
 * camera it passes in front of (INFERRED there, TRACKED without it).
 */
static void test_bystander(uint64_t seed)
{
	enum { W = 160, H = 120, FRAMES = 1080 };
	struct sim *a = make_kv("walk", seed, FRAMES, 1, "bystander", "yes",
				"resolution", "160x120", "drop_rate", "0");
	struct sim *b = make_kv("walk", seed, FRAMES, 1, "bystander", "no",
				"resolution", "160x120", "drop_rate", "0");
	static uint8_t lab[W * H];
	struct frameset fa, fb;
	struct skeleton ta, tb;
	struct intrinsics k;
	long truth_same = 0, frames = 0, lab2 = 0, lab2_frames = 0;
	long lab2_present = 0, present = 0, depth_elsewhere_diff = 0;
	long depth_on_by = 0, depth_on_by_diff = 0, occl_frames = 0;
	long occl_present = 0, hidden = 0, hidden_inferred = 0, crossings = 0;
	double closest = 1e9, close_min = 1e9, close_max = 0;
	int was = 0;

	if (!CHECK(a && b, "rigs with and without the bystander")) {
		sim_destroy(a);
		sim_destroy(b);
		return;
	}
	k = sim_intrinsics(a);
	while (sim_next(a, &fa, &ta) == 0 && sim_next(b, &fb, &tb) == 0) {
		int here = sim_bystander_present(a), any2 = 0;

		frames++;
		truth_same += !memcmp(&ta, &tb, sizeof(ta));
		present += here;
		/* closest approach per planned crossing (it can leave every
		 * view for a moment near a wall) */
		if (a->by.ln_k != was && closest < 1e8) {
			crossings++;
			close_min = fmin(close_min, closest);
			close_max = fmax(close_max, closest);
			closest = 1e9;
		}
		was = a->by.ln_k;
		if (here) {
			const float *p = a->by.joint[0], *q = ta.joint[0].pos;

			closest = fmin(closest, hypot(p[0] - q[0],
						      p[2] - q[2]));
		}
		for (int c = 0; c < fa.ncameras; c++) {
			struct sim_cam_truth ct;
			struct pose e;
			int more = 0;

			for (int j = 0; j < L->njoints; j++)
				more += (fa.cam[c].skel.joint[j].state ==
					 JOINT_INFERRED) -
					(fb.cam[c].skel.joint[j].state ==
					 JOINT_INFERRED);
			if (more >= 3) {
				occl_frames++;
				occl_present += here;
			}
			/* every other frame while it is about, now and then
			 * else */
			if (fa.frame % (here ? 2 : 6))
				continue;
			sim_label_image(a, c, lab, sizeof(lab));
			for (int i = 0; i < k.width * k.height; i++) {
				if (lab[i] == 2) {
					lab2++;
					any2 = 1;
					depth_on_by++;
					depth_on_by_diff += fa.cam[c].depth[i] !=
							    fb.cam[c].depth[i];
				} else {
					depth_elsewhere_diff +=
						fa.cam[c].depth[i] !=
						fb.cam[c].depth[i];
				}
			}
			sim_camera_truth(a, c, &ct);
			if (ct.back_facing)
				continue;
			sim_extrinsics(a, c, &e);
			for (int j = 0; j < L->njoints; j++) {
				float pc[3], u, v;
				int x, y;

				pose_apply_inverse(&e, ta.joint[j].pos, pc);
				if (camera_project(&k, pc, &u, &v))
					continue;
				x = (int)lrintf(u);
				y = (int)lrintf(v);
				if (x < 0 || y < 0 || x >= k.width ||
				    y >= k.height || lab[y * k.width + x] != 2 ||
				    fb.cam[c].skel.joint[j].state !=
				    JOINT_TRACKED)
					continue;
				hidden++;
				hidden_inferred += JOINT_INFERRED ==
					fa.cam[c].skel.joint[j].state;
			}
		}
		lab2_frames += any2;
		lab2_present += any2 && here;
	}
	sim_destroy(a);
	sim_destroy(b);
	printf("# bystander: %ld crossings, closest %.2f..%.2f m, present in "
	       "%ld frames, %ld label-2 pixels in %ld frames, %ld frames "
	       "with 3+ more INFERRED joints, %ld/%ld joints behind it "
	       "INFERRED\n", crossings, close_min, close_max, present, lab2,
	       lab2_frames, occl_frames, hidden_inferred, hidden);
	CHECK(truth_same == frames, "never in the truth: identical to the rig "
	      "without it (%ld/%ld)", truth_same, frames);
	CHECK(crossings >= 2 && close_min > 0.55 && close_max < 0.95,
	      "crosses %ld times, 0.6-0.9 m from the actor at its closest "
	      "(%.2f..%.2f m)", crossings, close_min, close_max);
	CHECK(lab2 > 1000 && lab2_present == lab2_frames,
	      "label-2 pixels appear (%ld) only while it is present",
	      lab2);
	CHECK(depth_on_by_diff > depth_on_by * 0.8 &&
	      depth_elsewhere_diff == 0, "in depth exactly where labelled: "
	      "%ld/%ld of its pixels differ from the rig without it, none "
	      "elsewhere (%ld)", depth_on_by_diff, depth_on_by,
	      depth_elsewhere_diff);
	CHECK(occl_frames >= 5 && occl_present == occl_frames,
	      "it hides the actor from some camera: %ld camera frames with 3 "
	      "or more joints INFERRED that the rig without it tracks",
	      occl_frames);
	CHECK(hidden >= 5 && hidden_inferred >= hidden * 0.95, "joints behind "
	      "it in the image are INFERRED (%ld/%ld)", hidden_inferred,
	      hidden);
}

int main(void)
{
	uint64_t seed = test_seed();

	L = skeleton_layout_get(20);
	test_front_jitter(seed);
	test_walk_views(seed);
	test_out_of_view(seed);
	test_failures(seed);
	test_depth(seed, 0);
	test_depth(seed, 1);
	test_surface_detail(seed);
	test_body_presets();
	test_new_scenarios(seed);
	test_leave(seed);
	test_bystander(seed);
	return test_done();
}
