/*
 * fusion.h - the plain C face of the C++17 fusion core.
 *
 * One frameset in, one unified 360° skeleton out, by the method of Ahmed,
 * "Multi-View RGB-D Video Analysis and Fusion for 360 Degrees Unified Motion
 * Reconstruction": front-facing cameras, Eq. 1, extrinsics, normals, Eq. 2,
 * per-joint selection. The modules behind it are listed in docs/fusion.md.
 *
 * Conventions: functions return 0 or a negative errno value; no exception
 * crosses this header: every entry point catches whatever the C++ core or
 * OpenCV throws and returns -ENOMEM (std::bad_alloc, OpenCV out of memory)
 * or -EIO (cv::Exception: a cascade file that does not parse, ...; any
 * other exception), with one line saying what in the caller's err / why
 * buffer or, for calls without one, in fusion_last_error(). Nothing here
 * logs. fusion_create() allocates everything the frame loop
 * will need, and fusion_step() allocates nothing (see docs/fusion.md for the
 * one stage, face detection, whose OpenCV calls do).
 *
 * Ownership: the caller owns the fusion object and frees it with
 * fusion_destroy(). Frames passed to fusion_step() are borrowed for the call
 * only. A fusion object is used by one thread at a time.
 */
#ifndef MOCAP_FUSION_H
#define MOCAP_FUSION_H

#include <stddef.h>

#include "../model/frame.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#define FUSION_API __attribute__((visibility("default")))
#else
#define FUSION_API
#endif

#define FUSION_PATH_LEN 256
#define FUSION_ERROR_LEN 256	/* fusion_last_error()'s text, with NUL */

/* How extrinsics are obtained (the paper's dynamic extrinsic calibration). */
enum fusion_calibration {
	FUSION_CALIB_FIXED = 0,	 /* use the given extrinsics as they are */
	FUSION_CALIB_STATIC = 1, /* given or solved once, refined over time */
	FUSION_CALIB_MOVING = 2, /* solved every frameset (hand-held rigs) */
};

struct fusion_config {
	int ncameras;		/* 1..MOCAP_MAX_CAMERAS */
	int layout;		/* 20 or 25 */
	float sigma, rho;	/* D term thresholds (Eq. 1), 1.2 / 2.0 */
	float still_m;		/* displacement below which a joint is still */
	float occlusion_m;	/* O term: tolerance of joint z vs depth */
	int learn_frames;	/* frames of front cameras to learn ideal bones */
	int have_ideal_bones;	/* 1: ideal_bones given, do not learn */
	float ideal_bones[SKELETON_MAX_BONES];	/* metres, bone order */
	int face_detection;	/* 1: cascades on colour; 0: use frame hints */
	char cascade_dir[FUSION_PATH_LEN];
	int face_lookahead;	/* frames of look-ahead allowed (0 live) */
	int face_gap_max;	/* longest face gap bridged, frames */
	int calibration;	/* enum fusion_calibration */
	int reference_camera;
	int normals;		/* 1: compute the N term of Eq. 2 */
	float hysteresis;	/* score margin to switch a joint's camera */
	int blend;		/* 1: confidence-weighted blend of good cameras */
	float smoothing;	/* temporal filter strength 0..1, 0 = off */
	/* Added by the fusion issue (defaults from fusion_config_default). */
	float normal_radius_m;	/* neighbourhood ball of the plane fit */
	int face_rotate;	/* 1: a cascade budget per frameset, cameras
				   in order of need; 0: every camera */
	float blend_margin;	/* score margin of cameras blended */
	float calib_min_score;	/* Eq. 1 score a joint needs for calibration */
	int timing;		/* 1: time each stage (fusion_last_timing) */
	float face_keep_deg;	/* bridge a face gap while the root normal is
				   within this angle of the camera */
	int face_budget;	/* face_rotate: cascade runs per frameset */
	int inferred_bones;	/* 1: INFERRED joints with a TRACKED parent
				   are put at the ideal bone length */
	float coherence;	/* score margin to take a joint from its
				   parent's camera (limb coherence); 0 off */
	int relative_filter;	/* 1: smoothing filters each joint's offset
				   from its parent, not its position */
	int all_views;		/* 1: cameras not judged front join the
				   blend as side or back views (needs blend) */
	int smooth_lookahead;	/* framesets of look-ahead for the fixed-lag
				   smoother, 0 (live: off) to 8 */
	int face_arena_kb;	/* memory for the face test's OpenCV
				   allocations (fusion/arena.h), KiB; 0 =
				   none: they go to the heap */
	/* Added by issue 17 (fusion/align.h). */
	int align;		/* 1: each camera's skeleton is moved to the
				   frameset's instant from its own utime */
	float align_max_ms;	/* longest time a skeleton is moved over */
	int noise_weights;	/* 1: the blend weighs each camera by its
				   measured noise (fusion/combine.h) */
};

