/*
 * pose.c - see pose.h.
 */
#include "pose.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* How a joint's twist about its primary bone is found. */
enum twist {
	TW_INHERIT = 0,	/* hinge / hand: no twist of its own */
	TW_LINE,	/* a body line tw_a - tw_b, rest tw_rest (hip, shoulder) */
	TW_BEND,	/* the next bone tw_a - tw_b bent away (elbow, knee) */
};

struct pose_builder {
	const struct skeleton_layout *lay;
	int n;
	int parent[SKELETON_MAX_JOINTS];
	int bone_of[SKELETON_MAX_JOINTS];	/* bone ending at j, -1 root */
	int order[SKELETON_MAX_JOINTS];		/* parents first */
	int primary[SKELETON_MAX_JOINTS];	/* aimed child, -1 leaf */
	int twist[SKELETON_MAX_JOINTS];
	int tw_a[SKELETON_MAX_JOINTS], tw_b[SKELETON_MAX_JOINTS];
	double tw_rest[SKELETON_MAX_JOINTS][3];
	/* Second choice for TW_LINE on the thigh: the knee's bend. */
	int tw2_a[SKELETON_MAX_JOINTS], tw2_b[SKELETON_MAX_JOINTS];
	double tw2_rest[SKELETON_MAX_JOINTS][3];
	double dir[SKELETON_MAX_JOINTS][3];	/* rest direction of bone to j */
	float len[SKELETON_MAX_BONES];
	/* Held from the last frame. */
	int seen[SKELETON_MAX_JOINTS];
	double held_offset[SKELETON_MAX_JOINTS][3];
	double held_local[SKELETON_MAX_JOINTS][4];
	double held_root[3];
	int have_prev;
};

/* ---- double-precision rotation helpers (w, x, y, z) ---- */

static void qmul(const double a[4], const double b[4], double o[4])
{
	double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
	double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
	double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
	double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];

	o[0] = w;
	o[1] = x;
	o[2] = y;
	o[3] = z;
}

static void qconj(const double q[4], double o[4])
{
	o[0] = q[0];
	o[1] = -q[1];
	o[2] = -q[2];
	o[3] = -q[3];
}

static void qrot(const double q[4], const double v[3], double o[3])
{
	double p[4] = {0, v[0], v[1], v[2]}, c[4], t[4], r[4];

	qconj(q, c);
	qmul(q, p, t);
	qmul(t, c, r);
	o[0] = r[1];
	o[1] = r[2];
	o[2] = r[3];
}

static void qnorm(double q[4])
{
	double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);

	if (!(n > 1e-12)) {
		q[0] = 1;
		q[1] = q[2] = q[3] = 0;
		return;
	}
	for (int i = 0; i < 4; i++)
		q[i] /= n;
}

/* Unit quaternion of a row-major rotation matrix (Shepperd's method). */
static void mat_to_q(const double m[9], double q[4])
{
	double tr = m[0] + m[4] + m[8];

	if (tr > 0) {
		double s = sqrt(tr + 1.0) * 2;

		q[0] = 0.25 * s;
		q[1] = (m[7] - m[5]) / s;
		q[2] = (m[2] - m[6]) / s;
		q[3] = (m[3] - m[1]) / s;
	} else if (m[0] > m[4] && m[0] > m[8]) {
		double s = sqrt(1.0 + m[0] - m[4] - m[8]) * 2;

		q[0] = (m[7] - m[5]) / s;
		q[1] = 0.25 * s;
		q[2] = (m[1] + m[3]) / s;
		q[3] = (m[2] + m[6]) / s;
	} else if (m[4] > m[8]) {
		double s = sqrt(1.0 + m[4] - m[0] - m[8]) * 2;

		q[0] = (m[2] - m[6]) / s;
		q[1] = (m[1] + m[3]) / s;
		q[2] = 0.25 * s;
		q[3] = (m[5] + m[7]) / s;
	} else {
		double s = sqrt(1.0 + m[8] - m[0] - m[4]) * 2;

		q[0] = (m[3] - m[1]) / s;
		q[1] = (m[2] + m[6]) / s;
		q[2] = (m[5] + m[7]) / s;
		q[3] = 0.25 * s;
	}
	qnorm(q);
}

