/*
 * actor.c - the articulated actor: bone lengths from the layout's ideal
 * proportions, a pose per scenario and instant (forward kinematics in the
 * body frame, then yaw and root), and the body surface (a capsule per bone,
 * two capsules for the torso, an ellipsoid head) that rendering, occlusion
 * and the tracker model use.
 *
 * Body frame: x = the actor's left, y = up, z = the way the actor faces;
 * Ry(yaw) takes it to the world frame (model/frame.h: y up, floor y = 0),
 * so an actor with yaw = azimuth a faces a camera standing at azimuth a.
 */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "sim_internal.h"

#define PI 3.14159265358979323846

static void v3set(float *o, double x, double y, double z)
{
	o[0] = (float)x;
	o[1] = (float)y;
	o[2] = (float)z;
}

/* o = a + k * b */
static void v3mad(float *o, const float *a, double k, const float *b)
{
	for (int i = 0; i < 3; i++)
		o[i] = (float)(a[i] + k * b[i]);
}

static float v3norm(float *v)
{
	float n = sqrtf(v3dot(v, v));

	if (n > 0)
		for (int i = 0; i < 3; i++)
			v[i] /= n;
	return n;
}

static int find_bone(const struct skeleton_layout *l, int parent, int child)
{
	for (int b = 0; b < l->nbones; b++)
		if (l->bones[b].parent == parent && l->bones[b].child == child)
			return b;
	return -1;
}

static int has(const char *s, const char *w)
{
	return strstr(s, w) != NULL;
}