/* Fill *c with the paper's defaults for `ncameras` and `layout`. */
FUSION_API void fusion_config_default(struct fusion_config *c, int ncameras,
				      int layout);

/*
 * Set one [fusion] option from its configuration text. Returns 0, -ENOENT
 * for an unknown key, -EINVAL with `why` saying what was expected.
 */
FUSION_API int fusion_config_set(struct fusion_config *c, const char *key,
				 const char *value, char *why, size_t whylen);

/* Validate the whole configuration. 0 or -EINVAL with `why`. */
FUSION_API int fusion_config_check(const struct fusion_config *c, char *why,
				   size_t whylen);

/*
 * The keys whose values differ between a and b, comma-separated: into live
 * those a running fusion object takes (fusion_reconfigure: the scoring and
 * selection parameters sigma, rho, still_m, occlusion_m, face_gap_max,
 * face_keep_deg, face_rotate, face_budget, normals, normal_radius_m,
 * hysteresis, blend, blend_margin, smoothing, coherence, relative_filter,
 * all_views, inferred_bones, timing, align, align_max_ms,
 * noise_weights), into restart those that need a new
 * one (fusion_create). Either buffer may be NULL. Returns how many differ.
 */
FUSION_API int fusion_config_diff(const struct fusion_config *a,
				  const struct fusion_config *b, char *live,
				  size_t livelen, char *restart,
				  size_t restartlen);

/*
 * Create a fusion object. Returns NULL with a message in err on failure
 * (bad configuration, cascade files missing, out of memory).
 */
FUSION_API struct fusion *fusion_create(const struct fusion_config *c,
					char *err, size_t errlen);
FUSION_API void fusion_destroy(struct fusion *f); /* accepts NULL */

/*
 * Take a new configuration while running (SIGHUP): 0 when every key that
 * differs is a live one (fusion_config_diff), which applies from the next
 * fusion_step(); -EPERM with why naming the keys that need a new fusion
 * object, -EINVAL for a configuration that fails the check; f is then
 * unchanged. Allocates nothing.
 */
FUSION_API int fusion_reconfigure(struct fusion *f,
				  const struct fusion_config *c, char *why,
				  size_t whylen);

/* Give the extrinsics of a camera (world from camera). 0 or -EINVAL. */
FUSION_API int fusion_set_extrinsics(struct fusion *f, int camera,
				     const struct pose *p);

/*
 * Current extrinsics of a camera, with the RMS residual (metres) and the
 * number of joints of the last solve (0 if given). 0, or -ENOENT if unknown.
 */
FUSION_API int fusion_get_extrinsics(const struct fusion *f, int camera,
				     struct pose *out, float *residual_m,
				     int *joints_used);

/* How far a camera's calibration has come (issue 12). */
enum fusion_calib_state {
	FUSION_CALIB_UNCALIBRATED = 0,	/* no link to the reference camera:
					   its joints are not used */
	FUSION_CALIB_CONVERGING = 1,	/* linked, not yet settled: not used */
	FUSION_CALIB_CALIBRATED = 2,	/* used */
	FUSION_CALIB_DRIFTED = 3,	/* was calibrated, its skeletons no
					   longer agree (moved): solved again */
};

/* Bits of fusion_calib_report.world: how the world frame was placed. */
#define FUSION_WORLD_GIVEN 0x10		/* given / loaded extrinsics */
#define FUSION_WORLD_FLOOR_DEPTH 0x1	/* floor fitted in depth */
#define FUSION_WORLD_FLOOR_FEET 0x2	/* floor from the feet over time */
#define FUSION_WORLD_CENTRE_AXES 0x4	/* origin under the optical axes */
#define FUSION_WORLD_CENTRE_TRACK 0x8	/* origin under the actor's track */

struct fusion_calib_report {
	int state;		/* enum fusion_calib_state */
	float residual_m;	/* RMS of the joints on its link */
	int joints_used;	/* correspondences on its link */
	int frames;		/* agreeing framesets on its weakest link */
	int world;		/* FUSION_WORLD_* bits (the rig as a whole) */
	long mirrored;		/* framesets left out, mirrored (all pairs) */
	int side_on_wait;	/* framesets it was left out of calibration
				   only because its tracker skeleton saw the
				   body side-on while the body stood still,
				   since it was last calibrated (0 while
				   calibrated) */
};

/* Camera c's calibration state. 0, or -EINVAL. */
FUSION_API int fusion_calibration_report(const struct fusion *f, int camera,
					 struct fusion_calib_report *out);

/*
 * Fuse one frameset into *out. 0, -EINVAL on a malformed frameset, -ENOMEM
 * or -EIO when something threw (fusion_last_error() says what). With
 * L = face_lookahead + smooth_lookahead > 0 the output is the frameset L
 * steps back (its own frame number and utime), and the first L calls
 * return -EAGAIN (*out is then no result). -ENODATA: no calibrated camera
 * tracks anyone in this frameset (*out has every joint NOT_TRACKED, at
 * zero), or a self-calibrating rig's world frame is not placed yet
 * (fusion_calibration_report's .world is 0): nothing to publish. fusion_camera_report describes the frameset
 * processed last (its .frame): face_lookahead steps back, not L.
 */