static double dot3(const double a[3], const double b[3])
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double a[3], const double b[3], double o[3])
{
	double x = a[1] * b[2] - a[2] * b[1];
	double y = a[2] * b[0] - a[0] * b[2];
	double z = a[0] * b[1] - a[1] * b[0];

	o[0] = x;
	o[1] = y;
	o[2] = z;
}

static double norm3(double v[3])
{
	double n = sqrt(dot3(v, v));

	if (n > 1e-12)
		for (int i = 0; i < 3; i++)
			v[i] /= n;
	return n;
}

/* Orthonormal frame (columns e1, e2, e3) from a and the part of r
 * perpendicular to it. 0, or -1 when r is (nearly) along a. */
static int frame_of(const double a[3], const double r[3], double m[9])
{
	double e1[3] = {a[0], a[1], a[2]}, e2[3], e3[3];
	double k;

	norm3(e1);
	k = dot3(r, e1);
	for (int i = 0; i < 3; i++)
		e2[i] = r[i] - k * e1[i];
	if (norm3(e2) < 1e-9)
		return -1;
	cross3(e1, e2, e3);
	for (int i = 0; i < 3; i++) {
		m[3 * i + 0] = e1[i];
		m[3 * i + 1] = e2[i];
		m[3 * i + 2] = e3[i];
	}
	return 0;
}

/* The rotation taking frame (a0, r0) to frame (a1, r1). 0 or -1. */
static int aim_twist(const double a0[3], const double r0[3],
		     const double a1[3], const double r1[3], double q[4])
{
	double f0[9], f1[9], g[9];

	if (frame_of(a0, r0, f0) < 0 || frame_of(a1, r1, f1) < 0)
		return -1;
	/* g = f1 * f0^T */
	for (int i = 0; i < 3; i++)
		for (int k = 0; k < 3; k++)
			g[3 * i + k] = f1[3 * i + 0] * f0[3 * k + 0] +
				       f1[3 * i + 1] * f0[3 * k + 1] +
				       f1[3 * i + 2] * f0[3 * k + 2];
	mat_to_q(g, q);
	return 0;
}

/* The smallest rotation taking unit u to unit v. */
static void swing(const double u[3], const double v[3], double q[4])
{
	double c = dot3(u, v), ax[3];

	if (c < -1 + 1e-12) {
		/* opposite: half a turn about any perpendicular */
		double t[3] = {1, 0, 0};

		if (fabs(u[0]) > 0.9) {
			t[0] = 0;
			t[1] = 1;
		}
		cross3(u, t, ax);
		norm3(ax);
		q[0] = 0;
		q[1] = ax[0];
		q[2] = ax[1];
		q[3] = ax[2];
		return;
	}
	cross3(u, v, ax);
	q[0] = 1 + c;
	q[1] = ax[0];
	q[2] = ax[1];
	q[3] = ax[2];
	qnorm(q);
}

static void slerp(const double a[4], const double b0[4], double t,
		  double o[4])
{
	double b[4] = {b0[0], b0[1], b0[2], b0[3]};
	double c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];

	if (c < 0) {
		for (int i = 0; i < 4; i++)
			b[i] = -b[i];
		c = -c;
	}
	if (c > 0.9995) {
		for (int i = 0; i < 4; i++)
			o[i] = a[i] + t * (b[i] - a[i]);
	} else {
		double th = acos(c), s = sin(th);
		double wa = sin((1 - t) * th) / s, wb = sin(t * th) / s;

		for (int i = 0; i < 4; i++)
			o[i] = wa * a[i] + wb * b[i];
	}
	qnorm(o);
}

/* ---- the public float helpers ---- */

