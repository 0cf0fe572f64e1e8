// bones.cpp - see bones.h.
#include "bones.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace mocap {

using Eigen::Vector3f;

BoneLearner::~BoneLearner() { std::free(learn_); }

bool BoneLearner::Init(const skeleton_layout *lay, const fusion_config &c) {
  lay_ = lay;
  ncameras_ = c.ncameras;
  learn_frames_ = c.learn_frames;
  given_ = c.have_ideal_bones != 0;
  known_ = given_;
  if (known_) std::memcpy(ideal_, c.ideal_bones, sizeof(ideal_));
  // Room for the first estimate (learn_frames framesets of every camera)
  // and for its refinement up to kLearnRefine samples per bone.
  cap_ = std::max(c.learn_frames * c.ncameras, kLearnRefine);
  std::free(learn_);
  learn_ = static_cast<float *>(std::calloc(
      static_cast<size_t>(cap_) * (SKELETON_MAX_BONES + 2), sizeof(float)));
  for (int b = 0; b < lay->nbones; b++) {
    const int mp = lay->mirror[lay->bones[b].parent];
    const int mc = lay->mirror[lay->bones[b].child];
    mirror_[b] = b;
    for (int b2 = 0; b2 < lay->nbones; b2++)
      if (lay->bones[b2].parent == mp && lay->bones[b2].child == mc)
        mirror_[b] = b2;
  }
  return learn_ != nullptr;
}

// The median of bone b's samples pooled with those of its mirror bone (the
// other side's), written to both; the pool's size goes to used_ of both.
// Copies into the scratch rows: no allocation.
void BoneLearner::Median(int b, float fallback) {
  const int m = mirror_[b];
  float *tmp = learn_ + static_cast<size_t>(SKELETON_MAX_BONES) * cap_;
  int n = n_[b];
  std::memcpy(tmp, learn_ + static_cast<size_t>(b) * cap_, sizeof(float) * n);
  if (m != b) {
    std::memcpy(tmp + n, learn_ + static_cast<size_t>(m) * cap_,
                sizeof(float) * n_[m]);
    n += n_[m];
  }
  float v = fallback;
  if (n > 0) {
    std::nth_element(tmp, tmp + n / 2, tmp + n);
    v = tmp[n / 2];
  }
  ideal_[b] = ideal_[m] = v;
  used_[b] = used_[m] = n;
}

void BoneLearner::Learn(const frameset *fs, const uint8_t *front) {
  if (given_) return;
  const int nb = lay_->nbones;
  bool any = false;
  for (int c = 0; c < ncameras_; c++) {
    if (!front[c]) continue;
    any = true;
    const skeleton &s = fs->cam[c].skel;
    for (int b = 0; b < nb; b++) {
      int pa = lay_->bones[b].parent, ch = lay_->bones[b].child;
      if (s.joint[pa].state != JOINT_TRACKED || s.joint[ch].state != JOINT_TRACKED)
        continue;
      if (n_[b] >= cap_) continue;
      float dx = s.joint[pa].pos[0] - s.joint[ch].pos[0];
      float dy = s.joint[pa].pos[1] - s.joint[ch].pos[1];
      float dz = s.joint[pa].pos[2] - s.joint[ch].pos[2];
      learn_[b * cap_ + n_[b]++] = std::sqrt(dx * dx + dy * dy + dz * dz);
    }
  }
  if (known_) {
    const int next = next_;
    next_ = (next + 1) % nb;
    for (int b = 0; b < nb; b++) {
      const int m = mirror_[b];
      if (m < b) continue;  // a pair is handled at its first bone
      const int n = n_[b] + (m != b ? n_[m] : 0);
      if (n <= used_[b]) continue;
      if (b != next && m != next && used_[b] >= learn_frames_) continue;
      Median(b, ideal_[b]);
    }
    return;
  }
  if (!any) return;
  if (++seen_ < learn_frames_) return;
  // The median resists the tracking failures of the first frames.
  float fallback[SKELETON_MAX_BONES];
  skeleton_ideal_bone_lengths(lay_, 1.75f, fallback);
  for (int b = 0; b < nb; b++)
    if (mirror_[b] >= b) Median(b, fallback[b]);
  known_ = true;
  next_ = 0;
}

