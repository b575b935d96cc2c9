// The projector-camera forward model (docs/projector.md, "The model"): every
// method of the `projector` family is checked through it.
//
// Projectors light a planar screen, the *canvas* (its pixels are the unit of
// screen position), whose reflectance is an image F (white by default), under
// ambient light e. A camera whose mapping to the canvas is calibrated sees the
// screen. Per projector: a resolution; a homography from projector pixels to
// canvas pixels; a response (black level + (1 - black) · drive^gamma) through
// per-channel primaries; a per-channel lateral offset (misregistration);
// optionally a Gaussian defocus; a brightness falloff from the keystone (the
// homography's area change) and vignetting. Per camera: a resolution, the
// homography canvas -> camera, a gamma response, Gaussian noise from a seeded
// hash (the same capture index gives the same noise), and quantization.
//
// Coordinates: pixel (i, j) of any image covers [i, i+1) x [j, j+1); its
// centre is (i + 0.5, j + 0.5).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/image.h"

namespace compdisp::projector {

using Mat3 = Eigen::Matrix3d;

struct Point2 {
    double x = 0, y = 0;
};

// h · (x, y, 1), dehomogenised.
inline Point2 apply(const Mat3& h, double x, double y) {
    const double w = h(2, 0) * x + h(2, 1) * y + h(2, 2);
    return {(h(0, 0) * x + h(0, 1) * y + h(0, 2)) / w, (h(1, 0) * x + h(1, 1) * y + h(1, 2)) / w};
}

// The homography taking the four points `from` to `to` (exact, by DLT), or a
// zero matrix when three of either set are collinear.
Mat3 homography_from_corners(const std::array<Point2, 4>& from, const std::array<Point2, 4>& to);
// The frame corners of a w x h image, clockwise from the top left.
std::array<Point2, 4> frame_corners(int width, int height);

struct ProjectorSpec {
    std::string name;
    int width = 640, height = 400;
    Mat3 to_canvas = Mat3::Identity();  // projector pixel -> canvas pixel
    double peak_nits = 200;   // white on a white screen at the projector's centre, cd/m²
    double black_level = 0.002;  // light at drive 0, as a fraction of the peak
    double gamma = 2.2;       // drive -> light
    Mat3 primaries = Mat3::Identity();  // column k: RGB light of channel k at full drive (gain included)
    std::array<Point2, 3> channel_offset{};  // where channel c lands, shifted by this, in projector pixels
    double defocus_sigma = 0;  // Gaussian PSF, projector pixels (0: in focus)
    double vignetting = 0;     // brightness 1 - v·r² (r: distance from the centre / half-diagonal)
    int bits = 8;              // drive code depth
};

struct CameraSpec {
    int width = 640, height = 400;
    Mat3 from_canvas = Mat3::Identity();  // canvas pixel -> camera pixel (the calibrated camera)
    double gamma = 2.2;       // linear light -> code is light^(1/gamma)
    double white_nits = 0;    // radiance that saturates the camera (resolved at parse: 0 = auto)
    double noise = 0.01;      // Gaussian noise, standard deviation in code units [0, 1]
    int bits = 8;
    unsigned seed = 1;
    int supersample = 2;      // n x n samples per camera pixel
};

struct ScreenSpec {
    int width = 640, height = 400;  // the canvas, pixels
    std::shared_ptr<const Image> reflectance;  // RGB linear, canvas size; null: white (1)
    std::string reflectance_label = "white";
    std::array<double, 3> ambient_nits{1, 1, 1};  // ambient light reflected by a white screen, cd/m²
    std::array<double, 2> size_m{0, 0};           // physical size (only for projector poses)
};

struct Setup {
    ScreenSpec screen;
    std::vector<ProjectorSpec> projectors;
    CameraSpec camera;
    std::string source;  // the description's file, for messages
};

// What a projector emits for a drive image (projector size, RGB, values in
// [0, 1]): relative light per channel after the response and the primaries,
// blurred by the defocus PSF. The black level is included.
Image emitted_light(const ProjectorSpec& p, const Image& drive);

// The screen's radiance in cd/m² (canvas size, RGB): the light of every
// projector (drives[i] for projector i, projector size) plus the ambient,
// times the reflectance. This is what a viewer facing the screen sees.
Image screen_radiance(const Setup& s, const std::vector<Image>& drives);

// The brightness of projector p at canvas point x relative to its centre
// (keystone area change and vignetting); 0 outside its frame.
double relative_brightness(const ProjectorSpec& p, Point2 projector_point);

// What the camera records of a screen radiance: code values in [0, 1]
// (camera size, RGB), with noise drawn for capture number `capture_index`.
Image capture(const CameraSpec& c, const Image& radiance, std::uint64_t capture_index);

// One capture with projector `index` showing `drive` and the others black;
// `counter` numbers the captures (each its own noise) and is advanced.
Image capture_projector(const Setup& s, std::size_t index, const Image& drive, std::uint64_t& counter);

// The camera's codes back to radiance (the camera is calibrated: its
// response and white are known), cd/m².
Image camera_to_radiance(const CameraSpec& c, const Image& codes);

// Camera pixels resampled onto the canvas (bilinear through the camera
// homography); `coverage` (optional) is 1 where the canvas point is inside
// the camera's frame.
Image camera_to_canvas(const CameraSpec& c, const Image& camera_image, int canvas_width, int canvas_height,
                       Image* coverage = nullptr);

// The canvas region (1 / 0, canvas size, 1 channel) that a projector lights,
// for the homography `to_canvas`.
Image footprint(const Mat3& to_canvas, int projector_width, int projector_height, int canvas_width,
                int canvas_height);

// Bilinear sample of channel `c` at continuous position (x, y), pixel centres
// at +0.5; `outside` beyond the image (edges clamped within half a pixel).
float sample_bilinear(const Image& img, double x, double y, int c, float outside);

// The camera white that `auto` resolves to: 1.2 x the brightest screen
// radiance with every projector at full white.
double auto_camera_white(const Setup& s);

}  // namespace compdisp::projector
