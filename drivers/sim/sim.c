/*
 * sim.c - the simulated rig: N virtual Kinect v1 sensors on a circle around
 * the actor, one frameset per sim_next(). Everything is allocated in
 * sim_create(); sim_next() only computes.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "sim_internal.h"

/* Camera at c looking at target, upright: z forward, y up, x = y cross z
 * (the sensor's left), world from camera. */
static void look_at(struct pose *p, const double c[3], const double tg[3])
{
	double z[3] = {tg[0] - c[0], tg[1] - c[1], tg[2] - c[2]};
	double x[3], y[3], n;

	n = sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
	for (int i = 0; i < 3; i++)
		z[i] /= n;
	/* x = (0,1,0) x z */
	x[0] = z[2];
	x[1] = 0;
	x[2] = -z[0];
	n = sqrt(x[0] * x[0] + x[2] * x[2]);
	x[0] /= n;
	x[2] /= n;
	/* y = z x x */
	y[0] = z[1] * x[2] - z[2] * x[1];
	y[1] = z[2] * x[0] - z[0] * x[2];
	y[2] = z[0] * x[1] - z[1] * x[0];
	for (int i = 0; i < 3; i++) {
		p->r[3 * i + 0] = x[i];
		p->r[3 * i + 1] = y[i];
		p->r[3 * i + 2] = z[i];
		p->t[i] = c[i];
	}
}

/*
 * Pitch a camera by `deg` about its own x axis (+ down), keeping it
 * upright: z' = cos z - sin y, y' = cos y + sin z, x unchanged.
 */
static void pitch(struct pose *p, double deg)
{
	double th = deg * M_PI / 180, c = cos(th), sn = sin(th);

	for (int i = 0; i < 3; i++) {
		double y = p->r[3 * i + 1], z = p->r[3 * i + 2];

		p->r[3 * i + 1] = c * y + sn * z;
		p->r[3 * i + 2] = c * z - sn * y;
	}
}

/*
 * Camera c's pose at time t: on the rig circle at its azimuth and height,
 * looking at the capture centre, then pitched by its tilt.
 */
static void mount(const struct sim *s, int c, double t, struct pose *p)
{
	double a = s->az_deg[c] * M_PI / 180, R = s->o.rig_radius_m;
	double hc = isnan(s->o.camera_heights_m[c]) ? s->o.camera_height_m :
		    s->o.camera_heights_m[c];
	double pos[3] = {R * sin(a), hc, R * cos(a)};
	double tg[3] = {0, 0.9 * s->o.actor_height_m / 1.75, 0};

	if (s->o.handheld_camera == c) {
		/* A hand-held camera: slow sway of a few cm and degrees. */
		double ph = (double)(s->o.seed % 1000) * 0.001 * 2 * M_PI;

		pos[0] += 0.04 * sin(2 * M_PI * 0.31 * t + ph);
		pos[1] += 0.02 * sin(2 * M_PI * 0.47 * t + 2 * ph);
		pos[2] += 0.04 * sin(2 * M_PI * 0.23 * t + 3 * ph);
		tg[0] += 0.08 * sin(2 * M_PI * 0.19 * t + ph);
		tg[1] += 0.04 * sin(2 * M_PI * 0.27 * t);
	}
	look_at(p, pos, tg);
	if (!isnan(s->o.camera_tilt_deg[c]) && s->o.camera_tilt_deg[c] != 0)
		pitch(p, s->o.camera_tilt_deg[c]);
}

static void scene_build(struct sim *s);
static void bystander_pose(struct sim *s, double ts);
static int bystander_seen(const struct sim *s);

static int access_ok(const char *path)
{
	return access(path, R_OK) == 0;
}

/* The face image: face_image, else the installed one, else the build's. */
static int load_face(struct sim *s, char *err, size_t errlen)
{
	char path[SIM_PATH_LEN + 32];
	const char *env = getenv("MOCAP_FACE_IMAGE");
	const char *build = getenv("BUILD");
	float half_w = 0.9f * 0.075f * s->actor.scale * s->actor.head_girth;
	float ppm = s->k.fx / 1.5f;

	if (s->o.face_image[0])
		return sim_face_load(&s->face, s->o.face_image, half_w, ppm,
				     err, errlen);
	if (env && *env)
		return sim_face_load(&s->face, env, half_w, ppm, err, errlen);
	snprintf(path, sizeof(path), "%s", MOCAP_PREFIX "/share/mocapd/face.ppm");
	if (access_ok(path))
		return sim_face_load(&s->face, path, half_w, ppm, err, errlen);
	if (build && *build) {
		snprintf(path, sizeof(path), "%s/share/face.ppm", build);
		if (access_ok(path))
			return sim_face_load(&s->face, path, half_w, ppm, err,
					     errlen);
	}
	return sim_face_load(&s->face, "build/share/face.ppm", half_w, ppm,
			     err, errlen);
}

