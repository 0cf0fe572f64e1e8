/*
 * sim.h - the simulated Kinect rig: options and the "sim" source.
 *
 * A seeded, deterministic rig of N virtual Kinect v1 sensors around an
 * articulated actor, with ground truth. Opened through source_open("sim")
 * or "sim:SCENARIO"; the options below come from the [sim] section of the
 * configuration (sim_options_set) and are borrowed by the source for the
 * duration of source_open() only (it copies what it needs).
 *
 * Error convention: 0 or a negative errno value; `why` receives a message
 * saying what was expected.
 */
#ifndef MOCAP_SIM_H
#define MOCAP_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "../source.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SIM_SCENARIO_LEN 16
#define SIM_PATH_LEN 256

struct sim_options {
	char scenario[SIM_SCENARIO_LEN];	/* walk, turn, box, idle, crouch,
					   leave, spin, figure8, dance, reach */
	uint64_t seed;
	int ncameras;			/* 1..MOCAP_MAX_CAMERAS */
	int width, height;		/* 640x480, 320x240 or 160x120 */
	int layout;			/* 20 or 25 joints */
	double fps;			/* capture rate, frames per second */
	int64_t frames;			/* framesets, 0 = endless */
	double speed;			/* motion speed factor, 1 = nominal */
	double actor_height_m;
	double arm_ratio, leg_ratio;	/* limb length factors, 1 = nominal */
	double rig_radius_m;		/* camera distance from the centre */
	double camera_height_m;
	double camera_azimuth_deg[MOCAP_MAX_CAMERAS];	/* NAN = evenly spaced */
	int handheld_camera;		/* camera that sways as if hand-held, -1 */
	double jitter_m;		/* skeleton jitter when faced, std, m */
	double drop_rate;		/* probability a camera drops a frame */
	int64_t clock_offset_us[MOCAP_MAX_CAMERAS];
	double failure_rate;		/* tracking failures per camera-second */
	double depth_noise;		/* scale of the z^2 depth noise model */
	int ir_holes;			/* 1: holes where IR patterns overlap */
	int render_depth, render_colour;
	int64_t start_utime;		/* µs of frame 0; 0 = wall clock at open */
	char face_image[SIM_PATH_LEN];	/* binary PPM (P6) of a real face */
	/* Added with the simulator proper (docs/simulator.md). */
	double walk_radius_m;		/* radius of the walk scenario's circle */
	double facing_deg;		/* idle/box/crouch facing azimuth; NAN =
					   auto (box: away from the last camera) */
	double view_noise;		/* side views: jitter and failures x
					   (1 + view_noise sin^2(facing)) */
	/* Added for the depth-only tracker (docs/simulator.md). */
	int sensor_skeleton;		/* 0: frames carry no skeleton (layout
					   0), as a Kinect on Linux */
	double camera_heights_m[MOCAP_MAX_CAMERAS];	/* NAN = camera_height */
	double camera_tilt_deg[MOCAP_MAX_CAMERAS];	/* pitch from the look-at
							   direction, + down;
							   NAN = 0 */
	double girth;			/* body radii, torso width and depth
					   factor (head 0.3x as much), 1 */
	int bystander;			/* 1: a second person crosses the room
					   every ~12 s (never in the truth) */
	int surface_detail;		/* 1: clothing folds, a loose hem and
					   hair volume on the bodies */
	/* Added by issue 17: unsynchronised sampling. Camera c samples the
	 * actor (skeleton and images) at the frameset's instant plus
	 * sample_offset_us[c] plus Gaussian jitter of std sample_jitter_us
	 * (clipped to 3 std), and stamps the frame with that instant (plus
	 * its clock offset): Kinect v1s run on their own clocks. */
	int64_t sample_offset_us[MOCAP_MAX_CAMERAS];
	double sample_jitter_us;
	/* The tracker's error shapes (issue 17; all 0 = the white jitter
	 * above alone, noise_model = white). noise_corr_s: the jitter is an
	 * AR(1) process with this time constant (errors correlated over
	 * time); noise_limb_corr 0..1: the share of a joint's jitter variance
	 * common to its limb (arms, legs, torso); view_bias_m: a joint is
	 * pulled toward the camera by this much x sin^2(facing) (a side view
	 * fits the near surface); swap_rate: left and right arms (or legs)
	 * exchanged for 3-10 frames, per camera-second. */
	double noise_corr_s;
	double noise_limb_corr;
	double view_bias_m;
	double swap_rate;
};

/* Fill *o with the defaults (4 cameras, walk, 640x480, seed 1). */
void sim_options_default(struct sim_options *o);

/*
 * Set one option from its configuration text. Returns 0, -ENOENT for an
 * unknown key, or -EINVAL with `why` saying what value was expected.
 */
int sim_options_set(struct sim_options *o, const char *key,
		    const char *value, char *why, size_t whylen);

/* Check the options as a whole (ranges, scenario name). 0 or -EINVAL. */
int sim_options_check(const struct sim_options *o, char *why, size_t whylen);

extern const struct source_ops sim_source_ops;

/*
 * The simulator itself, for tools and tests (the source above wraps it).
 *
 * sim_create() copies the options and allocates every buffer the rig will
 * ever need (images, backgrounds, the face texture); afterwards nothing
 * allocates. It returns NULL with a message naming the option or file in
 * err. The object belongs to one thread.
 */
