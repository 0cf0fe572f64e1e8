/*
 * skeleton.c - the joint layouts and bone tables declared in skeleton.h.
 */
#include "skeleton.h"

#include <string.h>

static const char *const kV1Names[SKELETON_LAYOUT_V1] = {
    "hip_center",     "spine",       "shoulder_center", "head",
    "shoulder_left",  "elbow_left",  "wrist_left",      "hand_left",
    "shoulder_right", "elbow_right", "wrist_right",     "hand_right",
    "hip_left",       "knee_left",   "ankle_left",      "foot_left",
    "hip_right",      "knee_right",  "ankle_right",     "foot_right",
};

// Bone order is the order of the paper's Table 1.
static const struct bone kV1Bones[19] = {
    {V1_HIP_CENTER, V1_SPINE, "pelvis"},
    {V1_SPINE, V1_SHOULDER_CENTER, "spine"},
    {V1_SHOULDER_CENTER, V1_HEAD, "head"},
    {V1_SHOULDER_CENTER, V1_SHOULDER_LEFT, "left shoulder"},
    {V1_SHOULDER_LEFT, V1_ELBOW_LEFT, "left upper arm"},
    {V1_ELBOW_LEFT, V1_WRIST_LEFT, "left forearm"},
    {V1_WRIST_LEFT, V1_HAND_LEFT, "left hand"},
    {V1_SHOULDER_CENTER, V1_SHOULDER_RIGHT, "right shoulder"},
    {V1_SHOULDER_RIGHT, V1_ELBOW_RIGHT, "right upper arm"},
    {V1_ELBOW_RIGHT, V1_WRIST_RIGHT, "right forearm"},
    {V1_WRIST_RIGHT, V1_HAND_RIGHT, "right hand"},
    {V1_HIP_CENTER, V1_HIP_LEFT, "left hip"},
    {V1_HIP_LEFT, V1_KNEE_LEFT, "left upper leg"},
    {V1_KNEE_LEFT, V1_ANKLE_LEFT, "left lower leg"},
    {V1_ANKLE_LEFT, V1_FOOT_LEFT, "left foot"},
    {V1_HIP_CENTER, V1_HIP_RIGHT, "right hip"},
    {V1_HIP_RIGHT, V1_KNEE_RIGHT, "right upper leg"},
    {V1_KNEE_RIGHT, V1_ANKLE_RIGHT, "right lower leg"},
    {V1_ANKLE_RIGHT, V1_FOOT_RIGHT, "right foot"},
};

// Segment length / stature, same order as kV1Bones (after Drillis & Contini).
static const float kV1Ratio[19] = {
    0.100f, 0.188f, 0.112f,                 // pelvis, spine, head
    0.100f, 0.186f, 0.146f, 0.054f,         // left arm
    0.100f, 0.186f, 0.146f, 0.054f,         // right arm
    0.060f, 0.245f, 0.246f, 0.070f,         // left leg
    0.060f, 0.245f, 0.246f, 0.070f,         // right leg
};

static const uint8_t kV1Mirror[SKELETON_LAYOUT_V1] = {
    V1_HIP_CENTER,  V1_SPINE,       V1_SHOULDER_CENTER, V1_HEAD,
    V1_SHOULDER_RIGHT, V1_ELBOW_RIGHT, V1_WRIST_RIGHT,  V1_HAND_RIGHT,
    V1_SHOULDER_LEFT,  V1_ELBOW_LEFT,  V1_WRIST_LEFT,   V1_HAND_LEFT,
    V1_HIP_RIGHT,   V1_KNEE_RIGHT,  V1_ANKLE_RIGHT,     V1_FOOT_RIGHT,
    V1_HIP_LEFT,    V1_KNEE_LEFT,   V1_ANKLE_LEFT,      V1_FOOT_LEFT,
};

static const char *const kV2Names[SKELETON_LAYOUT_V2] = {
    "spine_base",     "spine_mid",      "neck",           "head",
    "shoulder_left",  "elbow_left",     "wrist_left",     "hand_left",
    "shoulder_right", "elbow_right",    "wrist_right",    "hand_right",
    "hip_left",       "knee_left",      "ankle_left",     "foot_left",
    "hip_right",      "knee_right",     "ankle_right",    "foot_right",
    "spine_shoulder", "hand_tip_left",  "thumb_left",     "hand_tip_right",
    "thumb_right",
};