struct sim *sim_create(const struct sim_options *o, char *err, size_t errlen)
{
	char why[192], dummy[8];
	struct sim *s;
	size_t npx;
	int W, H;

	if (!err) {
		err = dummy;
		errlen = sizeof(dummy);
	}
	if (sim_options_check(o, why, sizeof(why)) < 0) {
		snprintf(err, errlen, "sim: expected %s", why);
		return NULL;
	}
	s = calloc(1, sizeof(*s));
	if (!s) {
		snprintf(err, errlen, "sim: out of memory");
		return NULL;
	}
	s->o = *o;
	s->ncams = o->ncameras;
	W = o->width;
	H = o->height;
	npx = (size_t)W * H;
	s->k = kinect_v1_intrinsics(W, H);
	s->period_us = llround(1e6 / o->fps);
	for (int c = 0; c < s->ncams; c++)
		s->az_deg[c] = isnan(o->camera_azimuth_deg[0]) ?
			360.0 * c / s->ncams : o->camera_azimuth_deg[c];
	for (int c = 0; c < s->ncams; c++) {
		struct sim_cam *cam = &s->cam[c];

		mount(s, c, 0, &cam->pose0);
		cam->pose = cam->pose0;
		cam->clock_offset = o->clock_offset_us[c];
		cam->fail_limb = -1;
		sim_rng_seed(&cam->rng_skel, o->seed, 100 + (uint64_t)c);
		sim_rng_seed(&cam->rng_img, o->seed, 200 + (uint64_t)c);
		sim_rng_seed(&cam->rng_time, o->seed, 300 + (uint64_t)c);
		sim_rng_seed(&cam->rng_noise, o->seed, 400 + (uint64_t)c);
	}
	if (sim_actor_init(&s->actor, o, s->az_deg, s->ncams, 0) < 0) {
		snprintf(err, errlen, "sim: cannot build the actor for layout "
			 "%d, scenario '%s'", o->layout, o->scenario);
		goto fail;
	}
	memcpy(s->prev_joint, s->actor.joint, sizeof(s->prev_joint));
	if (o->bystander) {
		/* its own shape: 1.68 m, slim, in other clothes */
		struct sim_options bo = *o;

		bo.actor_height_m = 1.68;
		bo.girth = 0.8;
		bo.leg_ratio = 1.03;
		bo.arm_ratio = 1.02;
		if (sim_actor_init(&s->by, &bo, s->az_deg, s->ncams, 1) < 0) {
			snprintf(err, errlen, "sim: cannot build the "
				 "bystander");
			goto fail;
		}
		bystander_pose(s, 0);
	}
	scene_build(s);
	for (int c = 0; c < s->ncams; c++)
		memcpy(s->cam_scene[c], s->scene,
		       (size_t)s->nscene * sizeof(s->scene[0]));
	s->sigma_d = 0.0016 * SIM_DISP_K * o->depth_noise;
	for (int d = 1; d < SIM_DISP_MAX; d++) {
		double z = SIM_DISP_K / d;

		s->lut[d] = z < SIM_MIN_Z || z > SIM_MAX_Z ? 0 :
			(uint16_t)lround(z * 1000);
	}
	if (o->render_colour && load_face(s, err, errlen) < 0)
		goto fail;
	if (o->render_depth || o->render_colour) {
		struct sim_rng g;

		s->ray = malloc(npx * 3 * sizeof(float));
		s->zbuf = malloc(npx * sizeof(float));
		s->tbuf = malloc(npx * sizeof(float));
		s->nbuf = malloc(npx * 3 * sizeof(float));
		s->win = malloc(npx);
		s->cosi = calloc(npx, 1);
		s->flags = calloc(npx, 1);
		s->gauss = malloc(SIM_NOISE_TABLE * sizeof(float));
		if (!s->ray || !s->zbuf || !s->cosi || !s->flags ||
		    !s->gauss || !s->tbuf || !s->nbuf || !s->win)
			goto oom;
		sim_rng_seed(&g, o->seed, 7);
		for (int i = 0; i < SIM_NOISE_TABLE; i++)
			s->gauss[i] = (float)sim_rng_gauss(&g);
		for (int y = 0; y < H; y++)
			for (int x = 0; x < W; x++) {
				float *r = &s->ray[3 * ((size_t)y * W + x)];
				float n;

				r[0] = (s->k.cx - (float)x) / s->k.fx;
				r[1] = (s->k.cy - (float)y) / s->k.fy;
				r[2] = 1;
				n = sqrtf(v3dot(r, r));
				r[0] /= n, r[1] /= n, r[2] /= n;
			}
		for (int c = 0; c < s->ncams; c++) {
			struct sim_cam *cam = &s->cam[c];

			cam->depth = calloc(npx, 2);
			cam->colour = calloc(npx, 3);
			cam->bg_z = calloc(npx, sizeof(float));
			cam->bg_colour = calloc(npx, 3);
			if (!cam->depth || !cam->colour || !cam->bg_z ||
			    !cam->bg_colour)
				goto oom;
			for (int v = 0; v < SIM_BG_VARIANTS; v++) {
				cam->bg_depth[v] = calloc(npx, 2);
				if (!cam->bg_depth[v])
					goto oom;
			}
		}
		for (int c = 0; c < s->ncams; c++)
			sim_render_background(s, c, SIM_BG_VARIANTS);
	}
	if (o->start_utime) {
		s->start_utime = o->start_utime;
	} else {
		struct timespec ts;

		clock_gettime(CLOCK_REALTIME, &ts);
		s->start_utime = (int64_t)ts.tv_sec * 1000000 +
				 ts.tv_nsec / 1000;
	}
	return s;
oom:
	snprintf(err, errlen, "sim: out of memory for %d cameras at %dx%d",
		 s->ncams, W, H);
fail:
	sim_destroy(s);
	return NULL;
}

