// dev_tracker.cpp - development driver: one scenario, verbose figures.
// Not a test (the runner runs test_*): tools for the tracker's author.
#include <cstdio>
#include <cstdlib>

#include "tracker_run.h"

int main(int argc, char **argv) {
  const char *sc = argc > 1 ? argv[1] : "walk";
  int frames = argc > 2 ? atoi(argv[2]) : 300;
  uint64_t seed = argc > 3 ? strtoull(argv[3], nullptr, 0) : 1;
  const char *opts = argc > 4 ? argv[4] : "";
  const char *topts = argc > 5 ? argv[5] : "";
  int verbose = getenv("V") ? atoi(getenv("V")) : 0;
  TrackerRun r;
  if (!RunTracker(sc, 4, frames, seed, opts, topts, &r, getenv("FACED") ? atof(getenv("FACED")) : 60.0f, verbose)) {
    std::printf("run failed: %s\n", r.err);
    return 1;
  }
  for (int c = 0; c < r.ncams; c++)
    std::printf("cam %d: tracker %.3f m (kinect %.3f) faced %d tracked %d "
                "swapped %d present %d/%d height %.2f zbias %.3f\n", c, r.mpjpe(c),
                r.kinect(c), r.faced_frames[c], r.faced_tracked[c],
                r.swapped[c], r.present_tracked[c], r.present_frames[c],
                r.height_est[c], r.zbias(c));
  const skeleton_layout *l = skeleton_layout_get(20);
  for (int j = 0; j < 20; j++)
    std::printf("  %-16s %.3f  z %+.3f\n", l->joint_names[j],
                r.joint_n[j] ? r.joint_sum[j] / r.joint_n[j] : -1.0,
                r.joint_n[j] ? r.joint_zsum[j] / r.joint_n[j] : 0.0);
  std::printf("entries %d acquired after frames:", r.entries);
  for (int a : r.acquire_frames) std::printf(" %d", a);
  std::printf("\n");
  std::printf("acq %d losses %d ghosts %d cost p50 %.0f p99 %.0f max %.0f us\n",
              r.acquisitions, r.losses, r.ghost_frames, r.Percentile(0.5),
              r.Percentile(0.99), r.Percentile(1.0));
  return 0;
}
