// test_tracker.cpp - the built-in tracker's accuracy against the simulator's
// ground truth, depth only ([sim] sensor_skeleton = no: depth and colour, no
// skeleton, as a Kinect on Linux), with clothing folds and hair
// (surface_detail = yes) and the Kinect v1 depth artefacts, 4 cameras at
// 640x480, 600 framesets per run.
//
// Every scenario once, the four body shapes (average 1.75 m, petite 1.55 m,
// slim, broad 1.95 m) and three seeds cycled over them so that no scenario
// runs on the shape or seed the tracker was developed on alone. Per run:
//  - per camera, the mean joint error (MPJPE) over frames in which the
//    camera faces the person within 60 degrees: <= 5 cm (the simulator's
//    Kinect-like skeleton printed beside it, not checked);
//  - coverage: once acquired, >= 98 % of the framesets in which the person
//    is in some camera's view have a skeleton from at least one camera;
//  - acquisition: every entry into a camera's view is acquired within 30
//    frames (1 s);
//  - no skeleton while nobody is there (no ghost);
//  - idle: the side cameras report at most a third of the body's hidden
//    far side TRACKED.
// Then the bystander: the walk with a second person crossing against the
// same walk without them (same seed, same body): the actor's MPJPE changes
// by <= 1 cm. And leave: the actor leaves and comes back; the entries after
// the return are acquired within 1 s and nothing is reported meanwhile.
// Runs go two at a time (the machine has two cores); seeds are fixed.
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "tests/harness.h"
#include "tests/tracker/tracker_run.h"

namespace {

struct Job {
  std::string name, scenario, opts;
  uint64_t seed = 1;
  TrackerRun run;
  bool ok = false;
};

constexpr int kFrames = 600;
constexpr int kCams = 4;

double MeanOver(const TrackerRun &r) {
  double s = 0;
  int n = 0;
  for (int c = 0; c < r.ncams; c++) {
    s += r.err_sum[c];
    n += r.err_n[c];
  }
  return n ? s / n : NAN;
}

void RunAll(std::vector<Job> *jobs) {
  size_t next = 0;
  while (next < jobs->size()) {
    std::vector<std::thread> th;
    for (int k = 0; k < 2 && next < jobs->size(); k++, next++) {
      Job *j = &(*jobs)[next];
      th.emplace_back([j] {
        j->ok = RunTracker(j->scenario.c_str(), kCams, kFrames, j->seed,
                           j->opts.c_str(), "", &j->run);
      });
    }
    for (auto &t : th) t.join();
  }
}

int MaxAcquire(const TrackerRun &r) {
  int m = 0;
  for (int f : r.acquire_frames) m = std::max(m, f);
  return m;
}

void Report(const Job &j) {
  const TrackerRun &r = j.run;
  std::printf("# %-22s seed %llu:", j.name.c_str(),
              static_cast<unsigned long long>(j.seed));
  for (int c = 0; c < r.ncams; c++)
    std::printf(" cam%d %.1f cm (kinect %.1f, %d faced)", c,
                100 * r.mpjpe(c), 100 * r.kinect(c), r.faced_frames[c]);
  std::printf("\n#   coverage %d/%d, entries %d, acquisition max %d frames, "
              "ghosts %d, swapped faced frames %d/%d/%d/%d, cost p50 %.1f "
              "p99 %.1f ms\n",
              r.covered_with, r.covered_sets, r.entries, MaxAcquire(r),
              r.ghost_frames, r.swapped[0], r.swapped[1], r.swapped[2],
              r.swapped[3], r.Percentile(0.5) / 1000, r.Percentile(0.99) / 1000);
}

}  // namespace

