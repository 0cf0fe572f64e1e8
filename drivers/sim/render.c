/*
 * render.c - depth and colour images of the rig.
 *
 * The room (floor, four walls, ceiling) is static for a mounted camera, so
 * its noise-free depth, its colour and SIM_BG_VARIANTS noisy depth images
 * are rendered once at create time. Per frameset only the body is
 * rendered: each primitive is ray-cast over its own screen-space bounding
 * rectangle into a z-buffer, and only the union of those rectangles gets
 * per-frame depth noise. A hand-held camera re-renders its room each frame.
 *
 * The depth model (docs/simulator.md): a Kinect v1 measures disparity,
 * z = K / d, with d quantised to 1/8 pixel; Gaussian noise of constant
 * std in disparity units gives a depth std growing with z^2 (about 4 cm at
 * 5 m) and the z^2 quantisation step. Readings are missing below 0.5 m and
 * beyond 7 m, at grazing incidence (cos < 0.15 always, up to 0.3 at
 * random), and, with ir_holes, in speckles where another sensor's pattern
 * lands on the same surface.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

/* ---- the face photograph */

static int ppm_token(FILE *f, int *out)
{
	int c, v = 0, n = 0;

	do {
		c = fgetc(f);
		if (c == '#')
			while (c != '\n' && c != EOF)
				c = fgetc(f);
	} while (c == ' ' || c == '\t' || c == '\n' || c == '\r');
	while (c >= '0' && c <= '9' && n < 6) {
		v = v * 10 + (c - '0');
		n++;
		c = fgetc(f);
	}
	if (!n || !(c == ' ' || c == '\t' || c == '\n' || c == '\r'))
		return -1;
	*out = v;
	return 0;
}

int sim_face_load(struct sim_face *f, const char *path, float head_half_w,
		  float px_per_m, char *err, size_t errlen)
{
	FILE *fp = fopen(path, "rb");
	int w, h, maxv, tw, th;
	uint8_t *src = NULL;
	char magic[2];

	memset(f, 0, sizeof(*f));
	if (!fp) {
		snprintf(err, errlen, "face_image '%s': %s (run 'make all' to "
			 "build it, or set face_image = a binary PPM)", path,
			 strerror(errno));
		return -ENOENT;
	}
	if (fread(magic, 1, 2, fp) != 2 || magic[0] != 'P' || magic[1] != '6' ||
	    ppm_token(fp, &w) || ppm_token(fp, &h) || ppm_token(fp, &maxv) ||
	    w < 8 || h < 8 || w > 4096 || h > 4096 || maxv != 255) {
		snprintf(err, errlen, "face_image '%s': expected a binary PPM "
			 "(P6, 8..4096 pixels a side, maxval 255)", path);
		fclose(fp);
		return -EINVAL;
	}
	src = malloc((size_t)w * h * 3);
	if (!src || fread(src, 3, (size_t)w * h, fp) != (size_t)w * h) {
		snprintf(err, errlen, "face_image '%s': %s", path,
			 src ? "truncated pixel data" : "out of memory");
		free(src);
		fclose(fp);
		return src ? -EINVAL : -ENOMEM;
	}
	fclose(fp);
	/* Box-filter down to the largest size the face ever has on screen,
	 * so bilinear sampling at render time does not alias. */
	tw = (int)lrintf(px_per_m * 2 * head_half_w);
	if (tw < 16)
		tw = 16;
	if (tw > w)
		tw = w;
	th = (int)lrintf((float)tw * (float)h / (float)w);
	if (th < 1)
		th = 1;
	f->rgb = malloc((size_t)tw * th * 3);
	if (!f->rgb) {
		free(src);
		snprintf(err, errlen, "face_image '%s': out of memory", path);
		return -ENOMEM;
	}
	for (int y = 0; y < th; y++) {
		int y0 = y * h / th, y1 = (y + 1) * h / th;

		if (y1 <= y0)
			y1 = y0 + 1;
		for (int x = 0; x < tw; x++) {
			int x0 = x * w / tw, x1 = (x + 1) * w / tw;
			unsigned sum[3] = {0, 0, 0}, n = 0;

			if (x1 <= x0)
				x1 = x0 + 1;
			for (int yy = y0; yy < y1; yy++)
				for (int xx = x0; xx < x1; xx++, n++)
					for (int k = 0; k < 3; k++)
						sum[k] += src[((size_t)yy * w +
							       xx) * 3 + k];
			for (int k = 0; k < 3; k++)
				f->rgb[((size_t)y * tw + x) * 3 + k] =
					(uint8_t)((sum[k] + n / 2) / n);
		}
	}
	free(src);
	f->w = tw;
	f->h = th;
	f->half_w = head_half_w;
	f->half_h = head_half_w * (float)h / (float)w;
	return 0;
}