int sim_actor_init(struct sim_actor *a, const struct sim_options *o,
		   const double *cam_az_deg, int ncams, int role)
{
	const struct skeleton_layout *l = skeleton_layout_get(o->layout);
	float s, g, gh;

	memset(a, 0, sizeof(*a));
	if (!l)
		return -EINVAL;
	a->lay = l;
	a->role = role;
	/* the bystander only ever crosses the room */
	a->scenario = role ? SC_LINE : sim_scenario_parse(o->scenario);
	if (a->scenario < 0)
		return -EINVAL;
	a->shirt_mat = role ? MAT_SHIRT_B : MAT_SHIRT;
	a->scale = s = (float)(o->actor_height_m / 1.75);
	/* girth widens the limbs and the torso; the skull grows less */
	a->girth = g = (float)o->girth;
	a->head_girth = gh = 1.0f + 0.3f * (g - 1.0f);
	skeleton_ideal_bone_lengths(l, (float)o->actor_height_m, a->bone_len);
	for (int b = 0; b < l->nbones; b++) {
		const char *n = l->bones[b].name;
		float r = 0;
		int m = MAT_SHIRT;

		if (has(n, "arm") || has(n, "hand") || has(n, "thumb"))
			a->bone_len[b] *= (float)o->arm_ratio;
		if (has(n, "leg") || has(n, "foot"))
			a->bone_len[b] *= (float)o->leg_ratio;
		if (has(n, "shoulder")) {
			r = 0.055f;
		} else if (has(n, "upper arm")) {
			r = 0.045f;
		} else if (has(n, "forearm")) {
			r = 0.038f, m = MAT_SKIN;
		} else if (has(n, "hand tip")) {
			r = 0.02f, m = MAT_SKIN;
		} else if (has(n, "thumb")) {
			r = 0.015f, m = MAT_SKIN;
		} else if (has(n, "hand")) {
			r = 0.035f, m = MAT_SKIN;
		} else if (has(n, "neck") || !strcmp(n, "head")) {
			r = 0.045f, m = MAT_SKIN;
		} else if (has(n, "hip")) {
			r = 0.075f, m = MAT_TROUSERS;
		} else if (has(n, "upper leg")) {
			r = 0.07f, m = MAT_TROUSERS;
		} else if (has(n, "lower leg")) {
			r = 0.05f, m = MAT_TROUSERS;
		} else if (has(n, "foot")) {
			r = 0.04f, m = MAT_SHOES;
		}
		a->bone_r[b] = r * s * g;
		if (role && m == MAT_SHIRT)
			m = MAT_SHIRT_B;
		if (role && m == MAT_TROUSERS)
			m = MAT_TROUSERS_B;
		a->bone_mat[b] = m;
	}
	a->ankle_h = 0.075f * s;
	/* Primitive numbering: bone capsules first, then torso, then head. */
	a->nprims = 0;
	for (int b = 0; b < l->nbones; b++)
		if (a->bone_r[b] > 0)
			a->nprims++;
	a->torso_prim0 = a->nprims;
	a->head_prim = a->nprims + 2;
	a->nprims += 3;
	for (int j = 0; j < l->njoints; j++) {
		const char *n = l->joint_names[j];
		int p = 0;
		float r = 0;

		for (int b = 0; b < l->nbones; b++) {
			if (a->bone_r[b] <= 0)
				continue;
			if (l->bones[b].parent == j || l->bones[b].child == j) {
				a->own_prims[j] |= 1u << p;
				if (a->bone_r[b] > r)
					r = a->bone_r[b];
			}
			p++;
		}
		if ((l->mirror[j] == j && j != l->head) ||
		    j == l->shoulder_left || j == l->shoulder_right ||
		    j == l->hip_left || j == l->hip_right) {
			a->own_prims[j] |= 3u << a->torso_prim0;
			if (l->mirror[j] == j)
				r = 0.105f * s * g;
		}
		if (j == l->head || j == l->neck)
			a->own_prims[j] |= 1u << a->head_prim;
		if (j == l->head)
			r = 0.095f * s * gh;
		a->joint_r[j] = r;
		a->limb_of[j] = -1;
		if (has(n, "elbow") || has(n, "wrist") || has(n, "hand") ||
		    has(n, "thumb"))
			a->limb_of[j] = has(n, "left") ? 0 : 1;
		if (has(n, "knee") || has(n, "ankle") || has(n, "foot"))
			a->limb_of[j] = has(n, "left") ? 2 : 3;
		a->limb_weight[j] = (has(n, "elbow") || has(n, "knee")) ?
			0.5f : 1.0f;
	}
	a->tip_joint[0] = skeleton_joint_index(l, "hand_left");
	a->tip_joint[1] = skeleton_joint_index(l, "hand_right");
	a->tip_joint[2] = skeleton_joint_index(l, "foot_left");
	a->tip_joint[3] = skeleton_joint_index(l, "foot_right");

	sim_rng_seed(&a->rng, o->seed, 0x5ce7a210 + 0x1000 * (uint64_t)role);
	if (!isnan(o->facing_deg))
		a->facing_rad = o->facing_deg * PI / 180;
	else if (a->scenario == SC_BOX)
		a->facing_rad = (cam_az_deg[ncams - 1] + 180) * PI / 180;
	else
		a->facing_rad = cam_az_deg[0] * PI / 180;
	a->walk_radius = o->walk_radius_m;
	a->phase0 = sim_rng_uniform(&a->rng) * 2 * PI;
	a->stride = 0.9 + 0.2 * sim_rng_uniform(&a->rng);
	a->punch_next = 0.3 + 0.4 * sim_rng_uniform(&a->rng);
	a->punch_t0 = -10;
	a->punch_side = (int)(sim_rng_next(&a->rng) & 1);
	if (a->scenario >= SC_LEAVE)
		sim_motion_init(a, o, cam_az_deg, ncams);
	sim_actor_pose(a, 0);
	return 0;
}

static double smooth(double x)
{
	if (x <= 0)
		return 0;
	if (x >= 1)
		return 1;
	return x * x * (3 - 2 * x);
}

static double lerp(double a, double b, double t)
{
	return a + (b - a) * t;
}