struct sim;

struct sim *sim_create(const struct sim_options *o, char *err, size_t errlen);
void sim_destroy(struct sim *s);			/* accepts NULL */

/*
 * Render the next frameset into *fs. fs->cam[c].depth / .colour point into
 * the sim's own buffers, valid until the next sim_next() or sim_destroy().
 * Dropped frames have fs->present[c] = 0. Each frame's skeleton is the
 * Kinect-like one (SKELETON_SENSOR, confidence 1), or none (layout 0) with
 * sensor_skeleton = no. *truth (may be NULL) receives the world-frame
 * ground truth at the frameset's instant (SKELETON_BODY, confidence 1, the
 * joints TRACKED but those beyond a wall, NOT_TRACKED).
 * fs->frame = 0, 1, 2, ...; fs->utime = start + frame * period, and each
 * camera's utime adds its sampling offset (its skeleton and images are of
 * that instant) and its clock offset (an error of its time stamp). Returns 0, or -ENODATA after
 * o->frames framesets (frames = 0: endless). Never allocates.
 */
int sim_next(struct sim *s, struct frameset *fs, struct skeleton *truth);

/*
 * The Kinect-like skeleton camera c computed for the last frameset, in the
 * camera frame, exactly as a frame carries it with sensor_skeleton = yes
 * (also for dropped frames, and also with sensor_skeleton = no, when the
 * frames carry none: the same draws, so images and truth do not change).
 * Layout 0 before the first sim_next(). 0 or -EINVAL for a bad camera.
 */
int sim_kinect_skeleton(const struct sim *s, int camera, struct skeleton *out);

/*
 * 1 when some of the actor is inside the room at the last frameset (so a
 * body pixel could be seen), 0 while it is away beyond the walls (leave).
 */
int sim_actor_present(const struct sim *s);

/*
 * 1 while some of the bystander (bystander = yes) is inside the room and in
 * some camera's view at the last frameset; 0 otherwise or without one.
 */
int sim_bystander_present(const struct sim *s);

/* True extrinsics (world from camera) at the last frameset. 0 or -EINVAL. */
int sim_extrinsics(const struct sim *s, int camera, struct pose *out);

/* Cameras, nominal period (µs) and intrinsics of the rig. Never fail. */
int sim_ncameras(const struct sim *s);
int64_t sim_period_us(const struct sim *s);
struct intrinsics sim_intrinsics(const struct sim *s);

/*
 * Truth for tests, about the last frameset. sim_facing_deg(): yaw of the
 * actor's face relative to the direction to camera c, degrees in [0, 180]
 * (0 = faces the camera; NAN for a bad camera id).
 */
double sim_facing_deg(const struct sim *s, int camera);

/* Per-camera truth about how the virtual sensor failed at the last frameset. */
struct sim_cam_truth {
	double facing_deg;	/* as sim_facing_deg() */
	int back_facing;	/* 1: the tracker reports a mirrored skeleton */
	int failure_limb;	/* limb jumped by a tracking failure, -1 none
				   (0 left arm, 1 right arm, 2 left leg,
				   3 right leg) */
	int dropped;		/* 1: this camera dropped the frame */
	float joint_speed_mps[SKELETON_MAX_JOINTS];	/* true joint speeds */
	double view_factor;	/* jitter and failure-rate scale of this view:
				   1 + view_noise sin^2(facing) */
	int64_t sample_offset_us;	/* when it sampled the frameset, from
					   the frameset's instant (issue 17) */
	int swapped_limbs;	/* swap_rate: -1 none, 0 arms, 1 legs */
};
int sim_camera_truth(const struct sim *s, int camera,
		     struct sim_cam_truth *out);

/*
 * Noise-free surface depth (z, metres, camera frame) that camera c sees at
 * pixel (u, v) at the last frameset (at the camera's own sampling instant,
 * as its depth): a body, and then *body (if not NULL)
 * is 1 for the actor, 2 for the bystander; else the room (*body = 0); *z_m
 * = 0 when nothing is in range. 0 or -EINVAL.
 */
int sim_surface_z(const struct sim *s, int camera, float u, float v,
		  float *z_m, int *body);

/*
 * Ground truth segmentation of camera c's last frameset, for tests and
 * training: out[v * width + u] = 0 room (or nothing), 1 actor, 2
 * bystander, from the same ray casts as the depth (a pixel whose reading
 * dropped out still says what it would have shown). Needs len >= width x
 * height; re-casts the rays over the bodies' screen rectangles (about 5
 * ms per camera at 640x480, docs/simulator.md); never allocates. 0 or
 * -EINVAL.
 */
int sim_label_image(const struct sim *s, int camera, uint8_t *out,
		    size_t len);

/*
 * The depth noise model: standard deviation (m) and quantisation step (m)
 * of a reading at depth z_m with the configured depth_noise. Never fail.
 */
double sim_depth_sigma_m(const struct sim *s, double z_m);
double sim_depth_step_m(const struct sim *s, double z_m);

/*
 * Benchmark baseline: 1 renders every pixel of every camera by ray-casting
 * all body primitives and the room (no cached background, no bounding
 * rectangles). Output is statistically the same, not bit-identical.
 */
void sim_set_naive_render(struct sim *s, int on);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_SIM_H */