void sim_face_free(struct sim_face *f)
{
	free(f->rgb);
	f->rgb = NULL;
}

static void face_sample(const struct sim_face *f, float u, float v,
			float out[3])
{
	float x = u * (float)f->w - 0.5f, y = v * (float)f->h - 0.5f;
	int x0 = (int)floorf(x), y0 = (int)floorf(y);
	float ax = x - (float)x0, ay = y - (float)y0;
	int x1 = x0 + 1, y1 = y0 + 1;

	x0 = x0 < 0 ? 0 : x0 >= f->w ? f->w - 1 : x0;
	x1 = x1 < 0 ? 0 : x1 >= f->w ? f->w - 1 : x1;
	y0 = y0 < 0 ? 0 : y0 >= f->h ? f->h - 1 : y0;
	y1 = y1 < 0 ? 0 : y1 >= f->h ? f->h - 1 : y1;
	for (int k = 0; k < 3; k++) {
		float a = f->rgb[((size_t)y0 * f->w + x0) * 3 + k];
		float b = f->rgb[((size_t)y0 * f->w + x1) * 3 + k];
		float c = f->rgb[((size_t)y1 * f->w + x0) * 3 + k];
		float d = f->rgb[((size_t)y1 * f->w + x1) * 3 + k];

		out[k] = (a + (b - a) * ax) * (1 - ay) +
			 (c + (d - c) * ax) * ay;
	}
}

/* ---- small helpers */

/* A stateless per-pixel hash (lowbias32 by C. Wellons). */
static inline uint32_t hash32(uint32_t x)
{
	x ^= x >> 16;
	x *= 0x7feb352du;
	x ^= x >> 15;
	x *= 0x846ca68bu;
	x ^= x >> 16;
	return x;
}

static inline uint8_t clamp8(float x)
{
	return x <= 0 ? 0 : x >= 255 ? 255 : (uint8_t)(x + 0.5f);
}

static void world_dir(const struct pose *p, const float d[3], float o[3])
{
	for (int i = 0; i < 3; i++)
		o[i] = (float)(p->r[3 * i] * d[0] + p->r[3 * i + 1] * d[1] +
			       p->r[3 * i + 2] * d[2]);
}

static void cam_dir(const struct pose *p, const float w[3], float o[3])
{
	for (int i = 0; i < 3; i++)
		o[i] = (float)(p->r[i] * w[0] + p->r[3 + i] * w[1] +
			       p->r[6 + i] * w[2]);
}

void sim_room_hit(const struct pose *p, const float dcam[3], float *z,
		  float *cosi, float nw[3], float pw[3])
{
	float d[3], o[3] = {(float)p->t[0], (float)p->t[1], (float)p->t[2]};
	float best = 1e30f;
	int axis = -1;
	float sgn = 0;

	world_dir(p, dcam, d);
	for (int i = 0; i < 3; i++) {
		float lo = i == 1 ? 0.0f : (float)-SIM_ROOM_HALF;
		float hi = i == 1 ? (float)SIM_ROOM_HEIGHT : (float)SIM_ROOM_HALF;
		float t;

		if (d[i] > 1e-6f)
			t = (hi - o[i]) / d[i];
		else if (d[i] < -1e-6f)
			t = (lo - o[i]) / d[i];
		else
			continue;
		if (t > 0 && t < best) {
			best = t;
			axis = i;
			sgn = d[i] > 0 ? -1.0f : 1.0f;
		}
	}
	if (axis < 0) {
		*z = 0;
		*cosi = 0;
		return;
	}
	nw[0] = nw[1] = nw[2] = 0;
	nw[axis] = sgn;
	for (int i = 0; i < 3; i++)
		pw[i] = o[i] + best * d[i];
	*z = best * dcam[2];
	*cosi = fabsf(d[axis]);
}