/* The scenarios: pose parameters at scenario time t (seconds * speed). */
static void scenario(struct sim_actor *a, double t, struct sim_pose_params *p)
{
	memset(p, 0, sizeof(*p));
	for (int i = 0; i < 2; i++) {
		p->sh_abd[i] = 0.12;
		p->elbow[i] = 0.15;
	}
	switch (a->scenario) {
	case SC_WALK: {
		/* 0.8 m/s round a circle: the body turns 360 deg per lap. */
		double v = 0.8, r = a->walk_radius;
		double w = r > 0.05 ? v / r : 1.0;
		double al = a->phase0 + w * t;
		double ph = 2 * PI * 0.9 * t + a->phase0;
		double sw = 0.42 * a->stride;

		p->x = r * sin(al);
		p->z = r * cos(al);
		p->yaw = al + PI / 2;
		p->lean = 0.05;
		for (int i = 0; i < 2; i++) {
			double q = ph + i * PI;

			p->hip_flex[i] = sw * sin(q);
			p->knee[i] = 0.1 + 0.6 * fmax(0, sin(q + PI / 2));
			p->sh_flex[i] = -0.35 * a->stride * sin(q);
			p->elbow[i] = 0.3 + 0.2 * fmax(0, -sin(q));
		}
		break;
	}
	case SC_TURN: {
		/* About 240 deg/s on the spot, with small steps. */
		double w = 4.2;

		p->yaw = a->facing_rad + w * (0.8 * t + 0.2 / 0.7 *
					      (1 - cos(0.7 * t)));
		for (int i = 0; i < 2; i++) {
			double q = 2 * PI * 1.5 * t + i * PI;

			p->sh_abd[i] = 0.35;
			p->sh_flex[i] = 0.2;
			p->elbow[i] = 0.5;
			p->hip_flex[i] = 0.12 * sin(q);
			p->knee[i] = 0.1 + 0.3 * fmax(0, sin(q + PI / 2));
			p->hip_abd[i] = 0.05;
		}
		break;
	}
	case SC_BOX: {
		/* Guard, fast straight punches, never turned toward the last
		 * camera (the sway stays within +-30 deg of the facing). */
		double ext;
		int s;

		while (t >= a->punch_next) {
			a->punch_t0 = a->punch_next;
			if (sim_rng_uniform(&a->rng) < 0.7)
				a->punch_side ^= 1;
			a->punch_next += 0.35 + 0.5 * sim_rng_uniform(&a->rng);
		}
		s = a->punch_side;
		{
			double u = (t - a->punch_t0) / 0.3;

			ext = u < 0 || u > 1 ? 0 :
				u < 0.35 ? smooth(u / 0.35) :
				smooth((1 - u) / 0.65);
		}
		p->yaw = a->facing_rad + 0.32 * sin(2 * PI * 0.25 * t) +
			 0.08 * sin(2 * PI * 0.6 * t) +
			 (s ? 0.15 : -0.15) * ext;
		p->lean = 0.12;
		for (int i = 0; i < 2; i++) {
			double e = i == s ? ext : 0;

			p->sh_flex[i] = lerp(0.7, 1.5, e);
			p->sh_abd[i] = lerp(0.25, 0.05, e);
			p->elbow[i] = lerp(1.9, 0.05, e);
			p->hip_flex[i] = 0.2 + 0.03 * sin(2 * PI * 2 * t);
			p->knee[i] = 0.35 + 0.06 * sin(2 * PI * 2 * t);
			p->hip_abd[i] = 0.12;
		}
		break;
	}
	case SC_IDLE:
		p->yaw = a->facing_rad + 0.05 * sin(0.5 * t);
		p->lean = 0.02 * sin(2 * PI * 0.25 * t);
		p->x = 0.02 * sin(0.3 * t + a->phase0);
		for (int i = 0; i < 2; i++)
			p->hip_abd[i] = 0.05;
		break;
	case SC_CROUCH: {
		double c = 0.5 - 0.5 * cos(2 * PI * t / 3.0);

		p->yaw = a->facing_rad + 0.35 * t;
		p->lean = 0.5 * c;
		for (int i = 0; i < 2; i++) {
			p->hip_flex[i] = 1.5 * c;
			p->knee[i] = 1.9 * c;
			p->hip_abd[i] = 0.08 + 0.1 * c;
			p->sh_flex[i] = 1.2 * c;
			p->elbow[i] = 0.2;
		}
		break;
	}
	default:
		sim_motion(a, t, p);
		break;
	}
}

