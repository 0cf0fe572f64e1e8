/*
 * sim_internal.h - what the simulator's files share (not for users: the
 * public interface is sim.h).
 *
 * Files: options.c (the [sim] keys), rng.c (seeded PRNG), actor.c (the
 * articulated actor and its body surface), motion.c (the newer scenarios
 * and the bystander's crossings), render.c (depth, colour and labels),
 * sensor.c (the Kinect tracker's error model), sim.c (the rig and the
 * frameset), sim_source.c (the "sim" source).
 */
#ifndef MOCAP_SIM_INTERNAL_H
#define MOCAP_SIM_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "sim.h"
#include "../../model/frame.h"
#include "../../model/skeleton.h"

/* ---- rng.c: xoshiro256** seeded by splitmix64; bit-identical everywhere. */
struct sim_rng {
	uint64_t s[4];
};

void sim_rng_seed(struct sim_rng *r, uint64_t seed, uint64_t stream);
uint64_t sim_rng_next(struct sim_rng *r);
double sim_rng_uniform(struct sim_rng *r);		/* [0, 1) */
double sim_rng_gauss(struct sim_rng *r);		/* N(0, 1) */

/* ---- actor.c */
#define SIM_MAX_PRIMS 32
#define SIM_MAX_SCENE (2 * SIM_MAX_PRIMS)	/* the actor and the bystander */

enum sim_prim_kind {
	PRIM_CAPSULE, PRIM_ELLIPSOID,
	PRIM_HAIR,	/* an ellipsoid less the face's quarter (cut[]) */
};

/* Surface detail (surface_detail = yes): clothing folds. */
#define SIM_FOLD_TERMS 3
#define SIM_FOLD_MAX_M 7	/* most waves round a capsule (2^n - 1) */
#define SIM_DETAIL_MAX 0.015f	/* |displacement| bound, m */

enum sim_material {
	MAT_SHIRT, MAT_SKIN, MAT_TROUSERS, MAT_SHOES, MAT_HEAD,
	MAT_SHIRT_B, MAT_TROUSERS_B,	/* the bystander's clothes */
	MAT_HAIR,
};

/* What a pixel shows (sim_label_image). */
enum sim_label { LABEL_ROOM, LABEL_ACTOR, LABEL_BYSTANDER };

/* One piece of the body surface, in the world frame. */
struct sim_prim {
	int kind;		/* enum sim_prim_kind */
	int material;		/* enum sim_material */
	float a[3], b[3];	/* capsule axis ends; ellipsoid centre in a */
	float r;		/* capsule radius, m */
	float axes[3];		/* ellipsoid semi-axes (left, up, forward) */
	float rot[9];		/* ellipsoid: rows = local axes in world */
	/* surface detail: a capsule's folds, fixed to the body */
	int detail;		/* 1 folds, 2 folds and a loose hem */
	float ax[3];		/* unit axis a -> b */
	float ref[3], ref2[3];	/* unit, across the axis: the field's angle 0
				   and 90 deg (ax x ref) */
	float fold[SIM_FOLD_TERMS][4];	/* amplitude m, rad/m along the
					   axis, phase, turns round it */
	float hem_c, hem_s;	/* cos and sin of the hem wave's phase */
	float cut[2];		/* PRIM_HAIR: no hair where local up < cut[0]
				   and forward > cut[1] (the face) */
};

/* Pose parameters, angles in radians; [0] = left side, [1] = right. */
struct sim_pose_params {
	double x, z, yaw, lean;
	double sh_flex[2], sh_abd[2], elbow[2];
	double hip_flex[2], hip_abd[2], knee[2];
};

/* Arc length of a planar curve at n + 1 evenly spaced parameters. */
#define SIM_ARC_N 128
struct sim_arc {
	int n;
	float s[SIM_ARC_N + 1];	/* cumulative length, m */
	double len;
};

/* A planar cubic Bezier (world x, z) with its arc-length table. */
struct sim_cubic {
	double p[4][2];
	struct sim_arc arc;
};