void quat_mul(const float a[4], const float b[4], float out[4])
{
	double da[4], db[4], o[4];

	for (int i = 0; i < 4; i++) {
		da[i] = a[i];
		db[i] = b[i];
	}
	qmul(da, db, o);
	for (int i = 0; i < 4; i++)
		out[i] = (float)o[i];
}

void quat_rotate(const float q[4], const float v[3], float out[3])
{
	double dq[4] = {q[0], q[1], q[2], q[3]}, dv[3] = {v[0], v[1], v[2]};
	double o[3];

	qrot(dq, dv, o);
	for (int i = 0; i < 3; i++)
		out[i] = (float)o[i];
}

void quat_to_matrix(const float q[4], double m[9])
{
	double w = q[0], x = q[1], y = q[2], z = q[3];

	m[0] = 1 - 2 * (y * y + z * z);
	m[1] = 2 * (x * y - w * z);
	m[2] = 2 * (x * z + w * y);
	m[3] = 2 * (x * y + w * z);
	m[4] = 1 - 2 * (x * x + z * z);
	m[5] = 2 * (y * z - w * x);
	m[6] = 2 * (x * z - w * y);
	m[7] = 2 * (y * z + w * x);
	m[8] = 1 - 2 * (x * x + y * y);
}

/* ---- the tree ---- */

static int jnamed(const struct skeleton_layout *l, const char *name)
{
	return skeleton_joint_index(l, name);
}

/* Rest direction of the bone that ends at joint j, by its name. */
static void rest_dir(const char *name, double d[3])
{
	int left = strstr(name, "_left") != NULL;
	int right = strstr(name, "_right") != NULL;
	double s = left ? 1 : -1;

	d[0] = d[1] = d[2] = 0;
	if (!left && !right) {
		d[1] = 1;	/* spine, neck, head */
	} else if (!strncmp(name, "shoulder", 8)) {
		d[0] = s * 0.966;	/* out and a little down (the sim, */
		d[1] = -0.259;		/* the Kinect's shoulder joints) */
	} else if (!strncmp(name, "hip", 3)) {
		d[0] = s * 0.94;
		d[1] = -0.342;
	} else if (!strncmp(name, "knee", 4) || !strncmp(name, "ankle", 5)) {
		d[1] = -1;
	} else if (!strncmp(name, "foot", 4)) {
		d[2] = 1;
	} else if (!strncmp(name, "thumb", 5)) {
		d[0] = s * 0.7;	/* out along the hand, a little forward */
		d[2] = 0.7;
		norm3(d);
	} else {
		d[0] = s;	/* elbow, wrist, hand, hand_tip: T-pose */
	}
}

static void set_twist(struct pose_builder *b, int j, int kind, int a,
		      int bb, double x, double y, double z)
{
	if (j < 0)
		return;
	b->twist[j] = kind;
	b->tw_a[j] = a;
	b->tw_b[j] = bb;
	b->tw_rest[j][0] = x;
	b->tw_rest[j][1] = y;
	b->tw_rest[j][2] = z;
}

static void rest_offsets_from_lengths(struct pose_builder *b)
{
	for (int j = 0; j < b->n; j++) {
		if (b->bone_of[j] < 0)
			continue;
		if (!b->seen[j])
			for (int i = 0; i < 3; i++)
				b->held_offset[j][i] =
					b->dir[j][i] * b->len[b->bone_of[j]];
	}
}

