// eval.cpp - bone-length variation, bounding-box overlap, MPJPE, swaps and
// front/back accuracy (see eval.h).
#include "eval.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <algorithm>
#include <limits>

#include <Eigen/Geometry>
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wcast-qual"
#pragma GCC diagnostic ignored "-Wshadow"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#pragma GCC diagnostic pop

namespace mocap {

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

float Len(const skeleton &s, int a, int b) {
  if (s.joint[a].state == JOINT_NOT_TRACKED ||
      s.joint[b].state == JOINT_NOT_TRACKED)
    return kNaN;
  float dx = s.joint[a].pos[0] - s.joint[b].pos[0];
  float dy = s.joint[a].pos[1] - s.joint[b].pos[1];
  float dz = s.joint[a].pos[2] - s.joint[b].pos[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

float Dist(const float *a, const float *b) {
  float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Box half-width per bone, from its name: "initialized manually" in the
// paper; these are body-segment radii of an adult.
float HalfWidth(const char *name) {
  if (std::strstr(name, "pelvis") || std::strstr(name, "spine")) return 0.15f;
  if (std::strstr(name, "head") || std::strstr(name, "neck")) return 0.11f;
  if (std::strstr(name, "upper leg")) return 0.09f;
  if (std::strstr(name, "lower leg") || std::strstr(name, "hip") ||
      std::strstr(name, "shoulder"))
    return 0.07f;
  if (std::strstr(name, "upper arm")) return 0.06f;
  return 0.05f;  // forearms, hands, feet, thumbs
}

skeleton FromUnified(const unified_skeleton &u) {
  skeleton s;
  s.layout = u.layout;
  for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
    for (int k = 0; k < 3; k++) s.joint[j].pos[k] = u.joint[j].pos[k];
    s.joint[j].state = u.joint[j].state;
  }
  return s;
}

}  // namespace

bool LeftRightSwapped(const skeleton_layout *lay, const skeleton &s,
                      const skeleton &truth) {
  double same = 0.0, swapped = 0.0;
  int n = 0;
  for (int j = 0; j < lay->njoints; j++) {
    int m = lay->mirror[j];
    if (m == j || s.joint[j].state == JOINT_NOT_TRACKED) continue;
    same += Dist(s.joint[j].pos, truth.joint[j].pos);
    swapped += Dist(s.joint[j].pos, truth.joint[m].pos);
    n++;
  }
  return n > 0 && swapped < same;
}

bool Evaluator::Init(int layout, int ncams, const float *ideal,
                     const EvalOptions &o) {
  lay_ = skeleton_layout_get(layout);
  if (!lay_ || ncams < 1 || ncams > MOCAP_MAX_CAMERAS) return false;
  ncams_ = ncams;
  o_ = o;
  ideal_given_ = ideal_set_ = ideal != nullptr;
  for (int b = 0; b < lay_->nbones; b++) {
    ideal_[b] = ideal ? ideal[b] : 0.0f;
    half_[b] = HalfWidth(lay_->bones[b].name);
    size_d_[b].clear();
  }
  sized_ = o.size_frames <= 0;
  size_seen_ = 0;
  for (int s = 0; s <= ncams_; s++) {
    bone_[s].assign(lay_->nbones, BoneAcc());
    joint_[s].assign(lay_->njoints, JointAcc());
  }
  return true;
}

// Box sizing from data: each cloud point near the skeleton is given to the
// bone whose axis segment is nearest, and its distance from that axis
// recorded; the size_pct percentile of a bone's distances is its limb's
// thickness as the depth images see it.
void Evaluator::SizeSample(const skeleton &s, const float *cloud, int n) {
  const int nb = lay_->nbones;
  Eigen::Vector3f a[SKELETON_MAX_BONES], d[SKELETON_MAX_BONES];
  float len2[SKELETON_MAX_BONES];
  bool ok[SKELETON_MAX_BONES];
  for (int b = 0; b < nb; b++) {
    int pa = lay_->bones[b].parent, ch = lay_->bones[b].child;
    ok[b] = s.joint[pa].state != JOINT_NOT_TRACKED &&
            s.joint[ch].state != JOINT_NOT_TRACKED;
    a[b] = Eigen::Vector3f(s.joint[pa].pos[0], s.joint[pa].pos[1], s.joint[pa].pos[2]);
    Eigen::Vector3f q(s.joint[ch].pos[0], s.joint[ch].pos[1], s.joint[ch].pos[2]);
    d[b] = q - a[b];
    len2[b] = d[b].squaredNorm();
    if (!(len2[b] > 1e-6f)) ok[b] = false;
  }
  const int stride = o_.cloud_stride < 1 ? 1 : o_.cloud_stride;
  for (int i = 0; i < n; i += stride) {
    Eigen::Vector3f p(cloud[3 * i], cloud[3 * i + 1], cloud[3 * i + 2]);
    int best = -1;
    float bd = 0.25f;  // farther than this from every bone: not the body
    for (int b = 0; b < nb; b++) {
      if (!ok[b]) continue;
      float t = (p - a[b]).dot(d[b]) / len2[b];
      if (t < 0.0f || t > 1.0f) continue;  // beside the segment only
      float dist = (p - a[b] - t * d[b]).norm();
      if (dist < bd) {
        bd = dist;
        best = b;
      }
    }
    if (best >= 0) size_d_[best].push_back(bd);
  }
}

void Evaluator::SizeFinish() {
  for (int b = 0; b < lay_->nbones; b++) {
    std::vector<float> &v = size_d_[b];
    if (v.size() < 20) continue;  // too few points: keep the adult radius
    size_t k = static_cast<size_t>(o_.size_pct * (v.size() - 1));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    float h = v[k];
    half_[b] = h < 0.03f ? 0.03f : h > 0.20f ? 0.20f : h;
    std::vector<float>().swap(v);
  }
  sized_ = true;
}

double Evaluator::Xi(const skeleton &s, const float *cloud, int n) const {
  // One oriented box per bone, fixed size: length = the ideal length (plus
  // a half-width at each end), cross-section 2 half-widths square.
  struct Box {
    Eigen::Vector3f a, axis, e1, e2;
    float len, half;
    Eigen::Vector3f centre;
    float reach2;
  } boxes[SKELETON_MAX_BONES];
  int nb = 0;
  for (int b = 0; b < lay_->nbones; b++) {
    int pa = lay_->bones[b].parent, ch = lay_->bones[b].child;
    if (s.joint[pa].state == JOINT_NOT_TRACKED ||
        s.joint[ch].state == JOINT_NOT_TRACKED)
      continue;
    Eigen::Vector3f p(s.joint[pa].pos[0], s.joint[pa].pos[1], s.joint[pa].pos[2]);
    Eigen::Vector3f q(s.joint[ch].pos[0], s.joint[ch].pos[1], s.joint[ch].pos[2]);
    Eigen::Vector3f d = q - p;
    if (!(d.norm() > 1e-4f)) continue;
    Box &x = boxes[nb++];
    x.axis = d.normalized();
    x.half = half_[b];
    x.len = ideal_[b];
    // The box keeps its first-frame size: centred on the bone's midpoint.
    Eigen::Vector3f mid = 0.5f * (p + q);
    x.a = mid - 0.5f * x.len * x.axis;
    Eigen::Vector3f ref = std::fabs(x.axis.y()) < 0.9f ? Eigen::Vector3f::UnitY()
                                                       : Eigen::Vector3f::UnitX();
    x.e1 = x.axis.cross(ref).normalized();
    x.e2 = x.axis.cross(x.e1);
    x.centre = mid;
    float r = 0.5f * x.len + 2.0f * x.half;
    x.reach2 = r * r;
  }
  if (n <= 0) return 0.0;
  long inside = 0, total = 0;
  const int stride = o_.cloud_stride < 1 ? 1 : o_.cloud_stride;
  for (int i = 0; i < n; i += stride) {
    total++;
    Eigen::Vector3f pt(cloud[3 * i], cloud[3 * i + 1], cloud[3 * i + 2]);
    for (int b = 0; b < nb; b++) {
      const Box &x = boxes[b];
      if ((pt - x.centre).squaredNorm() > x.reach2) continue;
      Eigen::Vector3f d = pt - x.a;
      float s_ax = d.dot(x.axis);
      if (s_ax < -x.half || s_ax > x.len + x.half) continue;
      if (std::fabs(d.dot(x.e1)) > x.half || std::fabs(d.dot(x.e2)) > x.half)
        continue;
      inside++;
      break;  // union: each point counts once
    }
  }
  return total ? static_cast<double>(inside) / total : 0.0;
}

void Evaluator::Add(const EvalFrame &f) {
  const int nb = lay_->nbones, nj = lay_->njoints;
  if (!ideal_set_ && f.have_truth) {
    for (int b = 0; b < nb; b++)
      ideal_[b] = Len(f.truth, lay_->bones[b].parent, lay_->bones[b].child);
    ideal_set_ = true;
  }
  frames_++;
  frame_no_.push_back(f.frame);
  skeleton uni = FromUnified(f.uni);
  for (int s = 0; s <= ncams_; s++) {
    const bool is_uni = s == ncams_;
    const skeleton *sk = is_uni ? &uni : &f.cam[s];
    bool use = is_uni ? true : (s < f.ncams && f.present[s]);
    bool front = is_uni || (use && f.judged_front[s]);
    for (int b = 0; b < nb; b++) {
      float l = use ? Len(*sk, lay_->bones[b].parent, lay_->bones[b].child) : kNaN;
      // The paper compares a camera's bones over its front-facing frames.
      if (!front) l = kNaN;
      series_[s].push_back(l);
      if (std::isnan(l) || !ideal_set_) continue;
      BoneAcc &a = bone_[s][b];
      a.sum += l;
      a.abs += std::fabs(l - ideal_[b]);
      a.n++;
    }
    double frame_sum = 0.0;
    int frame_n = 0;
    if (f.have_truth && use) {
      for (int j = 0; j < nj; j++) {
        if (sk->joint[j].state == JOINT_NOT_TRACKED) continue;
        double e = Dist(sk->joint[j].pos, f.truth.joint[j].pos);
        if (front) {
          frame_sum += e;
          frame_n++;
        }
        JointAcc &a = joint_[s][j];
        a.sum += e;
        a.n++;
        if (front) {
          a.sum_front += e;
          a.n_front++;
        }
      }
    }
    mpjpe_frame_[s].push_back(frame_n ? static_cast<float>(frame_sum / frame_n) : kNaN);
  }
  if (f.have_truth) truth_frames_++;
  for (int j = 0; j < nj; j++) {
    const bool ut = f.uni.joint[j].state != JOINT_NOT_TRACKED;
    const bool gt = f.have_truth && f.truth.joint[j].state != JOINT_NOT_TRACKED;
    for (int i = 0; i < 3; i++) {
      lag_u_.push_back(ut ? f.uni.joint[j].pos[i] : kNaN);
      lag_g_.push_back(gt ? f.truth.joint[j].pos[i] : kNaN);
    }
  }
  for (int j = 0; j < nj; j++)
    source_.push_back(f.uni.joint[j].state == JOINT_NOT_TRACKED
                          ? static_cast<int8_t>(-1)
                          : f.uni.joint[j].camera);
  {
    const int r = lay_->root;
    const bool ut = f.uni.joint[r].state != JOINT_NOT_TRACKED;
    track_.push_back(ut ? f.uni.joint[r].pos[0] : kNaN);
    track_.push_back(ut ? f.uni.joint[r].pos[2] : kNaN);
    track_.push_back(f.have_truth ? f.truth.joint[r].pos[0] : kNaN);
    track_.push_back(f.have_truth ? f.truth.joint[r].pos[2] : kNaN);
  }
  if (f.cloud && f.npoints > 0) depth_frames_++;
  if (f.have_truth && LeftRightSwapped(lay_, uni, f.truth)) {
    swaps_++;
    if (swap_frames_ < 1000000) swap_frames_++;
  }
  if (f.have_truth)
    for (int c = 0; c < f.ncams && c < ncams_; c++) {
      if (!f.present[c] || f.facing_deg[c] < 0.0f) continue;
      if (f.facing_deg[c] > o_.back_deg) {
        back_exp_[c]++;
        back_ok_[c] += !f.judged_front[c];
      } else if (f.facing_deg[c] < o_.front_deg) {
        front_exp_[c]++;
        front_ok_[c] += f.judged_front[c];
      }
    }
  // Bounding-box overlap, once the boxes are sized (the first size_frames
  // framesets with a cloud size them from the unified skeleton).
  float xu = kNaN, xr = kNaN;
  if (!sized_ && f.cloud && f.npoints > 0) {
    SizeSample(f.have_truth ? f.truth : uni, f.cloud, f.npoints);
    if (++size_seen_ >= o_.size_frames) SizeFinish();
  }
  if (sized_ && f.cloud && f.npoints > 0 && ideal_set_) {
    xu = static_cast<float>(Xi(uni, f.cloud, f.npoints));
    double sum = 0.0;
    int n = 0;
    for (int c = 0; c < ncams_; c++) {
      float x = kNaN;
      if (c < f.ncams && f.present[c] && f.judged_front[c]) {
        x = static_cast<float>(Xi(f.cam[c], f.cloud, f.npoints));
        sum += x;
        n++;
      }
      xi_cam_[c].push_back(x);
    }
    if (n) xr = static_cast<float>(sum / n);
  } else {
    for (int c = 0; c < ncams_; c++) xi_cam_[c].push_back(kNaN);
  }
  float xt = kNaN;
  if (sized_ && f.have_truth && f.cloud && f.npoints > 0 && ideal_set_)
    xt = static_cast<float>(Xi(f.truth, f.cloud, f.npoints));
  xi_uni_.push_back(xu);
  xi_front_.push_back(xr);
  xi_truth_.push_back(xt);
}

float Evaluator::BoneDev(int s, int b) const {
  const BoneAcc &a = bone_[s][b];
  if (!a.n) return kNaN;
  return static_cast<float>(std::fabs(a.sum / a.n - ideal_[b]));
}

bool Evaluator::BoneAbsDevPaired(int c, int b, float *uni, float *cam) const {
  const int nb = lay_->nbones, U = ncams_;
  double su = 0.0, sc = 0.0;
  long n = 0;
  if (c < 0 || c >= ncams_ || b < 0 || b >= nb || !ideal_set_) return false;
  for (size_t i = static_cast<size_t>(b); i < series_[c].size(); i += nb) {
    float lc = series_[c][i], lu = series_[U][i];
    if (std::isnan(lc) || std::isnan(lu)) continue;
    sc += std::fabs(lc - ideal_[b]);
    su += std::fabs(lu - ideal_[b]);
    n++;
  }
  if (!n) return false;
  *uni = static_cast<float>(su / n);
  *cam = static_cast<float>(sc / n);
  return true;
}

float Evaluator::BoneAbsDev(int s, int b) const {
  const BoneAcc &a = bone_[s][b];
  if (!a.n) return kNaN;
  return static_cast<float>(a.abs / a.n);
}

double Evaluator::MeanXiUnified() const {
  double s = 0;
  int n = 0;
  for (size_t i = 0; i < xi_uni_.size(); i++)
    if (!std::isnan(xi_uni_[i]) && !std::isnan(xi_front_[i])) {
      s += xi_uni_[i];
      n++;
    }
  return n ? s / n : 0.0;
}

double Evaluator::MeanXiFront() const {
  double s = 0;
  int n = 0;
  for (size_t i = 0; i < xi_front_.size(); i++)
    if (!std::isnan(xi_uni_[i]) && !std::isnan(xi_front_[i])) {
      s += xi_front_[i];
      n++;
    }
  return n ? s / n : 0.0;
}

double Evaluator::MeanXiTruth() const {
  double s = 0;
  int n = 0;
  for (size_t i = 0; i < xi_truth_.size(); i++)
    if (!std::isnan(xi_uni_[i]) && !std::isnan(xi_front_[i]) &&
        !std::isnan(xi_truth_[i])) {
      s += xi_truth_[i];
      n++;
    }
  return n ? s / n : 0.0;
}

double Evaluator::Mpjpe(int s, int joint, bool front_only) const {
  double sum = 0;
  long n = 0;
  for (int j = 0; j < lay_->njoints; j++) {
    if (joint >= 0 && j != joint) continue;
    const JointAcc &a = joint_[s][j];
    sum += front_only ? a.sum_front : a.sum;
    n += front_only ? a.n_front : a.n;
  }
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

static std::string SourceName(int s, int ncams) {
  if (s == ncams) return "unified";
  char b[16];
  std::snprintf(b, sizeof(b), "cam%d", s);
  return b;
}

// One table cell: "-" for a camera that never had the bone (never front).
static void Cell(FILE *out, float v) {
  if (std::isnan(v))
    std::fprintf(out, " %8s", "-");
  else
    std::fprintf(out, " %8.4f", v);
}

double Evaluator::LagFrames(int max_lag) const {
  const int nj = lay_->njoints, n = static_cast<int>(frame_no_.size());
  std::vector<double> err(2 * max_lag + 1, 0.0);
  std::vector<long> cnt(2 * max_lag + 1, 0);
  for (int k = -max_lag; k <= max_lag; k++) {
    for (int t = std::max(0, k); t < n && t - k < n; t++) {
      if (t - k < 0 || frame_no_[t] - frame_no_[t - k] != k) continue;
      for (int j = 0; j < nj; j++) {
        const float *u = &lag_u_[(static_cast<size_t>(t) * nj + j) * 3];
        const float *g = &lag_g_[(static_cast<size_t>(t - k) * nj + j) * 3];
        if (std::isnan(u[0]) || std::isnan(g[0])) continue;
        double d = 0;
        for (int i = 0; i < 3; i++) d += (u[i] - g[i]) * (u[i] - g[i]);
        err[k + max_lag] += d;
        cnt[k + max_lag]++;
      }
    }
  }
  int best = -1;
  for (int i = 0; i <= 2 * max_lag; i++) {
    if (!cnt[i]) return kNaN;
    err[i] /= cnt[i];
    if (best < 0 || err[i] < err[best]) best = i;
  }
  double frac = 0;
  if (best > 0 && best < 2 * max_lag) {
    const double a = err[best - 1], b = err[best], c = err[best + 1];
    const double den = a - 2 * b + c;
    if (den > 0) frac = 0.5 * (a - c) / den;
  }
  return best - max_lag + frac;
}

void Evaluator::Report(FILE *out) const {
  std::fprintf(out, "mocap-eval: %d framesets, %d cameras, layout %d\n\n",
               frames_, ncams_, lay_->njoints);
  std::fprintf(out, "Bone-length variation (Table 1 style): |mean - ideal| m"
                    " (cameras over their front-facing frames; - never "
                    "front)\n");
  std::fprintf(out, "%-18s %7s", "bone", "ideal");
  for (int s = 0; s <= ncams_; s++)
    std::fprintf(out, " %8s", SourceName(s, ncams_).c_str());
  std::fprintf(out, "\n");
  for (int b = 0; b < lay_->nbones; b++) {
    std::fprintf(out, "%-18s %7.4f", lay_->bones[b].name, ideal_[b]);
    for (int s = 0; s <= ncams_; s++) Cell(out, BoneDev(s, b));
    std::fprintf(out, "\n");
  }
  std::fprintf(out, "\nMean absolute bone-length deviation, m:\n%-18s %7s", "bone", "");
  for (int s = 0; s <= ncams_; s++)
    std::fprintf(out, " %8s", SourceName(s, ncams_).c_str());
  std::fprintf(out, "\n");
  for (int b = 0; b < lay_->nbones; b++) {
    std::fprintf(out, "%-18s %7s", lay_->bones[b].name, "");
    for (int s = 0; s <= ncams_; s++) Cell(out, BoneAbsDev(s, b));
    std::fprintf(out, "\n");
  }
  // What a log cannot show is said, not printed as 0 or nan.
  const char *no_depth = "not measurable: the log has no depth (its camera "
                         "frames carry no images: record with camera_images "
                         "= yes, or mocap-sim --images)";
  const char *no_truth = "not measurable: the log has no truth (no "
                         "MOCAP_TRUTH: only the simulator knows it)";
  double xu = MeanXiUnified(), xr = MeanXiFront();
  if (!depth_frames_ || !(xr > 0))
    std::fprintf(out, "\nBounding-box overlap (xi_t, xi_r): %s\n",
                 !depth_frames_ ? no_depth
                                : "not measurable: no frame with a depth "
                                  "cloud and a front camera");
  else
    std::fprintf(out, "\nBounding-box overlap: mean xi_t (unified) %.4f, mean "
                      "xi_r (front cameras) %.4f, ratio %.3f\n",
                 xu, xr, xu / xr);
  double xt = MeanXiTruth();
  if (xt > 0 && xr > 0)
    std::fprintf(out, "  ground truth's mean xi %.4f (ceiling: ratio %.3f)\n", xt,
                 xt / xr);
  if (!truth_frames_) {
    std::fprintf(out, "\nMPJPE: %s\n", no_truth);
    std::fprintf(out, "\nUnified frames with left/right swapped: %s\n",
                 no_truth);
    std::fprintf(out, "\nFront/back judgement: %s\n", no_truth);
    return;
  }
  std::fprintf(out, "\nMPJPE, m (all frames / front-judged frames):\n");
  for (int s = 0; s <= ncams_; s++)
    std::fprintf(out, "  %-8s %.4f / %.4f\n", SourceName(s, ncams_).c_str(),
                 Mpjpe(s, -1, false), Mpjpe(s, -1, true));
  std::fprintf(out, "\nLag of the unified skeleton behind the truth: %.2f "
               "framesets (least-squares shift over +-5, the "
               "cross-correlation peak)\n", LagFrames());
  std::fprintf(out, "\nUnified frames with left/right swapped: %d of %d\n",
               swaps_, frames_);
  std::fprintf(out, "\nFront/back judgement (front < %.0f deg, back > %.0f deg):\n",
               o_.front_deg, o_.back_deg);
  for (int c = 0; c < ncams_; c++)
    std::fprintf(out, "  cam%d: back %d/%d (%.1f%%), front %d/%d (%.1f%%)\n", c,
                 back_ok_[c], back_exp_[c],
                 back_exp_[c] ? 100.0 * back_ok_[c] / back_exp_[c] : 100.0,
                 front_ok_[c], front_exp_[c],
                 front_exp_[c] ? 100.0 * front_ok_[c] / front_exp_[c] : 100.0);
}

bool Evaluator::WriteCsv(const std::string &dir, std::string *err) const {
  auto open = [&](const char *name, FILE **fp) {
    std::string p = dir + "/" + name;
    *fp = std::fopen(p.c_str(), "w");
    if (!*fp) *err = p + ": " + std::strerror(errno);
    return *fp != nullptr;
  };
  FILE *fp;
  if (!open("bones.csv", &fp)) return false;
  std::fprintf(fp, "bone,ideal_m");
  for (int s = 0; s <= ncams_; s++)
    std::fprintf(fp, ",%s_dev_m,%s_absdev_m,%s_n", SourceName(s, ncams_).c_str(),
                 SourceName(s, ncams_).c_str(), SourceName(s, ncams_).c_str());
  std::fprintf(fp, "\n");
  for (int b = 0; b < lay_->nbones; b++) {
    std::fprintf(fp, "%s,%.5f", lay_->bones[b].name, ideal_[b]);
    for (int s = 0; s <= ncams_; s++)
      std::fprintf(fp, ",%.5f,%.5f,%d", BoneDev(s, b), BoneAbsDev(s, b),
                   BoneCount(s, b));
    std::fprintf(fp, "\n");
  }
  std::fclose(fp);
  if (!open("xi.csv", &fp)) return false;
  std::fprintf(fp, "frame,xi_unified,xi_r");
  for (int c = 0; c < ncams_; c++) std::fprintf(fp, ",xi_cam%d", c);
  std::fprintf(fp, "\n");
  for (size_t i = 0; i < xi_uni_.size(); i++) {
    std::fprintf(fp, "%lld,%.5f,%.5f", static_cast<long long>(frame_no_[i]),
                 xi_uni_[i], xi_front_[i]);
    for (int c = 0; c < ncams_; c++) std::fprintf(fp, ",%.5f", xi_cam_[c][i]);
    std::fprintf(fp, "\n");
  }
  std::fclose(fp);
  if (!open("mpjpe.csv", &fp)) return false;
  std::fprintf(fp, "joint");
  for (int s = 0; s <= ncams_; s++)
    std::fprintf(fp, ",%s_m,%s_front_m", SourceName(s, ncams_).c_str(),
                 SourceName(s, ncams_).c_str());
  std::fprintf(fp, "\n");
  for (int j = -1; j < lay_->njoints; j++) {
    std::fprintf(fp, "%s", j < 0 ? "all" : lay_->joint_names[j]);
    for (int s = 0; s <= ncams_; s++)
      std::fprintf(fp, ",%.5f,%.5f", Mpjpe(s, j, false), Mpjpe(s, j, true));
    std::fprintf(fp, "\n");
  }
  std::fclose(fp);
  if (!open("front.csv", &fp)) return false;
  std::fprintf(fp, "camera,back_expected,back_correct,front_expected,"
                   "front_correct\n");
  for (int c = 0; c < ncams_; c++)
    std::fprintf(fp, "%d,%d,%d,%d,%d\n", c, back_exp_[c], back_ok_[c],
                 front_exp_[c], front_ok_[c]);
  std::fprintf(fp, "# unified left/right swapped frames: %d of %d\n", swaps_,
               frames_);
  std::fclose(fp);
  return true;
}

bool Evaluator::WriteSeries(const std::string &dir, std::string *err) const {
  auto open = [&](const char *name, FILE **fp) {
    std::string p = dir + "/" + name;
    *fp = std::fopen(p.c_str(), "w");
    if (!*fp) *err = p + ": " + std::strerror(errno);
    return *fp != nullptr;
  };
  auto val = [](FILE *fp, float v) {
    if (std::isnan(v))
      std::fputs(",", fp);
    else
      std::fprintf(fp, ",%.5f", v);
  };
  const int nb = lay_->nbones, nj = lay_->njoints;
  FILE *fp;
  if (!open("bone_series.csv", &fp)) return false;
  std::fprintf(fp, "frame");
  for (int s = 0; s <= ncams_; s++)
    for (int b = 0; b < nb; b++)
      std::fprintf(fp, ",%s:%s", SourceName(s, ncams_).c_str(), lay_->bones[b].name);
  std::fprintf(fp, "\n");
  for (size_t i = 0; i < frame_no_.size(); i++) {
    std::fprintf(fp, "%lld", static_cast<long long>(frame_no_[i]));
    for (int s = 0; s <= ncams_; s++)
      for (int b = 0; b < nb; b++) val(fp, series_[s][i * nb + b]);
    std::fprintf(fp, "\n");
  }
  std::fclose(fp);
  if (!open("mpjpe_series.csv", &fp)) return false;
  std::fprintf(fp, "frame");
  for (int s = 0; s <= ncams_; s++) std::fprintf(fp, ",%s_m", SourceName(s, ncams_).c_str());
  std::fprintf(fp, "\n");
  for (size_t i = 0; i < frame_no_.size(); i++) {
    std::fprintf(fp, "%lld", static_cast<long long>(frame_no_[i]));
    for (int s = 0; s <= ncams_; s++) val(fp, mpjpe_frame_[s][i]);
    std::fprintf(fp, "\n");
  }
  std::fclose(fp);
  if (!open("source_series.csv", &fp)) return false;
  std::fprintf(fp, "frame");
  for (int j = 0; j < nj; j++) std::fprintf(fp, ",%s", lay_->joint_names[j]);
  std::fprintf(fp, "\n");
  for (size_t i = 0; i < frame_no_.size(); i++) {
    std::fprintf(fp, "%lld", static_cast<long long>(frame_no_[i]));
    for (int j = 0; j < nj; j++) std::fprintf(fp, ",%d", source_[i * nj + j]);
    std::fprintf(fp, "\n");
  }
  std::fclose(fp);
  if (!open("track.csv", &fp)) return false;
  std::fprintf(fp, "frame,unified_x,unified_z,truth_x,truth_z\n");
  for (size_t i = 0; i < frame_no_.size(); i++) {
    std::fprintf(fp, "%lld", static_cast<long long>(frame_no_[i]));
    for (int k = 0; k < 4; k++) val(fp, track_[i * 4 + k]);
    std::fprintf(fp, "\n");
  }
  std::fclose(fp);
  return true;
}

bool Evaluator::Plot(const std::string &path, std::string *err) const {
  const int nb = lay_->nbones, cols = 4, rows = (nb + cols - 1) / cols;
  const int pw = 360, ph = 170, mx = 40, my = 22;
  cv::Mat img(rows * ph + 30, cols * pw, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar colours[] = {
      cv::Scalar(200, 60, 60), cv::Scalar(60, 160, 60), cv::Scalar(60, 60, 220),
      cv::Scalar(0, 160, 200), cv::Scalar(160, 0, 160), cv::Scalar(120, 120, 0),
      cv::Scalar(0, 100, 255), cv::Scalar(128, 128, 128)};
  const int nf = frames_;
  for (int b = 0; b < nb; b++) {
    int ox = (b % cols) * pw, oy = (b / cols) * ph;
    cv::Rect area(ox + mx, oy + my, pw - mx - 10, ph - my - 18);
    cv::rectangle(img, area, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, lay_->bones[b].name, cv::Point(ox + mx, oy + 16),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
    float lo = ideal_[b] * 0.6f, hi = ideal_[b] * 1.4f;
    if (!(hi > lo)) {
      lo = 0.0f;
      hi = 0.5f;
    }
    auto yof = [&](float l) {
      float t = (l - lo) / (hi - lo);
      t = t < 0 ? 0 : t > 1 ? 1 : t;
      return area.y + area.height - static_cast<int>(t * area.height);
    };
    auto xof = [&](int i) {
      return area.x + (nf > 1 ? i * (area.width - 1) / (nf - 1) : 0);
    };
    // The ideal length, dotted, as in Fig. 6.
    for (int x = area.x; x < area.x + area.width; x += 6)
      cv::line(img, cv::Point(x, yof(ideal_[b])), cv::Point(x + 2, yof(ideal_[b])),
               cv::Scalar(0, 0, 0), 1);
    char lab[32];
    std::snprintf(lab, sizeof(lab), "%.2f", hi);
    cv::putText(img, lab, cv::Point(ox + 2, area.y + 10), cv::FONT_HERSHEY_PLAIN,
                0.8, cv::Scalar(0, 0, 0));
    std::snprintf(lab, sizeof(lab), "%.2f", lo);
    cv::putText(img, lab, cv::Point(ox + 2, area.y + area.height),
                cv::FONT_HERSHEY_PLAIN, 0.8, cv::Scalar(0, 0, 0));
    for (int s = 0; s <= ncams_; s++) {
      const bool is_uni = s == ncams_;
      cv::Scalar col = is_uni ? cv::Scalar(0, 0, 0) : colours[s % 8];
      const std::vector<float> &v = series_[s];
      cv::Point prev;
      bool have = false;
      for (int i = 0; i < nf; i++) {
        float l = v[static_cast<size_t>(i) * nb + b];
        if (std::isnan(l)) {
          have = false;
          continue;
        }
        cv::Point p(xof(i), yof(l));
        if (have) cv::line(img, prev, p, col, is_uni ? 2 : 1);
        prev = p;
        have = true;
      }
    }
  }
  int lx = 10, ly = rows * ph + 20;
  for (int s = 0; s <= ncams_; s++) {
    cv::Scalar col = s == ncams_ ? cv::Scalar(0, 0, 0) : colours[s % 8];
    cv::line(img, cv::Point(lx, ly - 4), cv::Point(lx + 20, ly - 4), col, 2);
    cv::putText(img, SourceName(s, ncams_), cv::Point(lx + 24, ly),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
    lx += 110;
  }
  cv::putText(img, "bone length (m) over frames; dotted: ideal", cv::Point(lx, ly),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
  // OpenCV wants BGR; our colours were written as BGR already.
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception &e) {
    *err = path + ": " + e.what();
    return false;
  }
  if (!ok) *err = path + ": cannot write PNG";
  return ok;
}

EvalHold::Slot &EvalHold::Hold(int64_t frame, const EvalFrame &f,
                               const camera_frame *cams, const pose *world) {
  Slot &s = slot_[next_];
  next_ = (next_ + 1) % slot_.size();
  s.frame = frame;
  s.f = f;
  for (int c = 0; c < f.ncams && c < MOCAP_MAX_CAMERAS; c++) {
    s.world[c] = world[c];
    s.cam[c] = cams[c];
    s.cam[c].colour = nullptr;
    s.cam[c].depth = nullptr;
    if (f.present[c] && cams[c].depth) {
      const size_t np = static_cast<size_t>(cams[c].k.width) * cams[c].k.height;
      s.depth[c].assign(cams[c].depth, cams[c].depth + np);
      s.cam[c].depth = s.depth[c].data();
    }
  }
  return s;
}

void EvalHold::Judge(int64_t frame, int c, bool front) {
  Slot *s = Find(frame);
  if (s && c >= 0 && c < MOCAP_MAX_CAMERAS) s->f.judged_front[c] = front;
}

EvalHold::Slot *EvalHold::Find(int64_t frame) {
  for (Slot &s : slot_)
    if (s.frame == frame) return &s;
  return nullptr;
}

int EvalHold::FrontViews(const Slot &s, DepthView *views) {
  int nv = 0;
  for (int c = 0; c < s.f.ncams && c < MOCAP_MAX_CAMERAS; c++) {
    if (!s.f.present[c] || !s.f.judged_front[c] || !s.cam[c].depth) continue;
    DepthView &v = views[nv++];
    v.f = &s.cam[c];
    for (int a = 0; a < 3; a++) {
      for (int b = 0; b < 3; b++)
        v.r(a, b) = static_cast<float>(s.world[c].r[3 * a + b]);
      v.t(a) = static_cast<float>(s.world[c].t[a]);
    }
    v.rt = v.r.transpose();
  }
  return nv;
}

}  // namespace mocap