struct sim_actor {
	const struct skeleton_layout *lay;
	int role;				/* 0 actor, 1 bystander */
	int shirt_mat;				/* enum sim_material */
	int scenario;				/* enum sim_scenario */
	float scale;				/* height / 1.75 m */
	float girth, head_girth;		/* radius factors, 1 = nominal */
	float bone_len[SKELETON_MAX_BONES];
	float bone_r[SKELETON_MAX_BONES];	/* capsule radius, 0 = none */
	int bone_mat[SKELETON_MAX_BONES];
	float joint_r[SKELETON_MAX_JOINTS];	/* body radius at the joint */
	uint32_t own_prims[SKELETON_MAX_JOINTS];/* prims a joint sits in */
	int limb_of[SKELETON_MAX_JOINTS];	/* 0..3 or -1 */
	float limb_weight[SKELETON_MAX_JOINTS];	/* share of a limb's jump */
	int tip_joint[4];			/* hand/foot of each limb */
	float ankle_h;				/* ankle height on the floor */
	/* scenario parameters and state */
	double facing_rad;
	double walk_radius, phase0, stride;
	double punch_t0, punch_next;
	int punch_side;
	struct sim_rng rng;
	/* the newer scenarios (motion.c): their own stream of events */
	struct sim_rng rng_ev;
	double ev_t0, ev_next, ev_dur, ev_yaw0, ev_yaw1, ev_amp;
	int ev_kind, ev_side, ev_count, ev_perm[3];
	double beat;				/* dance: s per beat */
	double rig_radius;
	struct sim_arc f8;			/* figure8: the path's length */
	double f8_size, f8_rot, f8_s0;
	/* leave: walk the circle, out through a door, back (motion.c) */
	int lv_seg;				/* enum in motion.c */
	double lv_t0, lv_t1;			/* segment start and end, s */
	double lv_al0, lv_d0;			/* circle angle, distance */
	double lv_door[2], lv_n[2], lv_psi;	/* door, outward normal, yaw */
	double lv_len;				/* path length of the segment */
	struct sim_cubic lv_cub;
	/* the bystander's straight crossing (motion.c) */
	double ln_m[2], ln_w[2];		/* closest point, direction */
	double ln_tmid, ln_tin, ln_tout, ln_v;
	int ln_k, ln_cam;
	/* the pose at the current instant */
	float joint[SKELETON_MAX_JOINTS][3];	/* world, m */
	float yaw;				/* facing azimuth, rad */
	float head_c[3];			/* head centre, world */
	int nprims;
	struct sim_prim prim[SIM_MAX_PRIMS];
	int torso_prim0, head_prim;
	int detail;				/* surface_detail = yes */
	int hair_prim;				/* -1 without detail */
	float fold[SIM_MAX_PRIMS][SIM_FOLD_TERMS][4];	/* per primitive */
	float hem_psi[2];
};

enum sim_scenario {
	SC_WALK, SC_TURN, SC_BOX, SC_IDLE, SC_CROUCH,
	SC_LEAVE, SC_SPIN, SC_FIGURE8, SC_DANCE, SC_REACH,
	SC_LINE,	/* the bystander's crossing, not a [sim] scenario */
};

int sim_scenario_parse(const char *name);	/* enum or -1 */
/* A body preset's shape: height (m), girth, leg and arm ratios. 0, -1. */
int sim_body_preset(const char *name, double *height, double *girth,
		    double *leg_ratio, double *arm_ratio);
int sim_actor_init(struct sim_actor *a, const struct sim_options *o,
		   const double *cam_az_deg, int ncams, int role);
void sim_actor_pose(struct sim_actor *a, double t);	/* t: scenario s */

/* ---- motion.c: the scenarios added after the first five */
void sim_motion_init(struct sim_actor *a, const struct sim_options *o,
		     const double *cam_az_deg, int ncams);
void sim_motion(struct sim_actor *a, double t, struct sim_pose_params *p);
/*
 * Plan the bystander's crossings: called before each pose with the
 * scenario time; reads a copy of the actor to predict where it will be.
 */
void sim_bystander_plan(struct sim_actor *by, const struct sim_actor *actor,
			const double (*cam_xz)[2], int ncams, double t);
int sim_prim_in_view(const struct sim *s, int c, const struct sim_prim *w);

/*
 * First hit of a ray (origin o, unit direction d) with prim p, as ray
 * length t > 0 with outward unit normal n; -1 if none.
 */
float sim_prim_hit(const struct sim_prim *p, const float o[3],
		   const float d[3], float n[3]);
/*
 * Surface detail: the hit t of sim_prim_hit() moved along the ray by the
 * folds' displacement (at most SIM_DETAIL_MAX, + outward) at the hit's
 * body-fixed place on the capsule, n tilted by the folds' slope. t as it
 * is for a prim without detail.
 */
float sim_prim_displace(const struct sim_prim *p, const float o[3],
			const float d[3], float t, float n[3]);


/* ---- render.c */
struct sim_face {
	int w, h;
	uint8_t *rgb;		/* w*h*3, box-filtered to the expected size */
	float half_w, half_h;	/* metres on the head the texture covers */
};

int sim_face_load(struct sim_face *f, const char *path, float head_half_w,
		  float px_per_m, char *err, size_t errlen);
void sim_face_free(struct sim_face *f);

/* ---- the rig (sim.c) */
#define SIM_BG_VARIANTS 4
#define SIM_DISP_K 351.0	/* disparity units * m: z = K / d */
#define SIM_DISP_MAX 2048
#define SIM_MIN_Z 0.5
#define SIM_MAX_Z 7.0
#define SIM_ROOM_HALF 3.5
#define SIM_ROOM_HEIGHT 3.0
#define SIM_NOISE_TABLE 65536

