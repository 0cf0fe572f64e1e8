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

static void clothe(const struct sim_actor *a, struct sim_prim *q, int k,
		   const float ref[3], int hem);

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
	a->detail = o->surface_detail;
	a->hair_prim = -1;
	if (a->detail)
		a->hair_prim = a->nprims++;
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
		if (j == l->head || j == l->neck) {
			a->own_prims[j] |= 1u << a->head_prim;
			if (a->hair_prim >= 0)
				a->own_prims[j] |= 1u << a->hair_prim;
		}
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
	if (a->detail) {
		/* The folds of each primitive, from their own stream: rings
		 * of bunched cloth (a few cm apart, nearly round the limb),
		 * diagonal creases and short bumps; amplitudes keep slopes
		 * under about 0.5 along and round the capsule. */
		struct sim_rng fr;
		static const float lam_lo[3] = {0.04f, 0.06f, 0.03f};
		static const float lam_span[3] = {0.05f, 0.08f, 0.03f};
		static const int m_lo[3] = {0, 2, 3}, m_span[3] = {2, 3, 5};

		sim_rng_seed(&fr, o->seed, 0xf01d0000 + (uint64_t)role);
		for (int k = 0; k < SIM_MAX_PRIMS; k++) {
			/* the radius of slot k, for the wave round it */
			float r = 0.06f * s;
			int slot = 0;

			for (int b = 0; b < l->nbones; b++)
				if (a->bone_r[b] > 0 && slot++ == k)
					r = a->bone_r[b];
			if (k == a->torso_prim0 || k == a->torso_prim0 + 1)
				r = 0.105f * s * g;
			for (int i = 0; i < SIM_FOLD_TERMS; i++) {
				float *f = a->fold[k][i];
				double lam = lam_lo[i] + lam_span[i] *
					     sim_rng_uniform(&fr);
				int m = m_lo[i] + (int)(sim_rng_next(&fr) %
							(uint64_t)m_span[i]);
				double lc = m ? 2 * PI * r / m : 1;
				double amp = (0.3 + 0.7 * sim_rng_uniform(&fr)) *
					     fmin(lam, lc) / 14;

				f[0] = (float)fmin(amp, 0.006);
				f[1] = (float)(2 * PI / lam);
				f[2] = (float)(2 * PI * sim_rng_uniform(&fr));
				f[3] = (float)((sim_rng_next(&fr) & 1) ? m : -m);
			}
		}
		a->hem_psi[0] = (float)(2 * PI * sim_rng_uniform(&fr));
		a->hem_psi[1] = (float)(2 * PI * sim_rng_uniform(&fr));
	}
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
	float bref[SKELETON_MAX_BONES][3];	/* folds' angle 0, body frame */
	float tref[3];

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
	if (a->detail) {
		/*
		 * Where the folds' angle starts on each bone, fixed to the
		 * body: a limb's hinge axis (across the limb whatever its
		 * flexion and abduction), the trunk's forward axis elsewhere.
		 */
		float ha[2][3], hl[2][3];

		trunk(tref, p.lean, 0, 0, 1);
		for (int sd = 0; sd < 2; sd++) {
			double sg = sd ? 1 : -1;

			trunk(ha[sd], p.lean, -cos(p.sh_abd[sd]),
			      sg * sin(p.sh_abd[sd]), 0);
			v3set(hl[sd], -cos(p.hip_abd[sd]),
			      sg * sin(p.hip_abd[sd]), 0);
		}
		for (int b = 0; b < l->nbones; b++) {
			int ch = l->bones[b].child;

			memcpy(bref[b], tref, sizeof(tref));
			for (int sd = 0; sd < 2; sd++)
				for (int k = 1; k < 4; k++) {
					if (ch == arm[sd][k])
						memcpy(bref[b], ha[sd], 12);
					if (ch == leg[sd][k])
						memcpy(bref[b], hl[sd], 12);
				}
		}
	}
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
#define YAWED(v) do { \
		float x_ = (v)[0], z_ = (v)[2]; \
		(v)[0] = (float)(cy * x_ + sy * z_); \
		(v)[2] = (float)(-sy * x_ + cy * z_); \
	} while (0)
		if (a->detail) {
			for (int b = 0; b < l->nbones; b++)
				YAWED(bref[b]);
			YAWED(tref);
		}
