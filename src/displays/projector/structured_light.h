// Geometric calibration by structured light (docs/projector.md,
// "Calibration"): Gray-code column and row patterns, each with its inverse,
// captured through the projector-camera model, decoded per camera pixel, and a
// homography camera -> projector fitted per projector (normalised DLT, then
// RANSAC and iteratively reweighted least squares). With the camera's own
// calibration (canvas -> camera) that gives each projector's homography onto
// the canvas.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "displays/projector/model.h"

namespace compdisp::projector {

enum class HomographyFit { dlt, irls, ransac };
std::string to_string(HomographyFit f);

struct CalibrationParams {
    HomographyFit fit = HomographyFit::ransac;  // ransac: RANSAC, then IRLS on the inliers
    double min_contrast = 0.02;   // |pattern - inverse| (camera code units) below which a bit is unreliable
    double mask_contrast = 0.05;  // white - black (code units) below which a camera pixel sees no projector
    int ransac_iterations = 300;
    double inlier_px = 1.5;       // RANSAC inlier threshold and IRLS Huber scale, projector pixels
    int irls_iterations = 5;
    unsigned seed = 7;
    int max_points = 40000;       // correspondences kept per projector (evenly strided)
};

struct Correspondence {
    Point2 camera, projector;
};

// Bits of the Gray code for n columns (or rows): ceil(log2 n), at least 1.
int gray_bits(int n);
// The drive image (projector size, RGB 0/1) of Gray-code bit `bit` (0 = the
// most significant) of the column index (`columns`) or the row index, or its
// inverse; in channel `channel` only (0..2), or in all three (-1).
Image gray_code_pattern(int width, int height, int bit, bool columns, bool inverse, int channel = -1);
unsigned gray_to_binary(unsigned g);

// Decodes captures (camera code values): `bits` pairs (pattern, inverse),
// most significant first, into an index per camera pixel, -1 where a bit's
// contrast is below `min_contrast`, the pixel is outside `mask`, or the index
// is >= `count`. `channel`: the camera channel read (-1: the mean of the three).
std::vector<int> decode_gray(const std::vector<Image>& patterns, const std::vector<Image>& inverses,
                             const std::vector<std::uint8_t>& mask, int count, double min_contrast, int channel = -1);

// Least-squares homography from a to b (normalised DLT, Hartley), with
// optional per-point weights. Zero matrix with fewer than four points.
Mat3 fit_homography_dlt(const std::vector<Correspondence>& points, const std::vector<double>* weights = nullptr);

struct FitReport {
    std::size_t points = 0, inliers = 0;
    double rms_px = 0;  // transfer error over the inliers, projector pixels
};
// The robust fit camera -> projector of `params.fit`.
Mat3 fit_homography(const std::vector<Correspondence>& points, const CalibrationParams& params, FitReport* report);

// Distance |H_b(a) - b| for one correspondence (projector pixels).
double transfer_error(const Mat3& camera_to_projector, const Correspondence& c);

struct ProjectorCalibration {
    Mat3 to_canvas = Mat3::Zero();  // estimated projector -> canvas
    std::size_t decoded_pixels = 0;  // camera pixels with a column and a row
    int captures = 0;
    FitReport fit;
    Image pattern_capture;  // the camera's view of the second column pattern (for the report)
};

// Runs the whole procedure for projector `index` (the others black): white,
// black, then every column and row pattern with its inverse. `capture_counter`
// numbers the captures (the camera noise of each). `channel` 0..2 projects
// and decodes that colour channel alone (colour convergence): the homography
// of where that channel lands; -1 uses all three.
ProjectorCalibration calibrate_projector(const Setup& setup, std::size_t index, const CalibrationParams& params,
                                         std::uint64_t& capture_counter, int channel = -1);

// RMS distance (projector pixels) between the projector pixel centres
// (shifted by `offset`: a channel's misregistration) and where the estimated
// homography takes them, mapped back by the true one, over the pixels whose
// true position lies on the canvas (every `step`th pixel).
double homography_error_px(const Mat3& estimated_to_canvas, const ProjectorSpec& truth, int canvas_width,
                           int canvas_height, int step = 2, Point2 offset = {});

}  // namespace compdisp::projector
