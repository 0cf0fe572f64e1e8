// extremity.h - the ends of the body in one camera's depth: the points of
// the person's region farthest from the torso along the surface (geodesic
// distance over the depth image, which breaks where the depth jumps: an
// arm in front of the chest is reached through the shoulder, not through
// the chest). Head, hands and feet are such ends whatever the pose (Plagemann
// et al. 2010; Baak et al. 2011, cited by the paper). The fit uses them to
// follow fast limbs that ICP alone loses (a punch moves a hand 15 cm per
// frame).
//
// Internal to tracker/. Storage comes from Init(); Find() allocates nothing.
#ifndef MOCAP_TRACKER_EXTREMITY_H
#define MOCAP_TRACKER_EXTREMITY_H

#include <cstdint>
#include <vector>

#include "body.h"
#include "scene.h"

namespace mocap {
namespace track {

constexpr int kMaxExtremities = 6;

struct Extremity {
  Vec3 p;          // camera frame, on the surface
  float geo_m;     // geodesic distance from the torso centre
  int pixel;       // working pixel
};

class Extremities {
 public:
  void Init(int max_pixels);
  // Geodesic ends of the scene's actor region, starting from the actor
  // pixel nearest `centre` (camera frame). Returns how many were found.
  int Find(const Scene &sc, const Vec3 &centre, Extremity *out);

 private:
  void Relax(const Scene &sc, int src);
  std::vector<float> dist_;
  std::vector<int> heap_;       // binary heap of pixels by dist_
  std::vector<int> pos_;        // pixel -> heap slot, -1 none
  int nheap_ = 0;
  void Push(int i);
  int Pop();
  void Up(int slot);
  void Down(int slot);
};

}  // namespace track
}  // namespace mocap

#endif  // MOCAP_TRACKER_EXTREMITY_H
