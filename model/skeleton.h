/*
 * skeleton.h - joint layouts, the bone table and ideal proportions.
 *
 * The one place where joint names, joint order and bones live. Two layouts:
 * Kinect v1 (20 joints, the paper's) and Kinect v2 (25 joints). The first 20
 * joints of both are listed in the v1 order's meaning where they exist, but
 * the numeric order is each SDK's own, so always go through the tables.
 *
 * Plain C, usable from C11 and C++17. All data is static and read-only; no
 * function here allocates or fails unless stated.
 */
#ifndef MOCAP_SKELETON_H
#define MOCAP_SKELETON_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SKELETON_MAX_JOINTS 25
#define SKELETON_MAX_BONES 24
#define SKELETON_LAYOUT_V1 20
#define SKELETON_LAYOUT_V2 25

/* Tracking state, as the Kinect SDK reports it. */
enum joint_state {
	JOINT_NOT_TRACKED = 0,
	JOINT_INFERRED = 1,
	JOINT_TRACKED = 2,
};

/* Kinect v1 joint order (NUI_SKELETON_POSITION_INDEX). */
enum kinect_v1_joint {
	V1_HIP_CENTER = 0,
	V1_SPINE,
	V1_SHOULDER_CENTER,
	V1_HEAD,
	V1_SHOULDER_LEFT,
	V1_ELBOW_LEFT,
	V1_WRIST_LEFT,
	V1_HAND_LEFT,
	V1_SHOULDER_RIGHT,
	V1_ELBOW_RIGHT,
	V1_WRIST_RIGHT,
	V1_HAND_RIGHT,
	V1_HIP_LEFT,
	V1_KNEE_LEFT,
	V1_ANKLE_LEFT,
	V1_FOOT_LEFT,
	V1_HIP_RIGHT,
	V1_KNEE_RIGHT,
	V1_ANKLE_RIGHT,
	V1_FOOT_RIGHT,
};

/* Kinect v2 joint order (JointType). */
enum kinect_v2_joint {
	V2_SPINE_BASE = 0,
	V2_SPINE_MID,
	V2_NECK,
	V2_HEAD,
	V2_SHOULDER_LEFT,
	V2_ELBOW_LEFT,
	V2_WRIST_LEFT,
	V2_HAND_LEFT,
	V2_SHOULDER_RIGHT,
	V2_ELBOW_RIGHT,
	V2_WRIST_RIGHT,
	V2_HAND_RIGHT,
	V2_HIP_LEFT,
	V2_KNEE_LEFT,
	V2_ANKLE_LEFT,
	V2_FOOT_LEFT,
	V2_HIP_RIGHT,
	V2_KNEE_RIGHT,
	V2_ANKLE_RIGHT,
	V2_FOOT_RIGHT,
	V2_SPINE_SHOULDER,
	V2_HAND_TIP_LEFT,
	V2_THUMB_LEFT,
	V2_HAND_TIP_RIGHT,
	V2_THUMB_RIGHT,
};

/* A bone joins joint `parent` to joint `child`. */
struct bone {
	uint8_t parent;
	uint8_t child;
	const char *name;
};

/*
 * A layout: its joints and bones. `mirror[j]` is the joint that j becomes
 * when left and right are swapped (j itself on the mid-line). `root` is the
 * joint whose normal tells the body's facing (hip centre / spine base);
 * `head`, `neck`, `shoulder_left/right` and `hip_left/right` name the joints
 * that front-facing logic needs, whatever the layout.
 */
struct skeleton_layout {
	int njoints;
	int nbones;
	const char *const *joint_names;
	const struct bone *bones;
	const uint8_t *mirror;
	int root, spine, neck, head;
	int shoulder_left, shoulder_right;
	int hip_left, hip_right;
};

/*
 * Returns the layout for 20 (Kinect v1) or 25 (Kinect v2), or NULL for any
 * other value. The returned object is static: never free it.
 */
const struct skeleton_layout *skeleton_layout_get(int layout);

/*
 * Ideal bone lengths, metres, for an actor of `height_m`, in the layout's
 * bone order (out must hold layout->nbones floats). Proportions follow
 * common anthropometric ratios (segment length / stature). Never fails.
 */
void skeleton_ideal_bone_lengths(const struct skeleton_layout *layout,
				 float height_m, float *out);

/* Index of the joint called `name` in the layout, or -1. */
int skeleton_joint_index(const struct skeleton_layout *layout,
			 const char *name);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_SKELETON_H */
