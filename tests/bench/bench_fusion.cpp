// bench_fusion.cpp - per-frameset cost of the fusion, 4 cameras at 640x480
// (walk scenario, depth + colour), median and p99 in wall-clock and thread
// CPU time, each stage separately (fusion_last_timing):
//   - fusion without face detection (face hints from the frames);
//   - fusion with the face test as shipped (head ROI sized from depth,
//     frontal cascade first, a budget of cascade runs per frameset);
//   - the face test on every camera every frameset (face_rotate = 0);
// and, measured in the same run for the ratios, the paper's own pipeline
// twice:
//   - as first benchmarked (the old baseline, printed for comparison):
//     full-frame cascades with no size bound, frontal and both profile
//     directions always, and a FLANN kd-tree built over the whole unified
//     cloud of the front cameras every frameset;
//   - as the paper describes it, written as a careful implementer of the
//     paper would (the fair baseline): full-frame Viola-Jones (no head ROI:
//     the paper has none) bounded to the face size the skeleton's head
//     depth implies, the profile cascades only when the frontal one finds
//     nothing; the kd-tree over the unified cloud as the paper uses it, but
//     of the actor's region only (a 0.8 m cylinder round the root joint,
//     the floor cut), built once per frameset and searched for every joint;
// then radius searches and plane fits for every joint of every front
// camera; beside them the projective window lookup fusion uses for the same
// normals. Benchmarks print, they do not assert.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wcast-qual"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <flann/flann.hpp>
#include <opencv2/core/utility.hpp>
#pragma GCC diagnostic pop

#include "drivers/sim/sim.h"
#include "fusion/cloud.h"
#include "fusion/front.h"
#include "fusion/fusion.h"
#include "fusion/normals.h"