/* Colour of the room at world point pw with normal nw: a tiled floor,
 * walls with a skirting board and a door, a light ceiling. */
static void room_colour(const float pw[3], const float nw[3], float out[3])
{
	float base[3];

	if (nw[1] > 0.5f) {
		float gx = pw[0] * 2.0f, gz = pw[2] * 2.0f;
		int t = ((int)floorf(gx) + (int)floorf(gz)) & 1;
		float fx = gx - floorf(gx), fz = gz - floorf(gz);
		int grout = fx < 0.03f || fz < 0.03f;

		base[0] = grout ? 90 : t ? 168 : 142;
		base[1] = grout ? 85 : t ? 150 : 124;
		base[2] = grout ? 80 : t ? 122 : 100;
	} else if (nw[1] < -0.5f) {
		base[0] = base[1] = 225;
		base[2] = 220;
	} else {
		float along = nw[0] != 0 ? pw[2] : pw[0];

		if (pw[1] < 0.12f) {
			base[0] = 70, base[1] = 60, base[2] = 50;
		} else if (along > 0.8f && along < 1.7f && pw[1] < 2.05f) {
			base[0] = 120, base[1] = 82, base[2] = 50;
		} else {
			float g = 0.85f + 0.15f * pw[1] / (float)SIM_ROOM_HEIGHT;

			base[0] = 205 * g, base[1] = 196 * g, base[2] = 172 * g;
		}
	}
	for (int k = 0; k < 3; k++)
		out[k] = base[k];
}

/* Is world point pw (normal nw) lit by another sensor's IR projector? */
static int ir_overlap(const struct sim *s, int c, const float pw[3],
		      const float nw[3])
{
	for (int o = 0; o < s->ncams; o++) {
		const struct pose *q = &s->cam[o].pose;
		float v[3], vc[3], u, w;

		if (o == c)
			continue;
		for (int i = 0; i < 3; i++)
			v[i] = (float)(q->t[i] - pw[i]);
		if (v3dot(v, nw) <= 0)
			continue;
		pose_apply_inverse(q, pw, vc);
		if (camera_project(&s->k, vc, &u, &w) == 0 && u >= 0 &&
		    w >= 0 && u < (float)s->k.width && w < (float)s->k.height)
			return 1;
	}
	return 0;
}

/* One depth reading from the model: z (m), incidence cosine, IR overlap. */
static inline uint16_t depth_reading(const struct sim *s, float z,
				     float cosi, int overlap, uint32_t h,
				     int px, int py)
{
	float u = (float)(h >> 16) * (1.0f / 65536.0f);
	float d;
	int di;

	if (z < SIM_MIN_Z || z > SIM_MAX_Z || cosi < 0.15f)
		return 0;
	if (cosi < 0.3f && u < (0.3f - cosi) * 4.0f)
		return 0;
	if (overlap) {
		/* speckle holes in 4x4 cells, ~10 % of the overlapped area */
		uint32_t cell = hash32((uint32_t)(px >> 2) * 73856093u ^
				       (uint32_t)(py >> 2) * 19349663u ^
				       (h & 0xff000000u));
		if ((cell & 0xff) < 20 || (h & 0x3f00) == 0)
			return 0;
	}
	d = (float)(SIM_DISP_K / z) +
	    (float)s->sigma_d * s->gauss[h & (SIM_NOISE_TABLE - 1)];
	di = (int)lrintf(d);
	if (di <= 0 || di >= SIM_DISP_MAX)
		return 0;
	return s->lut[di];
}