struct pose_builder *pose_builder_create(int layout, char *err,
					 size_t errlen)
{
	const struct skeleton_layout *l = skeleton_layout_get(layout);
	struct pose_builder *b;
	int no = 0;

	if (!l) {
		snprintf(err, errlen, "pose: layout %d (expected 20 or 25)",
			 layout);
		return NULL;
	}
	b = calloc(1, sizeof(*b));
	if (!b) {
		snprintf(err, errlen, "pose: out of memory");
		return NULL;
	}
	b->lay = l;
	b->n = l->njoints;
	for (int j = 0; j < b->n; j++) {
		b->parent[j] = -1;
		b->bone_of[j] = -1;
		b->primary[j] = -1;
		b->tw_a[j] = b->tw_b[j] = b->tw2_a[j] = b->tw2_b[j] = -1;
		rest_dir(l->joint_names[j], b->dir[j]);
	}
	b->order[no++] = l->root;
	for (int k = 0; k < l->nbones; k++) {
		int p = l->bones[k].parent, c = l->bones[k].child;

		b->parent[c] = p;
		b->bone_of[c] = k;
		b->order[no++] = c;
	}
	/* Primary children: the next bone of each chain. */
	for (int k = 0; k < l->nbones; k++) {
		int p = l->bones[k].parent, c = l->bones[k].child;
		const char *pn = l->joint_names[p], *cn = l->joint_names[c];
		int p_mid = !strstr(pn, "_left") && !strstr(pn, "_right");
		int c_mid = !strstr(cn, "_left") && !strstr(cn, "_right");

		/* a mid-line joint aims the mid-line bone; a limb joint its
		 * first child (the hand, not the thumb) */
		if (b->primary[p] < 0 && (!p_mid || c_mid))
			b->primary[p] = c;
	}
	/* Twists, by name (both layouts). */
	{
		int hl = l->hip_left, hr = l->hip_right;
		int sl = l->shoulder_left, sr = l->shoulder_right;

		set_twist(b, l->root, TW_LINE, hl, hr, 1, 0, 0);
		set_twist(b, l->spine, TW_LINE, sl, sr, 1, 0, 0);
		/* the chest: shoulder_center / spine_shoulder */
		set_twist(b, b->parent[sl], TW_LINE, sl, sr, 1, 0, 0);
		for (int sd = 0; sd < 2; sd++) {
			const char *suf = sd ? "right" : "left";
			char n1[32], n2[32], n3[32];
			int sh, el, wr, hip, kn, an, ft;

			snprintf(n1, sizeof(n1), "shoulder_%s", suf);
			snprintf(n2, sizeof(n2), "elbow_%s", suf);
			snprintf(n3, sizeof(n3), "wrist_%s", suf);
			sh = jnamed(l, n1);
			el = jnamed(l, n2);
			wr = jnamed(l, n3);
			/* the forearm bends forward from the T-pose: +z */
			set_twist(b, sh, TW_BEND, wr, el, 0, 0, 1);
			snprintf(n1, sizeof(n1), "hip_%s", suf);
			snprintf(n2, sizeof(n2), "knee_%s", suf);
			snprintf(n3, sizeof(n3), "ankle_%s", suf);
			hip = jnamed(l, n1);
			kn = jnamed(l, n2);
			an = jnamed(l, n3);
			snprintf(n1, sizeof(n1), "foot_%s", suf);
			ft = jnamed(l, n1);
			/* the thigh: the foot points forward (+z); with the
			 * foot lost, the bent knee's shin goes back (-z) */
			set_twist(b, hip, TW_BEND, ft, an, 0, 0, 1);
			b->tw2_a[hip] = an;
			b->tw2_b[hip] = kn;
			b->tw2_rest[hip][2] = -1;
		}
	}
	skeleton_ideal_bone_lengths(l, 1.75f, b->len);
	pose_builder_reset(b);
	return b;
}

void pose_builder_destroy(struct pose_builder *b)
{
	free(b);
}

int pose_builder_set_lengths(struct pose_builder *b, const float *len)
{
	for (int k = 0; k < b->lay->nbones; k++)
		if (!(len[k] > 0 && len[k] <= 2.0f))
			return -EINVAL;
	memcpy(b->len, len, sizeof(float) * (size_t)b->lay->nbones);
	rest_offsets_from_lengths(b);
	return 0;
}

void pose_builder_reset(struct pose_builder *b)
{
	memset(b->seen, 0, sizeof(b->seen));
	for (int j = 0; j < b->n; j++) {
		b->held_local[j][0] = 1;
		b->held_local[j][1] = b->held_local[j][2] = 0;
		b->held_local[j][3] = 0;
	}
	b->held_root[0] = b->held_root[1] = b->held_root[2] = 0;
	b->have_prev = 0;
	rest_offsets_from_lengths(b);
}

