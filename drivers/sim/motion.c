/*
 * motion.c - the scenarios added for the depth-only tracker: spin,
 * figure8, dance, reach and leave, and the bystander's straight crossing.
 *
 * Each gives the pose parameters of actor.c (angles in the body frame,
 * root position and yaw in the world) at scenario time t. They draw their
 * events from the actor's own stream rng_ev, never from the first five
 * scenarios' stream, and only go forward in time, as box does. Knees and
 * elbows bend one way only (knee, elbow >= 0 in actor.c's kinematics) and
 * the lower ankle always stands on the floor (actor.c).
 */
#include <math.h>
#include <string.h>

#include "sim_internal.h"

#define PI 3.14159265358979323846

/* The walk's gait: 0.8 m/s at 0.9 strides/s (actor.c's walk). */
#define WALK_V 0.8
#define WALK_HZ 0.9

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

static double uni(struct sim_actor *a)
{
	return sim_rng_uniform(&a->rng_ev);
}

/*
 * Legs and arms of a walking gait at phase ph (rad), amplitude g (0 =
 * standing, 1 = the walk's), stride factor st: the walk of actor.c.
 */
static void gait(struct sim_pose_params *p, double ph, double g, double st)
{
	double sw = 0.42 * st;

	for (int i = 0; i < 2; i++) {
		double q = ph + i * PI;

		p->hip_flex[i] = g * sw * sin(q);
		p->knee[i] = 0.1 + g * 0.6 * fmax(0, sin(q + PI / 2));
		p->sh_flex[i] = -g * 0.35 * st * sin(q);
		p->elbow[i] = lerp(0.15, 0.3 + 0.2 * fmax(0, -sin(q)), g);
	}
	p->lean = 0.05 * g;
}

/* ---- arc length of planar curves */

/* Fill the table from n + 1 points of the curve at parameters 0..1. */
static void arc_build(struct sim_arc *t, const double (*pt)[2], int n)
{
	double sum = 0;

	t->n = n;
	t->s[0] = 0;
	for (int i = 1; i <= n; i++) {
		sum += hypot(pt[i][0] - pt[i - 1][0], pt[i][1] - pt[i - 1][1]);
		t->s[i] = (float)sum;
	}
	t->len = sum;
}

/* The parameter (0..1) at arc length d along the table's curve. */
static double arc_param(const struct sim_arc *t, double d)
{
	int lo = 0, hi = t->n;

	if (d <= 0)
		return 0;
	if (d >= t->len)
		return 1;
	while (hi - lo > 1) {
		int mid = (lo + hi) / 2;

		if (t->s[mid] <= d)
			lo = mid;
		else
			hi = mid;
	}
	{
		double span = t->s[hi] - t->s[lo];

		return (lo + (span > 0 ? (d - t->s[lo]) / span : 0)) / t->n;
	}
}

static void cubic_eval(const struct sim_cubic *c, double u, double pos[2],
		       double tan[2])
{
	double v = 1 - u;

	for (int i = 0; i < 2; i++) {
		pos[i] = v * v * v * c->p[0][i] + 3 * v * v * u * c->p[1][i] +
			 3 * v * u * u * c->p[2][i] + u * u * u * c->p[3][i];
		tan[i] = 3 * v * v * (c->p[1][i] - c->p[0][i]) +
			 6 * v * u * (c->p[2][i] - c->p[1][i]) +
			 3 * u * u * (c->p[3][i] - c->p[2][i]);
	}
}

/*
 * A cubic from p0 leaving along unit t0 to p3 arriving along unit t3,
 * control arms a third of the chord: a smooth turn, no loop for the
 * gentle turns leave makes.
 */
static void cubic_make(struct sim_cubic *c, const double p0[2],
		       const double t0[2], const double p3[2],
		       const double t3[2])
{
	double pt[SIM_ARC_N + 1][2], tan[2];
	double k = hypot(p3[0] - p0[0], p3[1] - p0[1]) / 3;

	for (int i = 0; i < 2; i++) {
		c->p[0][i] = p0[i];
		c->p[1][i] = p0[i] + k * t0[i];
		c->p[2][i] = p3[i] - k * t3[i];
		c->p[3][i] = p3[i];
	}
	for (int i = 0; i <= SIM_ARC_N; i++)
		cubic_eval(c, (double)i / SIM_ARC_N, pt[i], tan);
	arc_build(&c->arc, (const double (*)[2])pt, SIM_ARC_N);
}