/* A limb direction: flexion forward about x, then abduction outward. */
static void limb_dir(float *o, double flex, double abd, int side)
{
	double cf = cos(flex), sf = sin(flex);
	double sa = sin(abd) * (side ? -1 : 1), ca = cos(abd);

	v3set(o, cf * sa, -cf * ca, sf);
}

/* trunk frame (leaning forward by `lean`) to body frame */
static void trunk(float *o, double lean, double x, double y, double z)
{
	double c = cos(lean), s = sin(lean);

	v3set(o, x, y * c - z * s, y * s + z * c);
}

void sim_actor_pose(struct sim_actor *a, double t)
{
	const struct skeleton_layout *l = a->lay;
	struct sim_pose_params p;
	float (*J)[3] = a->joint;
	float up[3], top[3], d[3], tmp[3];
	float s = a->scale, g = a->girth, gh = a->head_girth;
	int v2 = l->njoints == SKELETON_LAYOUT_V2;
	int arm[2][4], leg[2][4];	/* shoulder/elbow/wrist/hand, hip.. */
	int top_j;

	scenario(a, t, &p);
	memset(J, 0, sizeof(a->joint));
#define L(pa, ch) a->bone_len[find_bone(l, pa, ch)]
	trunk(up, p.lean, 0, 1, 0);
	v3set(J[l->root], 0, 0, 0);
	if (v2) {
		v3mad(J[V2_SPINE_MID], J[V2_SPINE_BASE],
		      L(V2_SPINE_BASE, V2_SPINE_MID), up);
		v3mad(J[V2_SPINE_SHOULDER], J[V2_SPINE_MID],
		      L(V2_SPINE_MID, V2_SPINE_SHOULDER), up);
		v3mad(J[V2_NECK], J[V2_SPINE_SHOULDER],
		      L(V2_SPINE_SHOULDER, V2_NECK), up);
		v3mad(J[V2_HEAD], J[V2_NECK], L(V2_NECK, V2_HEAD), up);
		top_j = V2_SPINE_SHOULDER;
	} else {
		v3mad(J[V1_SPINE], J[V1_HIP_CENTER],
		      L(V1_HIP_CENTER, V1_SPINE), up);
		v3mad(J[V1_SHOULDER_CENTER], J[V1_SPINE],
		      L(V1_SPINE, V1_SHOULDER_CENTER), up);
		v3mad(J[V1_HEAD], J[V1_SHOULDER_CENTER],
		      L(V1_SHOULDER_CENTER, V1_HEAD), up);
		top_j = V1_SHOULDER_CENTER;
	}
	memcpy(top, J[top_j], sizeof(top));
	/* v1 and v2 share the limb joint numbers 4..19. */
	for (int sd = 0; sd < 2; sd++) {
		arm[sd][0] = 4 + 4 * sd;
		leg[sd][0] = 12 + 4 * sd;
		for (int k = 1; k < 4; k++) {
			arm[sd][k] = arm[sd][0] + k;
			leg[sd][k] = leg[sd][0] + k;
		}
	}
	for (int sd = 0; sd < 2; sd++) {
		int *A = arm[sd], *G = leg[sd];
		double sg = sd ? -1 : 1;
		float fore[3];

		trunk(d, p.lean, sg * 0.966, -0.259, 0);
		v3mad(J[A[0]], top, L(top_j, A[0]), d);
		limb_dir(tmp, p.sh_flex[sd], p.sh_abd[sd], sd);
		trunk(d, p.lean, tmp[0], tmp[1], tmp[2]);
		v3mad(J[A[1]], J[A[0]], L(A[0], A[1]), d);
		limb_dir(tmp, p.sh_flex[sd] + p.elbow[sd], p.sh_abd[sd], sd);
		trunk(fore, p.lean, tmp[0], tmp[1], tmp[2]);
		v3mad(J[A[2]], J[A[1]], L(A[1], A[2]), fore);
		v3mad(J[A[3]], J[A[2]], L(A[2], A[3]), fore);
		if (v2) {
			int tip = sd ? V2_HAND_TIP_RIGHT : V2_HAND_TIP_LEFT;
			int th = sd ? V2_THUMB_RIGHT : V2_THUMB_LEFT;

			v3mad(J[tip], J[A[3]], L(A[3], tip), fore);
			v3set(d, fore[0] - sg * 0.7, fore[1], fore[2] + 0.3);
			v3norm(d);
			v3mad(J[th], J[A[2]], L(A[2], th), d);
		}
		v3set(d, sg * 0.94, -0.342, 0);
		v3mad(J[G[0]], J[l->root], L(l->root, G[0]), d);
		limb_dir(d, p.hip_flex[sd], p.hip_abd[sd], sd);
		v3mad(J[G[1]], J[G[0]], L(G[0], G[1]), d);
		limb_dir(d, p.hip_flex[sd] - p.knee[sd], p.hip_abd[sd], sd);
		v3mad(J[G[2]], J[G[1]], L(G[1], G[2]), d);
		v3set(d, 0, -0.41, 0.91);
		v3mad(J[G[3]], J[G[2]], L(G[2], G[3]), d);
	}
#undef L
	/* Feet on the floor: the lower ankle at ankle height. */
	{
		float lo = fminf(J[leg[0][2]][1], J[leg[1][2]][1]);
		double cy = cos(p.yaw), sy = sin(p.yaw);
		double ry = a->ankle_h - lo;
		float torso[2][2][3];

		/* torso capsules in the body frame before the yaw */
		for (int sd = 0; sd < 2; sd++) {
			double w = (sd ? -0.065 : 0.065) * s * g;

			v3set(torso[sd][0], w, -0.03 * s, 0);
			trunk(d, p.lean, w, 0, 0);
			v3mad(torso[sd][1], top, -0.06 * s, up);
			torso[sd][1][0] += d[0];
			torso[sd][1][1] += d[1];
			torso[sd][1][2] += d[2];
		}
#define TOWORLD(v) do { \
		float x_ = (v)[0], z_ = (v)[2]; \
		(v)[0] = (float)(cy * x_ + sy * z_ + p.x); \
		(v)[1] = (float)((v)[1] + ry); \
		(v)[2] = (float)(-sy * x_ + cy * z_ + p.z); \
	} while (0)
		for (int j = 0; j < l->njoints; j++)
			TOWORLD(J[j]);
		for (int sd = 0; sd < 2; sd++) {
			TOWORLD(torso[sd][0]);
			TOWORLD(torso[sd][1]);
		}
#undef TOWORLD
		a->yaw = (float)p.yaw;
		/* Body primitives. */
		{
			int k = 0;

			for (int b = 0; b < l->nbones; b++) {
				struct sim_prim *q;

				if (a->bone_r[b] <= 0)
					continue;
				q = &a->prim[k++];
				q->kind = PRIM_CAPSULE;
				q->material = a->bone_mat[b];
				memcpy(q->a, J[l->bones[b].parent], 12);
				memcpy(q->b, J[l->bones[b].child], 12);
				q->r = a->bone_r[b];
			}
			for (int sd = 0; sd < 2; sd++) {
				struct sim_prim *q = &a->prim[k++];

				q->kind = PRIM_CAPSULE;
				q->material = a->shirt_mat;
				memcpy(q->a, torso[sd][0], 12);
				memcpy(q->b, torso[sd][1], 12);
				q->r = 0.105f * s * g;
			}
			{
				struct sim_prim *q = &a->prim[k++];

				q->kind = PRIM_ELLIPSOID;
				q->material = MAT_HEAD;
				memcpy(q->a, J[l->head], 12);
				q->a[1] += 0.01f * s;
				memcpy(a->head_c, q->a, 12);
				v3set(q->axes, 0.075 * s * gh, 0.105 * s * gh,
				      0.095 * s * gh);
				v3set(q->rot + 0, cy, 0, -sy);
				v3set(q->rot + 3, 0, 1, 0);
				v3set(q->rot + 6, sy, 0, cy);
				q->r = 0.105f * s * gh;
			}
		}
	}
}

