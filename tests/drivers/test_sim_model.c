/*
 * test_sim_model.c - the virtual Kinects' error model measured against the
 * simulator's own ground truth: jitter when faced, left/right swapped from
 * behind, INFERRED far-side joints, NOT_TRACKED out of view, tracking
 * failures (more under fast motion), and depth at each visible joint equal
 * to the rendered surface within the noise model.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/sim/sim.h"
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
static void test_depth(uint64_t seed)
{
	struct sim *s = make("walk", seed, 120, 1, NULL, NULL);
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

		printf("# depth at %ld visible joints: %ld missing, %ld within "
		       "4 sigma + step, normalised rms %.2f, mean %.3f\n", n,
		       zero, within, rms, sum / (got ? got : 1));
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

int main(void)
{
	uint64_t seed = test_seed();

	L = skeleton_layout_get(20);
	test_front_jitter(seed);
	test_walk_views(seed);
	test_out_of_view(seed);
	test_failures(seed);
	test_depth(seed);
	test_body_presets();
	return test_done();
}