FUSION_API int fusion_step(struct fusion *f, const struct frameset *fs,
			   struct unified_skeleton *out);

/*
 * At the end of the input (a replay's last frameset): the skeletons the
 * look-ahead still holds, one per call, oldest first, each fused with the
 * framesets after it that there are. 0 with *out, -ENODATA for one with
 * nothing to publish (as fusion_step), -ENOENT when none is left. Call
 * fusion_step no more after it.
 */
FUSION_API int fusion_drain(struct fusion *f, struct unified_skeleton *out);

/*
 * What the last failed fusion_step() (or other call without an err buffer)
 * caught, "fusion_step: OpenCV(...) ... error: ...", one printable line;
 * "" after a fusion_step() that threw nothing. Valid until the next call on
 * f; never NULL.
 */
FUSION_API const char *fusion_last_error(const struct fusion *f);

/* How a camera's skeleton was used for the frameset processed last. */
enum fusion_view {
	FUSION_VIEW_NONE = 0,	/* not used (absent, no pose, or facing away
				   without all_views) */
	FUSION_VIEW_FRONT = 1,	/* front-facing: the paper's candidates */
	FUSION_VIEW_SIDE = 2,	/* all_views: side-on, blended as it came */
	FUSION_VIEW_BACK = 3,	/* all_views: from behind, left and right
				   restored, blended */
};

/* What fusion decided about one camera in the last step. */
struct fusion_camera_report {
	int64_t frame;		/* the frameset this describes (with
				   face_lookahead, that many steps back) */
	int present;		/* the camera was in the frameset */
	int front;		/* judged front-facing */
	int face;		/* enum face_hint of the detector or hint */
	int view;		/* enum fusion_view: how it was used */
	int shift_us;		/* align: the time its skeleton was moved
				   over, frameset utime - camera utime
				   (bounded by align_max_ms); 0 not moved */
	float score[SKELETON_MAX_JOINTS];	/* Eq. 2 per joint, 0 if unused */
};

/* The function shares the struct's name; C++ warns under -Wshadow. */
#if defined(__cplusplus) && defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#endif
FUSION_API int fusion_camera_report(const struct fusion *f, int camera,
				    struct fusion_camera_report *out);
#if defined(__cplusplus) && defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

/*
 * Per-stage cost of the last fusion_step() (config key timing = 1), wall
 * and thread CPU time in microseconds. -ENODATA when timing is off.
 */
enum fusion_stage {
	FUSION_STAGE_FRONT = 0,	 /* face detection + front decision */
	FUSION_STAGE_SCORE,	 /* Eq. 1 */
	FUSION_STAGE_CALIB,	 /* dynamic extrinsic calibration */
	FUSION_STAGE_NORMALS,	 /* per-joint normals */
	FUSION_STAGE_SELECT,	 /* Eq. 2 + selection */
	FUSION_STAGE_SMOOTH,	 /* the fixed-lag smoother */
	FUSION_STAGE_TOTAL,
	FUSION_NSTAGES
};
struct fusion_timing {
	double wall_us[FUSION_NSTAGES];
	double cpu_us[FUSION_NSTAGES];
	int face_cascades;	/* cascade runs in the last step */
};
FUSION_API int fusion_last_timing(const struct fusion *f,
				  struct fusion_timing *out);

/*
 * The face test's arena (fusion/arena.h): OpenCV's allocations inside the
 * face test come from it, not the heap. -ENOENT without face detection.
 */
struct fusion_arena_stats {
	size_t bytes;		/* its capacity */
	size_t high;		/* bytes of it used so far (high water) */
	long allocs;		/* blocks it served */
	long overflows;		/* requests that did not fit: the heap's */
	long live;		/* blocks in use now */
};
FUSION_API int fusion_face_arena(const struct fusion *f,
				 struct fusion_arena_stats *out);

/*
 * Ideal bone lengths in use (metres, layout's bone order, nbones floats).
 * Returns 1 when known (given or learned), 0 while still learning.
 */
FUSION_API int fusion_ideal_bones(const struct fusion *f, float *out);

/*
 * Save the current extrinsics to a text file ("camera N" then the 9
 * row-major rotation values, the 3 translation values, residual and joints
 * per line), or load such a file (as given extrinsics). 0, or a negative
 * errno with err naming the file, line and what was expected.
 */
FUSION_API int fusion_save_calibration(const struct fusion *f,
				       const char *path, char *err,
				       size_t errlen);
FUSION_API int fusion_load_calibration(struct fusion *f, const char *path,
				       char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_FUSION_H */
