// body.cpp - see body.h.
//
// Every degree of freedom is a translation of the root or a rotation about
// an axis through a pivot, both known in the camera frame once the chain
// above it is placed; so d point / d dof = axis x (point - pivot) for every
// point the rotation carries (the classic articulated-ICP Jacobian, e.g.
// Ganapathi et al. 2012), computed exactly during forward kinematics.
#include "body.h"

#include <Eigen/Geometry>
#include <cmath>
#include <algorithm>
#include <cstring>

namespace mocap {
namespace track {
namespace {

constexpr float kInf = 1e9f;

Mat3 Rx(float a) {
  Mat3 m;
  const float c = std::cos(a), s = std::sin(a);
  m << 1, 0, 0, 0, c, -s, 0, s, c;
  return m;
}
Mat3 Ry(float a) {
  Mat3 m;
  const float c = std::cos(a), s = std::sin(a);
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}
Mat3 Rz(float a) {
  Mat3 m;
  const float c = std::cos(a), s = std::sin(a);
  m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

// Limits; the order is that of enum Dof.
DofLimit MakeLimit(int dof) {
  if (dof < kLumbarFlex) return {-kInf, kInf};
  switch (dof) {
    case kLumbarFlex: return {-0.4f, 1.4f};
    case kLumbarSide: return {-0.5f, 0.5f};
    case kLumbarTwist: return {-0.7f, 0.7f};
    case kNeckFlex: return {-0.7f, 0.9f};
    case kNeckSide: return {-0.6f, 0.6f};
    case kNeckTwist: return {-1.2f, 1.2f};
    default: break;
  }
  if (dof < kLegL) {
    switch ((dof - kArmL) % 8) {
      case kGirdleElev: return {-0.2f, 0.5f};
      case kGirdleProt: return {-0.3f, 0.3f};
      case kShFlex: return {-1.0f, 3.1f};
      case kShAbd: return {-0.5f, 3.0f};
      case kShTwist: return {-1.5f, 1.5f};
      case kElbow: return {0.0f, 2.6f};
      case kWristFlex: return {-1.0f, 1.0f};
      default: return {-0.5f, 0.5f};  // wrist deviation
    }
  }
  switch ((dof - kLegL) % 6) {
    case kHipFlex: return {-0.6f, 2.4f};
    case kHipAbd: return {-0.5f, 1.0f};
    case kHipTwist: return {-0.8f, 0.8f};
    case kKnee: return {0.0f, 2.6f};
    case kAnklePitch: return {-0.8f, 0.8f};
    default: return {-0.5f, 0.5f};  // ankle yaw
  }
}

struct LimitTable {
  DofLimit l[kNumDof];
  LimitTable() {
    for (int i = 0; i < kNumDof; i++) l[i] = MakeLimit(i);
  }
};
const LimitTable kLimits;

// The rest angle of the foot from the shin: forward and down, 65.7 degrees
// from the leg's line (a foot flat on the floor under a straight leg).
constexpr float kFootRest = 1.147f;

// The kinematic chain being placed: a rotation and the dofs that move it.
struct Rec {
  int8_t dof;
  bool rot;
  Vec3 axis;
  Vec3 pivot;
};
struct Chain {
  Mat3 R;
  int n = 0;
  Rec rec[kNumDof];
  void Add(int dof, const Vec3 &axis, const Vec3 &pivot) {
    rec[n].dof = static_cast<int8_t>(dof);
    rec[n].rot = true;
    rec[n].axis = axis;
    rec[n].pivot = pivot;
    n++;
  }
};

// Place model point `i` at x, carried by chain c.
void Place(Kinematics *k, int i, const Vec3 &x, const Chain &c) {
  k->p[i] = x;
  k->mask[i] = 0;
  for (int r = 0; r < c.n; r++) {
    const Rec &e = c.rec[r];
    k->d[i][e.dof] = e.rot ? Vec3(e.axis.cross(x - e.pivot)) : e.axis;
    k->mask[i] |= 1ull << e.dof;
  }
}

}  // namespace

const DofLimit &Limit(int dof) { return kLimits.l[dof]; }

void ClampPose(Pose *p) {
  for (int i = kLumbarFlex; i < kNumDof; i++) {
    const DofLimit &l = kLimits.l[i];
    p->q[i] = p->q[i] < l.lo ? l.lo : p->q[i] > l.hi ? l.hi : p->q[i];
  }
  // Keep R a rotation despite the float increments.
  Eigen::JacobiSVD<Mat3> svd(p->R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  p->R = svd.matrixU() * svd.matrixV().transpose();
}

void FlipPose(const Pose &in, const Vec3 &up, Pose *out) {
  // A rotation by pi about the body's own up: x and z of the body frame
  // change sign, so the left limbs become the right ones. Conjugating each
  // joint's rotation by it gives the angles below (body.h).
  (void)up;
  *out = in;
  out->R = in.R * Ry(static_cast<float>(M_PI));
  out->q[kLumbarFlex] = -in.q[kLumbarFlex];
  out->q[kLumbarSide] = -in.q[kLumbarSide];
  out->q[kNeckFlex] = -in.q[kNeckFlex];
  out->q[kNeckSide] = -in.q[kNeckSide];
  for (int sd = 0; sd < 2; sd++) {
    const int a = kArmL + 8 * sd, b = kArmL + 8 * (1 - sd);
    out->q[a + kGirdleElev] = in.q[b + kGirdleElev];
    out->q[a + kGirdleProt] = -in.q[b + kGirdleProt];
    out->q[a + kShFlex] = -in.q[b + kShFlex];
    out->q[a + kShAbd] = in.q[b + kShAbd];
    out->q[a + kShTwist] = -in.q[b + kShTwist];
    out->q[a + kElbow] = -in.q[b + kElbow];
    out->q[a + kWristFlex] = -in.q[b + kWristFlex];
    out->q[a + kWristDev] = in.q[b + kWristDev];
    const int g = kLegL + 6 * sd, h = kLegL + 6 * (1 - sd);
    out->q[g + kHipFlex] = -in.q[h + kHipFlex];
    out->q[g + kHipAbd] = in.q[h + kHipAbd];
    out->q[g + kHipTwist] = -in.q[h + kHipTwist];
    out->q[g + kKnee] = -in.q[h + kKnee];
    out->q[g + kAnklePitch] = -2 * kFootRest - in.q[h + kAnklePitch];
    out->q[g + kAnkleYaw] = -in.q[h + kAnkleYaw];
  }
  ClampPose(out);
}

void DefaultShape(const skeleton_layout *lay, float stature, Shape *s) {
  const float k = stature / 1.75f;
  *s = Shape();
  s->stature = stature;
  skeleton_ideal_bone_lengths(lay, stature, s->len);
  // Radii of an average adult (limb girths / 2 pi), scaled by stature;
  // refined from the depth once the person is tracked (tracker.cpp).
  for (int b = 0; b < lay->nbones; b++) {
    const char *n = lay->bones[b].name;
    float r = 0;
    if (std::strstr(n, "shoulder")) r = 0.05f;
    else if (std::strstr(n, "upper arm")) r = 0.048f;
    else if (std::strstr(n, "forearm")) r = 0.04f;
    else if (std::strstr(n, "hand tip")) r = 0.02f;
    else if (std::strstr(n, "thumb")) r = 0.015f;
    else if (std::strstr(n, "hand")) r = 0.035f;
    else if (std::strstr(n, "neck") || !std::strcmp(n, "head")) r = 0.05f;
    else if (std::strstr(n, "hip")) r = 0.08f;
    else if (std::strstr(n, "upper leg")) r = 0.075f;
    else if (std::strstr(n, "lower leg")) r = 0.053f;
    else if (std::strstr(n, "foot")) r = 0.042f;
    s->rad[b] = r * k;
  }
  s->torso_half_w = 0.07f * k;
  s->torso_r = 0.11f * k;
  s->head_r = 0.095f * k;
}

int Body::bone_of(int parent, int child) const {
  for (int b = 0; b < lay_->nbones; b++)
    if (lay_->bones[b].parent == parent && lay_->bones[b].child == child)
      return b;
  return -1;
}

void Body::Init(const skeleton_layout *lay) {
  lay_ = lay;
  v2_ = lay->njoints == SKELETON_LAYOUT_V2;
  // v1 and v2 share the limb joint numbers 4..19 (model/skeleton.h).
  for (int sd = 0; sd < 2; sd++)
    for (int k = 0; k < 4; k++) {
      arm_[sd][k] = 4 + 4 * sd + k;
      leg_[sd][k] = 12 + 4 * sd + k;
    }
  top_ = v2_ ? static_cast<int>(V2_SPINE_SHOULDER)
             : static_cast<int>(V1_SHOULDER_CENTER);
  if (v2_) {
    b_pelvis_ = bone_of(V2_SPINE_BASE, V2_SPINE_MID);
    b_spine_ = bone_of(V2_SPINE_MID, V2_SPINE_SHOULDER);
    b_neck_ = bone_of(V2_SPINE_SHOULDER, V2_NECK);
    b_head_ = bone_of(V2_NECK, V2_HEAD);
  } else {
    b_pelvis_ = bone_of(V1_HIP_CENTER, V1_SPINE);
    b_spine_ = bone_of(V1_SPINE, V1_SHOULDER_CENTER);
    b_head_ = bone_of(V1_SHOULDER_CENTER, V1_HEAD);
  }
  // Length groups: a bone and its mirror image share one.
  nlen_ = 0;
  for (int b = 0; b < lay->nbones; b++) {
    const char *n = lay->bones[b].name;
    const char *base = !std::strncmp(n, "left ", 5) ? n + 5
                       : !std::strncmp(n, "right ", 6) ? n + 6 : n;
    len_group_[b] = -1;
    for (int o = 0; o < b && len_group_[b] < 0; o++) {
      const char *m = lay->bones[o].name;
      const char *mb = !std::strncmp(m, "left ", 5) ? m + 5
                       : !std::strncmp(m, "right ", 6) ? m + 6 : m;
      if (!std::strcmp(base, mb)) len_group_[b] = len_group_[o];
    }
    if (len_group_[b] < 0 && nlen_ < kMaxLenGroups) len_group_[b] = nlen_++;
  }
  // Bones from the root to each point (a point moves along every one of
  // them when that bone grows).
  for (int i = 0; i < kNumPoints; i++) anc_[i] = 0;
  for (int j = 0; j < lay->njoints; j++) {
    int c = j;
    for (int guard = 0; guard < SKELETON_MAX_JOINTS && c != lay->root; guard++) {
      int pb = -1;
      for (int b = 0; b < lay->nbones; b++)
        if (lay->bones[b].child == c) pb = b;
      if (pb < 0) break;
      anc_[j] |= 1u << pb;
      c = lay->bones[pb].parent;
    }
  }
  anc_[kTorsoTopL] = anc_[kTorsoTopR] = anc_[top_];
  anc_[kHeadCentre] = anc_[lay->head];
  for (int sd = 0; sd < 2; sd++) {
    b_sh_[sd] = bone_of(top_, arm_[sd][0]);
    b_ua_[sd] = bone_of(arm_[sd][0], arm_[sd][1]);
    b_fa_[sd] = bone_of(arm_[sd][1], arm_[sd][2]);
    b_hand_[sd] = bone_of(arm_[sd][2], arm_[sd][3]);
    b_hip_[sd] = bone_of(lay->root, leg_[sd][0]);
    b_ul_[sd] = bone_of(leg_[sd][0], leg_[sd][1]);
    b_ll_[sd] = bone_of(leg_[sd][1], leg_[sd][2]);
    b_foot_[sd] = bone_of(leg_[sd][2], leg_[sd][3]);
    if (v2_) {
      const int tip = sd ? V2_HAND_TIP_RIGHT : V2_HAND_TIP_LEFT;
      const int th = sd ? V2_THUMB_RIGHT : V2_THUMB_LEFT;
      b_tip_[sd] = bone_of(arm_[sd][3], tip);
      b_thumb_[sd] = bone_of(arm_[sd][2], th);
    }
  }
}

void Body::Forward(const Pose &pose, const Shape &shape, Kinematics *k) const {
  const float *q = pose.q;
  const float s = shape.stature / 1.75f;
  const Vec3 ex(1, 0, 0), ey(0, 1, 0), ez(0, 0, 1), down(0, -1, 0);
  const float *L = shape.len;

  std::memset(static_cast<void *>(k->d), 0, sizeof(k->d));
  for (int i = 0; i < kNumPoints; i++) k->mask[i] = 0;
  // Root: translation and rotation about the camera axes at the hip centre.
  Chain pel;
  pel.R = pose.R;
  for (int i = 0; i < 3; i++) {
    pel.rec[pel.n].dof = static_cast<int8_t>(kTx + i);
    pel.rec[pel.n].rot = false;
    pel.rec[pel.n].axis = Vec3::Unit(i);
    pel.rec[pel.n].pivot = pose.t;
    pel.n++;
  }
  for (int i = 0; i < 3; i++) pel.Add(kRx + i, Vec3::Unit(i), pose.t);
  const Vec3 root = pose.t;
  Place(k, lay_->root, root, pel);

  // Upper body: the lumbar rotation at the hip centre (forward lean first).
  Chain up = pel;
  {
    Mat3 A = pel.R;
    up.Add(kLumbarFlex, A * ex, root);
    A = A * Rx(q[kLumbarFlex]);
    up.Add(kLumbarSide, A * ez, root);
    A = A * Rz(q[kLumbarSide]);
    up.Add(kLumbarTwist, A * ey, root);
    up.R = A * Ry(q[kLumbarTwist]);
  }
  k->frame_upper = up.R;
  const Vec3 uy = up.R * ey;
  Vec3 top;
  if (v2_) {
    const Vec3 mid = root + L[b_pelvis_] * uy;
    Place(k, V2_SPINE_MID, mid, up);
    top = mid + L[b_spine_] * uy;
    Place(k, V2_SPINE_SHOULDER, top, up);
  } else {
    const Vec3 sp = root + L[b_pelvis_] * uy;
    Place(k, V1_SPINE, sp, up);
    top = sp + L[b_spine_] * uy;
    Place(k, V1_SHOULDER_CENTER, top, up);
  }
  // Head and neck: a rotation where the neck leaves the torso.
  Chain hd = up;
  {
    Mat3 A = up.R;
    hd.Add(kNeckFlex, A * ex, top);
    A = A * Rx(q[kNeckFlex]);
    hd.Add(kNeckSide, A * ez, top);
    A = A * Rz(q[kNeckSide]);
    hd.Add(kNeckTwist, A * ey, top);
    hd.R = A * Ry(q[kNeckTwist]);
  }
  k->frame_head = hd.R;
  const Vec3 hy = hd.R * ey;
  Vec3 head;
  if (v2_) {
    const Vec3 neck = top + L[b_neck_] * hy;
    Place(k, V2_NECK, neck, hd);
    head = neck + L[b_head_] * hy;
    Place(k, V2_HEAD, head, hd);
  } else {
    head = top + L[b_head_] * hy;
    Place(k, V1_HEAD, head, hd);
  }
  Place(k, kHeadCentre, head + 0.01f * s * hy, hd);

  // Torso capsules: from the pelvis to below the shoulders, either side of
  // the mid line.
  for (int sd = 0; sd < 2; sd++) {
    const float sg = sd ? -1.0f : 1.0f;
    const float w = shape.torso_half_w;
    Place(k, kTorsoBottomL + sd,
          root + pel.R * Vec3(sg * w, -0.03f * s, 0), pel);
    Place(k, kTorsoTopL + sd,
          top - 0.06f * s * uy + up.R * Vec3(sg * w, 0, 0), up);
  }

  for (int sd = 0; sd < 2; sd++) {
    const float sg = sd ? -1.0f : 1.0f;
    const int a0 = kArmL + 8 * sd;
    // Shoulder girdle: elevation and protraction of the shoulder.
    Chain g = up;
    Mat3 A = up.R;
    g.Add(a0 + kGirdleElev, sg * (A * ez), top);
    A = A * Rz(sg * q[a0 + kGirdleElev]);
    g.Add(a0 + kGirdleProt, -sg * (A * ey), top);
    A = A * Ry(-sg * q[a0 + kGirdleProt]);
    g.R = A;
    const Vec3 sh = top + L[b_sh_[sd]] * (A * Vec3(sg * 0.966f, -0.259f, 0));
    Place(k, arm_[sd][0], sh, g);
    // Upper arm: abduction, flexion (forward), twist.
    Chain ua = g;
    ua.Add(a0 + kShAbd, sg * (A * ez), sh);
    A = A * Rz(sg * q[a0 + kShAbd]);
    ua.Add(a0 + kShFlex, -(A * ex), sh);
    A = A * Rx(-q[a0 + kShFlex]);
    ua.Add(a0 + kShTwist, sg * (A * ey), sh);
    A = A * Ry(sg * q[a0 + kShTwist]);
    ua.R = A;
    const Vec3 el = sh + L[b_ua_[sd]] * (A * down);
    Place(k, arm_[sd][1], el, ua);
    // Forearm: the elbow bends it forward.
    Chain fa = ua;
    fa.Add(a0 + kElbow, -(A * ex), el);
    A = A * Rx(-q[a0 + kElbow]);
    fa.R = A;
    const Vec3 wr = el + L[b_fa_[sd]] * (A * down);
    Place(k, arm_[sd][2], wr, fa);
    const Mat3 Afa = A;
    // Hand.
    Chain hn = fa;
    hn.Add(a0 + kWristFlex, -(A * ex), wr);
    A = A * Rx(-q[a0 + kWristFlex]);
    hn.Add(a0 + kWristDev, sg * (A * ez), wr);
    A = A * Rz(sg * q[a0 + kWristDev]);
    hn.R = A;
    const Vec3 hand = wr + L[b_hand_[sd]] * (A * down);
    Place(k, arm_[sd][3], hand, hn);
    if (v2_) {
      const int tip = sd ? V2_HAND_TIP_RIGHT : V2_HAND_TIP_LEFT;
      const int th = sd ? V2_THUMB_RIGHT : V2_THUMB_LEFT;
      Place(k, tip, hand + L[b_tip_[sd]] * (A * down), hn);
      const Vec3 td = Vec3(-sg * 0.7f, -1.0f, 0.3f).normalized();
      Place(k, th, wr + L[b_thumb_[sd]] * (Afa * td), fa);
    }

    // Leg.
    const int l0 = kLegL + 6 * sd;
    const Vec3 hip = root + L[b_hip_[sd]] * (pel.R * Vec3(sg * 0.94f, -0.342f, 0));
    Place(k, leg_[sd][0], hip, pel);
    Chain th = pel;
    A = pel.R;
    th.Add(l0 + kHipAbd, sg * (A * ez), hip);
    A = A * Rz(sg * q[l0 + kHipAbd]);
    th.Add(l0 + kHipFlex, -(A * ex), hip);
    A = A * Rx(-q[l0 + kHipFlex]);
    th.Add(l0 + kHipTwist, sg * (A * ey), hip);
    A = A * Ry(sg * q[l0 + kHipTwist]);
    th.R = A;
    const Vec3 kn = hip + L[b_ul_[sd]] * (A * down);
    Place(k, leg_[sd][1], kn, th);
    Chain sh2 = th;
    sh2.Add(l0 + kKnee, A * ex, kn);
    A = A * Rx(q[l0 + kKnee]);
    sh2.R = A;
    const Vec3 an = kn + L[b_ll_[sd]] * (A * down);
    Place(k, leg_[sd][2], an, sh2);
    Chain ft = sh2;
    ft.Add(l0 + kAnkleYaw, sg * (A * ey), an);
    A = A * Ry(sg * q[l0 + kAnkleYaw]);
    ft.Add(l0 + kAnklePitch, -(A * ex), an);
    A = A * Rx(-(kFootRest + q[l0 + kAnklePitch]));
    ft.R = A;
    Place(k, leg_[sd][3], an + L[b_foot_[sd]] * (A * down), ft);
  }
  // d point / d length: the bone's direction, for every bone on the way.
  Vec3 dir[SKELETON_MAX_BONES];
  for (int b = 0; b < lay_->nbones; b++) {
    const Vec3 v = k->p[lay_->bones[b].child] - k->p[lay_->bones[b].parent];
    const float n = v.norm();
    dir[b] = n > 1e-9f ? Vec3(v / n) : Vec3::Zero();
  }
  for (int i = 0; i < kNumPoints; i++) {
    if (i >= lay_->njoints && i < SKELETON_MAX_JOINTS) continue;
    for (uint32_t m = anc_[i]; m; m &= m - 1) {
      const int b = __builtin_ctz(m);
      const int g = len_group_[b];
      if (g < 0) continue;
      k->d[i][kNumDof + g] += dir[b];
      k->mask[i] |= 1ull << (kNumDof + g);
    }
  }
}

void Body::ApplyLengths(const float *dl, Shape *s) const {
  float ref[SKELETON_MAX_BONES];
  skeleton_ideal_bone_lengths(lay_, s->stature, ref);
  for (int b = 0; b < lay_->nbones; b++) {
    const int g = len_group_[b];
    if (g < 0) continue;
    float l = s->len[b] + dl[g];
    l = std::max(0.75f * ref[b], std::min(1.25f * ref[b], l));
    s->len[b] = l;
  }
}

int Body::Prims(const Shape &shape, Prim *out) const {
  int n = 0;
  for (int b = 0; b < lay_->nbones && n < kMaxPrims - 3; b++) {
    if (shape.rad[b] <= 0) continue;
    const char *nm = lay_->bones[b].name;
    Prim &p = out[n++];
    p.a = lay_->bones[b].parent;
    p.b = lay_->bones[b].child;
    p.bone = static_cast<uint8_t>(b);
    p.r = shape.rad[b];
    if (std::strstr(nm, "hand") || std::strstr(nm, "thumb"))
      p.part = kPartHand;
    else if (std::strstr(nm, "foot"))
      p.part = kPartFoot;
    else if (std::strstr(nm, "arm"))
      p.part = kPartArm;
    else if (std::strstr(nm, "leg"))
      p.part = kPartLeg;
    else if (std::strstr(nm, "neck") || !std::strcmp(nm, "head"))
      p.part = kPartHead;
    else
      p.part = kPartTorso;
  }
  for (int sd = 0; sd < 2; sd++) {
    Prim &p = out[n++];
    p.a = static_cast<uint8_t>(kTorsoBottomL + sd);
    p.b = static_cast<uint8_t>(kTorsoTopL + sd);
    p.bone = 255;
    p.part = kPartTorso;
    p.r = shape.torso_r;
  }
  Prim &h = out[n++];
  h.a = h.b = kHeadCentre;
  h.bone = 255;
  h.part = kPartHead;
  h.r = shape.head_r;
  return n;
}

void Body::Apply(const Pose &in, const float *dx, Pose *out) {
  *out = in;
  out->t += Vec3(dx[kTx], dx[kTy], dx[kTz]);
  const Vec3 w(dx[kRx], dx[kRy], dx[kRz]);
  const float a = w.norm();
  if (a > 1e-9f) {
    const Mat3 dR = Eigen::AngleAxisf(a, w / a).toRotationMatrix();
    out->R = dR * in.R;
  }
  for (int i = kLumbarFlex; i < kNumDof; i++) out->q[i] += dx[i];
  ClampPose(out);
}

}  // namespace track
}  // namespace mocap