void sim_render_background(struct sim *s, int c, int variants)
{
	struct sim_cam *cam = &s->cam[c];
	int W = s->k.width, H = s->k.height;
	uint8_t *ov = s->flags;		/* scratch: IR overlap */

	for (int y = 0; y < H; y++) {
		for (int x = 0; x < W; x++) {
			size_t i = (size_t)y * W + x;
			float z, ci, nw[3], pw[3], col[3];
			uint32_t h = hash32((uint32_t)i * 2654435761u ^
					    (uint32_t)c * 0x51ed27u);

			sim_room_hit(&cam->pose, &s->ray[3 * i], &z, &ci, nw,
				     pw);
			if (z <= 0) {
				cam->bg_z[i] = 0;
				memset(&cam->bg_colour[3 * i], 0, 3);
				ov[i] = 0;
				s->cosi[i] = 0;
				continue;
			}
			cam->bg_z[i] = z;
			s->cosi[i] = (uint8_t)(ci * 255.0f);
			ov[i] = s->o.ir_holes ? (uint8_t)ir_overlap(s, c, pw, nw)
					      : 0;
			room_colour(pw, nw, col);
			/* a little fixed texture, and lighting falling off
			 * with distance from the camera */
			for (int k = 0; k < 3; k++)
				cam->bg_colour[3 * i + k] = clamp8(
					col[k] * (0.75f + 0.25f * ci) +
					(float)((h >> (8 * k)) & 15) - 7.5f);
		}
	}
	for (int v = 0; v < variants; v++) {
		uint32_t seed = (uint32_t)sim_rng_next(&cam->rng_img);

		for (int y = 0; y < H; y++)
			for (int x = 0; x < W; x++) {
				size_t i = (size_t)y * W + x;
				uint32_t h = hash32((uint32_t)i ^ seed);

				cam->bg_depth[v][i] = cam->bg_z[i] > 0 ?
					depth_reading(s, cam->bg_z[i],
						      (float)s->cosi[i] /
						      255.0f, ov[i], h, x, y) :
					0;
			}
	}
}

static const float mat_albedo[][3] = {
	[MAT_SHIRT] = {45, 85, 160},
	[MAT_SKIN] = {214, 166, 136},
	[MAT_TROUSERS] = {58, 56, 68},
	[MAT_SHOES] = {28, 26, 26},
	[MAT_HEAD] = {214, 166, 136},
	[MAT_SHIRT_B] = {150, 46, 52},
	[MAT_TROUSERS_B] = {124, 108, 82},
	[MAT_HAIR] = {48, 32, 22},
};

/* A primitive moved into camera c's frame (the ray origin is 0 there). */
void sim_prim_to_cam(const struct pose *p, const struct sim_prim *w,
		     struct sim_prim *o)
{
	*o = *w;
	pose_apply_inverse(p, w->a, o->a);
	if (w->kind == PRIM_CAPSULE) {
		pose_apply_inverse(p, w->b, o->b);
		if (w->detail) {
			cam_dir(p, w->ax, o->ax);
			cam_dir(p, w->ref, o->ref);
			cam_dir(p, w->ref2, o->ref2);
		}
	} else {
		for (int i = 0; i < 3; i++)
			cam_dir(p, w->rot + 3 * i, o->rot + 3 * i);
	}
}

/* Screen rectangle [x0,x1) x [y0,y1) that bounds a camera-frame prim. */
static int prim_rect(const struct intrinsics *k, const struct sim_prim *p,
		     int r[4])
{
	float lo[3], hi[3], u0 = 1e30f, u1 = -1e30f, v0 = 1e30f, v1 = -1e30f;

	for (int i = 0; i < 3; i++) {
		float e = p->kind == PRIM_CAPSULE ? p->r :
			  p->kind == PRIM_HAIR ? 1.05f * fmaxf(p->axes[0],
				fmaxf(p->axes[1], p->axes[2])) :
			  p->axes[1] * 1.05f;

		if (p->kind == PRIM_CAPSULE) {
			lo[i] = fminf(p->a[i], p->b[i]) - e;
			hi[i] = fmaxf(p->a[i], p->b[i]) + e;
		} else {
			lo[i] = p->a[i] - e;
			hi[i] = p->a[i] + e;
		}
	}
	if (lo[2] < 0.05f) {
		if (hi[2] < 0.05f)
			return 0;
		r[0] = 0, r[1] = 0, r[2] = k->width, r[3] = k->height;
		return 1;
	}
	for (int c = 0; c < 8; c++) {
		float q[3] = {c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1],
			      c & 4 ? hi[2] : lo[2]};
		float u = 0, v = 0;

		camera_project(k, q, &u, &v);
		u0 = fminf(u0, u), u1 = fmaxf(u1, u);
		v0 = fminf(v0, v), v1 = fmaxf(v1, v);
	}
	r[0] = (int)floorf(u0) - 1;
	r[1] = (int)floorf(v0) - 1;
	r[2] = (int)ceilf(u1) + 2;
	r[3] = (int)ceilf(v1) + 2;
	r[0] = r[0] < 0 ? 0 : r[0];
	r[1] = r[1] < 0 ? 0 : r[1];
	r[2] = r[2] > k->width ? k->width : r[2];
	r[3] = r[3] > k->height ? k->height : r[3];
	return r[0] < r[2] && r[1] < r[3];
}