void sim_destroy(struct sim *s)
{
	if (!s)
		return;
	for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) {
		struct sim_cam *cam = &s->cam[c];

		free(cam->depth);
		free(cam->colour);
		free(cam->bg_z);
		free(cam->bg_colour);
		for (int v = 0; v < SIM_BG_VARIANTS; v++)
			free(cam->bg_depth[v]);
	}
	free(s->ray);
	free(s->zbuf);
	free(s->tbuf);
	free(s->nbuf);
	free(s->win);
	free(s->cosi);
	free(s->flags);
	free(s->gauss);
	sim_face_free(&s->face);
	free(s);
}

int sim_next(struct sim *s, struct frameset *fs, struct skeleton *truth)
{
	const struct skeleton_layout *l = s->actor.lay;
	double t = (double)s->frame / s->o.fps, dt = 1.0 / s->o.fps;
	int images = s->o.render_depth || s->o.render_colour, moved;

	if (s->o.frames && s->frame >= s->o.frames)
		return -ENODATA;
	sim_actor_pose(&s->actor, t * s->o.speed);
	for (int j = 0; j < l->njoints; j++) {
		float d[3];

		for (int i = 0; i < 3; i++)
			d[i] = s->actor.joint[j][i] - s->prev_joint[j][i];
		s->speed[j] = s->frame ? sqrtf(v3dot(d, d)) / (float)dt : 0;
	}
	memcpy(s->prev_joint, s->actor.joint, sizeof(s->prev_joint));
	s->actor_in = sim_body_in_room(&s->actor);
	if (s->o.bystander)
		bystander_pose(s, t * s->o.speed);
	scene_build(s);
	if (s->o.handheld_camera >= 0)
		mount(s, s->o.handheld_camera, t,
		      &s->cam[s->o.handheld_camera].pose);
	s->by_seen = s->o.bystander && bystander_seen(s);

	memset(fs, 0, sizeof(*fs));
	fs->frame = s->frame;
	fs->utime = s->start_utime + llround((double)s->frame * 1e6 /
					     s->o.fps);
	fs->ncameras = s->ncams;
	s->at_t = s->actor;
	moved = 0;
	for (int c = 0; c < s->ncams; c++) {
		struct sim_cam *cam = &s->cam[c];
		struct camera_frame *f = &fs->cam[c];
		double g = sim_rng_gauss(&cam->rng_time);

		/* Each camera samples at its own instant: the actor posed
		 * there from the frameset's state (so the scenario's own
		 * state and draws never see these extra instants). */
		g = g > 3 ? 3 : g < -3 ? -3 : g;
		cam->sample_offset = s->o.sample_offset_us[c] +
			llround(g * s->o.sample_jitter_us);
		if (cam->sample_offset || moved) {
			s->actor = s->at_t;
			if (cam->sample_offset)
				sim_actor_pose(&s->actor, (t + (double)
					cam->sample_offset / 1e6) * s->o.speed);
			scene_build(s);
			moved = cam->sample_offset != 0;
		}
		cam->dropped = sim_rng_uniform(&cam->rng_skel) < s->o.drop_rate;
		sim_sensor_skeleton(s, c, dt);
		memcpy(s->cam_scene[c], s->scene,
		       (size_t)s->nscene * sizeof(s->scene[0]));
		if (cam->dropped)
			continue;
		if (images) {
			uint32_t seed = (uint32_t)sim_rng_next(&cam->rng_img);

			if (s->naive) {
				sim_render_naive(s, c, seed);
			} else {
				if (s->o.handheld_camera == c)
					sim_render_background(s, c, 1);
				sim_render_camera(s, c, seed);
			}
		}
		fs->present[c] = 1;
		f->utime = fs->utime + cam->sample_offset + cam->clock_offset;
		f->sequence = s->frame;
		f->camera = c;
		f->k = s->k;
		/* sensor_skeleton = no: a Kinect on Linux gives none (the
		 * memset above left layout 0); the model still ran, so the
		 * draws and the images are the same either way. */
		if (s->o.sensor_skeleton)
			f->skel = cam->skel;
		f->face = FACE_UNKNOWN;
		f->depth = s->o.render_depth ? cam->depth : NULL;
		f->colour = s->o.render_colour ? cam->colour : NULL;
	}
	/* back to the frameset's instant: the truth, the next frameset's
	 * state and the scene queries (sim_surface_z, sim_label_image) */
	if (moved) {
		s->actor = s->at_t;
		scene_build(s);
	}
	if (truth) {
		memset(truth, 0, sizeof(*truth));
		truth->layout = l->njoints;
		truth->convention = SKELETON_BODY;
		truth->confidence = 1;
		/* joints beyond a wall (leave) are nowhere to be seen:
		 * NOT_TRACKED, at their true place */
		for (int j = 0; j < l->njoints; j++) {
			memcpy(truth->joint[j].pos, s->actor.joint[j], 12);
			truth->joint[j].state =
				sim_outside_room(s->actor.joint[j]) ?
				JOINT_NOT_TRACKED : JOINT_TRACKED;
		}
	}
	s->frame++;
	return 0;
}

