/*
 * pose.h - the unified skeleton as bone rotations (pose_t on MOCAP_POSE).
 *
 * A pose builder turns each unified skeleton into the layout's joint tree
 * (rooted at hip_center / spine_base): rest offsets from the bone lengths
 * it is given, the root's world position, a local unit quaternion per
 * joint and this frame's offsets. Conventions (docs/lcm.md, "Poses"):
 *  - rest pose: T-pose in the world frame, facing +z, the body's left +x,
 *    +y up; spine, neck and head bones +y, arms +-x, legs -y, feet +z,
 *    shoulders and hips as the Kinect places them (out and a little down).
 *  - a joint's rotation turns its children's offsets: a child c of joint
 *    p sits at P_p + G_p * offset_c, G_p the product of the rotations from
 *    the root down to p (G_root = rotation[root]).
 *  - each joint's rotation aims its "primary" child bone exactly (the
 *    spine for the root, the neck/head for the chest, the next limb bone
 *    elsewhere); its twist about that bone comes from the body: the hip
 *    line for the pelvis, the shoulder line for the spine and chest, the
 *    elbow's bend for the upper arm, the foot for the thigh; hinge joints
 *    (elbow, knee) and the hand take their parent's twist.
 *  - quaternions are (w, x, y, z), unit, and the one of q / -q nearer the
 *    previous frame's is given (no sign flips; the first frame w >= 0).
 *  - a joint not tracked keeps its offset from the last frame that had it
 *    (the rest offset before any) and its parent's rotation for it is the
 *    last one: a gap holds the last good pose, it never makes NaN.
 *
 * Plain C11. pose_builder_create() allocates the one object; nothing else
 * allocates. Ownership: the caller frees it with pose_builder_destroy().
 * One thread at a time.
 */
#ifndef MOCAP_POSE_H
#define MOCAP_POSE_H

#include <stddef.h>
#include <stdint.h>

#include "frame.h"

#ifdef __cplusplus
extern "C" {
#endif

struct body_pose {
	int64_t utime, frame;
	int layout;				/* 20 or 25 */
	int8_t parent[SKELETON_MAX_JOINTS];	/* -1 root / unused */
	float rest_offset[SKELETON_MAX_JOINTS][3];	/* metres */
	float offset[SKELETON_MAX_JOINTS][3];		/* metres */
	float root[3];				/* world, metres */
	float rotation[SKELETON_MAX_JOINTS][4];	/* local, w x y z */
	int8_t state[SKELETON_MAX_JOINTS];
};

struct pose_builder;

/* A builder for layout 20 or 25; NULL with a message in err. Bone lengths
 * start at the ideal ones of a 1.75 m actor. */
struct pose_builder *pose_builder_create(int layout, char *err,
					 size_t errlen);
void pose_builder_destroy(struct pose_builder *b); /* accepts NULL */

/* Bone lengths in metres, the layout's bone order (fusion_ideal_bones). 0,
 * or -EINVAL (a length not finite or not in (0, 2 m]: nothing changed). */
int pose_builder_set_lengths(struct pose_builder *b, const float *len);

/* Forget the previous frame (a new take, a new person). */
void pose_builder_reset(struct pose_builder *b);

/*
 * Build the pose of one unified skeleton into *out. 0; -EINVAL when u's
 * layout is not the builder's; -ENODATA when no joint of u is tracked or
 * inferred (*out then holds the last pose, with u's utime and frame, every
 * state 0). Positions not finite or beyond 10 km count as not tracked.
 * Allocates nothing.
 */
int pose_builder_step(struct pose_builder *b,
		      const struct unified_skeleton *u, struct body_pose *out);

/*
 * Forward kinematics: world positions of every joint of p into pos
 * (layout entries), with the frame's offsets (rigid = 0) or the rest
 * offsets (rigid = 1). Never fails.
 */
void pose_forward(const struct body_pose *p, int rigid,
		  float pos[SKELETON_MAX_JOINTS][3]);

/* The global rotation (w x y z) of each joint: the product from the root. */
void pose_global(const struct body_pose *p,
		 float g[SKELETON_MAX_JOINTS][4]);

/* Rotation helpers shared with the exporters. */
void quat_mul(const float a[4], const float b[4], float out[4]);
void quat_rotate(const float q[4], const float v[3], float out[3]);
/* Row-major 3x3 matrix of unit q. */
void quat_to_matrix(const float q[4], double m[9]);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_POSE_H */