/* Ray / capsule after I. Quilez ("capIntersect"), unit direction d. */
static float capsule_hit(const struct sim_prim *p, const float o[3],
			 const float d[3], float n[3])
{
	float ba[3], oa[3], ob[3];
	float baba, bard, baoa, rdoa, oaoa, ka, kb, kc, h, t = -1, y;
	float r2 = p->r * p->r;

	for (int i = 0; i < 3; i++) {
		ba[i] = p->b[i] - p->a[i];
		oa[i] = o[i] - p->a[i];
		ob[i] = o[i] - p->b[i];
	}
	baba = v3dot(ba, ba);
	bard = v3dot(ba, d);
	baoa = v3dot(ba, oa);
	rdoa = v3dot(d, oa);
	oaoa = v3dot(oa, oa);
	ka = baba - bard * bard;
	kb = baba * rdoa - baoa * bard;
	kc = baba * oaoa - baoa * baoa - r2 * baba;
	h = kb * kb - ka * kc;
	if (h < 0)
		return -1;
	if (ka > 1e-12f) {
		t = (-kb - sqrtf(h)) / ka;
		y = baoa + t * bard;
		if (y > 0 && y < baba)
			goto found;
	} else {
		y = 0;
	}
	{
		const float *oc = y <= 0 ? oa : ob;
		float b2 = v3dot(d, oc), c2 = v3dot(oc, oc) - r2;

		h = b2 * b2 - c2;
		if (h <= 0)
			return -1;
		t = -b2 - sqrtf(h);
	}
found:
	if (t <= 0)
		return -1;
	{
		float pt[3], q;

		for (int i = 0; i < 3; i++)
			pt[i] = o[i] + t * d[i] - p->a[i];
		q = baba > 0 ? v3dot(pt, ba) / baba : 0;
		q = q < 0 ? 0 : q > 1 ? 1 : q;
		for (int i = 0; i < 3; i++)
			n[i] = (pt[i] - ba[i] * q) / p->r;
	}
	return t;
}