/* Does primitive w (world frame) reach into camera c's image? */
int sim_prim_in_view(const struct sim *s, int c, const struct sim_prim *w)
{
	struct sim_prim q;
	int r[4];

	sim_prim_to_cam(&s->cam[c].pose, w, &q);
	return prim_rect(&s->k, &q, r);
}

/* Shade a body hit: Lambert under a head light, the face on the head. */
static void body_colour(const struct sim *s, const struct sim_prim *p,
			const float d[3], float t, const float n[3],
			uint8_t *out)
{
	float l[3] = {-d[0], -d[1] + 0.6f, -d[2]}, col[3], ln;
	float ndl;

	ln = sqrtf(v3dot(l, l));
	ndl = v3dot(n, l) / ln;
	ndl = ndl < 0 ? 0 : ndl;
	if (p->material == MAT_HAIR) {
		for (int k = 0; k < 3; k++)
			out[k] = clamp8(mat_albedo[MAT_HAIR][k] *
					(0.5f + 0.5f * ndl));
		return;
	}
	if (p->kind == PRIM_ELLIPSOID) {
		float q[3], lp[3], lo[3], ld[3];

		for (int i = 0; i < 3; i++)
			q[i] = t * d[i] - p->a[i];
		for (int i = 0; i < 3; i++) {
			lp[i] = v3dot(p->rot + 3 * i, q);
			lo[i] = -v3dot(p->rot + 3 * i, p->a);
			ld[i] = v3dot(p->rot + 3 * i, d);
		}
		/* The photograph lies on a plane across the front of the head
		 * and is painted where the front half of the head is seen: a
		 * yawed face is foreshortened by cos(yaw) horizontally, as
		 * the sensor would see it, and vanishes past 90 deg. */
		if (lp[2] > 0 && ld[2] < -0.1f && s->face.rgb) {
			float zf = 0.5f * p->axes[2];
			float k = (zf - lo[2]) / ld[2];
			float fx = lo[0] + k * ld[0], fy = lo[1] + k * ld[1];
			float u = 0.5f + fx / (2 * s->face.half_w);
			float v = 0.5f - fy / (2 * s->face.half_h);

			if (u >= 0 && u < 1 && v >= 0 && v < 1) {
				face_sample(&s->face, u, v, col);
				for (int k2 = 0; k2 < 3; k2++)
					out[k2] = clamp8(col[k2] *
							 (0.8f + 0.2f * ndl));
				return;
			}
		}
		if (lp[2] < 0.01f * p->axes[2] || lp[1] > 0.55f * p->axes[1]) {
			static const float hair[3] = {48, 32, 22};

			for (int k = 0; k < 3; k++)
				out[k] = clamp8(hair[k] * (0.5f + 0.5f * ndl));
			return;
		}
	}
	for (int k = 0; k < 3; k++)
		out[k] = clamp8(mat_albedo[p->material][k] *
				(0.3f + 0.7f * ndl));
}

/* IR overlap of a body point seen by camera c (camera-frame normal n). */
static int body_overlap(const struct sim *s, const float oc[][3], int c,
			const float pc[3], const float n[3])
{
	for (int o = 0; o < s->ncams; o++) {
		float v[3];

		if (o == c)
			continue;
		for (int i = 0; i < 3; i++)
			v[i] = oc[o][i] - pc[i];
		if (v3dot(v, n) > 0.2f * sqrtf(v3dot(v, v)))
			return 1;
	}
	return 0;
}