/* Tracked or inferred, finite and within 10 km: beyond that differences
 * of positions could overflow float into inf, then NaN rotations. */
static int usable(const struct unified_joint *j)
{
	for (int i = 0; i < 3; i++)
		if (!(fabsf(j->pos[i]) < 1e4f))
			return 0;
	return j->state > 0;
}

/* The unit vector p_a - p_b, 0; -1 when either is missing or they meet. */
static int line(const struct unified_skeleton *u, const int *pres, int a,
		int bb, double v[3])
{
	if (a < 0 || bb < 0 || !pres[a] || !pres[bb])
		return -1;
	for (int i = 0; i < 3; i++)
		v[i] = (double)u->joint[a].pos[i] - u->joint[bb].pos[i];
	return norm3(v) > 1e-6 ? 0 : -1;
}

/* Weight of a twist reference r against the aimed direction d (unit):
 * 0 when r is within ~6 degrees of d (no twist in it), 1 past ~14. */
static double twist_weight(const double d[3], const double r[3])
{
	double c[3], s;

	cross3(d, r, c);
	s = sqrt(dot3(c, c));	/* sin of the angle */
	s = (s - 0.1) / 0.15;
	return s < 0 ? 0 : s > 1 ? 1 : s;
}

static void fill_out(const struct pose_builder *b,
		     const struct unified_skeleton *u, struct body_pose *out)
{
	out->utime = u->utime;
	out->frame = u->frame;
	out->layout = b->lay->njoints;
	for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
		int in = j < b->n;

		out->parent[j] = (int8_t)(in ? b->parent[j] : -1);
		for (int i = 0; i < 3; i++) {
			out->rest_offset[j][i] =
				in && b->bone_of[j] >= 0
					? (float)(b->dir[j][i] *
						  b->len[b->bone_of[j]])
					: 0.0f;
			out->offset[j][i] = in && b->bone_of[j] >= 0
						    ? (float)b->held_offset[j][i]
						    : 0.0f;
		}
		for (int i = 0; i < 4; i++)
			out->rotation[j][i] =
				in ? (float)b->held_local[j][i] : (i == 0);
		out->state[j] = 0;
	}
	for (int i = 0; i < 3; i++)
		out->root[i] = (float)b->held_root[i];
}