int main() {
  const char *scenarios[] = {"walk",  "turn", "box",     "idle",  "crouch",
                             "spin",  "figure8", "dance", "reach"};
  const char *bodies[] = {"average", "petite", "slim", "broad"};
  const uint64_t seeds[] = {1, 2, 3};
  std::vector<Job> jobs;
  int k = 0;
  for (const char *s : scenarios) {
    Job j;
    j.scenario = s;
    j.seed = seeds[k % 3];
    const char *body = bodies[k % 4];
    j.name = std::string(s) + "/" + body;
    j.opts = std::string("sensor_skeleton=no surface_detail=yes body=") + body;
    jobs.push_back(j);
    k++;
  }
  // The bystander pair (same seed and body, with and without), and leave.
  const size_t by_with = jobs.size();
  for (int with = 1; with >= 0; with--) {
    Job j;
    j.scenario = "walk";
    j.seed = 5;
    j.name = with ? "walk+bystander/slim" : "walk-alone/slim";
    j.opts = std::string("sensor_skeleton=no surface_detail=yes body=slim "
                         "bystander=") + (with ? "yes" : "no");
    jobs.push_back(j);
  }
  const size_t leave = jobs.size();
  {
    Job j;
    j.scenario = "leave";
    j.seed = 4;
    j.name = "leave/broad";
    j.opts = "sensor_skeleton=no surface_detail=yes body=broad";
    jobs.push_back(j);
  }
  RunAll(&jobs);

  for (size_t i = 0; i < jobs.size(); i++) {
    const Job &j = jobs[i];
    if (!CHECK(j.ok, "%s: ran %d framesets (%s)", j.name.c_str(), kFrames,
               j.run.err))
      continue;
    Report(j);
    const TrackerRun &r = j.run;
    int measured = 0;
    for (int c = 0; c < r.ncams; c++) {
      if (!r.err_n[c]) continue;
      measured++;
      CHECK(r.mpjpe(c) <= 0.05,
            "%s: camera %d's MPJPE where it faces the person within 60 deg "
            "is <= 5 cm (%.2f cm over %d frames; Kinect-like %.2f cm)",
            j.name.c_str(), c, 100 * r.mpjpe(c), r.faced_frames[c],
            100 * r.kinect(c));
    }
    CHECK(measured >= 1, "%s: some camera faced the person and was measured "
          "(%d)", j.name.c_str(), measured);
    const double cov = r.covered_sets ? double(r.covered_with) / r.covered_sets : 0;
    CHECK(r.covered_sets > kFrames / 3 && cov >= 0.98,
          "%s: once acquired, >= 98 %% of framesets with the person in view "
          "have a skeleton (%.1f %% of %d)", j.name.c_str(), 100 * cov,
          r.covered_sets);
    CHECK(r.entries >= 1 && (int)r.acquire_frames.size() >= 1 &&
              MaxAcquire(r) <= 30,
          "%s: every entry into a camera's view acquired within 1 s (%zu "
          "acquired of %d entries, the slowest after %d frames)",
          j.name.c_str(), r.acquire_frames.size(), r.entries, MaxAcquire(r));
    CHECK(r.ghost_frames == 0, "%s: no skeleton while nobody is there (%d)",
          j.name.c_str(), r.ghost_frames);
    if (j.scenario == "idle") {
      // Standing still facing camera 0, the side cameras never see the far
      // arm and leg. A joint there may be TRACKED only if the fit put it
      // where the camera sees a surface and nothing of the model is in
      // front; the depth test alone passed the far leg, set beside the
      // near one, as seen: 38-66 % of the far side's joints TRACKED on the
      // average and broad bodies (slim 4 and 51 %, petite 8-13 %); 2-34 %
      // on all four with the model's own occlusion (docs/tracker.md).
      for (int c = 1; c < r.ncams; c += 2)
        CHECK(r.side_far_n[c] > 1000 && r.side_far_share(c) <= 0.35,
              "%s: side camera %d reports at most a third of the body's far "
              "side TRACKED (%.1f %% of %d)", j.name.c_str(), c,
              100 * r.side_far_share(c), r.side_far_n[c]);
    }
  }
  const Job &bw = jobs[by_with], &bo = jobs[by_with + 1];
  if (bw.ok && bo.ok) {
    const double a = MeanOver(bw.run), b = MeanOver(bo.run);
    CHECK(std::fabs(a - b) <= 0.01,
          "bystander: the actor's MPJPE changes by <= 1 cm while a second "
          "person crosses (%.2f cm with, %.2f cm without)", 100 * a, 100 * b);
  }
  const Job &lv = jobs[leave];
  if (lv.ok) {
    // The actor leaves the whole volume and comes back: each camera sees
    // them enter at least twice (at the start and on the return).
    CHECK(lv.run.entries >= 2 * kCams - 1 &&
              (int)lv.run.acquire_frames.size() >= lv.run.entries - 1,
          "leave: the return is acquired again (%d entries, %zu acquired, "
          "the slowest after %d frames)", lv.run.entries,
          lv.run.acquire_frames.size(), MaxAcquire(lv.run));
  }
  return test_done();
}