namespace {

double Now(clockid_t id) {
  timespec t;
  clock_gettime(id, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

struct Series {
  std::vector<double> v;
  void Add(double x) { v.push_back(x); }
  double Pct(double p) const {
    if (v.empty()) return NAN;
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    size_t k = static_cast<size_t>(p * (s.size() - 1) + 0.5);
    return s[k];
  }
};

void Print(const char *name, const Series &w, const Series &c) {
  std::printf("%-44s wall med %8.3f p99 %8.3f ms | cpu med %8.3f p99 %8.3f ms"
              " (n=%zu)\n",
              name, w.Pct(0.5), w.Pct(0.99), c.Pct(0.5), c.Pct(0.99), w.v.size());
}

sim *MakeSim(int frames) {
  sim_options o;
  sim_options_default(&o);
  const char *b = std::getenv("BUILD");
  std::snprintf(o.face_image, sizeof(o.face_image), "%s/share/face.ppm",
                b ? b : "build");
  o.start_utime = 1;
  o.frames = frames;
  o.seed = 7;
  char err[256];
  sim *s = sim_create(&o, err, sizeof(err));
  if (!s) std::fprintf(stderr, "bench_fusion: %s\n", err);
  return s;
}

struct Stages {
  Series w[FUSION_NSTAGES], c[FUSION_NSTAGES];
  Series cascades;
};

// Fusion over `n` framesets (after 30 of warm-up). hints: face evidence
// from the sim's truth (no detection); otherwise the detector.
// The shipped [fusion] (etc/mocapd.conf); recording = 1: its recording
// profile (the fixed-lag smoother instead of the causal filter).
bool RunFusion(int n, int face, int rotate, Stages *st, int recording = 0) {
  sim *s = MakeSim(n + 30);
  if (!s) return false;
  fusion_config fc;
  fusion_config_default(&fc, 4, 20);
  fc.face_detection = face;
  fc.face_rotate = rotate;
  fc.timing = 1;
  fc.blend = 1;
  fc.blend_margin = 1.0f;
  fc.hysteresis = 0.3f;
  fc.smoothing = recording ? 0.0f : 0.4f;
  fc.relative_filter = 1;
  fc.coherence = 0.6f;
  fc.all_views = 1;
  fc.smooth_lookahead = recording ? 4 : 0;
  char err[256];
  fusion *f = fusion_create(&fc, err, sizeof(err));
  if (!f) {
    std::fprintf(stderr, "bench_fusion: %s\n", err);
    sim_destroy(s);
    return false;
  }
  pose p;
  for (int c = 0; c < 4; c++) {
    sim_extrinsics(s, c, &p);
    fusion_set_extrinsics(f, c, &p);
  }
  frameset *fs = new frameset();
  skeleton truth;
  unified_skeleton u;
  for (int i = 0; i < n + 30; i++) {
    if (sim_next(s, fs, &truth) < 0) break;
    if (!face)
      for (int c = 0; c < 4; c++)
        fs->cam[c].face = sim_facing_deg(s, c) < 75.0 ? FACE_FRONTAL : FACE_NONE;
    fusion_step(f, fs, &u);
    fusion_timing t;
    if (i < 30 || fusion_last_timing(f, &t) < 0) continue;
    for (int k = 0; k < FUSION_NSTAGES; k++) {
      st->w[k].Add(t.wall_us[k] * 1e-3);
      st->c[k].Add(t.cpu_us[k] * 1e-3);
    }
    st->cascades.Add(t.face_cascades);
  }
  delete fs;
  fusion_destroy(f);
  sim_destroy(s);
  return true;
}

const char *kStage[FUSION_NSTAGES] = {"front", "score (Eq. 1)", "calib",
                                      "normals", "select (Eq. 2, other views)",
                                      "smooth (fixed-lag)", "TOTAL"};

}  // namespace

int main(int argc, char **argv) {
  int n = argc > 1 ? std::atoi(argv[1]) : 300;
  if (n < 10) n = 10;
  std::printf("bench_fusion: 4 cameras 640x480, walk, %d framesets per run "
              "(this VM's wall tails are noisy: CPU time beside them)\n\n", n);

  Stages nf, rec, fd, all;
  if (!RunFusion(n, 0, 1, &nf) || !RunFusion(n, 0, 1, &rec, 1) ||
      !RunFusion(n, 1, 1, &fd) || !RunFusion(n / 3, 1, 0, &all))
    return 1;
  std::printf("fusion WITHOUT face detection (hints), live profile:\n");
  for (int k = 0; k < FUSION_NSTAGES; k++) Print(kStage[k], nf.w[k], nf.c[k]);
  std::printf("\nfusion WITHOUT face detection, recording profile "
              "(smooth_lookahead = 4):\n");
  for (int k = 0; k < FUSION_NSTAGES; k++) Print(kStage[k], rec.w[k], rec.c[k]);
  std::printf("\nfusion WITH the face test (ROI, budget of 4 cascade runs, "
              "median %.0f / max %.0f runs per frameset):\n",
              fd.cascades.Pct(0.5), fd.cascades.Pct(1.0));
  for (int k = 0; k < FUSION_NSTAGES; k++) Print(kStage[k], fd.w[k], fd.c[k]);
  std::printf("\nface test on every camera every frameset (face_rotate = 0, "
              "median %.0f runs):\n", all.cascades.Pct(0.5));
  Print("front (4 ROIs)", all.w[FUSION_STAGE_FRONT], all.c[FUSION_STAGE_FRONT]);

  // ---- The paper's pipeline, the baseline.
  sim *s = MakeSim(0);
  if (!s) return 1;
  mocap::FaceDetector det;
  mocap::FaceParams fp;
  char err[256];
  if (!det.Load("/usr/share/opencv4/haarcascades", fp, err, sizeof(err))) {
    std::fprintf(stderr, "bench_fusion: %s\n", err);
    return 1;
  }
  frameset *fs = new frameset();
  skeleton truth;
  pose pz[4];
  mocap::DepthView views[4];
  mocap::Cloud cloud;
  cloud.Init(4 * 640 * 480);
  Series fw, fc, kw, kc, kbw, kbc, pw, pc, roiw, roic;
  Series ffw, ffc, fkw, fkc, fkbw, fkbc;  // the fair baseline
  const int nfull = std::getenv("BENCH_FULL") ? std::atoi(std::getenv("BENCH_FULL")) : 4;
  const int nkd = 20;
  long kd_points = 0, win_points = 0, kd_nb = 0, nq = 0;
  long fair_points = 0, fair_nb = 0, fair_q = 0;
  for (int i = 0; i < 30 + std::max(nfull, nkd); i++) {
    sim_next(s, fs, &truth);
    if (i < 30) continue;
    const int it = i - 30;
    for (int c = 0; c < 4; c++) {
      sim_extrinsics(s, c, &pz[c]);
      views[c].f = &fs->cam[c];
      for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++)
          views[c].r(a, b) = static_cast<float>(pz[c].r[3 * a + b]);
        views[c].t(a) = static_cast<float>(pz[c].t[a]);
      }
      views[c].rt = views[c].r.transpose();
    }
    if (it < nfull) {
      // Full-frame cascades on every camera: frontal + both profiles.
      double w0 = Now(CLOCK_MONOTONIC), c0 = Now(CLOCK_THREAD_CPUTIME_ID);
      for (int c = 0; c < 4; c++) {
        mocap::FaceHit h;
        det.DetectFull(fs->cam[c], nullptr, &h);
      }
      fw.Add(Now(CLOCK_MONOTONIC) - w0);
      fc.Add(Now(CLOCK_THREAD_CPUTIME_ID) - c0);
      // Fair: the whole image, sizes bounded by the head's depth, the
      // profiles only when the frontal cascade finds nothing, and OpenCV's
      // own thread pool on every core (as OpenCV ships; fusion turns it
      // off for its small regions). Wall time is what counts here: CPU
      // time is this thread's only.
      cv::setNumThreads(-1);
      w0 = Now(CLOCK_MONOTONIC);
      c0 = Now(CLOCK_THREAD_CPUTIME_ID);
      for (int c = 0; c < 4; c++) {
        mocap::FaceHit h;
        const joint_sample &hd = fs->cam[c].skel.joint[V1_HEAD];
        det.DetectFull(fs->cam[c],
                       hd.state != JOINT_NOT_TRACKED ? hd.pos : nullptr, &h,
                       false);
      }
      ffw.Add(Now(CLOCK_MONOTONIC) - w0);
      ffc.Add(Now(CLOCK_THREAD_CPUTIME_ID) - c0);
      cv::setNumThreads(0);
      // The ROI test on the same 4 cameras, for the same frames.
      w0 = Now(CLOCK_MONOTONIC);
      c0 = Now(CLOCK_THREAD_CPUTIME_ID);
      for (int c = 0; c < 4; c++) {
        mocap::FaceHit h;
        det.DetectRoi(fs->cam[c], fs->cam[c].skel.joint[V1_HEAD].pos, &h);
      }
      roiw.Add(Now(CLOCK_MONOTONIC) - w0);
      roic.Add(Now(CLOCK_THREAD_CPUTIME_ID) - c0);
    }
    if (it < nkd) {
      // The unified cloud of the cameras facing the actor (facing < 90:
      // two or three of the four), the kd-tree rebuilt over it, a 15 cm
      // radius search and a plane fit per joint per camera.
      mocap::DepthView fv[4];
      int nv = 0;
      for (int c = 0; c < 4; c++)
        if (sim_facing_deg(s, c) < 90.0) fv[nv++] = views[c];
      double w0 = Now(CLOCK_MONOTONIC), c0 = Now(CLOCK_THREAD_CPUTIME_ID);
      size_t np = cloud.Build(fv, nv, 1);
      flann::Matrix<float> data(cloud.mutable_xyz(), np, 3);
      flann::Index<flann::L2<float>> index(data, flann::KDTreeSingleIndexParams(10));
      index.buildIndex();
      double wb = Now(CLOCK_MONOTONIC) - w0, cb = Now(CLOCK_THREAD_CPUTIME_ID) - c0;
      std::vector<std::vector<int>> idx;
      std::vector<std::vector<float>> dist;
      std::vector<float> pts;
      flann::SearchParams sp;
      sp.checks = 128;
      for (int v = 0; v < nv; v++) {
        const camera_frame &cf = *fv[v].f;
        for (int j = 0; j < 20; j++) {
          if (cf.skel.joint[j].state == JOINT_NOT_TRACKED) continue;
          const float *q = cf.skel.joint[j].pos;
          Eigen::Vector3f x = fv[v].r * Eigen::Vector3f(q[0], q[1], q[2]) + fv[v].t;
          float qq[3] = {x.x(), x.y(), x.z()};
          flann::Matrix<float> query(qq, 1, 3);
          index.radiusSearch(query, idx, dist, 0.15f * 0.15f, sp);
          pts.clear();
          for (int id : idx[0])
            for (int k = 0; k < 3; k++) pts.push_back(cloud.xyz()[3 * id + k]);
          kd_nb += static_cast<long>(idx[0].size());
          nq++;
          Eigen::Vector3f nrm;
          mocap::FitPlane(pts.data(), static_cast<int>(pts.size() / 3), fv[v].t, &nrm);
        }
      }
      kw.Add(Now(CLOCK_MONOTONIC) - w0);
      kc.Add(Now(CLOCK_THREAD_CPUTIME_ID) - c0);
      kbw.Add(wb);
      kbc.Add(cb);
      kd_points += static_cast<long>(np);
      // Fair: the same kd-tree use, over the actor's region only (a
      // cylinder round the root joint as a front camera sees it, the floor
      // cut): what a careful implementer of the paper would index.
      {
        const camera_frame &c0f = *fv[0].f;
        const float *rq = c0f.skel.joint[V1_HIP_CENTER].pos;
        Eigen::Vector3f root = fv[0].r * Eigen::Vector3f(rq[0], rq[1], rq[2]) + fv[0].t;
        w0 = Now(CLOCK_MONOTONIC);
        c0 = Now(CLOCK_THREAD_CPUTIME_ID);
        size_t fnp = cloud.Build(fv, nv, 1, 0.02f, root.x(), root.z(), 0.8f);
        flann::Matrix<float> fdata(cloud.mutable_xyz(), fnp, 3);
        flann::Index<flann::L2<float>> findex(fdata,
                                              flann::KDTreeSingleIndexParams(10));
        findex.buildIndex();
        fkbw.Add(Now(CLOCK_MONOTONIC) - w0);
        fkbc.Add(Now(CLOCK_THREAD_CPUTIME_ID) - c0);
        for (int v = 0; v < nv; v++) {
          const camera_frame &cf = *fv[v].f;
          for (int j = 0; j < 20; j++) {
            if (cf.skel.joint[j].state == JOINT_NOT_TRACKED) continue;
            const float *q = cf.skel.joint[j].pos;
            Eigen::Vector3f x = fv[v].r * Eigen::Vector3f(q[0], q[1], q[2]) + fv[v].t;
            float qq[3] = {x.x(), x.y(), x.z()};
            flann::Matrix<float> query(qq, 1, 3);
            findex.radiusSearch(query, idx, dist, 0.15f * 0.15f, sp);
            pts.clear();
            for (int id : idx[0])
              for (int k = 0; k < 3; k++) pts.push_back(cloud.xyz()[3 * id + k]);
            fair_nb += static_cast<long>(idx[0].size());
            fair_q++;
            Eigen::Vector3f nrm;
            mocap::FitPlane(pts.data(), static_cast<int>(pts.size() / 3), fv[v].t,
                            &nrm);
          }
        }
        fkw.Add(Now(CLOCK_MONOTONIC) - w0);
        fkc.Add(Now(CLOCK_THREAD_CPUTIME_ID) - c0);
        fair_points += static_cast<long>(fnp);
      }
      // Projective windows for the same joints (fusion's way).
      w0 = Now(CLOCK_MONOTONIC);
      c0 = Now(CLOCK_THREAD_CPUTIME_ID);
      mocap::NormalParams npar;
      for (int v = 0; v < nv; v++) {
        const camera_frame &cf = *fv[v].f;
        for (int j = 0; j < 20; j++) {
          if (cf.skel.joint[j].state == JOINT_NOT_TRACKED) continue;
          const float *q = cf.skel.joint[j].pos;
          Eigen::Vector3f x = fv[v].r * Eigen::Vector3f(q[0], q[1], q[2]) + fv[v].t;
          mocap::NormalFit fit;
          mocap::FitNormal(fv, nv, x, npar, &fit);
          win_points += fit.points;
        }
      }
      pw.Add(Now(CLOCK_MONOTONIC) - w0);
      pc.Add(Now(CLOCK_THREAD_CPUTIME_ID) - c0);
    }
  }
  delete fs;
  sim_destroy(s);

