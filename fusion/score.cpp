// score.cpp - Equation 1 of the paper (see score.h).
#include "score.h"

#include <cmath>

namespace mocap {

void ScoreHistory::Reset() {
  for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
    frame[j] = -1;
    disp_frame[j] = -1;
    disp[j] = -1.0f;
  }
}

float ScoreR(int state) {
  // "A joint that is not tracked should not have any weight ... inferred
  // ... half of the weight of the joint that is independently tracked."
  if (state == JOINT_TRACKED) return 1.0f;
  if (state == JOINT_INFERRED) return 0.5f;
  return 0.0f;
}

float ScoreO(const camera_frame &f, const float p[3], float tol) {
  if (!f.depth) return 1.0f;
  float u, v;
  if (camera_project(&f.k, p, &u, &v) < 0) return 0.0f;
  int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
  if (iu < 1 || iv < 1 || iu >= f.k.width - 1 || iv >= f.k.height - 1)
    return 0.0f;  // outside the view: nothing confirms the joint
  // The paper compares the joint's z with the depth image at its projection.
  // A 3x3 majority keeps one noisy or missing pixel from deciding.
  int valid = 0, front = 0;
  const float zlim_mm = (p[2] - tol) * 1000.0f;
  for (int dv = -1; dv <= 1; dv++) {
    const uint16_t *row = f.depth + static_cast<size_t>(iv + dv) * f.k.width;
    for (int du = -1; du <= 1; du++) {
      uint16_t d = row[iu + du];
      if (!d) continue;
      valid++;
      if (static_cast<float>(d) < zlim_mm) front++;
    }
  }
  if (!valid) return 1.0f;
  return 2 * front > valid ? 0.0f : 1.0f;
}

float ScoreD(float dt, float dprev, const ScoreParams &p) {
  // "If the joint is not moving, or if there is very little movement, then
  // it is set to 1." The previous displacement is floored at the same
  // threshold so that a joint starting to move from rest is not punished.
  if (dt <= p.still_m || dprev < 0.0f) return 1.0f;
  float ref = dprev > p.still_m ? dprev : p.still_m;
  if (dt <= p.sigma * ref) return 1.0f;
  if (dt <= p.rho * ref) return 0.5f;
  return 0.0f;
}

float ScoreB(float len, float ideal) {
  if (!(len > 0.0f) || !(ideal > 0.0f)) return 0.0f;
  return ideal > len ? len / ideal : ideal / len;
}

static float Dist(const float a[3], const float b[3]) {
  float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

void JointBoneSums(const skeleton_layout *lay, const skeleton &s,
                   const float *ideal, float len_sum[SKELETON_MAX_JOINTS],
                   float ideal_sum[SKELETON_MAX_JOINTS]) {
  for (int j = 0; j < lay->njoints; j++) {
    len_sum[j] = 0.0f;
    if (ideal) ideal_sum[j] = 0.0f;
  }
  for (int b = 0; b < lay->nbones; b++) {
    int a = lay->bones[b].parent, c = lay->bones[b].child;
    if (s.joint[a].state == JOINT_NOT_TRACKED ||
        s.joint[c].state == JOINT_NOT_TRACKED)
      continue;
    float l = Dist(s.joint[a].pos, s.joint[c].pos);
    len_sum[a] += l;
    len_sum[c] += l;
    if (ideal) {
      ideal_sum[a] += ideal[b];
      ideal_sum[c] += ideal[b];
    }
  }
}

void ScoreFrame(const ScoreParams &p, const skeleton_layout *lay,
                const camera_frame &f, int64_t frame, const float *ideal,
                ScoreHistory *h, JointTerms out[SKELETON_MAX_JOINTS]) {
  float len[SKELETON_MAX_JOINTS], isum[SKELETON_MAX_JOINTS];
  JointBoneSums(lay, f.skel, ideal, len, isum);
  for (int j = 0; j < lay->njoints; j++) {
    const joint_sample &s = f.skel.joint[j];
    JointTerms &t = out[j];
    t.r = ScoreR(s.state);
    if (s.state == JOINT_NOT_TRACKED) {
      t.o = t.d = t.b = t.s1 = 0.0f;
      h->frame[j] = -1;
      h->disp_frame[j] = -1;
      continue;
    }
    t.o = ScoreO(f, s.pos, p.occlusion_m);
    // Displacement per frame; a dropped frame in between spreads the
    // displacement over the frames it spans.
    float dt = -1.0f, dprev = -1.0f;
    if (h->frame[j] >= 0 && frame > h->frame[j]) {
      dt = Dist(s.pos, h->pos[j]) / static_cast<float>(frame - h->frame[j]);
      if (h->disp_frame[j] == h->frame[j]) dprev = h->disp[j];
    }
    t.d = dt < 0.0f ? 1.0f : ScoreD(dt, dprev, p);
    t.b = ideal ? ScoreB(len[j], isum[j]) : 1.0f;
    t.s1 = t.r + t.o + t.d + t.b;
    if (dt >= 0.0f) {
      h->disp[j] = dt;
      h->disp_frame[j] = frame;
    }
    for (int k = 0; k < 3; k++) h->pos[j][k] = s.pos[k];
    h->frame[j] = frame;
  }
  for (int j = lay->njoints; j < SKELETON_MAX_JOINTS; j++)
    out[j] = JointTerms{0, 0, 0, 0, 0};
}

}  // namespace mocap
