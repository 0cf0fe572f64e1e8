// test_learn.cpp - the learned ideal bone lengths (the B term's lengths,
// also used by the inferred-joint step) against the simulator's truth: after
// a take they are within 5 mm of the actor's bones, a left bone and its
// mirror share one length (pooled), and the estimate keeps improving after
// the first learn_frames framesets (refinement). 3 cameras on box, the
// sequence on which a first estimate from too few samples was 1.74 cm off
// (docs/fusion.md); stand-in face hints (scenario.h), 320x240 without
// colour: what is tested is the learning, not the face test.
#include <cmath>

#include "tests/fusion/scenario.h"
#include "tests/harness.h"

static bool Learned(const char *fopts, uint64_t seed, int frames,
                    mocap::Evaluator *ev, float *out, int *nb) {
  ScenarioResult r;
  fusion *fu = nullptr;
  // Simultaneous sampling (issue 17's offsets off): the learned left hand
  // sat 4.9 mm from the truth before the offsets, 0.1 mm inside the bar,
  // and 6.8 mm with the default 1 ms sampling jitter (with and without
  // align alike): a median of noisy lengths of a fast, short bone moving by
  // a millimetre, not the learner's doing. See the noise report.
  bool ok = RunScenario("box", 3, frames, seed,
                        "render_colour=0 sample_offsets_us=0 sample_jitter_us=0", fopts, 1, ev,
                        &r, &fu, 1);
  CHECK(ok && fu, "box, %d framesets through sim and fusion (%s)", frames, r.err);
  if (!fu) return false;
  int known = fusion_ideal_bones(fu, out);
  CHECK(known == 1, "ideal bones learned after %d framesets", frames);
  *nb = ev->layout()->nbones;
  fusion_destroy(fu);
  return known == 1;
}

int main() {
  uint64_t seed = test_seed();
  mocap::Evaluator ev;
  float id[SKELETON_MAX_BONES];
  int nb = 0;
  if (!Learned("face_detection=0", seed, 400, &ev, id, &nb)) return test_done();
  const skeleton_layout *lay = ev.layout();
  float worst = 0.0f;
  int worst_b = 0;
  for (int b = 0; b < nb; b++) {
    float e = std::fabs(id[b] - ev.ideal(b));
    if (e > worst) {
      worst = e;
      worst_b = b;
    }
  }
  CHECK(worst < 0.005f, "learned ideal lengths within 5 mm of the truth's bones "
        "(worst %s: %.4f vs %.4f m)", lay->bones[worst_b].name, id[worst_b],
        ev.ideal(worst_b));
  // Pooling: every bone whose mirror is another bone has its length.
  int pairs = 0, unequal = 0;
  for (int b = 0; b < nb; b++) {
    int mp = lay->mirror[lay->bones[b].parent], mc = lay->mirror[lay->bones[b].child];
    for (int b2 = 0; b2 < nb; b2++) {
      if (b2 == b || lay->bones[b2].parent != mp || lay->bones[b2].child != mc)
        continue;
      pairs++;
      unequal += id[b] != id[b2];
    }
  }
  CHECK(pairs >= 14 && unequal == 0, "left/right bones share one learned length "
        "(%d ordered pairs, %d unequal)", pairs, unequal);
  // Refinement: the estimate after 400 framesets is closer to the truth than
  // the one of the first learn_frames framesets alone (learn_frames = 10
  // and a take just long enough to make the first estimate).
  mocap::Evaluator ev0;
  float id0[SKELETON_MAX_BONES];
  int nb0 = 0;
  mocap::Evaluator ev1;
  float id1[SKELETON_MAX_BONES];
  int nb1 = 0;
  if (!Learned("face_detection=0 learn_frames=10", seed, 12, &ev0, id0, &nb0) ||
      !Learned("face_detection=0 learn_frames=10", seed, 400, &ev1, id1, &nb1))
    return test_done();
  double e0 = 0, e1 = 0;
  for (int b = 0; b < nb; b++) {
    e0 += std::fabs(id0[b] - ev0.ideal(b));
    e1 += std::fabs(id1[b] - ev1.ideal(b));
  }
  e0 /= nb;
  e1 /= nb;
  printf("# mean |learned - truth|: first estimate (10 framesets) %.4f m, "
         "refined over 400 framesets %.4f m\n", e0, e1);
  CHECK(e1 < e0, "refined ideal lengths closer to the truth than the first "
        "estimate (%.4f vs %.4f m)", e1, e0);
  return test_done();
}
