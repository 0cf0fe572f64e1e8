/*
 * sensor.c - what a Kinect v1's skeleton tracker reports, given the truth.
 *
 * The failure modes (docs/simulator.md), per camera:
 *  - faced: truth plus Gaussian jitter, jitter_m per axis at rest, growing
 *    with the joint's speed (motion blur of the depth image);
 *  - joints hidden behind the body from this camera: INFERRED, with a drift
 *    that wanders (an Ornstein-Uhlenbeck walk, ~5 cm) and decays once seen;
 *  - the actor's back toward the camera (facing > 110 deg, hysteresis down
 *    to 95 deg): the tracker still fits a frontal skeleton, so left and
 *    right are swapped (layout->mirror) and the joints sit on the back
 *    surface, mostly TRACKED. This is the trap the paper's face test is for;
 *  - tracking failures: a limb jumps 20-50 cm for 3-8 frames, still
 *    TRACKED; failure_rate per camera-second, scaled up by the speed of the
 *    hands and feet;
 *  - the error shapes of real trackers (issue 17, off by default): jitter
 *    correlated over time (AR(1), noise_corr_s) and along a limb
 *    (noise_limb_corr), a pull toward the camera growing in side views
 *    (view_bias_m), arms or legs swapped for a few frames (swap_rate);
 *  - joints outside the image, nearer than 0.5 m or beyond a wall (the room
 *    hides them): NOT_TRACKED; fewer than 6 joints in view: the whole
 *    skeleton is lost.
 */
#include <math.h>
#include <string.h>

#include "sim_internal.h"

#define BACK_ENTER_DEG 110.0
#define BACK_LEAVE_DEG 95.0

/*
 * Is the segment from the camera to p hidden by a body surface: the scene
 * but for the primitives `own` the joint (the actor's, and all the
 * bystander's), nearest along the ray and then moved by its surface
 * detail, as the images see it, more than 2 cm before p?
 */
static int occluded(const struct sim *s, const float cam[3], const float p[3],
		    uint32_t own)
{
	float d[3], n[3], bn[3], len, best = 1e30f;
	int bk = -1;

	for (int i = 0; i < 3; i++)
		d[i] = p[i] - cam[i];
	len = sqrtf(v3dot(d, d));
	if (len <= 1e-6f)
		return 0;
	for (int i = 0; i < 3; i++)
		d[i] /= len;
	for (int k = 0; k < s->nscene; k++) {
		float t;

		if (k < 32 && (own & (1u << k)))
			continue;
		t = sim_prim_hit(&s->scene[k], cam, d, n);
		if (t <= 0 || t >= best)
			continue;
		if (!s->scene[k].detail && t < len - 0.02f)
			return 1;	/* no need to look further */
		best = t;
		bk = k;
		memcpy(bn, n, sizeof(bn));
	}
	if (bk >= 0 && s->scene[bk].detail)
		best = sim_prim_displace(&s->scene[bk], cam, d, best, bn);
	return best < len - 0.02f;
}