/* ---- figure8: a lemniscate of Gerono, x = a sin f, z = a sin f cos f */

static void f8_point(const struct sim_actor *a, double f, double pos[2],
		     double tan[2])
{
	double cr = cos(a->f8_rot), sr = sin(a->f8_rot), A = a->f8_size;
	double x = A * sin(f), z = A * sin(f) * cos(f);
	double tx = A * cos(f), tz = A * cos(2 * f);

	pos[0] = cr * x + sr * z;
	pos[1] = -sr * x + cr * z;
	tan[0] = cr * tx + sr * tz;
	tan[1] = -sr * tx + cr * tz;
}

/* ---- leave */

enum { LV_WALK, LV_EXIT, LV_TURN, LV_RETURN };

#define LV_WALK_S 4.0	/* walking the circle between absences */
#define LV_INSIDE 1.0	/* the straight path starts this far inside */
#define LV_BEYOND 1.1	/* and stops this far beyond the wall */
#define LV_BRAKE 0.5	/* metres to stop in and to get going again */
#define LV_TURN_S 0.8	/* turning round behind the wall */

static double lv_radius(const struct sim_actor *a)
{
	return a->walk_radius < 0.3 ? 0.3 : a->walk_radius;
}

/*
 * The door of the four (one per wall, painted 0.8..1.7 m along it by
 * render.c) whose straight approach passes farthest from every camera.
 */
