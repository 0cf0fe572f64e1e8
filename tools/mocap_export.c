/*
 * mocap-export - a take's unified skeleton stream as BVH and/or CSV.
 *
 * Usage: mocap-export TAKE.lcmlog [--bvh OUT.bvh] [--csv OUT.csv] [--rigid]
 *
 * Reads MOCAP_SKELETON (skeleton_t) from an LCM log (a take of mocapd's
 * recorder, or lcm-logger's), every message checked by the validating
 * decoder; other channels are skipped. The pose is built as mocapd builds
 * pose_t (model/pose.h) with rest bone lengths = each bone's median over
 * the take's frames where both its joints are tracked.
 *
 * BVH: joints named as in docs/lcm.md (hip_center, spine, ...), the
 * layout's tree rooted at hip_center / spine_base, centimetres, the
 * stream's world frame (y up, right-handed), Frame Time from the take's
 * frameset period, one frame per frameset number from the first skeleton
 * to the last (a frameset missing from the take, or with nobody tracked,
 * holds the last good pose: never NaN). Channels: the root's position and
 * every joint's Zrotation Xrotation Yrotation (v = Rz Rx Ry v_local);
 * without --rigid every joint also has Xposition Yposition Zposition, its
 * offset from its parent this frame (replacing OFFSET, as Blender and
 * MotionBuilder read them), so that the joints land exactly on the
 * unified positions; with --rigid the OFFSETs (the rest pose from the
 * median lengths) are the bones, a rig of fixed lengths.
 *
 * CSV: one row per frameset: frame, utime_us, gap (1: held, no skeleton in
 * the take for it), then per joint x, y, z (world, metres, forward
 * kinematics: held joints where the last good pose put them), state, and
 * the local rotation qw, qx, qy, qz.
 *
 * Exit 0; 1 when the take cannot be read or holds no skeleton (message
 * naming the file and what was wrong); 2 on bad usage. A take cut short
 * (kill -9) is exported up to its last whole message, with a warning.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/camera_msg.h"
#include "drivers/lcmlog.h"
#include "model/pose.h"

#define MAX_EVENT (16u << 20)	/* camera frames with images fit */
#define MAX_FRAMES 10000000L	/* ~3.8 days at 30 Hz */

struct take {
	const char *path;
	int layout;
	long skeletons, bad, other;
	int64_t first_frame, last_frame;
	int64_t first_utime, last_utime;
	double period_s;
	float len[SKELETON_MAX_BONES];
	int cut;	/* the file ended inside a record */
};

static void usage(void)
{
	fprintf(stderr, "usage: mocap-export TAKE.lcmlog [--bvh OUT.bvh] "
		"[--csv OUT.csv] [--rigid]\n");
}

static int cmpf(const void *a, const void *b)
{
	float x = *(const float *)a, y = *(const float *)b;

	return (x > y) - (x < y);
}

