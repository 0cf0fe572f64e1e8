// mocap_eval.cpp - the paper's two validations (and, with ground truth,
// three more) on any LCM log.
//
// Usage: mocap-eval [--refuse] [--out DIR] [--plot DIR]
//                   [--fusion KEY=VALUE]... [--progress] LOG.lcmlog
//
// Reads MOCAP_CAMERA (camera_frame_t), MOCAP_SKELETON (skeleton_t, the
// unified skeleton), MOCAP_TRUTH (skeleton_t, ground truth) and
// MOCAP_CALIBRATION (calibration_t) with the validating reader
// (drivers/lcmlog.h) and decoders (drivers/camera_msg.h). Camera frames are
// grouped into framesets (a frameset ends when a camera repeats or the
// capture time moves on by more than 20 ms). When the log has no
// MOCAP_SKELETON, or with --refuse, fusion is run again over the camera
// frames (with --fusion options, the [fusion] keys of fusion.h).
//
// Prints a report (fusion/eval.h: Table-1-style bone-length variation,
// xi_t per frame and mean xi_t vs xi_r, MPJPE per joint and overall, the
// left/right swap count, front/back judgement accuracy) and, with --out,
// writes report.txt, bones.csv, xi.csv, mpjpe.csv, front.csv and a
// Fig.-6-like bones.png into DIR. Front/back truth: the angle between the
// truth skeleton's forward direction ((left - right) x up, shoulders and
// hips) and the direction from its root to each camera (calibration).
// --plot DIR does what --out does and also writes the per-frame series
// (bone_series.csv, mpjpe_series.csv, source_series.csv, track.csv,
// cameras.csv) and runs tools/mocap_plot.py (installed in
// PREFIX/share/mocapd; Debian's python3-matplotlib) over them: plot_bones.png
// (Table 1 as a figure), plot_xi.png, plot_sources.png, plot_mpjpe.png,
// plot_rig.png, each 1200 x 800 px. MOCAP_PLOT_SCRIPT and MOCAP_PYTHON
// override where the script and the interpreter are.
// A progress bar goes to stderr when it is a terminal or with --progress.
//
// Exit 0, 1 on a runtime error (bad log: file and byte offset), 2 on bad
// usage.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "drivers/camera_msg.h"
#include "drivers/lcmlog.h"
#include "fusion/cloud.h"
#include "fusion/eval.h"
#include "fusion/front.h"
#include "fusion/fusion.h"
#include "mocap_calibration_t.h"

namespace {

// MOCAP_CAMERA, or a capture node's MOCAP_CAMERA/<node> (a log of the LAN).
bool CameraChannel(const char *ch) {
  return std::strncmp(ch, "MOCAP_CAMERA", 12) == 0 &&
         (ch[12] == '\0' || (ch[12] == '/' && ch[13] != '\0'));
}

}  // namespace

namespace {

void Usage() {
  std::fprintf(stderr,
               "usage: mocap-eval [--refuse] [--out DIR] [--plot DIR] "
               "[--fusion KEY=VALUE]... [--progress] LOG.lcmlog\n");
}

struct CamSlot {
  frame_buf fb;
  std::vector<uint16_t> depth;
  std::vector<uint8_t> colour;
  void Init() {
    depth.assign(MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT, 0);
    colour.assign(MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT * 3, 0);
    std::memset(&fb, 0, sizeof(fb));
    fb.depth_buf = depth.data();
    fb.depth_cap = depth.size();
    fb.colour_buf = colour.data();
    fb.colour_cap = colour.size();
  }
};

struct Scan {
  int ncams = 0, layout = 0;
  long camera_events = 0, framesets = 0, unified = 0, truth = 0;
  bool have_calib = false;
};

// Horizontal angle (degrees) between the truth's forward and the direction
// from its root to camera position cam; -1 when the truth lacks the joints.
float FacingDeg(const skeleton_layout *lay, const skeleton &t, const double *cam) {
  Eigen::Vector3f w[SKELETON_MAX_JOINTS];
  for (int j = 0; j < lay->njoints; j++)
    w[j] = Eigen::Vector3f(t.joint[j].pos[0], t.joint[j].pos[1], t.joint[j].pos[2]);
  Eigen::Vector3f fwd;
  if (!mocap::SkeletonForward(lay, w, t, &fwd)) return -1.0f;
  Eigen::Vector3f v(static_cast<float>(cam[0]) - w[lay->root].x(), 0.0f,
                    static_cast<float>(cam[2]) - w[lay->root].z());
  if (!(v.norm() > 1e-3f)) return -1.0f;
  float c = fwd.dot(v.normalized());
  c = c > 1 ? 1 : c < -1 ? -1 : c;
  return std::acos(c) * 180.0f / static_cast<float>(M_PI);
}

class Progress {
 public:
  Progress(bool on, long total) : on_(on), total_(total > 0 ? total : 1) {}
  void Step(long done) {
    if (!on_) return;
    int pct = static_cast<int>(100 * done / total_);
    if (pct == last_) return;
    last_ = pct;
    char bar[41];
    int fill = pct * 40 / 100;
    for (int i = 0; i < 40; i++) bar[i] = i < fill ? '#' : '.';
    bar[40] = 0;
    std::fprintf(stderr, "\rmocap-eval [%s] %3d%% (%ld/%ld framesets)", bar, pct,
                 done, total_);
    if (pct >= 100) std::fprintf(stderr, "\n");
  }