int sim_extrinsics(const struct sim *s, int camera, struct pose *out)
{
	if (!s || camera < 0 || camera >= s->ncams)
		return -EINVAL;
	*out = s->cam[camera].pose;
	return 0;
}

/*
 * Does any of the body's surface reach into the room? Each primitive's
 * bounding box against the walls: beyond them the room hides it.
 */
static int prim_in_room(const struct sim_prim *p)
{
	float e = p->kind == PRIM_CAPSULE ? p->r :
		  fmaxf(p->axes[0], fmaxf(p->axes[1], p->axes[2]));

	for (int i = 0; i < 3; i += 2) {
		float lo = p->a[i], hi = p->a[i];

		if (p->kind == PRIM_CAPSULE) {
			lo = fminf(lo, p->b[i]);
			hi = fmaxf(hi, p->b[i]);
		}
		if (lo - e >= SIM_ROOM_HALF || hi + e <= -SIM_ROOM_HALF)
			return 0;
	}
	return 1;
}

int sim_body_in_room(const struct sim_actor *a)
{
	for (int k = 0; k < a->nprims; k++)
		if (prim_in_room(&a->prim[k]))
			return 1;
	return 0;
}

/* Is some of the bystander in the room and in some camera's view? */
static int bystander_seen(const struct sim *s)
{
	for (int k = 0; s->by_in && k < s->by.nprims; k++) {
		if (!prim_in_room(&s->by.prim[k]))
			continue;
		for (int c = 0; c < s->ncams; c++)
			if (sim_prim_in_view(s, c, &s->by.prim[k]))
				return 1;
	}
	return 0;
}