struct sim_cam {
	struct pose pose;		/* world from camera, current */
	struct pose pose0;		/* mounted pose (hand-held sways) */
	uint16_t *depth;		/* output, mm */
	uint8_t *colour;		/* output, RGB8 */
	uint16_t *bg_depth[SIM_BG_VARIANTS];	/* noisy room depth, mm */
	float *bg_z;			/* noise-free room z, m (0 none) */
	uint8_t *bg_colour;
	struct sim_rng rng_skel, rng_img;
	struct sim_rng rng_time;	/* sampling jitter (its own stream: the
					   skeleton's draws do not move) */
	int64_t clock_offset;
	int64_t sample_offset;		/* this frameset's, µs */
	/* the error shapes (noise_*): AR(1) states of unit variance per
	 * joint and per limb (4 = the torso), the limb swap */
	struct sim_rng rng_noise;
	float err[SKELETON_MAX_JOINTS][3];
	float limb_err[5][3];
	int swap_pair, swap_left;	/* 0 arms, 1 legs; frames left */
	/* tracker state */
	float drift[SKELETON_MAX_JOINTS][3];
	int back;
	int fail_limb, fail_left;
	float fail_off[3];
	double facing_deg;
	double view_factor;	/* jitter and failure scale of this view */
	int dropped;
	struct skeleton skel;		/* camera frame */
};

struct sim {
	struct sim_options o;
	int ncams;
	struct intrinsics k;
	int64_t period_us;
	int64_t frame;
	int64_t start_utime;
	double az_deg[MOCAP_MAX_CAMERAS];
	struct sim_actor actor;
	struct sim_actor by;		/* the bystander, bystander = yes */
	struct sim_actor at_t;		/* the actor at the frameset's instant,
					   while cameras sample their own */
	int by_in, by_seen;		/* in the room; and in some view */
	/* every body's surface at the last frameset, world frame: the
	 * actor's primitives first (their indices are the actor's own), then
	 * the bystander's while it is in the room */
	int nscene;
	struct sim_prim scene[SIM_MAX_SCENE];
	uint8_t scene_label[SIM_MAX_SCENE];	/* enum sim_label */
	/* the scene as each camera sampled it (sample_offsets_us): what
	 * sim_surface_z() and sim_label_image() describe, with its depth */
	struct sim_prim cam_scene[MOCAP_MAX_CAMERAS][SIM_MAX_SCENE];
	float prev_joint[SKELETON_MAX_JOINTS][3];
	float speed[SKELETON_MAX_JOINTS];	/* m/s */
	struct sim_cam cam[MOCAP_MAX_CAMERAS];
	float *ray;			/* W*H*3 unit rays, camera frame */
	float *zbuf;			/* W*H body z, m (scratch) */
	float *tbuf, *nbuf;		/* W*H ray length, 3 W*H normal */
	uint8_t *win;			/* W*H nearest primitive (scratch) */
	uint8_t *cosi;			/* W*H incidence cosine * 255 */
	uint8_t *flags;			/* W*H: 1 IR overlap */
	float *gauss;			/* SIM_NOISE_TABLE N(0,1) samples */
	int actor_in;			/* some of the actor is in the room */
	uint16_t lut[SIM_DISP_MAX];	/* disparity -> mm */
	double sigma_d;			/* noise std, disparity units */
	struct sim_face face;
	int naive;
};

void sim_prim_to_cam(const struct pose *p, const struct sim_prim *w,
		     struct sim_prim *o);
int sim_cast_bodies(const struct sim_prim *pc, int np, const int (*rect)[4],
		    const int *ok, int x, int y, const float d[3], float bz,
		    float *z_m, const uint8_t *label);
void sim_render_background(struct sim *s, int c, int variants);
void sim_render_camera(struct sim *s, int c, uint32_t seed);
void sim_render_naive(struct sim *s, int c, uint32_t seed);
void sim_room_hit(const struct pose *p, const float dcam[3], float *z,
		  float *cosi, float nw[3], float pw[3]);
void sim_sensor_skeleton(struct sim *s, int c, double dt);

/* Is world point p beyond a wall (where the room hides it from every
 * camera, all of which stand inside)? */
static inline int sim_outside_room(const float p[3])
{
	return p[0] >= SIM_ROOM_HALF || p[0] <= -SIM_ROOM_HALF ||
	       p[2] >= SIM_ROOM_HALF || p[2] <= -SIM_ROOM_HALF;
}

int sim_body_in_room(const struct sim_actor *a);	/* sim.c */

/* small vector helpers */
static inline float v3dot(const float a[3], const float b[3])
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

#endif /* MOCAP_SIM_INTERNAL_H */
