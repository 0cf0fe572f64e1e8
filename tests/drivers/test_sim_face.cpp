// test_sim_face.cpp - the simulator's face against the REAL OpenCV Haar
// cascades (opencv-data): frontal (default and alt2) and profile, both
// profile directions through a flipped image, searched in a head ROI
// around the projected true head joint (a full-frame search is too slow,
// docs/facts.md). The face must be found in >= 90 % of frames where the actor
// faces a sensor within 30 deg, and in <= 2 % where it faces away (> 120).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wcast-qual"
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#pragma GCC diagnostic pop

#include "drivers/sim/sim.h"
#include "tests/harness.h"

namespace {

const char *kDir = "/usr/share/opencv4/haarcascades/";

struct Detectors {
  cv::CascadeClassifier frontal, alt2, profile;
};

// Any face in the head ROI of camera c? Returns 1 frontal, 2 profile, 0.
int FindFace(Detectors &d, const camera_frame &f, const pose &ext,
             const float head_w[3]) {
  float hc[3], u, v;
  pose_apply_inverse(&ext, head_w, hc);
  if (camera_project(&f.k, hc, &u, &v) != 0) return 0;
  // ROI: 0.4 m square around the head at its depth, scaled so that the
  // head is about 90 px tall (the cascades' windows start at 24 px).
  int side = static_cast<int>(f.k.fx * 0.4f / hc[2]);
  cv::Rect roi(static_cast<int>(u) - side / 2, static_cast<int>(v) - side / 2,
               side, side);
  roi &= cv::Rect(0, 0, f.k.width, f.k.height);
  if (roi.width < 8 || roi.height < 8) return 0;
  cv::Mat rgb(f.k.height, f.k.width, CV_8UC3,
              const_cast<uint8_t *>(f.colour));
  cv::Mat grey, big;
  cv::cvtColor(rgb(roi), grey, cv::COLOR_RGB2GRAY);
  double scale = 150.0 / side;
  cv::resize(grey, big, cv::Size(), scale, scale, cv::INTER_LINEAR);
  cv::equalizeHist(big, big);
  std::vector<cv::Rect> faces;
  cv::Size minsz(30, 30);
  d.frontal.detectMultiScale(big, faces, 1.1, 3, 0, minsz);
  if (!faces.empty()) return 1;
  d.alt2.detectMultiScale(big, faces, 1.1, 3, 0, minsz);
  if (!faces.empty()) return 1;
  d.profile.detectMultiScale(big, faces, 1.1, 3, 0, minsz);
  if (!faces.empty()) return 2;
  cv::Mat flipped;
  cv::flip(big, flipped, 1);
  d.profile.detectMultiScale(flipped, faces, 1.1, 3, 0, minsz);
  if (!faces.empty()) return 2;
  return 0;
}

}  // namespace

int main() {
  Detectors d;
  std::string dir(kDir);
  if (!d.frontal.load(dir + "haarcascade_frontalface_default.xml") ||
      !d.alt2.load(dir + "haarcascade_frontalface_alt2.xml") ||
      !d.profile.load(dir + "haarcascade_profileface.xml"))
    test_skip("OpenCV cascades not installed (opencv-data)");

  sim_options o;
  char err[256], why[128];
  sim_options_default(&o);
  o.seed = test_seed();
  o.frames = 330;  // two laps of the walk circle: every yaw, every camera
  o.start_utime = 1;
  const char *build = getenv("BUILD");
  std::string face = std::string(build ? build : "build") + "/share/face.ppm";
  CHECK(sim_options_set(&o, "face_image", face.c_str(), why, sizeof(why)) ==
            0,
        "face_image = %s accepted", face.c_str());
  sim *s = sim_create(&o, err, sizeof(err));
  if (!s) {
    CHECK(0, "sim_create: %s", err);
    return test_done();
  }
  frameset fs;
  skeleton truth;
  int front_n = 0, front_hit = 0, back_n = 0, back_hit = 0, side_n = 0,
      side_hit = 0;
  const int head = skeleton_layout_get(o.layout)->head;
  for (int i = 0; sim_next(s, &fs, &truth) == 0; i++) {
    if (i % 2) continue;  // every other frameset keeps the test short
    for (int c = 0; c < fs.ncameras; c++) {
      if (!fs.present[c]) continue;
      double yaw = sim_facing_deg(s, c);
      if (yaw > 30 && yaw <= 120 && i % 6) continue;
      pose ext;
      sim_extrinsics(s, c, &ext);
      int hit = FindFace(d, fs.cam[c], ext, truth.joint[head].pos) != 0;
      if (getenv("FACE_DEBUG") && ((yaw <= 30 && !hit) || (yaw > 120 && hit)))
        std::printf("# frame %d cam %d yaw %.1f hit %d\n", i, c, yaw, hit);
      if (yaw <= 30) {
        front_n++;
        front_hit += hit;
      } else if (yaw > 120) {
        back_n++;
        back_hit += hit;
      } else {
        side_n++;
        side_hit += hit;
      }
    }
  }
  sim_destroy(s);
  std::printf("# faced <= 30 deg: %d/%d found; 30..120: %d/%d; > 120: %d/%d\n",
              front_hit, front_n, side_hit, side_n, back_hit, back_n);
  CHECK(front_n >= 50, "enough frames facing a sensor within 30 deg (%d)",
        front_n);
  CHECK(back_n >= 50, "enough frames facing away > 120 deg (%d)", back_n);
  CHECK(front_hit >= 0.9 * front_n,
        "cascades find the face in >= 90%% of frames faced within 30 deg "
        "(%.1f%%)",
        100.0 * front_hit / (front_n ? front_n : 1));
  CHECK(back_hit <= 0.02 * back_n,
        "cascades find a face in <= 2%% of frames facing away > 120 deg "
        "(%.1f%%)",
        100.0 * back_hit / (back_n ? back_n : 1));
  return test_done();
}