 private:
  bool on_;
  long total_;
  int last_ = -1;
};

// The series and the cameras, then the plotting script over them.
int WritePlots(const mocap::Evaluator &evl, const char *dir, int ncams,
               const pose *cam_pose, const bool *known) {
  std::string e;
  if (!evl.WriteSeries(dir, &e)) {
    std::fprintf(stderr, "mocap-eval: %s\n", e.c_str());
    return 1;
  }
  std::string cp = std::string(dir) + "/cameras.csv";
  FILE *fp = std::fopen(cp.c_str(), "w");
  if (!fp) {
    std::fprintf(stderr, "mocap-eval: %s: %s\n", cp.c_str(), std::strerror(errno));
    return 1;
  }
  // position and optical axis (the camera's +z in the world)
  std::fprintf(fp, "camera,x,y,z,axis_x,axis_y,axis_z\n");
  for (int c = 0; c < ncams; c++)
    if (known[c])
      std::fprintf(fp, "%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", c, cam_pose[c].t[0],
                   cam_pose[c].t[1], cam_pose[c].t[2], cam_pose[c].r[2], cam_pose[c].r[5],
                   cam_pose[c].r[8]);
  std::fclose(fp);
  // The script: $MOCAP_PLOT_SCRIPT, else the installed one, else the source
  // tree's beside this binary (build/bin/../../tools), else ./tools.
  const char *script = std::getenv("MOCAP_PLOT_SCRIPT");
  std::string s = MOCAP_PREFIX "/share/mocapd/mocap_plot.py";
  if (!script && access(s.c_str(), R_OK) != 0) {
    char exe[4096];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
    s = "tools/mocap_plot.py";
    if (n > 0) {
      exe[n] = '\0';
      std::string d(exe);
      d = d.substr(0, d.rfind('/'));
      const std::string t = d + "/../../tools/mocap_plot.py";
      if (access(t.c_str(), R_OK) == 0) s = t;
    }
  }
  if (!script) script = s.c_str();
  const char *py = std::getenv("MOCAP_PYTHON");
  if (!py) py = "/usr/bin/python3";
  std::fflush(nullptr);
  pid_t pid = fork();
  if (pid < 0) {
    std::fprintf(stderr, "mocap-eval: fork: %s\n", std::strerror(errno));
    return 1;
  }
  if (pid == 0) {
    execl(py, py, script, dir, static_cast<char *>(nullptr));
    std::fprintf(stderr, "mocap-eval: cannot run %s %s: %s\n", py, script, std::strerror(errno));
    _exit(127);
  }
  int st = 0;
  while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
    std::fprintf(stderr, "mocap-eval: %s %s %s failed (status %d)\n", py, script, dir,
                 WIFEXITED(st) ? WEXITSTATUS(st) : -1);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char **argv) {
  bool refuse = false, progress = isatty(2) != 0, plot = false;
  const char *out_dir = nullptr, *path = nullptr;
  std::vector<std::pair<std::string, std::string>> fopts;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!std::strcmp(a, "--refuse")) {
      refuse = true;
    } else if (!std::strcmp(a, "--progress")) {
      progress = true;
    } else if (!std::strcmp(a, "--out") || !std::strcmp(a, "--fusion") ||
               !std::strcmp(a, "--plot")) {
      if (++i >= argc) {
        std::fprintf(stderr, "mocap-eval: %s needs a value\n", a);
        return 2;
      }
      if (a[2] == 'o') {
        out_dir = argv[i];
      } else if (a[2] == 'p') {
        out_dir = argv[i];
        plot = true;
      } else {
        const char *eq = std::strchr(argv[i], '=');
        if (!eq || eq == argv[i]) {
          std::fprintf(stderr, "mocap-eval: --fusion '%s': expected KEY=VALUE\n",
                       argv[i]);
          return 2;
        }
        fopts.emplace_back(std::string(argv[i], eq - argv[i]), std::string(eq + 1));
      }
    } else if (!std::strcmp(a, "-h") || !std::strcmp(a, "--help")) {
      Usage();
      return 0;
    } else if (a[0] == '-' || path) {
      std::fprintf(stderr, "mocap-eval: unknown argument '%s'\n", a);
      Usage();
      return 2;
    } else {
      path = a;
    }
  }
  if (!path) {
    Usage();
    return 2;
  }
  char err[512], why[256];
  lcmlog *log = lcmlog_open(path, CAMERA_MSG_MAX_SIZE, err, sizeof(err));
  if (!log) {
    std::fprintf(stderr, "mocap-eval: %s\n", err);
    return 1;
  }
  CamSlot scratch;
  scratch.Init();

  // Pass 1: what the log holds.
  Scan sc;
  mocap_calibration_t calib;
  std::memset(&calib, 0, sizeof(calib));
  lcmlog_event ev;
  int rc;
  {
    uint8_t seen[MOCAP_MAX_CAMERAS] = {};
    std::string scan_owner[MOCAP_MAX_CAMERAS];
    int64_t group_utime = 0;
    bool open_group = false;
    while ((rc = lcmlog_next(log, &ev, err, sizeof(err))) == 1) {
      if (CameraChannel(ev.channel)) {
        if (camera_msg_decode(ev.data, ev.len, &scratch.fb, why, sizeof(why)) < 0)
          continue;  // counted again (and reported) in pass 2
        const camera_frame &cf = scratch.fb.f;
        if (scan_owner[cf.camera].empty()) scan_owner[cf.camera] = ev.channel;
        if (scan_owner[cf.camera] != ev.channel) continue;
        sc.camera_events++;
        if (cf.camera + 1 > sc.ncams) sc.ncams = cf.camera + 1;
        if (cf.skel.layout)  // 0: a depth-only camera, no skeleton
          sc.layout = cf.skel.layout;
        if (!open_group || seen[cf.camera] ||
            std::llabs(cf.utime - group_utime) > 20000) {
          std::memset(seen, 0, sizeof(seen));
          group_utime = cf.utime;
          open_group = true;
          sc.framesets++;
        }
        seen[cf.camera] = 1;
      } else if (!std::strcmp(ev.channel, "MOCAP_SKELETON")) {
        sc.unified++;
      } else if (!std::strcmp(ev.channel, "MOCAP_TRUTH")) {
        sc.truth++;
      } else if (!std::strcmp(ev.channel, "MOCAP_CALIBRATION") && !sc.have_calib) {
        mocap_calibration_t m;
        if (mocap_calibration_t_decode(ev.data, 0, static_cast<int>(ev.len), &m) >= 0 &&
            m.ncameras >= 0 && m.ncameras <= 8) {
          calib = m;
          sc.have_calib = true;
        }
      }
    }
  }
  if (rc < 0) std::fprintf(stderr, "mocap-eval: warning: %s (evaluating what came before)\n", err);
  if (sc.ncams > 0 && sc.layout == 0) {
    std::fprintf(stderr,
                 "mocap-eval: %s: its camera frames carry no skeleton (layout 0: a "
                 "depth-only recording); replay it through mocapd "
                 "(--source replay:FILE --record DIR, [tracker] enable = auto) so "
                 "the tracker fits skeletons, then evaluate that take\n",
                 path);
    lcmlog_close(log);
    return 1;
  }
  if (sc.ncams == 0 || !skeleton_layout_get(sc.layout)) {
    std::fprintf(stderr, "mocap-eval: %s: no valid MOCAP_CAMERA frames\n", path);
    lcmlog_close(log);
    return 1;
  }
  const bool do_fuse = refuse || sc.unified == 0;
  const skeleton_layout *lay = skeleton_layout_get(sc.layout);
  std::fprintf(stderr,
               "mocap-eval: %s: %ld camera frames, %d cameras, %ld framesets, "
               "%ld unified, %ld truth; %s\n",
               path, sc.camera_events, sc.ncams, sc.framesets, sc.unified, sc.truth,
               do_fuse ? "running fusion over the camera frames"
                       : "using the recorded unified skeletons");

  // Fusion (when re-fusing), given the log's calibration.
  fusion_config fc;
  fusion_config_default(&fc, sc.ncams, sc.layout);
  for (auto &kv : fopts) {
    if (fusion_config_set(&fc, kv.first.c_str(), kv.second.c_str(), why, sizeof(why)) < 0) {
      std::fprintf(stderr, "mocap-eval: --fusion %s\n", why);
      lcmlog_close(log);
      return 2;
    }
  }
  fusion *fu = nullptr;
  pose cam_pose[MOCAP_MAX_CAMERAS];
  bool pose_known[MOCAP_MAX_CAMERAS] = {};
  for (int i = 0; sc.have_calib && i < calib.ncameras; i++) {
    const mocap_camera_pose_t &p = calib.cameras[i];
    if (!p.valid || p.camera < 0 || p.camera >= sc.ncams) continue;
    for (int k = 0; k < 9; k++) cam_pose[p.camera].r[k] = p.rotation[k];
    for (int k = 0; k < 3; k++) cam_pose[p.camera].t[k] = p.translation[k];
    pose_known[p.camera] = true;
  }
  if (do_fuse) {
    fu = fusion_create(&fc, err, sizeof(err));
    if (!fu) {
      std::fprintf(stderr, "mocap-eval: %s\n", err);
      lcmlog_close(log);
      return 1;
    }
    for (int c = 0; c < sc.ncams; c++)
      if (pose_known[c] && fusion_set_extrinsics(fu, c, &cam_pose[c]) < 0)
        std::fprintf(stderr, "mocap-eval: calibration of camera %d rejected\n", c);
  }

  // Pass 2: framesets through fusion (or the recorded unified) and the
  // evaluation.
  std::vector<CamSlot> slot(sc.ncams);
  for (auto &s : slot) s.Init();
  std::map<int64_t, skeleton> truth_by_frame;
  std::vector<unified_skeleton> recorded;
  lcmlog_rewind(log);
  // Truth and recorded skeletons first (they may come after the frames).
  while ((rc = lcmlog_next(log, &ev, err, sizeof(err))) == 1) {
    bool t = !std::strcmp(ev.channel, "MOCAP_TRUTH");
    bool u = !std::strcmp(ev.channel, "MOCAP_SKELETON");
    if (!t && !u) continue;
    skeleton s;
    int64_t utime, frame;
    int cam;
    float score[SKELETON_MAX_JOINTS];
    int8_t src[SKELETON_MAX_JOINTS];
    if (skeleton_msg_decode(ev.data, ev.len, &s, &utime, &frame, &cam, score, src,
                            why, sizeof(why)) < 0) {
      std::fprintf(stderr, "mocap-eval: %s: byte offset %lld: %s: %s\n", path,
                   static_cast<long long>(ev.offset), ev.channel, why);
      continue;
    }
    if (t) {
      truth_by_frame[frame] = s;
    } else {
      unified_skeleton us;
      std::memset(&us, 0, sizeof(us));
      us.utime = utime;
      us.frame = frame;
      us.layout = s.layout;
      for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
        for (int k = 0; k < 3; k++) us.joint[j].pos[k] = s.joint[j].pos[k];
        us.joint[j].state = s.joint[j].state;
        us.joint[j].score = score[j];
        us.joint[j].camera = src[j];
      }
      recorded.push_back(us);
    }
  }
  lcmlog_rewind(log);

  mocap::Evaluator evl;
  mocap::EvalOptions eo;
  eo.cloud_stride = 2;
  bool ev_init = false;
  mocap::Cloud cloud;
  cloud.Init(static_cast<size_t>(sc.ncams) * MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT / 4);
  frameset *fs = new frameset();
  std::memset(fs, 0, sizeof(*fs));
  fs->ncameras = sc.ncams;
  int64_t group_utime = 0, nsets = 0, bad = 0, fused = 0;
  bool open_group = false;
  Progress bar(progress, sc.framesets);
  std::vector<float> ideal(SKELETON_MAX_BONES, 0.0f);

  mocap::EvalHold hold;
  hold.Init(do_fuse ? fc.face_lookahead + fc.smooth_lookahead : 0);
  std::string owner[MOCAP_MAX_CAMERAS];
  std::function<void(unified_skeleton &)> take;
  auto flush = [&]() {
    if (!open_group) return;
    open_group = false;
    fs->frame = nsets;
    nsets++;
    bar.Step(nsets);
    unified_skeleton u;
    int r = 0;
    if (do_fuse) {
      r = fusion_step(fu, fs, &u);
      if (r < 0 && r != -EAGAIN && r != -ENODATA) return;  // a bad frameset
      for (int c = 0; c < sc.ncams; c++) {
        float res;
        int used;
        pose_known[c] = fusion_get_extrinsics(fu, c, &cam_pose[c], &res, &used) == 0 ||
                        pose_known[c];
      }
    } else {
      if (fused >= static_cast<int64_t>(recorded.size())) return;
      u = recorded[fused];
    }
    // This frameset's data waits in `hold` until its unified skeleton comes
    // out (later with look-ahead). The sim numbers truth by frameset = the
    // cameras' sequence.
    int64_t key = -1;
    for (int c = 0; c < sc.ncams; c++)
      if (fs->present[c]) {
        key = fs->cam[c].sequence;
        break;
      }
    auto it = truth_by_frame.find(key);
    mocap::EvalFrame f;
    f.frame = fs->frame;
    f.have_truth = it != truth_by_frame.end();
    if (f.have_truth) f.truth = it->second;
    f.ncams = sc.ncams;
    for (int c = 0; c < sc.ncams; c++) {
      f.present[c] = fs->present[c] && pose_known[c];
      f.facing_deg[c] = f.have_truth && pose_known[c]
                            ? FacingDeg(lay, f.truth, cam_pose[c].t)
                            : -1.0f;
      if (!f.present[c]) continue;
      f.cam[c] = fs->cam[c].skel;
      for (int j = 0; j < lay->njoints; j++)
        pose_apply(&cam_pose[c], fs->cam[c].skel.joint[j].pos, f.cam[c].joint[j].pos);
    }
    hold.Hold(fs->frame, f, fs->cam, cam_pose);
    if (r == -EAGAIN) return;  // the look-ahead filling
    take(u);
  };
  // A unified skeleton out of fusion (or the recording) against the data
  // its frameset left in `hold`.
  take = [&](unified_skeleton &u) {
    if (do_fuse) {
      // The report is of the frameset fusion processed last (cr.frame).
      for (int c = 0; c < sc.ncams; c++) {
        struct fusion_camera_report cr;
        if (fusion_camera_report(fu, c, &cr) == 0) hold.Judge(cr.frame, c, cr.front != 0);
      }
    } else {
      // The recording says which cameras contributed: judged front.
      for (int j = 0; j < lay->njoints; j++)
        if (u.joint[j].camera >= 0 && u.joint[j].camera < sc.ncams)
          hold.Judge(fs->frame, u.joint[j].camera, true);
      fused++;
      u.frame = fs->frame;
    }
    mocap::EvalHold::Slot *held = hold.Find(u.frame);
    if (!held) return;
    mocap::EvalFrame &e = held->f;
    e.uni = u;
    if (!ev_init) {
      // Ideal bones: the truth's first frame, or fusion's learned ones.
      if (e.have_truth) {
        ev_init = evl.Init(sc.layout, sc.ncams, nullptr, eo);
      } else if (fu && fusion_ideal_bones(fu, ideal.data()) == 1) {
        ev_init = evl.Init(sc.layout, sc.ncams, ideal.data(), eo);
      } else if (!fu) {
        skeleton_ideal_bone_lengths(lay, 1.75f, ideal.data());
        ev_init = evl.Init(sc.layout, sc.ncams, ideal.data(), eo);
      }
      if (!ev_init) return;
    }
    // The actor's points of the unified cloud (docs/fusion.md): front
    // cameras' depth, a floor cut 5 cm above y = 0, within 1 m of the
    // unified root's vertical axis.
    mocap::DepthView views[MOCAP_MAX_CAMERAS];
    const int nv = mocap::EvalHold::FrontViews(*held, views);
    if (nv > 0 && u.joint[lay->root].camera >= 0) {
      const float *root = u.joint[lay->root].pos;
      cloud.Build(views, nv, 2, 0.05f, root[0], root[2], 1.0f);
      e.cloud = cloud.xyz();
      e.npoints = static_cast<int>(cloud.size());
    }
    evl.Add(e);
  };

  while ((rc = lcmlog_next(log, &ev, err, sizeof(err))) == 1) {
    if (!CameraChannel(ev.channel)) continue;
    if (camera_msg_decode(ev.data, ev.len, &scratch.fb, why, sizeof(why)) < 0) {
      if (bad++ < 5)
        std::fprintf(stderr, "mocap-eval: %s: byte offset %lld: MOCAP_CAMERA: %s\n",
                     path, static_cast<long long>(ev.offset), why);
      continue;
    }
    const int c = scratch.fb.f.camera;
    if (c < 0 || c >= sc.ncams) continue;
    // each camera its first channel's (a fusion node's republished copy
    // of a capture node's frames skipped), as mocapd's replay does
    if (owner[c].empty()) owner[c] = ev.channel;
    if (owner[c] != ev.channel) continue;
    if (open_group && (fs->present[c] || std::llabs(scratch.fb.f.utime - group_utime) > 20000))
      flush();
    if (!open_group) {
      std::memset(fs->present, 0, sizeof(fs->present));
      group_utime = scratch.fb.f.utime;
      fs->utime = group_utime;
      open_group = true;
    }
    std::swap(slot[c], scratch);  // keep this frame's buffers in the slot
    scratch.fb.depth_buf = scratch.depth.data();
    scratch.fb.colour_buf = scratch.colour.data();
    slot[c].fb.depth_buf = slot[c].depth.data();
    slot[c].fb.colour_buf = slot[c].colour.data();
    fs->cam[c] = slot[c].fb.f;
    fs->present[c] = 1;
  }
  flush();
  if (do_fuse) {
    // The look-ahead's last framesets (as mocapd does at a replay's end).
    unified_skeleton u;
    int r;
    while ((r = fusion_drain(fu, &u)) != -ENOENT) {
      if (r < 0 && r != -ENODATA) break;
      take(u);
    }
  }
  if (rc < 0) std::fprintf(stderr, "mocap-eval: warning: %s\n", err);
  if (bad) std::fprintf(stderr, "mocap-eval: %lld malformed camera frames skipped\n",
                        static_cast<long long>(bad));
  delete fs;
  lcmlog_close(log);
  if (fu) fusion_destroy(fu);
  if (!ev_init || evl.frames() == 0) {
    std::fprintf(stderr, "mocap-eval: nothing to evaluate\n");
    return 1;
  }
  evl.Report(stdout);
  if (out_dir) {
    if (mkdir(out_dir, 0755) < 0 && errno != EEXIST) {
      std::fprintf(stderr, "mocap-eval: %s: %s\n", out_dir, std::strerror(errno));
      return 1;
    }
    std::string e;
    std::string rp = std::string(out_dir) + "/report.txt";
    FILE *fp = std::fopen(rp.c_str(), "w");
    if (!fp) {
      std::fprintf(stderr, "mocap-eval: %s: %s\n", rp.c_str(), std::strerror(errno));
      return 1;
    }
    evl.Report(fp);
    std::fclose(fp);
    if (!evl.WriteCsv(out_dir, &e) || !evl.Plot(std::string(out_dir) + "/bones.png", &e)) {
      std::fprintf(stderr, "mocap-eval: %s\n", e.c_str());
      return 1;
    }
    std::fprintf(stderr, "mocap-eval: wrote %s/{report.txt,bones.csv,xi.csv,mpjpe.csv,"
                 "front.csv,bones.png}\n", out_dir);
    if (plot) return WritePlots(evl, out_dir, sc.ncams, cam_pose, pose_known);
  }
  return 0;
}