static const struct bone kV2Bones[24] = {
    {V2_SPINE_BASE, V2_SPINE_MID, "pelvis"},
    {V2_SPINE_MID, V2_SPINE_SHOULDER, "spine"},
    {V2_SPINE_SHOULDER, V2_NECK, "neck"},
    {V2_NECK, V2_HEAD, "head"},
    {V2_SPINE_SHOULDER, V2_SHOULDER_LEFT, "left shoulder"},
    {V2_SHOULDER_LEFT, V2_ELBOW_LEFT, "left upper arm"},
    {V2_ELBOW_LEFT, V2_WRIST_LEFT, "left forearm"},
    {V2_WRIST_LEFT, V2_HAND_LEFT, "left hand"},
    {V2_HAND_LEFT, V2_HAND_TIP_LEFT, "left hand tip"},
    {V2_WRIST_LEFT, V2_THUMB_LEFT, "left thumb"},
    {V2_SPINE_SHOULDER, V2_SHOULDER_RIGHT, "right shoulder"},
    {V2_SHOULDER_RIGHT, V2_ELBOW_RIGHT, "right upper arm"},
    {V2_ELBOW_RIGHT, V2_WRIST_RIGHT, "right forearm"},
    {V2_WRIST_RIGHT, V2_HAND_RIGHT, "right hand"},
    {V2_HAND_RIGHT, V2_HAND_TIP_RIGHT, "right hand tip"},
    {V2_WRIST_RIGHT, V2_THUMB_RIGHT, "right thumb"},
    {V2_SPINE_BASE, V2_HIP_LEFT, "left hip"},
    {V2_HIP_LEFT, V2_KNEE_LEFT, "left upper leg"},
    {V2_KNEE_LEFT, V2_ANKLE_LEFT, "left lower leg"},
    {V2_ANKLE_LEFT, V2_FOOT_LEFT, "left foot"},
    {V2_SPINE_BASE, V2_HIP_RIGHT, "right hip"},
    {V2_HIP_RIGHT, V2_KNEE_RIGHT, "right upper leg"},
    {V2_KNEE_RIGHT, V2_ANKLE_RIGHT, "right lower leg"},
    {V2_ANKLE_RIGHT, V2_FOOT_RIGHT, "right foot"},
};

static const float kV2Ratio[24] = {
    0.120f, 0.150f, 0.050f, 0.080f,                   // trunk and head
    0.100f, 0.186f, 0.146f, 0.040f, 0.050f, 0.035f,   // left arm
    0.100f, 0.186f, 0.146f, 0.040f, 0.050f, 0.035f,   // right arm
    0.060f, 0.245f, 0.246f, 0.070f,                   // left leg
    0.060f, 0.245f, 0.246f, 0.070f,                   // right leg
};

static const uint8_t kV2Mirror[SKELETON_LAYOUT_V2] = {
    V2_SPINE_BASE, V2_SPINE_MID, V2_NECK, V2_HEAD,
    V2_SHOULDER_RIGHT, V2_ELBOW_RIGHT, V2_WRIST_RIGHT, V2_HAND_RIGHT,
    V2_SHOULDER_LEFT, V2_ELBOW_LEFT, V2_WRIST_LEFT, V2_HAND_LEFT,
    V2_HIP_RIGHT, V2_KNEE_RIGHT, V2_ANKLE_RIGHT, V2_FOOT_RIGHT,
    V2_HIP_LEFT, V2_KNEE_LEFT, V2_ANKLE_LEFT, V2_FOOT_LEFT,
    V2_SPINE_SHOULDER, V2_HAND_TIP_RIGHT, V2_THUMB_RIGHT, V2_HAND_TIP_LEFT,
    V2_THUMB_LEFT,
};

static const struct skeleton_layout kV1 = {
    SKELETON_LAYOUT_V1, 19, kV1Names, kV1Bones, kV1Mirror,
    V1_HIP_CENTER, V1_SPINE, V1_SHOULDER_CENTER, V1_HEAD,
    V1_SHOULDER_LEFT, V1_SHOULDER_RIGHT, V1_HIP_LEFT, V1_HIP_RIGHT,
};

static const struct skeleton_layout kV2 = {
    SKELETON_LAYOUT_V2, 24, kV2Names, kV2Bones, kV2Mirror,
    V2_SPINE_BASE, V2_SPINE_MID, V2_NECK, V2_HEAD,
    V2_SHOULDER_LEFT, V2_SHOULDER_RIGHT, V2_HIP_LEFT, V2_HIP_RIGHT,
};

const struct skeleton_layout *skeleton_layout_get(int layout)
{
	if (layout == SKELETON_LAYOUT_V1)
		return &kV1;
	if (layout == SKELETON_LAYOUT_V2)
		return &kV2;
	return NULL;
}

void skeleton_ideal_bone_lengths(const struct skeleton_layout *layout,
				 float height_m, float *out)
{
	const float *ratio = layout->njoints == SKELETON_LAYOUT_V1 ? kV1Ratio
								   : kV2Ratio;

	for (int b = 0; b < layout->nbones; b++)
		out[b] = ratio[b] * height_m;
}

int skeleton_joint_index(const struct skeleton_layout *layout,
			 const char *name)
{
	for (int j = 0; j < layout->njoints; j++)
		if (strcmp(layout->joint_names[j], name) == 0)
			return j;
	return -1;
}
