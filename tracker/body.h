// body.h - the tracker's articulated body model: a kinematic skeleton in the
// layout's joint order (Kinect v1 or v2), its degrees of freedom with their
// limits, its shape (bone lengths, capsule radii, torso and head), forward
// kinematics with the derivative of every joint with respect to every
// degree of freedom, and the capsules the fit matches the depth against.
//
// Frames: everything is in the camera frame (model/frame.h). The body's own
// frame is x = the body's left, y = up, z = the way it faces.
//
// Internal to tracker/ (C++17, no exceptions, fixed-size storage only).
#ifndef MOCAP_TRACKER_BODY_H
#define MOCAP_TRACKER_BODY_H

#include <Eigen/Core>
#include <cstdint>

#include "model/skeleton.h"

namespace mocap {
namespace track {

using Vec3 = Eigen::Vector3f;
using Mat3 = Eigen::Matrix3f;

// Degrees of freedom. Angles in radians; a right-side angle means the same
// anatomical motion as its left-side twin (the signs are mirrored inside).
enum Dof {
  kTx = 0, kTy, kTz,                 // root (hip centre) translation, m
  kRx, kRy, kRz,                     // root rotation increments, world axes
  kLumbarFlex, kLumbarSide, kLumbarTwist,
  kNeckFlex, kNeckSide, kNeckTwist,
  kArmL,                             // 8 per arm:
  kArmR = kArmL + 8,
  kLegL = kArmR + 8,                 // 6 per leg:
  kLegR = kLegL + 6,
  kNumDof = kLegR + 6,
};
// Offsets inside an arm / a leg block.
enum ArmDof { kGirdleElev = 0, kGirdleProt, kShFlex, kShAbd, kShTwist, kElbow,
              kWristFlex, kWristDev };
enum LegDof { kHipFlex = 0, kHipAbd, kHipTwist, kKnee, kAnklePitch, kAnkleYaw };

// Points the model moves: the layout's joints, then a few virtual points
// (the torso capsules' ends and the head's centre).
enum VirtualPoint {
  kTorsoBottomL = SKELETON_MAX_JOINTS, kTorsoBottomR, kTorsoTopL, kTorsoTopR,
  kHeadCentre,
  kNumPoints,
};

// A body primitive the depth is matched against: a capsule between two
// model points (a sphere when a == b).
struct Prim {
  uint8_t a, b;     // model points
  uint8_t bone;     // layout bone for per-bone statistics, or 255 (torso)
  uint8_t part;     // Part, for visibility and colour cues
  float r;          // radius, m
};
enum Part { kPartTorso = 0, kPartHead, kPartArm, kPartLeg, kPartHand, kPartFoot };

constexpr int kMaxPrims = 32;

// Bone lengths as parameters of the fit while the shape is learned: one per
// bone, left and right tied (the body is symmetric), after the pose dofs.
constexpr int kMaxLenGroups = 16;
constexpr int kNumParams = kNumDof + kMaxLenGroups;
static_assert(kNumParams <= 64, "parameters fit a 64-bit mask");

// The body's dimensions. Estimated from the depth (tracker/shape.*), never
// read from the simulator.
struct Shape {
  float stature = 1.75f;                  // m
  float len[SKELETON_MAX_BONES] = {};     // bone lengths, layout bone order
  float rad[SKELETON_MAX_BONES] = {};     // capsule radius per bone, 0 none
  float torso_half_w = 0.065f;            // torso capsules' axes from the mid line
  float torso_r = 0.105f;
  float head_r = 0.095f;
};

// Generic human proportions for a stature (skeleton_ideal_bone_lengths and
// radii from anthropometric tables; not any particular body). Never fails.
void DefaultShape(const skeleton_layout *lay, float stature, Shape *s);

struct Pose {
  Vec3 t = Vec3::Zero();        // hip centre, camera frame
  Mat3 R = Mat3::Identity();    // body frame -> camera frame
  float q[kNumDof] = {};        // joint angles (root entries unused)
};

struct DofLimit {
  float lo, hi;
};
// Limits of each angle (root entries are +-inf). Never fails.
const DofLimit &Limit(int dof);
// Clamp every angle into its limits.
void ClampPose(Pose *p);
// Mirror hypothesis: the same silhouette seen as the body turned by 180 deg
// about `up` with left and right exchanged (the front/back ambiguity).
void FlipPose(const Pose &in, const Vec3 &up, Pose *out);

// Forward kinematics result: positions of all model points and their
// derivatives d point / d dof (zero where the dof does not move the point).
struct Kinematics {
  Vec3 p[kNumPoints];
  Vec3 d[kNumPoints][kNumParams];  // then d point / d length group
  uint64_t mask[kNumPoints];    // bit k: parameter k moves the point
  Mat3 frame_upper;             // upper torso orientation (camera frame)
  Mat3 frame_head;
};

class Body {
 public:
  void Init(const skeleton_layout *lay);
  const skeleton_layout *layout() const { return lay_; }
  // Positions of the model points and their derivatives.
  void Forward(const Pose &pose, const Shape &shape, Kinematics *k) const;
  // The primitives for a shape (radii change as the shape is learned).
  int Prims(const Shape &shape, Prim *out) const;
  // Apply an increment dx (kNumDof) to a pose: root rotation by the
  // exponential of the rotation increments, angles added, then clamped.
  static void Apply(const Pose &in, const float *dx, Pose *out);
  // Joints of the arms and legs, per side: [side][0..3] = shoulder, elbow,
  // wrist, hand / hip, knee, ankle, foot.
  int arm(int side, int k) const { return arm_[side][k]; }
  int leg(int side, int k) const { return leg_[side][k]; }
  int bone_of(int parent, int child) const;
  // Length groups: bones that share a length (left and right).
  int nlen() const { return nlen_; }
  int len_group(int bone) const { return len_group_[bone]; }
  // Add increments dl[nlen()] to the shape's bone lengths, kept within
  // 25 % of the proportions for its stature.
  void ApplyLengths(const float *dl, Shape *s) const;

 private:
  const skeleton_layout *lay_ = nullptr;
  bool v2_ = false;
  int arm_[2][4] = {}, leg_[2][4] = {};
  int top_ = 0;            // joint the shoulders hang from
  int b_pelvis_ = -1, b_spine_ = -1, b_neck_ = -1, b_head_ = -1;
  int b_sh_[2] = {}, b_ua_[2] = {}, b_fa_[2] = {}, b_hand_[2] = {};
  int b_hip_[2] = {}, b_ul_[2] = {}, b_ll_[2] = {}, b_foot_[2] = {};
  int b_tip_[2] = {-1, -1}, b_thumb_[2] = {-1, -1};
  int nlen_ = 0;
  int len_group_[SKELETON_MAX_BONES] = {};
  uint32_t anc_[kNumPoints] = {};   // bones between the root and a point
};

}  // namespace track
}  // namespace mocap

#endif  // MOCAP_TRACKER_BODY_H