  std::printf("\nold baseline, the paper's pipeline as first benchmarked:\n");
  Print("face: full-frame cascades x3, 4 cameras", fw, fc);
  Print("face: head ROI, every cascade needed, 4 cams", roiw, roic);
  Print("normals: kd-tree build (FLANN) only", kbw, kbc);
  Print("normals: kd-tree build + radius + fits", kw, kc);
  Print("normals: projective windows + fits", pw, pc);
  std::printf("  (kd-tree cloud %ld points per frameset; neighbours per joint: "
              "kd-tree %.0f, windows %.0f of a 9x9 grid per camera)\n",
              kd_points / std::max<long>(1, static_cast<long>(kw.v.size())),
              static_cast<double>(kd_nb) / std::max<long>(1, nq),
              static_cast<double>(win_points) / std::max<long>(1, nq));
  std::printf("\nfair baseline, the paper's pipeline as a careful implementer "
              "of it would write it:\n");
  Print("face: full frame, head-size bounds, 4 cams", ffw, ffc);
  std::printf("  (OpenCV's thread pool on %d threads for this one)\n",
              cv::getNumberOfCPUs());
  Print("normals: kd-tree of the actor only, build", fkbw, fkbc);
  Print("normals: ... build + radius + fits", fkw, fkc);
  std::printf("  (the actor's cloud %ld points per frameset, %.0f neighbours "
              "per joint)\n",
              fair_points / std::max<long>(1, static_cast<long>(fkw.v.size())),
              static_cast<double>(fair_nb) / std::max<long>(1, fair_q));