int pose_builder_step(struct pose_builder *b,
		      const struct unified_skeleton *u, struct body_pose *out)
{
	const struct skeleton_layout *l = b->lay;
	int pres[SKELETON_MAX_JOINTS] = {0}, any = 0;
	double E[SKELETON_MAX_JOINTS][3];	/* positions used */
	double G[SKELETON_MAX_JOINTS][4];	/* global rotations */
	const double ident[4] = {1, 0, 0, 0};

	if (u->layout != l->njoints)
		return -EINVAL;
	for (int j = 0; j < b->n; j++) {
		pres[j] = usable(&u->joint[j]);
		any |= pres[j];
	}
	if (!any) {
		fill_out(b, u, out);
		return -ENODATA;
	}
	for (int k = 0; k < b->n; k++) {
		int p = b->order[k], par = b->parent[p], c = b->primary[p];
		const double *Gp = par >= 0 ? G[par] : ident;
		double q[4], local[4], inv[4], base[4];
		int aimed = 0;

		if (par < 0) {
			/* the root */
			for (int i = 0; i < 3; i++)
				E[p][i] = pres[p] ? u->joint[p].pos[i]
						  : b->held_root[i];
		}
		/* base: the parent's frame with this joint's last rotation
		 * (the hinges: with none of their own) */
		if (b->twist[p] == TW_INHERIT && par >= 0)
			memcpy(base, Gp, sizeof(base));
		else
			qmul(Gp, b->held_local[p], base);
		if (c >= 0 && pres[c]) {
			double d[3], r[3], a0[3], sw[4], tw[4];

			for (int i = 0; i < 3; i++)
				d[i] = u->joint[c].pos[i] - E[p][i];
			if (norm3(d) > 1e-4) {
				double w = 0;

				aimed = 1;
				/* swing the base so that it aims at d */
				qrot(base, b->dir[c], a0);
				swing(a0, d, sw);
				qmul(sw, base, q);
				if (b->twist[p] != TW_INHERIT) {
					const double *rr = b->tw_rest[p];
					int ok = line(u, pres, b->tw_a[p],
						      b->tw_b[p], r) == 0;

					if (ok)
						w = twist_weight(d, r);
					if (w <= 0 && b->tw2_a[p] >= 0 &&
					    line(u, pres, b->tw2_a[p],
						 b->tw2_b[p], r) == 0) {
						rr = b->tw2_rest[p];
						w = twist_weight(d, r);
					}
					if (w > 0 &&
					    aim_twist(b->dir[c], rr, d, r,
						      tw) == 0)
						slerp(q, tw, w, q);
				}
			}
		}
		if (!aimed)
			qmul(Gp, b->held_local[p], q);
		qnorm(q);
		memcpy(G[p], q, sizeof(q));
		/* local = Gp^-1 * G */
		qconj(Gp, inv);
		qmul(inv, q, local);
		qnorm(local);
		/* the sign nearer the last frame's (identity before any: w >= 0) */
		if (local[0] * b->held_local[p][0] + local[1] * b->held_local[p][1] +
			    local[2] * b->held_local[p][2] +
			    local[3] * b->held_local[p][3] <
		    0)
			for (int i = 0; i < 4; i++)
				local[i] = -local[i];
		memcpy(b->held_local[p], local, sizeof(local));
		/* children of p: offsets in p's frame */
		qconj(q, inv);
		for (int m = 0; m < l->nbones; m++) {
			int ch = l->bones[m].child;
			double v[3], o[3];

			if (l->bones[m].parent != p)
				continue;
			if (pres[ch]) {
				for (int i = 0; i < 3; i++)
					v[i] = u->joint[ch].pos[i] - E[p][i];
				qrot(inv, v, o);
				memcpy(b->held_offset[ch], o, sizeof(o));
				b->seen[ch] = 1;
				for (int i = 0; i < 3; i++)
					E[ch][i] = u->joint[ch].pos[i];
			} else {
				qrot(q, b->held_offset[ch], v);
				for (int i = 0; i < 3; i++)
					E[ch][i] = E[p][i] + v[i];
			}
		}
	}
	for (int i = 0; i < 3; i++)
		b->held_root[i] = E[l->root][i];
	b->have_prev = 1;
	fill_out(b, u, out);
	for (int j = 0; j < b->n; j++)
		out->state[j] = pres[j] ? u->joint[j].state : 0;
	return 0;
}

void pose_global(const struct body_pose *p, float g[SKELETON_MAX_JOINTS][4])
{
	const struct skeleton_layout *l = skeleton_layout_get(p->layout);
	int root;

	if (!l)
		return;
	root = l->root;
	memcpy(g[root], p->rotation[root], sizeof(g[root]));
	/* bones run from the root outward: a parent is done first */
	for (int k = 0; k < l->nbones; k++) {
		int c = l->bones[k].child, pa = l->bones[k].parent;

		quat_mul(g[pa], p->rotation[c], g[c]);
	}
}

void pose_forward(const struct body_pose *p, int rigid,
		  float pos[SKELETON_MAX_JOINTS][3])
{
	const struct skeleton_layout *l = skeleton_layout_get(p->layout);
	float g[SKELETON_MAX_JOINTS][4];

	if (!l)
		return;
	pose_global(p, g);
	memcpy(pos[l->root], p->root, sizeof(pos[l->root]));
	for (int k = 0; k < l->nbones; k++) {
		int c = l->bones[k].child, pa = l->bones[k].parent;
		float v[3];

		quat_rotate(g[pa], rigid ? p->rest_offset[c] : p->offset[c],
			    v);
		for (int i = 0; i < 3; i++)
			pos[c][i] = pos[pa][i] + v[i];
	}
}
