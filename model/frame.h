/*
 * frame.h - the data that flows through mocapd: camera frames, framesets,
 * the unified skeleton, intrinsics and extrinsics.
 *
 * Frames of reference (also in docs/lcm.md):
 *  - camera frame: the Kinect SDK's skeleton space. Right-handed, metres,
 *    origin at the depth sensor, +z along the optical axis into the scene,
 *    +y up, +x to the sensor's left (so +x appears on the image's left).
 *  - world frame: right-handed, metres, +y up, origin on the floor at the
 *    rig's centre. p_world = R * p_camera + t (struct pose).
 *
 * Plain C for C11 and C++17. Nothing here allocates. Buffers inside a
 * camera_frame are owned by whoever filled the frame (the source, or the
 * loop's pre-allocated pool) and stay valid until that owner refills it.
 */
#ifndef MOCAP_FRAME_H
#define MOCAP_FRAME_H

#include <stdint.h>

#include "skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MOCAP_MAX_CAMERAS 8
/* The largest depth and colour images: Kinect v1 640x480, Kinect v2 depth
 * 512x424, Azure Kinect NFOV 640x576, WFOV binned 512x512, up to 1024x1024
 * (Azure WFOV unbinned). Every frame buffer is allocated once, at start-up,
 * at this size. */
#define MOCAP_MAX_WIDTH 1024
#define MOCAP_MAX_HEIGHT 1024

/* Pinhole intrinsics of a depth image registered to its colour image. */
struct intrinsics {
	float fx, fy;	/* focal lengths, pixels */
	float cx, cy;	/* principal point, pixels */
	int width, height;
};

/* A rigid transform, world from camera: p_w = r * p_c + t. Row-major r. */
struct pose {
	double r[9];
	double t[3];
};

struct joint_sample {
	float pos[3];	/* metres, in the frame the skeleton is expressed in */
	int8_t state;	/* enum joint_state */
	float conf;	/* 0..1, how sure the tracker is (0: it did not say) */
};

/*
 * Whose left and right a camera skeleton's joints are named by.
 * SKELETON_SENSOR: the Kinect SDK's way: the tracker always fits a frontal
 * body, so seen from behind the body's left is reported as its right (and
 * the joints sit on the back surface). SKELETON_BODY: the body's own left
 * and right whichever way it faces the camera (mocapd's tracker, truth).
 */
enum skeleton_convention {
	SKELETON_SENSOR = 0,
	SKELETON_BODY = 1,
};

/*
 * A skeleton. layout 0 means "no skeleton" (a depth-only camera: a Kinect
 * on Linux before the tracker ran); then no joint is valid. `confidence` is
 * the tracker's overall fit quality 0..1 (1 for sensors that do not say).
 */
struct skeleton {
	int layout;	/* 0 (none), 20 or 25: number of valid joints */
	int8_t convention;	/* enum skeleton_convention */
	float confidence;
	struct joint_sample joint[SKELETON_MAX_JOINTS];
};

/* Face decision carried by a frame (from a capture node or the detector). */
enum face_hint {
	FACE_UNKNOWN = -1,
	FACE_NONE = 0,
	FACE_FRONTAL = 1,
	FACE_PROFILE = 2,
};

/*
 * One sensor's view of one instant. `depth` holds width*height samples in
 * millimetres (0 = no reading), `colour` width*height*3 bytes RGB8, both
 * registered to the same intrinsics; either may be NULL for skeleton-only
 * sources. The pointers are borrowed: see the header comment for lifetime.
 */
struct camera_frame {
	int64_t utime;		/* capture time, µs since the Unix epoch */
	int64_t sequence;	/* the sensor's own frame counter */
	int camera;		/* 0..MOCAP_MAX_CAMERAS-1 */
	struct intrinsics k;
	struct skeleton skel;	/* camera frame, metres */
	int8_t face;		/* enum face_hint */
	const uint16_t *depth;
	const uint8_t *colour;
};

/* The camera frames that belong to one instant. */
struct frameset {
	int64_t utime;		/* capture time of the frameset, µs */
	int64_t frame;		/* +1 per frameset */
	int ncameras;		/* cameras in the rig */
	uint8_t present[MOCAP_MAX_CAMERAS];	/* 1 if cam[i] is filled */
	struct camera_frame cam[MOCAP_MAX_CAMERAS];
};

struct unified_joint {
	float pos[3];	/* world frame, metres */
	int8_t state;	/* enum joint_state of the chosen sample */
	float score;	/* final confidence, Eq. 2 (0 if none) */
	int8_t camera;	/* source camera, -1 if none */
};

/* The fused 360° skeleton of one frameset, in the world frame. */
struct unified_skeleton {
	int64_t utime;
	int64_t frame;
	int layout;
	struct unified_joint joint[SKELETON_MAX_JOINTS];
};

/* Apply a pose: out = r * in + t. out may alias in. Never fails. */
static inline void pose_apply(const struct pose *p, const float in[3],
			      float out[3])
{
	double x = in[0], y = in[1], z = in[2];

	out[0] = (float)(p->r[0] * x + p->r[1] * y + p->r[2] * z + p->t[0]);
	out[1] = (float)(p->r[3] * x + p->r[4] * y + p->r[5] * z + p->t[1]);
	out[2] = (float)(p->r[6] * x + p->r[7] * y + p->r[8] * z + p->t[2]);
}

/* Inverse pose: out = r^T * (in - t). out may alias in. Never fails. */
static inline void pose_apply_inverse(const struct pose *p, const float in[3],
				      float out[3])
{
	double x = in[0] - p->t[0], y = in[1] - p->t[1], z = in[2] - p->t[2];

	out[0] = (float)(p->r[0] * x + p->r[3] * y + p->r[6] * z);
	out[1] = (float)(p->r[1] * x + p->r[4] * y + p->r[7] * z);
	out[2] = (float)(p->r[2] * x + p->r[5] * y + p->r[8] * z);
}

/*
 * Project a camera-frame point to pixel coordinates (u right, v down).
 * Returns 0, or -1 if the point is not in front of the camera.
 */
static inline int camera_project(const struct intrinsics *k, const float p[3],
				 float *u, float *v)
{
	if (!(p[2] > 1e-6f))
		return -1;
	*u = k->cx - k->fx * p[0] / p[2];
	*v = k->cy - k->fy * p[1] / p[2];
	return 0;
}

/* Back-project pixel (u, v) at depth z metres into the camera frame. */
static inline void camera_unproject(const struct intrinsics *k, float u,
				    float v, float z, float out[3])
{
	out[0] = (k->cx - u) * z / k->fx;
	out[1] = (k->cy - v) * z / k->fy;
	out[2] = z;
}

/* Kinect v1 (640x480) intrinsics scaled to width x height. Never fails. */
static inline struct intrinsics kinect_v1_intrinsics(int width, int height)
{
	struct intrinsics k;

	k.fx = 525.0f * (float)width / 640.0f;
	k.fy = 525.0f * (float)height / 480.0f;
	k.cx = ((float)width - 1.0f) * 0.5f;
	k.cy = ((float)height - 1.0f) * 0.5f;
	k.width = width;
	k.height = height;
	return k;
}

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_FRAME_H */