void sim_sensor_skeleton(struct sim *s, int c, double dt)
{
	struct sim_cam *cam = &s->cam[c];
	const struct sim_actor *a = &s->actor;
	const struct skeleton_layout *l = a->lay;
	float C[3] = {(float)cam->pose.t[0], (float)cam->pose.t[1],
		      (float)cam->pose.t[2]};
	float rep[SKELETON_MAX_JOINTS][3];
	int state[SKELETON_MAX_JOINTS], inview = 0;
	double facing, vtips = 0, view, ar, ar_in;
	int shaped;

	{
		double dx = C[0] - a->head_c[0], dz = C[2] - a->head_c[2];
		double to = atan2(dx, dz), diff = a->yaw - to;

		diff = fmod(diff, 2 * M_PI);
		if (diff < 0)
			diff += 2 * M_PI;
		if (diff > M_PI)
			diff = 2 * M_PI - diff;
		facing = diff * 180 / M_PI;
	}
	cam->facing_deg = facing;
	if (!cam->back && facing > BACK_ENTER_DEG)
		cam->back = 1;
	else if (cam->back && facing < BACK_LEAVE_DEG)
		cam->back = 0;

	/* The tracker was trained mostly on frontal views: turned sideways its
	 * fit degrades, visible joints included (Obdrzalek et al. 2012 on
	 * Kinect v1 side poses). sin^2 is 0 faced, 1 in profile, 0 again
	 * from behind, where the tracker fits a (mirrored) frontal body. */
	view = 1.0 + s->o.view_noise * pow(sin(facing * M_PI / 180), 2);
	cam->view_factor = view;
	for (int k = 0; k < 4; k++)
		vtips += a->tip_joint[k] >= 0 ? s->speed[a->tip_joint[k]] : 0;
	vtips /= 4;
	if (cam->fail_left > 0) {
		if (--cam->fail_left == 0)
			cam->fail_limb = -1;
	} else if (sim_rng_uniform(&cam->rng_skel) <
		   s->o.failure_rate * view * dt * (1.0 + vtips / 0.5)) {
		double th = 2 * M_PI * sim_rng_uniform(&cam->rng_skel);
		double ph = acos(2 * sim_rng_uniform(&cam->rng_skel) - 1);
		double m = 0.2 + 0.3 * sim_rng_uniform(&cam->rng_skel);

		cam->fail_limb = (int)(sim_rng_next(&cam->rng_skel) % 4);
		cam->fail_left = 3 + (int)(sim_rng_next(&cam->rng_skel) % 6);
		cam->fail_off[0] = (float)(m * sin(ph) * cos(th));
		cam->fail_off[1] = (float)(m * sin(ph) * sin(th));
		cam->fail_off[2] = (float)(m * cos(ph));
	}

	/* The error shapes: the limbs' common AR(1) terms, and a swap. */
	shaped = s->o.noise_corr_s > 0 || s->o.noise_limb_corr > 0;
	ar = s->o.noise_corr_s > 0 ? exp(-dt / s->o.noise_corr_s) : 0;
	ar_in = sqrt(1 - ar * ar);
	if (s->o.noise_limb_corr > 0)
		for (int k = 0; k < 5; k++)
			for (int i = 0; i < 3; i++)
				cam->limb_err[k][i] = (float)(ar *
					cam->limb_err[k][i] + ar_in *
					sim_rng_gauss(&cam->rng_noise));
	if (cam->swap_left > 0) {
		cam->swap_left--;
	} else if (s->o.swap_rate > 0 &&
		   sim_rng_uniform(&cam->rng_noise) < s->o.swap_rate * view * dt) {
		cam->swap_pair = (int)(sim_rng_next(&cam->rng_noise) % 2);
		cam->swap_left = 3 + (int)(sim_rng_next(&cam->rng_noise) % 8);
	}
	for (int j = 0; j < l->njoints; j++) {
		int src = cam->back ? l->mirror[j] : j;
		int limb = a->limb_of[j];

		/* a swapped pair: the left arm's labels on the right arm */
		if (cam->swap_left > 0 && limb >= 0 &&
		    limb / 2 == cam->swap_pair)
			src = l->mirror[src];
		float p[3], pc[3], u, v;
		double sigma;

		memcpy(p, a->joint[src], sizeof(p));
		if (cam->back) {
			/* onto the surface that faces the camera */
			float d[3], n;

			for (int i = 0; i < 3; i++)
				d[i] = C[i] - p[i];
			n = sqrtf(v3dot(d, d));
			for (int i = 0; i < 3; i++)
				p[i] += d[i] / n * a->joint_r[src];
		}
		pose_apply_inverse(&cam->pose, p, pc);
		/* a joint beyond a wall is hidden by the room (leave) */
		if (pc[2] < SIM_MIN_Z || camera_project(&s->k, pc, &u, &v) ||
		    u < 0 || v < 0 || u >= (float)s->k.width ||
		    v >= (float)s->k.height ||
		    sim_outside_room(a->joint[src])) {
			state[j] = JOINT_NOT_TRACKED;
		} else {
			inview++;
			state[j] = occluded(s, C, p, a->own_prims[src]) ?
				JOINT_INFERRED : JOINT_TRACKED;
		}
		for (int i = 0; i < 3; i++) {
			if (state[j] == JOINT_INFERRED)
				cam->drift[j][i] = (float)(0.9 * cam->drift[j][i] +
					0.02 * sim_rng_gauss(&cam->rng_skel));
			else
				cam->drift[j][i] *= 0.5f;
		}
		sigma = s->o.jitter_m * view * (1.0 + s->speed[src] / 2.0) *
			(state[j] == JOINT_INFERRED ? 2.0 : 1.0);
		if (s->o.view_bias_m > 0) {
			/* onto the near surface, more so side-on */
			float d[3], n;
			double b = s->o.view_bias_m *
				pow(sin(facing * M_PI / 180), 2);

			for (int i = 0; i < 3; i++)
				d[i] = C[i] - p[i];
			n = sqrtf(v3dot(d, d));
			for (int i = 0; i < 3; i++)
				p[i] += (float)(b * d[i] / n);
		}
		for (int i = 0; i < 3; i++) {
			double g = sim_rng_gauss(&cam->rng_skel);

			if (shaped) {
				double rho = s->o.noise_limb_corr;
				int k = limb >= 0 ? limb : 4;

				cam->err[j][i] = (float)(ar * cam->err[j][i] +
							 ar_in * g);
				g = sqrt(1 - rho) * cam->err[j][i] +
				    sqrt(rho) * cam->limb_err[k][i];
			}
			p[i] += cam->drift[j][i] + (float)(sigma * g);
			if (cam->fail_limb >= 0 && a->limb_of[j] == cam->fail_limb)
				p[i] += a->limb_weight[j] * cam->fail_off[i];
		}
		memcpy(rep[j], p, sizeof(p));
	}
	cam->skel.layout = l->njoints;
	cam->skel.convention = SKELETON_SENSOR;
	cam->skel.confidence = 1;
	memset(cam->skel.joint, 0, sizeof(cam->skel.joint));
	for (int j = 0; j < l->njoints; j++) {
		pose_apply_inverse(&cam->pose, rep[j], cam->skel.joint[j].pos);
		cam->skel.joint[j].state =
			(int8_t)(inview < 6 ? JOINT_NOT_TRACKED : state[j]);
	}
}