void sim_render_camera(struct sim *s, int c, uint32_t seed)
{
	struct sim_cam *cam = &s->cam[c];
	int W = s->k.width, H = s->k.height, np = s->nscene;
	struct sim_prim pc[SIM_MAX_SCENE];
	int rect[SIM_MAX_SCENE][4], ok[SIM_MAX_SCENE], u[4] = {W, H, 0, 0};
	float ocam[MOCAP_MAX_CAMERAS][3];
	const float zero[3] = {0, 0, 0};
	int v = (int)(sim_rng_next(&cam->rng_img) % SIM_BG_VARIANTS);

	if (s->o.handheld_camera == c)
		v = 0;
	if (s->o.render_depth)
		memcpy(cam->depth, cam->bg_depth[v], (size_t)W * H * 2);
	if (s->o.render_colour)
		memcpy(cam->colour, cam->bg_colour, (size_t)W * H * 3);
	for (int o = 0; o < s->ncams; o++) {
		float t[3] = {(float)s->cam[o].pose.t[0],
			      (float)s->cam[o].pose.t[1],
			      (float)s->cam[o].pose.t[2]};

		pose_apply_inverse(&cam->pose, t, ocam[o]);
	}
	for (int k = 0; k < np; k++) {
		sim_prim_to_cam(&cam->pose, &s->scene[k], &pc[k]);
		ok[k] = prim_rect(&s->k, &pc[k], rect[k]);
		if (!ok[k])
			continue;
		u[0] = rect[k][0] < u[0] ? rect[k][0] : u[0];
		u[1] = rect[k][1] < u[1] ? rect[k][1] : u[1];
		u[2] = rect[k][2] > u[2] ? rect[k][2] : u[2];
		u[3] = rect[k][3] > u[3] ? rect[k][3] : u[3];
	}
	if (u[0] >= u[2] || u[1] >= u[3])
		return;
	for (int y = u[1]; y < u[3]; y++)
		for (int x = u[0]; x < u[2]; x++)
			s->zbuf[(size_t)y * W + x] = 1e30f;
	/* Pass 1: each primitive over its rectangle into the z-buffer,
	 * keeping the winner, its ray length and normal. */
	for (int k = 0; k < np; k++) {
		if (!ok[k])
			continue;
		for (int y = rect[k][1]; y < rect[k][3]; y++) {
			for (int x = rect[k][0]; x < rect[k][2]; x++) {
				size_t i = (size_t)y * W + x;
				const float *d = &s->ray[3 * i];
				float n[3], t, z, bz;

				t = sim_prim_hit(&pc[k], zero, d, n);
				if (t <= 0)
					continue;
				z = t * d[2];
				bz = cam->bg_z[i];
				if (z >= s->zbuf[i] || (bz > 0 && z >= bz))
					continue;
				s->zbuf[i] = z;
				s->win[i] = (uint8_t)k;
				s->tbuf[i] = t;
				memcpy(&s->nbuf[3 * i], n, sizeof(n));
			}
		}
	}
	/* Pass 2: the winner of each pixel only: its surface detail, its
	 * incidence, colour and IR overlap. */
	for (int y = u[1]; y < u[3]; y++) {
		for (int x = u[0]; x < u[2]; x++) {
			size_t i = (size_t)y * W + x;
			const float *d = &s->ray[3 * i];
			const struct sim_prim *q;
			float n[3], t, z, ci;

			if (s->zbuf[i] >= 1e29f)
				continue;
			q = &pc[s->win[i]];
			t = s->tbuf[i];
			z = s->zbuf[i];
			memcpy(n, &s->nbuf[3 * i], sizeof(n));
			if (q->detail) {
				float bz = cam->bg_z[i];

				t = sim_prim_displace(q, zero, d, t, n);
				z = t * d[2];
				if (bz > 0 && z >= bz) {	/* into a wall */
					s->zbuf[i] = 1e30f;
					continue;
				}
				s->zbuf[i] = z;
			}
			ci = -v3dot(n, d);
			s->cosi[i] = ci <= 0 ? 0 : (uint8_t)(ci * 255.0f);
			if (s->o.render_colour)
				body_colour(s, q, d, t, n, &cam->colour[3 * i]);
			if (s->o.render_depth && s->o.ir_holes) {
				float p[3] = {t * d[0], t * d[1], z};

				s->flags[i] = (uint8_t)body_overlap(
					s, (const float (*)[3])ocam, c, p, n);
			} else {
				s->flags[i] = 0;
			}
		}
	}
	if (!s->o.render_depth)
		return;
	for (int y = u[1]; y < u[3]; y++)
		for (int x = u[0]; x < u[2]; x++) {
			size_t i = (size_t)y * W + x;

			if (s->zbuf[i] >= 1e29f)
				continue;
			cam->depth[i] = depth_reading(
				s, s->zbuf[i], (float)s->cosi[i] / 255.0f,
				s->flags[i], hash32((uint32_t)i ^ seed), x, y);
		}
}