static int cmpd(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/* The next MOCAP_SKELETON of the take: 1, 0 at its end, -1 on an error
 * (printed). Malformed skeletons are counted and skipped. */
static int next_skeleton(struct lcmlog *lg, struct take *t,
			 struct unified_skeleton *u, int count)
{
	struct lcmlog_event ev;
	char err[512], why[256];

	for (;;) {
		struct skeleton s;
		int64_t utime, frame;
		int camera, rc = lcmlog_next(lg, &ev, err, sizeof(err));
		float score[SKELETON_MAX_JOINTS];
		int8_t src[SKELETON_MAX_JOINTS];

		if (rc == 0)
			return 0;
		if (rc == -ENOMSG) {
			if (count) {
				fprintf(stderr, "mocap-export: warning: %s\n",
					err);
				t->cut = 1;
			}
			return 0;
		}
		if (rc < 0) {
			fprintf(stderr, "mocap-export: %s\n", err);
			return -1;
		}
		if (strcmp(ev.channel, "MOCAP_SKELETON")) {
			t->other += count;
			continue;
		}
		if (skeleton_msg_decode(ev.data, ev.len, &s, &utime, &frame,
					&camera, score, src, why,
					sizeof(why)) < 0 ||
		    (t->layout && s.layout != t->layout)) {
			if (count) {
				if (t->bad < 5)
					fprintf(stderr, "mocap-export: %s: byte "
						"offset %lld: MOCAP_SKELETON "
						"skipped: %s\n", t->path,
						(long long)ev.offset,
						t->layout && s.layout !=
								t->layout
							? "layout differs "
							  "from the first "
							  "skeleton's"
							: why);
				t->bad++;
			}
			continue;
		}
		memset(u, 0, sizeof(*u));
		u->utime = utime;
		u->frame = frame;
		u->layout = s.layout;
		for (int j = 0; j < s.layout; j++) {
			memcpy(u->joint[j].pos, s.joint[j].pos,
			       sizeof(u->joint[j].pos));
			u->joint[j].state = s.joint[j].state;
			u->joint[j].score = score[j];
			u->joint[j].camera = src[j];
		}
		if (count && !t->layout)
			t->layout = s.layout;
		return 1;
	}
}

/* Pass 1: layout, frame range, period, median bone lengths. */
static int survey(struct lcmlog *lg, struct take *t)
{
	struct unified_skeleton u;
	const struct skeleton_layout *l;
	float *samples[SKELETON_MAX_BONES] = {0};
	size_t n[SKELETON_MAX_BONES] = {0}, cap[SKELETON_MAX_BONES] = {0};
	double *dt = NULL;
	size_t ndt = 0, capdt = 0;
	int64_t pu = 0, pf = 0;
	int rc, ret = -1;

	while ((rc = next_skeleton(lg, t, &u, 1)) > 0) {
		l = skeleton_layout_get(u.layout);
		if (!t->skeletons) {
			t->first_frame = u.frame;
			t->first_utime = u.utime;
		} else if (u.frame <= pf) {
			if (t->bad < 5)
				fprintf(stderr, "mocap-export: %s: frame %lld "
					"after frame %lld (not increasing): "
					"skipped\n", t->path,
					(long long)u.frame, (long long)pf);
			t->bad++;
			continue;
		} else {
			double d = (double)(u.utime - pu) / (double)(u.frame - pf);

			if (ndt == capdt) {
				void *p = realloc(dt, (capdt = capdt * 2 + 64) *
							      sizeof(*dt));
				if (!p)
					goto oom;
				dt = p;
			}
			dt[ndt++] = d;
		}
		t->skeletons++;
		pu = t->last_utime = u.utime;
		pf = t->last_frame = u.frame;
		for (int b = 0; b < l->nbones; b++) {
			const struct unified_joint *a = &u.joint[l->bones[b].parent];
			const struct unified_joint *c = &u.joint[l->bones[b].child];
			float d = 0;

			if (a->state != JOINT_TRACKED || c->state != JOINT_TRACKED)
				continue;
			for (int i = 0; i < 3; i++)
				d += (a->pos[i] - c->pos[i]) * (a->pos[i] - c->pos[i]);
			d = sqrtf(d);
			if (!(d > 0.005f && d < 2.0f))
				continue;
			if (n[b] == cap[b]) {
				void *p = realloc(samples[b], (cap[b] = cap[b] * 2 + 256) *
								      sizeof(float));
				if (!p)
					goto oom;
				samples[b] = p;
			}
			samples[b][n[b]++] = d;
		}
	}
	if (rc < 0)
		goto out;
	if (!t->skeletons) {
		fprintf(stderr, "mocap-export: %s: no MOCAP_SKELETON message "
			"(%ld on other channels%s%s): nothing to export\n",
			t->path, t->other, t->bad ? ", and malformed skeletons" : "",
			t->cut ? "; the file is cut short" : "");
		goto out;
	}
	if (t->last_frame - t->first_frame + 1 > MAX_FRAMES) {
		fprintf(stderr, "mocap-export: %s: frames %lld..%lld: more than "
			"%ld framesets\n", t->path, (long long)t->first_frame,
			(long long)t->last_frame, MAX_FRAMES);
		goto out;
	}
	t->period_s = 1.0 / 30;
	if (ndt) {
		qsort(dt, ndt, sizeof(*dt), cmpd);
		if (dt[ndt / 2] > 100 && dt[ndt / 2] < 1e6)
			t->period_s = dt[ndt / 2] * 1e-6;
	}
	l = skeleton_layout_get(t->layout);
	skeleton_ideal_bone_lengths(l, 1.75f, t->len);
	for (int b = 0; b < l->nbones; b++) {
		if (!n[b]) {
			fprintf(stderr, "mocap-export: %s: bone %s never tracked "
				"at both ends: rest length %.1f cm (a 1.75 m "
				"actor's)\n", t->path, l->bones[b].name,
				t->len[b] * 100);
			continue;
		}
		qsort(samples[b], n[b], sizeof(float), cmpf);
		t->len[b] = samples[b][n[b] / 2];
	}
	ret = 0;
	goto out;
oom:
	fprintf(stderr, "mocap-export: out of memory\n");
out:
	for (int b = 0; b < SKELETON_MAX_BONES; b++)
		free(samples[b]);
	free(dt);
	return ret;
}

/* Depth-first order of the tree (BVH's channel order). */
static int dfs(const struct skeleton_layout *l, int j, int *order, int n)
{
	order[n++] = j;
	for (int b = 0; b < l->nbones; b++)
		if (l->bones[b].parent == j)
			n = dfs(l, l->bones[b].child, order, n);
	return n;
}

static void indent(FILE *f, int d)
{
	for (int i = 0; i < d; i++)
		fputc('\t', f);
}

static void bvh_joint(FILE *f, const struct skeleton_layout *l,
		      const struct body_pose *p, int j, int depth, int rigid)
{
	int leaf = 1;
	const char *pos = "Xposition Yposition Zposition ";

	indent(f, depth);
	fprintf(f, "%s %s\n", depth ? "JOINT" : "ROOT", l->joint_names[j]);
	indent(f, depth);
	fprintf(f, "{\n");
	indent(f, depth + 1);
	fprintf(f, "OFFSET %.4f %.4f %.4f\n", p->rest_offset[j][0] * 100.0,
		p->rest_offset[j][1] * 100.0, p->rest_offset[j][2] * 100.0);
	indent(f, depth + 1);
	if (depth && rigid)
		fprintf(f, "CHANNELS 3 Zrotation Xrotation Yrotation\n");
	else
		fprintf(f, "CHANNELS 6 %sZrotation Xrotation Yrotation\n", pos);
	for (int b = 0; b < l->nbones; b++) {
		if (l->bones[b].parent != j)
			continue;
		leaf = 0;
		bvh_joint(f, l, p, l->bones[b].child, depth + 1, rigid);
	}
	if (leaf) {
		/* BVH's End Site of a leaf joint: 30 % of its own bone further
		 * along the same direction, in cm (Blender takes the leaf
		 * bone's tail from it; no joint sits there) */
		double s = 0.3 * 100.0;

		indent(f, depth + 1);
		fprintf(f, "End Site\n");
		indent(f, depth + 1);
		fprintf(f, "{\n");
		indent(f, depth + 2);
		fprintf(f, "OFFSET %.4f %.4f %.4f\n", p->rest_offset[j][0] * s,
			p->rest_offset[j][1] * s, p->rest_offset[j][2] * s);
		indent(f, depth + 1);
		fprintf(f, "}\n");
	}
	indent(f, depth);
	fprintf(f, "}\n");
}

/* Euler angles (degrees) of q for v = Rz Rx Ry v_local. */
static void euler_zxy(const float q[4], double *z, double *x, double *y)
{
	double m[9], sx;

	quat_to_matrix(q, m);
	sx = m[7] > 1 ? 1 : m[7] < -1 ? -1 : m[7];
	*x = asin(sx);
	if (fabs(sx) < 0.999999) {
		*z = atan2(-m[1], m[4]);
		*y = atan2(-m[6], m[8]);
	} else {
		*z = atan2(m[3], m[0]);
		*y = 0;
	}
	*z *= 180.0 / M_PI;
	*x *= 180.0 / M_PI;
	*y *= 180.0 / M_PI;
}

static void bvh_frame(FILE *f, const struct body_pose *p, const int *order,
		      int n, int root, int rigid)
{
	for (int k = 0; k < n; k++) {
		int j = order[k];
		double z, x, y;

		if (j == root)
			fprintf(f, "%.4f %.4f %.4f ", p->root[0] * 100.0,
				p->root[1] * 100.0, p->root[2] * 100.0);
		else if (!rigid)
			fprintf(f, "%.4f %.4f %.4f ", p->offset[j][0] * 100.0,
				p->offset[j][1] * 100.0,
				p->offset[j][2] * 100.0);
		euler_zxy(p->rotation[j], &z, &x, &y);
		fprintf(f, "%.5f %.5f %.5f%s", z, x, y, k + 1 < n ? " " : "\n");
	}
}

static void csv_header(FILE *f, const struct skeleton_layout *l)
{
	fprintf(f, "frame,utime_us,gap");
	for (int j = 0; j < l->njoints; j++) {
		const char *n = l->joint_names[j];

		fprintf(f, ",%s_x,%s_y,%s_z,%s_state,%s_qw,%s_qx,%s_qy,%s_qz",
			n, n, n, n, n, n, n, n);
	}
	fputc('\n', f);
}

static void csv_row(FILE *f, const struct skeleton_layout *l,
		    const struct body_pose *p, int64_t frame, int64_t utime,
		    int gap)
{
	float pos[SKELETON_MAX_JOINTS][3];

	pose_forward(p, 0, pos);
	fprintf(f, "%lld,%lld,%d", (long long)frame, (long long)utime, gap);
	for (int j = 0; j < l->njoints; j++)
		fprintf(f, ",%.5f,%.5f,%.5f,%d,%.6f,%.6f,%.6f,%.6f", pos[j][0],
			pos[j][1], pos[j][2], gap ? 0 : p->state[j],
			p->rotation[j][0], p->rotation[j][1],
			p->rotation[j][2], p->rotation[j][3]);
	fputc('\n', f);
}

int main(int argc, char **argv)
{
	const char *in = NULL, *bvh = NULL, *csv = NULL;
	int rigid = 0, rc = 1, order[SKELETON_MAX_JOINTS], n;
	struct take t;
	struct lcmlog *lg;
	struct pose_builder *pb = NULL;
	const struct skeleton_layout *l;
	struct unified_skeleton u;
	struct body_pose p;
	FILE *fb = NULL, *fc = NULL;
	char err[512];
	int64_t next;
	long written = 0, held = 0;

	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--bvh") && i + 1 < argc)
			bvh = argv[++i];
		else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
			csv = argv[++i];
		else if (!strcmp(argv[i], "--rigid"))
			rigid = 1;
		else if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
			usage();
			return 0;
		} else if (argv[i][0] == '-' || in) {
			fprintf(stderr, "mocap-export: unexpected argument "
				"'%s'\n", argv[i]);
			usage();
			return 2;
		} else {
			in = argv[i];
		}
	}
	if (!in || (!bvh && !csv)) {
		fprintf(stderr, "mocap-export: %s\n", !in ? "no take given"
			: "nothing to write: give --bvh and/or --csv");
		usage();
		return 2;
	}
	memset(&t, 0, sizeof(t));
	t.path = in;
	lg = lcmlog_open(in, MAX_EVENT, err, sizeof(err));
	if (!lg) {
		fprintf(stderr, "mocap-export: %s\n", err);
		return 1;
	}
	if (survey(lg, &t) < 0 || lcmlog_rewind(lg) < 0)
		goto out;
	l = skeleton_layout_get(t.layout);
	pb = pose_builder_create(t.layout, err, sizeof(err));
	if (!pb || pose_builder_set_lengths(pb, t.len) < 0) {
		fprintf(stderr, "mocap-export: %s\n", pb ? "bad bone lengths" : err);
		goto out;
	}
	if (bvh && !(fb = fopen(bvh, "w"))) {
		fprintf(stderr, "mocap-export: %s: %s\n", bvh, strerror(errno));
		goto out;
	}
	if (csv && !(fc = fopen(csv, "w"))) {
		fprintf(stderr, "mocap-export: %s: %s\n", csv, strerror(errno));
		goto out;
	}
	n = dfs(l, l->root, order, 0);
	/* the hierarchy needs the rest offsets: from a builder's first pose */
	{
		struct unified_skeleton none;

		memset(&none, 0, sizeof(none));
		none.layout = t.layout;
		pose_builder_step(pb, &none, &p);	/* -ENODATA: rest */
	}
	if (fb) {
		fprintf(fb, "HIERARCHY\n");
		bvh_joint(fb, l, &p, l->root, 0, rigid);
		fprintf(fb, "MOTION\nFrames: %lld\nFrame Time: %.7f\n",
			(long long)(t.last_frame - t.first_frame + 1), t.period_s);
	}
	if (fc)
		csv_header(fc, l);
	next = t.first_frame;
	{
		struct take t2 = t;
		int r;
		int64_t pf = t.first_frame - 1;

		t2.bad = t2.other = 0;
		while ((r = next_skeleton(lg, &t2, &u, 0)) > 0) {
			int prc;

			if (u.frame <= pf)
				continue;	/* counted in the survey */
			pf = u.frame;
			/* framesets missing from the take: the last pose */
			while (next < u.frame) {
				int64_t ut = u.utime - (int64_t)((u.frame - next) *
								 t.period_s * 1e6);

				p.frame = next;
				p.utime = ut;
				if (fb)
					bvh_frame(fb, &p, order, n, l->root, rigid);
				if (fc)
					csv_row(fc, l, &p, next, ut, 1);
				next++;
				held++;
			}
			prc = pose_builder_step(pb, &u, &p);
			if (fb)
				bvh_frame(fb, &p, order, n, l->root, rigid);
			if (fc)
				csv_row(fc, l, &p, u.frame, u.utime,
					prc == -ENODATA);
			held += prc == -ENODATA;
			next++;
			written++;
		}
		if (r < 0)
			goto out;
	}
	if ((fb && (ferror(fb) || fclose(fb))) || (fc && (ferror(fc) || fclose(fc)))) {
		fb = fc = NULL;
		fprintf(stderr, "mocap-export: write failed: %s\n", strerror(errno));
		goto out;
	}
	fb = fc = NULL;
	fprintf(stderr, "mocap-export: %s: %lld framesets (%ld skeletons, %ld "
		"held: missing or nobody tracked; %ld malformed skipped) at "
		"%.2f Hz, layout %d%s\n", in,
		(long long)(t.last_frame - t.first_frame + 1), written, held,
		t.bad, 1.0 / t.period_s, t.layout,
		t.cut ? "; the take is cut short" : "");
	rc = 0;
out:
	if (fb)
		fclose(fb);
	if (fc)
		fclose(fc);
	if (rc && bvh)
		remove(bvh);
	if (rc && csv)
		remove(csv);
	pose_builder_destroy(pb);
	lcmlog_close(lg);
	return rc;
}