  const double base = fw.Pct(0.5) + kw.Pct(0.5);
  const double fair = ffw.Pct(0.5) + fkw.Pct(0.5);
  const double ours = fd.w[FUSION_STAGE_TOTAL].Pct(0.5);
  const double front = fd.w[FUSION_STAGE_FRONT].Pct(0.5);
  std::printf("\nratios (median wall), fair and old:\n");
  std::printf("  FAIR: the paper's pipeline (bounded full-frame cascades + "
              "kd-tree of the actor) %.1f ms vs fusion with the face test "
              "%.3f ms: %.1fx\n", fair, ours, fair / ours);
  std::printf("  OLD:  the paper's pipeline as first benchmarked (unbounded "
              "cascades x3 + kd-tree of the whole cloud) %.1f ms vs %.3f ms: "
              "%.0fx\n", base, ours, base / ours);
  std::printf("  face, fair: bounded full-frame cascades %.1f ms vs the ROI "
              "test %.3f ms: %.1fx (old: %.1f ms, %.0fx)\n", ffw.Pct(0.5),
              front, ffw.Pct(0.5) / front, fw.Pct(0.5), fw.Pct(0.5) / front);
  std::printf("  the paper's own report (12 framesets/s with I/O, 30 without, "
              "a 2.4 GHz quad-core i5): %.3f ms is %.0fx and %.0fx faster\n",
              ours, 1000.0 / 12.0 / ours, 1000.0 / 30.0 / ours);
  std::printf("  normals, fair: kd-tree of the actor %.2f ms vs projective "
              "windows %.3f ms: %.1fx (old: %.2f ms, %.0fx)\n", fkw.Pct(0.5),
              pw.Pct(0.5), fkw.Pct(0.5) / pw.Pct(0.5), kw.Pct(0.5),
              kw.Pct(0.5) / pw.Pct(0.5));
  std::printf("targets: fusion without face detection p99 %.3f ms live, %.3f "
              "ms recording (<= 1 ms); face test p99 %.3f ms (<= 8 ms) per "
              "frameset\n",
              nf.w[FUSION_STAGE_TOTAL].Pct(0.99), rec.w[FUSION_STAGE_TOTAL].Pct(0.99),
              fd.w[FUSION_STAGE_FRONT].Pct(0.99));
  return 0;
}