/*
 * The body surface along camera ray d (camera frame, from the origin):
 * the nearest primitive in front of the room (bz, 0 = none), the order
 * and tests of sim_render_camera(), then moved by its surface detail; a
 * primitive k counts only where ok[k] and, with rect, pixel (x, y) is in
 * rect[k]. Returns label[winner] (or 1 with label NULL) with *z_m (if
 * not NULL) its depth, or 0 (LABEL_ROOM) with *z_m = 0.
 */
int sim_cast_bodies(const struct sim_prim *pc, int np, const int (*rect)[4],
		    const int *ok, int x, int y, const float d[3], float bz,
		    float *z_m, const uint8_t *label)
{
	const float zero[3] = {0, 0, 0};
	float best = 1e30f, bt = 0, bn[3] = {0, 0, 0};
	int bk = -1;

	for (int k = 0; k < np; k++) {
		float n[3], t, z;

		if ((ok && !ok[k]) ||
		    (rect && (x < rect[k][0] || x >= rect[k][2] ||
			      y < rect[k][1] || y >= rect[k][3])))
			continue;
		t = sim_prim_hit(&pc[k], zero, d, n);
		if (t <= 0)
			continue;
		z = t * d[2];
		if (z >= best || (bz > 0 && z >= bz))
			continue;
		best = z;
		bt = t;
		bk = k;
		memcpy(bn, n, sizeof(bn));
	}
	if (bk >= 0 && pc[bk].detail) {
		bt = sim_prim_displace(&pc[bk], zero, d, bt, bn);
		best = bt * d[2];
		if (bz > 0 && best >= bz)
			bk = -1;
	}
	if (z_m)
		*z_m = bk >= 0 ? best : 0;
	return bk < 0 ? LABEL_ROOM : label ? label[bk] : 1;
}

/*
 * Which body each pixel of camera c shows at the last frameset: the same
 * primitives, rays, order and depth tests as sim_render_camera(), one
 * pixel at a time over the bodies' screen rectangles (so it re-casts the
 * rays, each against every primitive whose rectangle holds it). The rays and
 * the room are computed the way sim_create() did when the rig renders no
 * images.
 */
