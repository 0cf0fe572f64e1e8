// mocap-mkface - cut the face out of a real photograph for the simulator.
//
// Usage: mocap-mkface PHOTO OUT.ppm
// Runs the real OpenCV frontal cascade on the photograph, takes the largest
// face, widens the box so hair and chin come along, and writes it as a
// binary PPM (P6) that the C simulator reads without OpenCV.
#include <cstdio>
#include <vector>

// OpenCV's headers do not build under our -Wcast-qual -Werror.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wcast-qual"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#pragma GCC diagnostic pop

int main(int argc, char **argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: mocap-mkface PHOTO OUT.ppm\n");
    return 2;
  }
  cv::Mat img = cv::imread(argv[1], cv::IMREAD_COLOR);
  if (img.empty()) {
    std::fprintf(stderr, "mocap-mkface: %s: cannot read image\n", argv[1]);
    return 1;
  }
  const char *cascade =
      "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
  cv::CascadeClassifier det;
  if (!det.load(cascade)) {
    std::fprintf(stderr, "mocap-mkface: %s: cannot load cascade\n", cascade);
    return 1;
  }
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  std::vector<cv::Rect> faces;
  det.detectMultiScale(grey, faces, 1.1, 4, 0, cv::Size(24, 24));
  if (faces.empty()) {
    std::fprintf(stderr, "mocap-mkface: %s: no face found\n", argv[1]);
    return 1;
  }
  cv::Rect best = faces[0];
  for (const cv::Rect &r : faces)
    if (r.area() > best.area()) best = r;
  // Widen a little: the cascade box is brows-to-mouth; a head texture wants
  // the forehead and chin too, but no shirt below the chin.
  int mx = best.width / 8, mtop = best.height / 5, mbot = best.height / 12;
  cv::Rect box(best.x - mx, best.y - mtop, best.width + 2 * mx,
               best.height + mtop + mbot);
  box &= cv::Rect(0, 0, img.cols, img.rows);
  cv::Mat rgb;
  cv::cvtColor(img(box), rgb, cv::COLOR_BGR2RGB);
  FILE *f = std::fopen(argv[2], "wb");
  if (!f) {
    std::perror(argv[2]);
    return 1;
  }
  std::fprintf(f, "P6\n%d %d\n255\n", rgb.cols, rgb.rows);
  for (int y = 0; y < rgb.rows; y++)
    std::fwrite(rgb.ptr(y), 3, static_cast<size_t>(rgb.cols), f);
  if (std::fclose(f) != 0) {
    std::perror(argv[2]);
    return 1;
  }
  std::printf("mocap-mkface: face %dx%d at (%d,%d) -> %s\n", box.width,
              box.height, box.x, box.y, argv[2]);
  return 0;
}