static void lv_pick_door(struct sim_actor *a, const double *az, int ncams)
{
	static const double door[4][2] = {
		{SIM_ROOM_HALF, 1.25}, {-SIM_ROOM_HALF, 1.25},
		{1.25, SIM_ROOM_HALF}, {1.25, -SIM_ROOM_HALF},
	};
	static const double nrm[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
	double best = -1;

	for (int d = 0; d < 4; d++) {
		double a0[2] = {door[d][0] - 2.8 * nrm[d][0],
				door[d][1] - 2.8 * nrm[d][1]};
		double near = 1e9;

		for (int c = 0; c < ncams; c++) {
			double cx = a->rig_radius * sin(az[c] * PI / 180);
			double cz = a->rig_radius * cos(az[c] * PI / 180);
			double ex = door[d][0] - a0[0], ez = door[d][1] - a0[1];
			double u = ((cx - a0[0]) * ex + (cz - a0[1]) * ez) /
				   (ex * ex + ez * ez);

			u = u < 0 ? 0 : u > 1 ? 1 : u;
			near = fmin(near, hypot(cx - a0[0] - u * ex,
						cz - a0[1] - u * ez));
		}
		if (near > best + 1e-9) {
			best = near;
			memcpy(a->lv_door, door[d], sizeof(a->lv_door));
			memcpy(a->lv_n, nrm[d], sizeof(a->lv_n));
		}
	}
	a->lv_psi = atan2(a->lv_n[0], a->lv_n[1]);
}

/*
 * A walk segment on the circle from angle al0 at t0 ends when the body's
 * heading (al + 90 deg) points out of the door, at least `min_s` later:
 * the exit then leaves the circle along its tangent.
 */
static void lv_start_walk(struct sim_actor *a, double t0, double al0,
			  double d0, double min_s)
{
	double w = WALK_V / lv_radius(a);
	double gap = fmod(a->lv_psi - (al0 + PI / 2), 2 * PI);

	if (gap < 0)
		gap += 2 * PI;
	while (gap / w < min_s - 1e-9)
		gap += 2 * PI;
	a->lv_seg = LV_WALK;
	a->lv_t0 = t0;
	a->lv_t1 = t0 + gap / w;
	a->lv_al0 = al0;
	a->lv_d0 = d0;
}

/* Time to cover `len` m from standing (brake = 1) or to a stop (brake
 * = 2) or neither (0): constant speed but for the last/first LV_BRAKE m,
 * where the speed ramps linearly. */
static double lv_duration(double len, int ramp)
{
	return ramp ? (len - LV_BRAKE) / WALK_V + 2 * LV_BRAKE / WALK_V :
		      len / WALK_V;
}

/* Distance covered and speed factor tau seconds into a ramped segment. */
static double lv_distance(double len, int ramp, double tau, double *g)
{
	double tb = 2 * LV_BRAKE / WALK_V, cruise = (len - LV_BRAKE) / WALK_V;

	*g = 1;
	if (ramp == 1) {	/* getting going */
		if (tau < tb) {
			*g = tau / tb;
			return 0.5 * WALK_V * tau * tau / tb;
		}
		return LV_BRAKE + WALK_V * (tau - tb);
	}
	if (ramp == 2 && tau > cruise) {	/* stopping */
		double u = fmin(tau - cruise, tb);

		*g = 1 - u / tb;
		return len - LV_BRAKE + WALK_V * u - 0.5 * WALK_V * u * u / tb;
	}
	return WALK_V * tau;
}

/* Enter the segment after the current one, starting at a->lv_t1. */
static void lv_next(struct sim_actor *a)
{
	double t0 = a->lv_t1, r = lv_radius(a), w = WALK_V / r;
	double in[2] = {a->lv_door[0] - LV_INSIDE * a->lv_n[0],
			a->lv_door[1] - LV_INSIDE * a->lv_n[1]};
	double out[2] = {-a->lv_n[0], -a->lv_n[1]};

	switch (a->lv_seg) {
	case LV_WALK: {
		double al = a->lv_al0 + w * (a->lv_t1 - a->lv_t0);
		double q[2] = {r * sin(al), r * cos(al)};

		a->lv_d0 += WALK_V * (a->lv_t1 - a->lv_t0);
		cubic_make(&a->lv_cub, q, a->lv_n, in, a->lv_n);
		a->lv_len = a->lv_cub.arc.len + LV_INSIDE + LV_BEYOND;
		a->lv_seg = LV_EXIT;
		a->lv_t0 = t0;
		a->lv_t1 = t0 + lv_duration(a->lv_len, 2);
		break;
	}
	case LV_EXIT:
		a->lv_d0 += a->lv_len;
		a->lv_seg = LV_TURN;
		a->lv_t0 = t0;
		a->lv_t1 = t0 + LV_TURN_S;
		break;
	case LV_TURN: {
		/* back onto the circle where 4 s of walking bring the
		 * heading round to the door again */
		double al = a->lv_psi - w * LV_WALK_S - PI / 2;
		double q[2] = {r * sin(al), r * cos(al)};
		double tq[2] = {cos(al), -sin(al)};

		cubic_make(&a->lv_cub, in, out, q, tq);
		a->lv_len = LV_INSIDE + LV_BEYOND + a->lv_cub.arc.len;
		a->lv_seg = LV_RETURN;
		a->lv_t0 = t0;
		a->lv_t1 = t0 + lv_duration(a->lv_len, 1);
		a->lv_al0 = al;
		break;
	}
	case LV_RETURN:
		lv_start_walk(a, t0, a->lv_al0, a->lv_d0 + a->lv_len,
			      LV_WALK_S);
		break;
	}
}

static void leave(struct sim_actor *a, double t, struct sim_pose_params *p)
{
	double r = lv_radius(a), w = WALK_V / r, d, g = 1, pos[2], tan[2];
	double stand = LV_INSIDE + LV_BEYOND;

	while (t >= a->lv_t1)
		lv_next(a);
	switch (a->lv_seg) {
	case LV_WALK: {
		double al = a->lv_al0 + w * (t - a->lv_t0);

		pos[0] = r * sin(al);
		pos[1] = r * cos(al);
		tan[0] = cos(al);
		tan[1] = -sin(al);
		d = WALK_V * (t - a->lv_t0);
		break;
	}
	case LV_EXIT: {
		double cl = a->lv_cub.arc.len;

		d = lv_distance(a->lv_len, 2, t - a->lv_t0, &g);
		if (d < cl) {
			cubic_eval(&a->lv_cub, arc_param(&a->lv_cub.arc, d),
				   pos, tan);
		} else {
			for (int i = 0; i < 2; i++) {
				pos[i] = a->lv_cub.p[3][i] +
					 (d - cl) * a->lv_n[i];
				tan[i] = a->lv_n[i];
			}
		}
		break;
	}
	case LV_TURN: {
		double u = smooth((t - a->lv_t0) / LV_TURN_S);

		for (int i = 0; i < 2; i++)
			pos[i] = a->lv_door[i] + LV_BEYOND * a->lv_n[i];
		tan[0] = sin(a->lv_psi + PI * u);
		tan[1] = cos(a->lv_psi + PI * u);
		d = 0;
		g = 0;
		break;
	}
	default: {	/* LV_RETURN */
		d = lv_distance(a->lv_len, 1, t - a->lv_t0, &g);
		if (d < stand) {
			for (int i = 0; i < 2; i++) {
				pos[i] = a->lv_door[i] + (LV_BEYOND - d) *
					 a->lv_n[i];
				tan[i] = -a->lv_n[i];
			}
		} else {
			cubic_eval(&a->lv_cub,
				   arc_param(&a->lv_cub.arc, d - stand), pos,
				   tan);
		}
		break;
	}
	}
	p->x = pos[0];
	p->z = pos[1];
	p->yaw = atan2(tan[0], tan[1]);
	/* the gait's phase follows the distance walked, so it carries on
	 * through the changes of speed */
	gait(p, a->phase0 + 2 * PI * WALK_HZ * (a->lv_d0 + d) / WALK_V, g,
	     a->stride);
}

/* ---- spin: bursts of one fast turn on the spot, pauses between */

static void spin(struct sim_actor *a, double t, struct sim_pose_params *p)
{
	double u, e;

	while (t >= a->ev_next) {
		a->ev_yaw0 += a->ev_amp * 2 * PI;	/* the last burst */
		a->ev_t0 = a->ev_next;
		a->ev_dur = 1.0 + 0.3 * uni(a);
		/* mostly alternating directions, as a dancer unwinds */
		if (uni(a) < 0.7)
			a->ev_side ^= 1;
		a->ev_amp = a->ev_side ? -1 : 1;
		a->ev_next = a->ev_t0 + a->ev_dur + 0.7 + 1.1 * uni(a);
	}
	u = (t - a->ev_t0) / a->ev_dur;
	e = u > 0 && u < 1 ? sin(PI * u) : 0;	/* how hard it spins */
	p->yaw = a->ev_yaw0 + a->ev_amp * 2 * PI * smooth(u);
	p->lean = 0.03;
	for (int i = 0; i < 2; i++) {
		/* pivot steps */
		double q = 2 * PI * 2.5 * (t - a->ev_t0) + i * PI;

		p->sh_abd[i] = 0.12 + 0.8 * e;
		p->sh_flex[i] = 0.1 + 0.2 * e;
		p->elbow[i] = 0.15 + 0.5 * e;
		p->hip_flex[i] = 0.12 * e * sin(q);
		p->knee[i] = 0.08 + 0.35 * e * fmax(0, sin(q + PI / 2));
		p->hip_abd[i] = 0.06;
	}
}

/* ---- dance: side steps to a beat, arms up and down, quarter turns */

static void dance(struct sim_actor *a, double t, struct sim_pose_params *p)
{
	double b = a->beat, lat, ph4, kb, off, amp, blend;

	while (t >= a->ev_next) {		/* every two bars */
		double u = uni(a);

		a->ev_yaw0 += a->ev_yaw1;	/* the last turn, done */
		a->ev_t0 = a->ev_next;
		a->ev_yaw1 = u < 0.25 ? 0 : (uni(a) < 0.5 ? -PI / 2 : PI / 2);
		a->ev_dur = a->ev_amp;		/* the last bar's, to blend */
		a->ev_amp = 1.6 + 1.0 * uni(a);	/* how high the arms go */
		a->ev_side = a->ev_kind;
		a->ev_kind = uni(a) < 0.5;	/* arms together or in turn */
		a->ev_next += 8 * b;
	}
	p->yaw = a->ev_yaw0 + a->ev_yaw1 * smooth((t - a->ev_t0) / (2 * b)) +
		 0.1 * sin(2 * PI * t / (4 * b));
	ph4 = 2 * PI * t / (4 * b);
	lat = 0.2 * sin(ph4);		/* one step left, one right a bar */
	p->x = cos(p->yaw) * lat;
	p->z = -sin(p->yaw) * lat;
	kb = 0.5 - 0.5 * cos(2 * PI * t / b);	/* the bounce, each beat */
	/* the right arm drifts into or out of step and the arms' height
	 * changes over two beats */
	blend = smooth((t - a->ev_t0) / (2 * b));
	off = PI * lerp(a->ev_side, a->ev_kind, blend);
	amp = lerp(a->ev_dur, a->ev_amp, blend);
	p->lean = 0.04 + 0.04 * sin(2 * PI * t / b);
	for (int i = 0; i < 2; i++) {
		double arm = 0.5 - 0.5 * cos(ph4 + (i ? off : 0));

		/* the leg on the side it moves to steps out first */
		p->hip_abd[i] = 0.06 + 0.12 * fmax(0, (i ? -1 : 1) * cos(ph4));
		p->knee[i] = 0.12 + 0.25 * kb;
		p->hip_flex[i] = 0.5 * p->knee[i];
		p->sh_abd[i] = 0.15 + amp * arm;
		p->sh_flex[i] = 0.25 * arm;
		p->elbow[i] = 0.2 + 0.6 * (1 - arm);
	}
}

/* ---- reach: up, forward or down (bending at the waist), turning between */

static void reach(struct sim_actor *a, double t, struct sim_pose_params *p)
{
	double tau, e;

	while (t >= a->ev_next) {
		double dy = (2 * uni(a) - 1) * 0.9;

		a->ev_t0 = a->ev_next;
		a->ev_yaw0 = a->ev_yaw1;
		a->ev_yaw1 = a->ev_yaw0 + dy;
		/* stay within 90 deg of the facing: reflect at the edge */
		if (a->ev_yaw1 - a->facing_rad > 1.6)
			a->ev_yaw1 = a->facing_rad + 3.2 -
				     (a->ev_yaw1 - a->facing_rad);
		if (a->ev_yaw1 - a->facing_rad < -1.6)
			a->ev_yaw1 = a->facing_rad - 3.2 -
				     (a->ev_yaw1 - a->facing_rad);
		/* up, forward and down in a random order, each every three
		 * reaches */
		if (a->ev_count % 3 == 0) {
			for (int i = 0; i < 3; i++)
				a->ev_perm[i] = i;
			for (int i = 2; i > 0; i--) {
				int j = (int)((i + 1) * uni(a)), x;

				x = a->ev_perm[i];
				a->ev_perm[i] = a->ev_perm[j];
				a->ev_perm[j] = x;
			}
		}
		a->ev_kind = a->ev_perm[a->ev_count++ % 3];
		a->ev_side = a->ev_kind == 2 ? 2 : (int)(3 * uni(a));
		a->ev_next = a->ev_t0 + 2.9 + 0.3 + 0.6 * uni(a);
	}
	tau = t - a->ev_t0;
	/* turn 0..0.6 s, reach 0.6..1.5, hold to 2.0, back by 2.9 */
	e = tau < 0.6 ? 0 : tau < 1.5 ? smooth((tau - 0.6) / 0.9) :
	    tau < 2.0 ? 1 : smooth((2.9 - tau) / 0.9);
	p->yaw = lerp(a->ev_yaw0, a->ev_yaw1, smooth(tau / 0.6));
	p->lean = 0.02;
	for (int i = 0; i < 2; i++) {
		p->hip_abd[i] = 0.06;
		p->knee[i] = 0.05;
	}
	switch (a->ev_kind) {
	case 0:		/* up: the arm straight overhead, a slight arch */
	case 1:		/* forward: shoulder height, leaning in */
		for (int i = 0; i < 2; i++) {
			if (a->ev_side != i && a->ev_side != 2)
				continue;
			p->sh_flex[i] = lerp(0, a->ev_kind ? 1.45 : 2.75, e);
			p->sh_abd[i] = lerp(0.12, 0.05, e);
			p->elbow[i] = lerp(0.15, 0.06, e);
		}
		p->lean = lerp(0.02, a->ev_kind ? 0.3 : -0.06, e);
		break;
	default:	/* down: bend at the waist, hips back, knees soft;
			 * the arms hang just ahead of the vertical (flexion
			 * relative to the trunk = its lean + 0.2) */
		p->lean = lerp(0.02, 1.2, e);
		for (int i = 0; i < 2; i++) {
			p->sh_flex[i] = lerp(0, 1.4, e);
			p->elbow[i] = lerp(0.15, 0.1, e);
			p->hip_flex[i] = lerp(0, 0.45, e);
			p->knee[i] = lerp(0.05, 0.5, e);
		}
		break;
	}
}

/* ---- the bystander: a straight line through the room */

static void line(struct sim_actor *a, double t, struct sim_pose_params *p)
{
	double tc = t < a->ln_tin ? a->ln_tin : t > a->ln_tout ? a->ln_tout : t;
	double s = a->ln_v * (tc - a->ln_tmid);
	double g = t > a->ln_tin && t < a->ln_tout ? 1 : 0;

	p->x = a->ln_m[0] + s * a->ln_w[0];
	p->z = a->ln_m[1] + s * a->ln_w[1];
	p->yaw = atan2(a->ln_w[0], a->ln_w[1]);
	/* a brisker walk than the actor's: 1.25 m/s, 0.95 strides/s */
	gait(p, a->phase0 + 2 * PI * 0.95 * t, g, 1.1);
}

/*
 * Distance of the crossing line (point m, unit direction w, speed v, at m
 * at time tm) from the actor's predicted root a_j at times t_j, at its
 * closest.
 */
static double line_closest(const double m[2], const double w[2], double v,
			   double tm, const double (*aj)[2], const double *tj,
			   int n)
{
	double best = 1e9;

	for (int j = 0; j < n; j++) {
		double s = v * (tj[j] - tm);

		best = fmin(best, hypot(m[0] + s * w[0] - aj[j][0],
					m[1] + s * w[1] - aj[j][1]));
	}
	return best;
}

#define BY_MARGIN 1.0	/* the crossing starts and ends this far outside */
#define BY_SAMPLES 41	/* predicted actor positions, 0.1 s apart */

/*
 * Plan the bystander's next crossing once the last is over: it passes the
 * actor's predicted position, at its closest 0.6-0.9 m away, on the side
 * of one camera and square to the line of sight, so it walks between the
 * actor and that camera; the line keeps 0.7 m from every camera and runs
 * wall to wall, starting and ending out of the room (the room hides it).
 * The actor is predicted on a copy, posed forward in time: the actor
 * itself is not touched.
 */
void sim_bystander_plan(struct sim_actor *by, const struct sim_actor *actor,
			const double (*cam)[2], int ncams, double t)
{
	struct sim_actor cp;
	double aj[BY_SAMPLES][2], tj[BY_SAMPLES], tmid, earliest, dist, sign;
	double B = SIM_ROOM_HALF + BY_MARGIN, v = by->ln_v;
	int first = by->ln_k < 0, cam0;

	if (!first && t < by->ln_tout)
		return;
	tmid = first ? 6.0 + 2.0 * uni(by) :
	       by->ln_tmid + 12.0 + 2.0 * (uni(by) - 0.5);
	earliest = first ? 0.5 : by->ln_tout + 0.5;
	if (earliest < t)
		earliest = t;
	dist = 0.6 + 0.3 * uni(by);
	sign = uni(by) < 0.5 ? -1 : 1;
	cam0 = (int)(uni(by) * ncams) % ncams;
	for (int iter = 0; iter < 6; iter++) {
		double m[2] = {0, 0}, w[2] = {1, 0}, lo = -1e9, hi = 1e9;
		int found = 0;

		cp = *actor;
		for (int j = 0; j < BY_SAMPLES; j++) {
			tj[j] = tmid + 0.1 * (j - BY_SAMPLES / 2);
			sim_actor_pose(&cp, tj[j] > t ? tj[j] : t);
			aj[j][0] = cp.joint[cp.lay->root][0];
			aj[j][1] = cp.joint[cp.lay->root][2];
		}
		for (int ci = 0; ci < ncams && !found; ci++) {
			const double *am = aj[BY_SAMPLES / 2];
			int c = (cam0 + ci) % ncams;
			double u[2] = {cam[c][0] - am[0], cam[c][1] - am[1]};
			double un = hypot(u[0], u[1]);

			if (un < 1e-6)
				continue;
			u[0] /= un;
			u[1] /= un;
			w[0] = -sign * u[1];
			w[1] = sign * u[0];
			m[0] = am[0] + dist * u[0];
			m[1] = am[1] + dist * u[1];
			for (int r = 0; r < 3; r++) {
				double d = line_closest(m, w, v, tmid,
							(const double (*)[2])aj,
							tj, BY_SAMPLES);

				m[0] += (dist - d) * u[0];
				m[1] += (dist - d) * u[1];
			}
			found = 1;
			for (int o = 0; o < ncams; o++)
				if (fabs((cam[o][0] - m[0]) * w[1] -
					 (cam[o][1] - m[1]) * w[0]) < 0.7)
					found = 0;
			by->ln_cam = c;
		}
		/* wall to wall, BY_MARGIN beyond each */
		for (int i = 0; i < 2; i++) {
			double s1, s2;

			if (fabs(w[i]) < 1e-9)
				continue;
			s1 = (-B - m[i]) / w[i];
			s2 = (B - m[i]) / w[i];
			lo = fmax(lo, fmin(s1, s2));
			hi = fmin(hi, fmax(s1, s2));
		}
		memcpy(by->ln_m, m, sizeof(m));
		memcpy(by->ln_w, w, sizeof(w));
		by->ln_tmid = tmid;
		by->ln_tin = tmid + lo / v;
		by->ln_tout = tmid + hi / v;
		if (by->ln_tin >= earliest - 1e-9)
			break;
		tmid += earliest - by->ln_tin;
	}
	by->ln_k++;
}

void sim_motion_init(struct sim_actor *a, const struct sim_options *o,
		     const double *cam_az_deg, int ncams)
{
	sim_rng_seed(&a->rng_ev, o->seed, 0x5ce7a300 + (uint64_t)a->role);
	a->rig_radius = o->rig_radius_m;
	a->ev_t0 = -100;
	a->ev_dur = 1;
	a->ev_yaw0 = a->ev_yaw1 = a->facing_rad;
	switch (a->scenario) {
	case SC_SPIN:
		a->ev_amp = 0;
		a->ev_next = 0.6 + 0.8 * uni(a);
		break;
	case SC_DANCE:
		a->beat = 0.5 * (0.9 + 0.2 * uni(a));
		a->ev_amp = 1.0;
		a->ev_yaw1 = 0;
		a->ev_next = 0;
		break;
	case SC_REACH:
		a->ev_next = 0.3 + 0.4 * uni(a);
		break;
	case SC_FIGURE8: {
		double pt[SIM_ARC_N + 1][2], tan[2];

		a->f8_size = fmax(0.3, fmin(1.1, a->rig_radius - 1.2));
		a->f8_rot = 2 * PI * uni(a);
		for (int i = 0; i <= SIM_ARC_N; i++)
			f8_point(a, 2 * PI * i / SIM_ARC_N, pt[i], tan);
		arc_build(&a->f8, (const double (*)[2])pt, SIM_ARC_N);
		a->f8_s0 = a->f8.len * uni(a);
		break;
	}
	case SC_LEAVE:
		lv_pick_door(a, cam_az_deg, ncams);
		lv_start_walk(a, 0, a->phase0, 0, 2.0);
		break;
	case SC_LINE:
		/* parked out of the room until the first crossing is planned */
		a->ln_m[0] = a->ln_m[1] = 2 * SIM_ROOM_HALF;
		a->ln_w[0] = 1;
		a->ln_w[1] = 0;
		a->ln_v = 1.25;
		a->ln_tmid = a->ln_tin = a->ln_tout = -1;
		a->ln_k = -1;
		break;
	}
}

void sim_motion(struct sim_actor *a, double t, struct sim_pose_params *p)
{
	switch (a->scenario) {
	case SC_LEAVE:
		leave(a, t, p);
		break;
	case SC_SPIN:
		spin(a, t, p);
		break;
	case SC_FIGURE8: {
		double d = fmod(a->f8_s0 + WALK_V * t, a->f8.len);
		double pos[2], tan[2];

		f8_point(a, 2 * PI * arc_param(&a->f8, d), pos, tan);
		p->x = pos[0];
		p->z = pos[1];
		p->yaw = atan2(tan[0], tan[1]);
		gait(p, a->phase0 + 2 * PI * WALK_HZ * t, 1, a->stride);
		break;
	}
	case SC_DANCE:
		dance(a, t, p);
		break;
	case SC_REACH:
		reach(a, t, p);
		break;
	case SC_LINE:
		line(a, t, p);
		break;
	}
}
