// calib_file.h - a rig's extrinsics in a text file (calibration_file):
// saved at exit so the next start begins from what was calibrated, loaded
// at start as given extrinsics (fusion.h's fusion_save_calibration and
// fusion_load_calibration).
//
// Format: '#' comments and blank lines; one line per known camera,
//   camera N r00 r01 r02 r10 r11 r12 r20 r21 r22 tx ty tz residual_m joints
// world from camera, row-major rotation, metres. Loading checks every line:
// the camera id within the rig, finite values, a rotation (orthonormal,
// determinant +1).
//
// Stdio only; called at start and exit, never per frame. Errors: 0 or a
// negative errno, with err naming the file, line and what was expected.
// Internal C++ header.
#ifndef MOCAP_FUSION_CALIB_FILE_H
#define MOCAP_FUSION_CALIB_FILE_H

#include <Eigen/Core>
#include <cstddef>

#include "../model/frame.h"
#include "calib.h"

namespace mocap {

// A pose as a rigid transform: false unless finite and a rotation
// (orthonormal with determinant +1, to float precision).
bool PoseToRigid(const pose &p, Eigen::Matrix3d *r, Eigen::Vector3d *t);

// The known cameras of c (0..ncameras) into path.
int SaveCalibrationFile(const Calibrator &c, int ncameras, const char *path,
                        char *err, size_t errlen);

// Each line of path given to c (Calibrator::SetGiven) for cameras
// 0..ncameras; stops at the first bad line (the cameras before it stay
// given).
int LoadCalibrationFile(Calibrator *c, int ncameras, const char *path,
                        char *err, size_t errlen);

}  // namespace mocap

#endif  // MOCAP_FUSION_CALIB_FILE_H
