// scene.h - what one camera sees of its room and the people in it: the
// working image (a fixed lower resolution), the floor plane, a background
// model of the room (learned at start, kept current where nothing moves),
// the foreground, and the people as regions of a plan view (a top-down grid
// on the floor: one region per person standing in the volume; a person's
// arms and legs join their region, two people apart stay apart).
//
// Internal to tracker/. All storage is allocated by Init(); Prepare() and
// Commit() allocate nothing.
#ifndef MOCAP_TRACKER_SCENE_H
#define MOCAP_TRACKER_SCENE_H

#include <cstddef>
#include <cstdint>
#include <vector>

#include "body.h"
#include "model/frame.h"

namespace mocap {
namespace track {

// Labels of working pixels.
enum PixelLabel : uint8_t {
  kPxInvalid = 0,   // no reading, or out of range
  kPxBackground,    // the room as learned
  kPxFloor,         // on the floor plane
  kPxForeground,    // anything else: people, things put down
};

// A person-sized region of the plan view.
struct Region {
  int id;             // plan label
  int npix;           // working pixels
  Vec3 centroid;      // of its points, camera frame
  float top_m;        // highest point above the floor
  float bottom_m;     // lowest point above the floor
  float extent_m;     // largest plan-view extent
  float plan[2];      // plan-view centroid (lateral, forward), m
  bool person;        // passes the person test
  bool border;        // touches the image border (partly out of view)
};

constexpr int kMaxRegions = 16;

class Scene {
 public:
  // max_w x max_h: the largest input; work_w: the working image's width.
  bool Init(int max_w, int max_h, int work_w, float max_range_m,
            int min_region_px);
  void Reset();

  // Build the working image and the foreground of a frame, and find the
  // regions. Returns false for a frame it cannot use (size beyond Init).
  bool Prepare(const camera_frame &f);
  // After the tracker chose the actor's region (or -1): label the actor's
  // pixels, the distance transform of its silhouette, and learn the
  // background everywhere no person is.
  void Commit(int actor_region, const Vec3 *actor_points, int nactor_points);

  // Working image.
  int w() const { return ww_; }
  int h() const { return wh_; }
  int stride() const { return st_; }
  float fx() const { return fx_; }  // working-pixel focal lengths
  float fy() const { return fy_; }
  float cx() const { return cx_; }
  float cy() const { return cy_; }
  float z(int i) const { return z_[i]; }
  const Vec3 &xyz(int i) const { return xyz_[i]; }
  uint8_t label(int i) const { return label_[i]; }
  int region_of(int i) const { return pix_region_[i]; }
  bool Project(const Vec3 &p, float *u, float *v) const;  // working pixels

  // Floor: n.p + d = 0 with n up (camera frame); known() false before.
  bool floor_known() const { return floor_known_; }
  const Vec3 &up() const { return up_; }
  float floor_d() const { return floor_d_; }
  float Height(const Vec3 &p) const { return up_.dot(p) + floor_d_; }

  int nregions() const { return nreg_; }
  const Region &region(int r) const { return reg_[r]; }

  // After Commit: the actor's silhouette and its distance transform
  // (working pixels to the nearest actor pixel; 0 inside).
  bool actor(int i) const { return actor_[i] != 0; }
  float dt(int i) const { return dt_[i]; }
  // The actor's pixels, as a list (after Commit).
  int nactor() const { return nactor_; }
  int actor_pixel(int k) const { return actor_list_[k]; }
  // Depth seen at a working pixel, 0 if none.
  float seen(int x, int y) const { return z_[y * ww_ + x]; }

 private:
  void WorkingImage(const camera_frame &f);
  void FitFloor();
  void Label();
  void PlanRegions();
  void LearnBackground();
  void DistanceTransform();

  int max_ww_ = 0, max_wh_ = 0, work_w_ = 160;
  int ww_ = 0, wh_ = 0, st_ = 1, in_w_ = 0, in_h_ = 0;
  float fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0;
  float max_range_ = 5.5f;
  int min_region_px_ = 60;
  int64_t frames_ = 0;
  uint32_t rng_ = 12345;
  // per working pixel
  std::vector<float> z_;
  std::vector<Vec3> xyz_;
  std::vector<uint8_t> label_;
  std::vector<float> bg_;        // learned room depth, m (0 unknown)
  std::vector<uint16_t> still_;  // frames the foreground stayed put
  std::vector<float> last_z_;
  std::vector<int16_t> pix_cell_;   // plan cell (row-major), -1 none
  std::vector<int8_t> pix_region_;  // region, -1 none
  std::vector<uint8_t> actor_;
  std::vector<float> dt_;
  std::vector<int> actor_list_;
  int nactor_ = 0;
  int box_[4] = {1 << 20, 1 << 20, -1, -1};  // actor x0, y0, x1, y1
  // floor
  bool floor_known_ = false;
  Vec3 up_ = Vec3(0, 1, 0);
  float floor_d_ = 1.0f;
  int floor_inliers_ = 0;
  // plan view
  int pw_ = 0, ph_ = 0;
  float cell_ = 0.08f;
  Vec3 lat_ = Vec3(1, 0, 0), fwd_ = Vec3(0, 0, 1);
  std::vector<uint16_t> cell_count_;
  std::vector<int16_t> cell_label_;
  std::vector<int> uf_;
  int nreg_ = 0;
  Region reg_[kMaxRegions];
};

}  // namespace track
}  // namespace mocap

#endif  // MOCAP_TRACKER_SCENE_H