/* Pose the bystander at scenario time ts, planning its next crossing. */
static void bystander_pose(struct sim *s, double ts)
{
	double xz[MOCAP_MAX_CAMERAS][2];

	for (int c = 0; c < s->ncams; c++) {
		xz[c][0] = s->cam[c].pose0.t[0];
		xz[c][1] = s->cam[c].pose0.t[2];
	}
	sim_bystander_plan(&s->by, &s->actor, (const double (*)[2])xz,
			   s->ncams, ts);
	sim_actor_pose(&s->by, ts);
	s->by_in = sim_body_in_room(&s->by);
}

int sim_bystander_present(const struct sim *s)
{
	return s->by_seen;
}

/* The scene of the last pose: the actor, then the bystander if in the room. */
static void scene_build(struct sim *s)
{
	int n = 0;

	for (int k = 0; k < s->actor.nprims; k++) {
		s->scene[n] = s->actor.prim[k];
		s->scene_label[n++] = LABEL_ACTOR;
	}
	for (int k = 0; s->by_in && k < s->by.nprims; k++) {
		s->scene[n] = s->by.prim[k];
		s->scene_label[n++] = LABEL_BYSTANDER;
	}
	s->nscene = n;
}

int sim_actor_present(const struct sim *s)
{
	return s->actor_in;
}

int sim_kinect_skeleton(const struct sim *s, int camera, struct skeleton *out)
{
	if (!s || camera < 0 || camera >= s->ncams || !out)
		return -EINVAL;
	*out = s->cam[camera].skel;
	return 0;
}

int sim_ncameras(const struct sim *s)
{
	return s->ncams;
}

int64_t sim_period_us(const struct sim *s)
{
	return s->period_us;
}

struct intrinsics sim_intrinsics(const struct sim *s)
{
	return s->k;
}

double sim_facing_deg(const struct sim *s, int camera)
{
	if (!s || camera < 0 || camera >= s->ncams)
		return NAN;
	return s->cam[camera].facing_deg;
}

int sim_camera_truth(const struct sim *s, int camera,
		     struct sim_cam_truth *out)
{
	const struct sim_cam *cam;

	if (!s || camera < 0 || camera >= s->ncams)
		return -EINVAL;
	cam = &s->cam[camera];
	memset(out, 0, sizeof(*out));
	out->facing_deg = cam->facing_deg;
	out->view_factor = cam->view_factor;
	out->back_facing = cam->back;
	out->failure_limb = cam->fail_limb;
	out->dropped = cam->dropped;
	out->sample_offset_us = cam->sample_offset;
	out->swapped_limbs = cam->swap_left > 0 ? cam->swap_pair : -1;
	memcpy(out->joint_speed_mps, s->speed, sizeof(s->speed));
	return 0;
}

int sim_surface_z(const struct sim *s, int camera, float u, float v,
		  float *z_m, int *body)
{
	const struct sim_cam *cam;
	float d[3], nw[3], pw[3], z, ci, best = 0;
	int label;

	if (!s || camera < 0 || camera >= s->ncams)
		return -EINVAL;
	cam = &s->cam[camera];
	d[0] = (s->k.cx - u) / s->k.fx;
	d[1] = (s->k.cy - v) / s->k.fy;
	d[2] = 1;
	z = sqrtf(v3dot(d, d));
	d[0] /= z, d[1] /= z, d[2] /= z;
	{
		struct sim_prim pc[SIM_MAX_SCENE];

		for (int k = 0; k < s->nscene; k++)
			sim_prim_to_cam(&cam->pose, &s->cam_scene[camera][k],
					&pc[k]);
		sim_room_hit(&cam->pose, d, &z, &ci, nw, pw);
		label = sim_cast_bodies(pc, s->nscene, NULL, NULL, 0, 0, d,
					z, &best, s->scene_label);
	}
	if (label != LABEL_ROOM) {
		*z_m = best;
		if (body)
			*body = label;
	} else {
		*z_m = z > 0 ? z : 0;
		if (body)
			*body = 0;
	}
	if (*z_m > SIM_MAX_Z)
		*z_m = 0;
	return 0;
}

double sim_depth_sigma_m(const struct sim *s, double z_m)
{
	return s->sigma_d * z_m * z_m / SIM_DISP_K;
}

double sim_depth_step_m(const struct sim *s, double z_m)
{
	return z_m * z_m / SIM_DISP_K;
}

void sim_set_naive_render(struct sim *s, int on)
{
	s->naive = on;
}