int sim_label_image(const struct sim *s, int c, uint8_t *out, size_t len)
{
	const struct sim_cam *cam;
	int W, H, np, rect[SIM_MAX_SCENE][4], ok[SIM_MAX_SCENE];
	int u[4];
	struct sim_prim pc[SIM_MAX_SCENE];

	if (!s || c < 0 || c >= s->ncams || !out)
		return -EINVAL;
	W = s->k.width, H = s->k.height, np = s->nscene;
	if (len < (size_t)W * H)
		return -EINVAL;
	cam = &s->cam[c];
	memset(out, LABEL_ROOM, (size_t)W * H);
	u[0] = W, u[1] = H, u[2] = 0, u[3] = 0;
	for (int k = 0; k < np; k++) {
		sim_prim_to_cam(&cam->pose, &s->cam_scene[c][k], &pc[k]);
		ok[k] = prim_rect(&s->k, &pc[k], rect[k]);
		if (!ok[k])
			continue;
		u[0] = rect[k][0] < u[0] ? rect[k][0] : u[0];
		u[1] = rect[k][1] < u[1] ? rect[k][1] : u[1];
		u[2] = rect[k][2] > u[2] ? rect[k][2] : u[2];
		u[3] = rect[k][3] > u[3] ? rect[k][3] : u[3];
	}
	for (int y = u[1]; y < u[3]; y++) {
		for (int x = u[0]; x < u[2]; x++) {
			size_t i = (size_t)y * W + x;
			float dd[3], bz;
			const float *d = dd;

			if (s->ray) {
				d = &s->ray[3 * i];
			} else {
				float n;

				dd[0] = (s->k.cx - (float)x) / s->k.fx;
				dd[1] = (s->k.cy - (float)y) / s->k.fy;
				dd[2] = 1;
				n = sqrtf(v3dot(dd, dd));
				dd[0] /= n, dd[1] /= n, dd[2] /= n;
			}
			if (cam->bg_z) {
				bz = cam->bg_z[i];
			} else {
				float ci, nw[3], pw[3];

				sim_room_hit(&cam->pose, d, &bz, &ci, nw, pw);
			}
			out[i] = (uint8_t)sim_cast_bodies(pc, np,
				(const int (*)[4])rect, ok, x, y, d, bz, NULL,
				s->scene_label);
		}
	}
	return 0;
}

/*
 * The benchmark's baseline: every pixel ray-cast against the room and all
 * primitives, noise drawn per pixel, nothing cached.
 */
void sim_render_naive(struct sim *s, int c, uint32_t seed)
{
	struct sim_cam *cam = &s->cam[c];
	int W = s->k.width, H = s->k.height, np = s->nscene;
	struct sim_prim pc[SIM_MAX_SCENE];
	float ocam[MOCAP_MAX_CAMERAS][3];
	const float zero[3] = {0, 0, 0};

	for (int o = 0; o < s->ncams; o++) {
		float t[3] = {(float)s->cam[o].pose.t[0],
			      (float)s->cam[o].pose.t[1],
			      (float)s->cam[o].pose.t[2]};

		pose_apply_inverse(&cam->pose, t, ocam[o]);
	}
	for (int k = 0; k < np; k++)
		sim_prim_to_cam(&cam->pose, &s->scene[k], &pc[k]);
	for (int y = 0; y < H; y++) {
		for (int x = 0; x < W; x++) {
			size_t i = (size_t)y * W + x;
			const float *d = &s->ray[3 * i];
			float z, ci, nw[3], pw[3], best = 1e30f, bn[3], bt = 0;
			int bk = -1, ov = 0;
			uint32_t h = hash32((uint32_t)i ^ seed);

			for (int k = 0; k < np; k++) {
				float n[3], t;

				t = sim_prim_hit(&pc[k], zero, d, n);
				if (t > 0 && t * d[2] < best) {
					best = t * d[2];
					bt = t;
					bk = k;
					memcpy(bn, n, sizeof(bn));
				}
			}
			if (bk >= 0 && pc[bk].detail) {
				bt = sim_prim_displace(&pc[bk], zero, d, bt,
						       bn);
				best = bt * d[2];
			}
			sim_room_hit(&cam->pose, d, &z, &ci, nw, pw);
			if (bk >= 0 && (z <= 0 || best < z)) {
				float p[3] = {bt * d[0], bt * d[1], best};

				ci = -v3dot(bn, d);
				if (s->o.render_colour)
					body_colour(s, &pc[bk], d, bt, bn,
						    &cam->colour[3 * i]);
				if (s->o.ir_holes)
					ov = body_overlap(
						s, (const float (*)[3])ocam,
						c, p, bn);
				z = best;
			} else if (z > 0) {
				float col[3];

				if (s->o.render_colour) {
					room_colour(pw, nw, col);
					for (int k = 0; k < 3; k++)
						cam->colour[3 * i + k] = clamp8(
							col[k] * (0.75f +
								  0.25f * ci));
				}
				if (s->o.ir_holes)
					ov = ir_overlap(s, c, pw, nw);
			}
			if (s->o.render_depth)
				cam->depth[i] = z > 0 ?
					depth_reading(s, z, ci, ov, h, x, y) :
					0;
		}
	}
}