static float ellipsoid_hit(const struct sim_prim *p, const float o[3],
			   const float d[3], float n[3])
{
	float oc[3], lo[3], ld[3], ka, kb, kc, h, t;

	for (int i = 0; i < 3; i++)
		oc[i] = o[i] - p->a[i];
	for (int i = 0; i < 3; i++) {
		lo[i] = v3dot(p->rot + 3 * i, oc) / p->axes[i];
		ld[i] = v3dot(p->rot + 3 * i, d) / p->axes[i];
	}
	ka = v3dot(ld, ld);
	kb = v3dot(lo, ld);
	kc = v3dot(lo, lo) - 1;
	h = kb * kb - ka * kc;
	if (h < 0)
		return -1;
	t = (-kb - sqrtf(h)) / ka;
	if (t <= 0)
		return -1;
	{
		float g[3];

		for (int i = 0; i < 3; i++)
			g[i] = (lo[i] + t * ld[i]) / p->axes[i];
		for (int i = 0; i < 3; i++)
			n[i] = p->rot[i] * g[0] + p->rot[3 + i] * g[1] +
			       p->rot[6 + i] * g[2];
		v3norm(n);
	}
	return t;
}

float sim_prim_hit(const struct sim_prim *p, const float o[3],
		   const float d[3], float n[3])
{
	return p->kind == PRIM_CAPSULE ? capsule_hit(p, o, d, n) :
					 ellipsoid_hit(p, o, d, n);
}
