// Tone mapping and grading (Farouk 2013, chapter 5), film grain, and the
// output encoding: scene-linear RGB in, display-linear RGB in [0, 1] out.
//
//   c1 = 2^EV · M_wb · c                       exposure and white balance (Bradford, to D65)
//   c2 = curve(c1)                              the tonemap module's closed forms
//   c3 = Y + s · (c2 − Y)                       saturation around Rec. 709 luminance
//   c4 = lerp(c3, decode(LUT(encode(c3))), k)   a .cube LUT on the output-encoded values
#pragma once

#include <array>
#include <string>

#include "core/image.h"
#include "displays/filmic/params.h"

namespace compdisp::filmic {

// The chromaticity (x, y) of a white of colour temperature `kelvin`: the CIE
// daylight locus from 4000 K (6504 K gives D65), the Planckian locus below
// (Kim et al. 2002 cubic fits, 1667..4000 K).
std::array<double, 2> white_point_xy(double kelvin);
// The linear Rec. 709 matrix (row-major) that maps the white of `kelvin` (with
// `tint`: + towards magenta) to D65 white, by the Bradford transform.
std::array<double, 9> white_balance_matrix(double kelvin, double tint);

// The tone curve of `curve` on one exposed scene-linear RGB value.
std::array<double, 3> apply_tone_curve(const std::array<double, 3>& rgb, const GradeParams& g);

// Output transfer functions: display-linear [0, 1] <-> encoded [0, 1].
float encode_output(float linear, const std::string& transfer);
float decode_output(float encoded, const std::string& transfer);

// Scene-linear RGB -> display-linear RGB in [0, 1], in place.
void tone_and_grade(Image& rgb, const GradeParams& g, const std::string& transfer);

// Film grain on display-linear RGB, added in the output-encoded domain with a
// standard deviation intensity · 4e(1 − e) at encoded value e (zero at black
// and white, largest at mid-tones, as film grain is in density). The noise is a
// bilinearly interpolated lattice of Gaussian values (cell size_px), each one a
// hash of (seed, frame, cell, channel), rescaled to unit variance per pixel:
// reproducible per seed and frame, different from frame to frame.
void film_grain(Image& rgb, const GrainParams& g, const std::string& transfer);
// The unit-variance grain field alone (channel c), for tests and figures.
Image grain_field(int width, int height, const GrainParams& g, int channels = 1);

}  // namespace compdisp::filmic
