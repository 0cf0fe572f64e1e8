// dev_all.cpp - development summary over the scenarios (not a test).
#include <cstdio>
#include <cstdlib>
#include "tracker_run.h"
int main(int argc, char **argv) {
  int frames = argc > 1 ? atoi(argv[1]) : 300;
  uint64_t seed = argc > 2 ? strtoull(argv[2], nullptr, 0) : 1;
  const char *opts = argc > 3 ? argv[3] : "";
  const char *topts = argc > 4 ? argv[4] : "";
  const char *sc[] = {"walk", "turn", "box", "idle", "crouch"};
  double tot = 0; int totn = 0;
  for (const char *s : sc) {
    TrackerRun r;
    if (!RunTracker(s, 4, frames, seed, opts, topts, &r)) { printf("%s: %s\n", s, r.err); continue; }
    std::vector<double> v = r.frame_err; std::sort(v.begin(), v.end());
    int bad = 0; for (double e : v) bad += e > 0.10;
    int sw = 0; for (int c = 0; c < 4; c++) sw += r.swapped[c];
    double mean = 0; for (double e : v) mean += e; mean /= v.size() ? v.size() : 1;
    printf("%-7s mean %.3f median %.3f p90 %.3f bad(>10cm) %4.1f%% swaps %d worstcam %.3f kin %.3f acq %d p99 %.1fms\n", s, mean,
           v.empty() ? 0 : v[v.size() / 2], v.empty() ? 0 : v[v.size() * 9 / 10], 100.0 * bad / std::max<size_t>(1, v.size()), sw, r.worst(),
           r.kinect(0) == r.kinect(0) ? r.kinect(0) : r.kinect(1), r.acquisitions, r.Percentile(0.99) / 1000);
    tot += mean; totn++;
  }
  printf("overall mean %.4f\n", tot / totn);
}