#undef YAWED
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
				if (a->detail)
					clothe(a, q, k - 1, bref[b], 0);
			}
			for (int sd = 0; sd < 2; sd++) {
				struct sim_prim *q = &a->prim[k++];

				q->kind = PRIM_CAPSULE;
				q->material = a->shirt_mat;
				memcpy(q->a, torso[sd][0], 12);
				memcpy(q->b, torso[sd][1], 12);
				q->r = 0.105f * s * g;
				if (a->detail)
					clothe(a, q, k - 1, tref, 1 + sd);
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
			if (a->hair_prim >= 0) {
				/* Hair: a bigger ellipsoid moved back and up,
				 * 3.6 cm thick at the back, 2.8 on top, 1.2
				 * over the ears, none on the face. */
				const struct sim_prim *h = &a->prim[k - 1];
				struct sim_prim *q = &a->prim[k++];
				float hup = 0.012f * s, back = 0.022f * s;

				*q = *h;
				q->kind = PRIM_HAIR;
				q->material = MAT_HAIR;
				q->detail = 0;
				for (int i = 0; i < 3; i++)
					q->a[i] = h->a[i] + hup * h->rot[3 + i] -
						  back * h->rot[6 + i];
				q->axes[0] = h->axes[0] + 0.012f * s;
				q->axes[1] = h->axes[1] + 0.016f * s;
				q->axes[2] = h->axes[2] + 0.014f * s;
				/* the face: head-local forward > 0.3 az and
				 * up < 0.55 ay, in the hair's own frame */
				q->cut[0] = 0.55f * h->axes[1] - hup;
				q->cut[1] = 0.3f * h->axes[2] + back;
			}
		}
	}
}

/*
 * Give capsule q (primitive slot k) its folds if it is clothing: the
 * slot's fold terms, and angle 0 at `ref` (body frame turned to the
 * world) made square to the axis. hem: 1 + side for the torso's.
 */
static void clothe(const struct sim_actor *a, struct sim_prim *q, int k,
		   const float ref[3], int hem)
{
	int m = q->material;
	float ax[3], r[3], dp;

	q->detail = 0;
	if (m != MAT_SHIRT && m != MAT_TROUSERS && m != MAT_SHIRT_B &&
	    m != MAT_TROUSERS_B)
		return;
	for (int i = 0; i < 3; i++)
		ax[i] = q->b[i] - q->a[i];
	if (v3norm(ax) <= 0)
		return;
	dp = v3dot(ref, ax);
	for (int i = 0; i < 3; i++)
		r[i] = ref[i] - dp * ax[i];
	if (v3norm(r) < 0.1f)
		return;
	memcpy(q->ax, ax, sizeof(ax));
	memcpy(q->ref, r, sizeof(r));
	q->ref2[0] = ax[1] * r[2] - ax[2] * r[1];
	q->ref2[1] = ax[2] * r[0] - ax[0] * r[2];
	q->ref2[2] = ax[0] * r[1] - ax[1] * r[0];
	memcpy(q->fold, a->fold[k], sizeof(q->fold));
	q->detail = hem ? 2 : 1;
	q->hem_c = hem ? cosf(a->hem_psi[hem - 1]) : 1;
	q->hem_s = hem ? sinf(a->hem_psi[hem - 1]) : 0;
}

/*
 * sin and cos of x to about 1e-3, in plain float arithmetic (the folds
 * need no more, and then they are the same on every libm): x reduced to
 * a turn, then the parabola of Bhaskara-like form refined once.
 */
static inline void fast_sincos(float x, float *sn, float *cs)
{
	float y = x * 0.15915494f, c;

	y -= floorf(y + 0.5f);			/* [-0.5, 0.5) turns */
	c = y + 0.25f;				/* cos(x) = sin(x + 90 deg) */
	c -= floorf(c + 0.5f);
	y = 8 * y - 16 * y * fabsf(y);		/* sin, to 0.056 */
	c = 8 * c - 16 * c * fabsf(c);
	*sn = 0.225f * (y * fabsf(y) - y) + y;	/* to 0.001 */
	*cs = 0.225f * (c * fabsf(c) - c) + c;
}

static float smoothf(float x)
{
	return x <= 0 ? 0 : x >= 1 ? 1 : x * x * (3 - 2 * x);
}