void PlaceInferred(const skeleton_layout *lay, const float *ideal,
                   unified_skeleton *out) {
  const int nj = out->layout;
  // anchored[j]: j is TRACKED, or INFERRED and already put at its length
  // from an anchored parent (a chain of inferred joints follows it).
  uint8_t anchored[SKELETON_MAX_JOINTS] = {};
  for (int j = 0; j < nj; j++) anchored[j] = out->joint[j].state == JOINT_TRACKED;
  // An INFERRED root (hip centre) with a TRACKED spine: at the pelvis
  // length from the spine joint, then the anchor of the legs.
  unified_joint &rj = out->joint[lay->root];
  for (int b = 0; b < lay->nbones && rj.state == JOINT_INFERRED; b++) {
    if (lay->bones[b].parent != lay->root || lay->bones[b].child != lay->spine)
      continue;
    const unified_joint &sj = out->joint[lay->spine];
    if (sj.state != JOINT_TRACKED) break;
    Vector3f sp(sj.pos[0], sj.pos[1], sj.pos[2]);
    Vector3f d = Vector3f(rj.pos[0], rj.pos[1], rj.pos[2]) - sp;
    float len = d.norm();
    if (!(len > 1e-3f)) break;
    Vector3f q = sp + d * (ideal[b] / len);
    for (int k = 0; k < 3; k++) rj.pos[k] = q[k];
    anchored[lay->root] = 1;
  }
  for (int b = 0; b < lay->nbones; b++) {
    unified_joint &pj = out->joint[lay->bones[b].parent];
    unified_joint &cj = out->joint[lay->bones[b].child];
    if (!anchored[lay->bones[b].parent] || cj.state != JOINT_INFERRED) continue;
    anchored[lay->bones[b].child] = 1;
    const int child = lay->bones[b].child;
    Vector3f pp(pj.pos[0], pj.pos[1], pj.pos[2]);
    Vector3f m(cj.pos[0], cj.pos[1], cj.pos[2]);
    Vector3f d = m - pp;
    float len = d.norm();
    if (!(len > 1e-3f)) continue;
    const float l1 = ideal[b];
    Vector3f q = pp + d * (l1 / len);
    // With a single TRACKED child k the joint also sits at its ideal
    // length from k: the nearest point to the measurement on the circle
    // where the two spheres meet (when they do).
    int kb = -1, nkids = 0;
    for (int b2 = 0; b2 < lay->nbones; b2++)
      if (lay->bones[b2].parent == child) {
        kb = b2;
        nkids++;
      }
    if (nkids == 1 && out->joint[lay->bones[kb].child].state == JOINT_TRACKED) {
      const float *kp = out->joint[lay->bones[kb].child].pos;
      Vector3f kk(kp[0], kp[1], kp[2]);
      const float l2 = ideal[kb];
      Vector3f ax = kk - pp;
      float dd = ax.norm();
      if (dd > 1e-3f && dd < l1 + l2 && dd > std::fabs(l1 - l2)) {
        ax /= dd;
        float h = (dd * dd + l1 * l1 - l2 * l2) / (2.0f * dd);
        float r = std::sqrt(std::max(0.0f, l1 * l1 - h * h));
        Vector3f c0 = pp + h * ax;
        Vector3f w = (m - c0) - (m - c0).dot(ax) * ax;
        if (w.norm() > 1e-4f) q = c0 + r * w.normalized();
      }
    }
    for (int k = 0; k < 3; k++) cj.pos[k] = q[k];
  }
}

}  // namespace mocap
