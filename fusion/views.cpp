// views.cpp - see views.h.
#include "views.h"

#include <cmath>

#include "fusion.h"

namespace mocap {

using Eigen::Vector3f;

void OtherViews::Reset() {
  for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
    back_depth_[j] = 0.0f;
    back_depth_n_[j] = 0;
  }
}

void OtherViews::Classify(const ViewFrame &v, int ncameras, bool all_views,
                          const uint8_t *front, const uint8_t *posed,
                          const SelectState &sel, const Facing &facing,
                          uint8_t *view) const {
  const skeleton_layout *lay = v.lay;
  const frameset *fs = v.fs;
  const int torso[4] = {lay->shoulder_left, lay->shoulder_right,
                        lay->hip_left, lay->hip_right};
  for (int c = 0; c < ncameras; c++) {
    view[c] = FUSION_VIEW_NONE;
    if (front[c] && posed[c]) view[c] = FUSION_VIEW_FRONT;
    if (!all_views || front[c] || !posed[c]) continue;
    // A tracker that names the body's own left and right (mocapd's depth
    // tracker) is never mirrored: seen from the side or behind it is used
    // as it came.
    if (fs->cam[c].skel.convention == SKELETON_BODY) {
      view[c] = FUSION_VIEW_SIDE;
      continue;
    }
    if (!facing.ok) continue;
    float as_is = 0.0f, mirrored = 0.0f;
    bool ok = true;
    for (int j : torso) {
      const int m = lay->mirror[j];
      if (!sel.have[j] || fs->cam[c].skel.joint[j].state == JOINT_NOT_TRACKED ||
          fs->cam[c].skel.joint[m].state == JOINT_NOT_TRACKED) {
        ok = false;
        break;
      }
      as_is += (v.world[c][j] - sel.pos[j]).norm();
      mirrored += (v.world[c][m] - sel.pos[j]).norm();
    }
    if (!ok) continue;
    Vector3f d = v.calib->T(c).cast<float>() - facing.pos;
    d.y() = 0.0f;
    const float dn = d.norm();
    const bool behind = dn > 1e-3f && facing.n.dot(d / dn) < 0.0f;
    if (as_is < 4 * 0.15f && mirrored > 1.5f * as_is)
      view[c] = FUSION_VIEW_SIDE;
    else if (behind && mirrored < 4 * 0.15f && as_is > 1.5f * mirrored)
      view[c] = FUSION_VIEW_BACK;
  }
}

bool OtherViews::Sample(const ViewFrame &v, int c, int j, int view,
                        const Candidate *ref, Candidate *out) {
  const int m = view == FUSION_VIEW_BACK ? v.lay->mirror[j] : j;
  const joint_sample &s = v.fs->cam[c].skel.joint[m];
  if (s.state == JOINT_NOT_TRACKED) return false;
  const Vector3f raw = v.world[c][m];
  Vector3f pos = raw;
  if (view == FUSION_VIEW_BACK) {
    Vector3f ray = v.calib->T(c).cast<float>() - raw;
    const float rn = ray.norm();
    if (!(rn > 1e-3f)) return false;
    ray /= rn;
    if (ref && s.state == JOINT_TRACKED) {
      const float e = (raw - ref->pos).dot(ray);
      if (std::fabs(e) < 0.2f) {
        // A running mean, then a slow exponential one (about 500 samples).
        int &k = back_depth_n_[j];
        if (k < 500) k++;
        back_depth_[j] += (e - back_depth_[j]) / static_cast<float>(k);
      }
    }
    if (back_depth_n_[j] < 30) {
      // Not learned yet (no front camera has seen the joint beside this
      // one): the sample as it came, on the back surface, INFERRED, for a
      // frameset that has nothing better (the actor facing a camera still
      // calibrating while the calibrated ones see the back). A joint the
      // sensor itself only inferred stays INFERRED too (below); SelectJoint
      // takes INFERRED samples only where a joint has nothing else.
      *out = Candidate{c, JOINT_INFERRED, Eq2(v.terms[c][m], 0.0f), raw};
      return true;
    }
    pos = raw - back_depth_[j] * ray;
  }
  *out = Candidate{c, s.state, Eq2(v.terms[c][m], 0.0f), pos};
  return true;
}

}  // namespace mocap