float sim_prim_displace(const struct sim_prim *p, const float o[3],
			const float d[3], float t, float n[3])
{
	float pt[3], s, rr[3], rho2, rho, w, c, sn, tg[3];
	float cm[SIM_FOLD_MAX_M + 1], sm[SIM_FOLD_MAX_M + 1];
	float dl = 0, gs = 0, gth = 0, nn, inv;

	if (p->kind != PRIM_CAPSULE || !p->detail)
		return t;
	for (int i = 0; i < 3; i++)
		pt[i] = o[i] + t * d[i] - p->a[i];
	s = v3dot(pt, p->ax);
	nn = v3dot(n, p->ax);
	for (int i = 0; i < 3; i++)
		rr[i] = n[i] - nn * p->ax[i];
	rho2 = v3dot(rr, rr);
	/* the angle fades out over the caps' tips, where it is undefined */
	if (rho2 <= 0.04f)
		return t;
	rho = sqrtf(rho2);
	w = smoothf((rho - 0.2f) * 2.5f);
	inv = 1 / rho;
	c = v3dot(rr, p->ref) * inv;
	sn = v3dot(rr, p->ref2) * inv;
	/* cos and sin of m theta, without atan2 */
	cm[0] = 1, sm[0] = 0, cm[1] = c, sm[1] = sn;
	for (int m = 2; m <= SIM_FOLD_MAX_M; m++) {
		cm[m] = cm[m - 1] * c - sm[m - 1] * sn;
		sm[m] = sm[m - 1] * c + cm[m - 1] * sn;
	}
	for (int i = 0; i < SIM_FOLD_TERMS; i++) {
		const float *f = p->fold[i];
		int m = (int)fabsf(f[3]) & SIM_FOLD_MAX_M;
		float sg = f[3] < 0 ? -1.0f : 1.0f, sa, ca, val, der;

		fast_sincos(f[1] * s + f[2], &sa, &ca);
		/* sin(k s + phase + m theta) and its derivative */
		val = sa * cm[m] + ca * sg * sm[m];
		der = ca * cm[m] - sa * sg * sm[m];
		dl += f[0] * val;
		gs += f[0] * f[1] * der;
		gth += f[0] * f[3] * der;
	}
	if (p->detail == 2) {
		/* the shirt hangs loose over its bottom 14 cm, up to 1 cm out,
		 * the hem's edge wavy round the body */
		float x = (0.14f - s) * (1 / 0.14f), h = smoothf(x);
		float dh = x > 0 && x < 1 ? -6 * x * (1 - x) * (1 / 0.14f) : 0;
		float wave = 0.8f + 0.2f * (cm[2] * p->hem_c +
					    sm[2] * p->hem_s);

		dl += 0.010f * h * wave;
		gs += 0.010f * dh * wave;
	}
	dl *= w, gs *= w, gth *= w / p->r;
	dl = dl > SIM_DETAIL_MAX ? SIM_DETAIL_MAX :
	     dl < -SIM_DETAIL_MAX ? -SIM_DETAIL_MAX : dl;
	/* tilt the normal by the slope: along the axis and round it (the
	 * direction of growing angle is ax x rr) */
	tg[0] = (p->ax[1] * rr[2] - p->ax[2] * rr[1]) * inv;
	tg[1] = (p->ax[2] * rr[0] - p->ax[0] * rr[2]) * inv;
	tg[2] = (p->ax[0] * rr[1] - p->ax[1] * rr[0]) * inv;
	for (int i = 0; i < 3; i++)
		n[i] -= gs * p->ax[i] + gth * tg[i];
	nn = 1 / sqrtf(v3dot(n, n));
	for (int i = 0; i < 3; i++)
		n[i] *= nn;
	return t - dl;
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

/*
 * Hair: the ellipsoid less the face's quarter Q = {up < cut[0], forward >
 * cut[1]} (local frame). A ray whose entry falls in Q enters the solid
 * where it leaves Q, through one of the cut's two faces, if that is
 * before it leaves the ellipsoid.
 */
static float hair_hit(const struct sim_prim *p, const float o[3],
		      const float d[3], float n[3])
{
	float oc[3], lo[3], ld[3], ka, kb, kc, h, t0, t1, te;
	float u0, f0, du, df;

	for (int i = 0; i < 3; i++)
		oc[i] = o[i] - p->a[i];
	for (int i = 0; i < 3; i++) {
		lo[i] = v3dot(p->rot + 3 * i, oc);
		ld[i] = v3dot(p->rot + 3 * i, d);
	}
	{
		float so[3], sd[3];

		for (int i = 0; i < 3; i++) {
			so[i] = lo[i] / p->axes[i];
			sd[i] = ld[i] / p->axes[i];
		}
		ka = v3dot(sd, sd);
		kb = v3dot(so, sd);
		kc = v3dot(so, so) - 1;
	}
	h = kb * kb - ka * kc;
	if (h < 0)
		return -1;
	t0 = (-kb - sqrtf(h)) / ka;
	t1 = (-kb + sqrtf(h)) / ka;
	if (t1 <= 0)
		return -1;
	u0 = lo[1] + t0 * ld[1];
	f0 = lo[2] + t0 * ld[2];
	if (!(u0 < p->cut[0] && f0 > p->cut[1]))
		return t0 > 0 ? ellipsoid_hit(p, o, d, n) : -1;
	/* entered in the face's quarter: where does the ray leave it? */
	du = ld[1], df = ld[2];
	te = 1e30f;
	if (du > 1e-9f)
		te = fminf(te, (p->cut[0] - lo[1]) / du);
	if (df < -1e-9f)
		te = fminf(te, (p->cut[1] - lo[2]) / df);
	if (te >= t1 || te <= 0)
		return -1;
	{
		/* the face crossed last is the one the ray comes through */
		int up_face = du > 1e-9f && fabsf((p->cut[0] - lo[1]) / du -
						  te) < 1e-6f;
		const float *axis = p->rot + (up_face ? 3 : 6);
		float sg = up_face ? -1.0f : 1.0f;

		for (int i = 0; i < 3; i++)
			n[i] = sg * axis[i];
	}
	return te;
}

float sim_prim_hit(const struct sim_prim *p, const float o[3],
		   const float d[3], float n[3])
{
	return p->kind == PRIM_CAPSULE ? capsule_hit(p, o, d, n) :
	       p->kind == PRIM_HAIR ? hair_hit(p, o, d, n) :
				      ellipsoid_hit(p, o, d, n);
}
