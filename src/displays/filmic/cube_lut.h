// 3D LUTs in the Adobe / Resolve .cube format ("Cube LUT Specification 1.0"):
//   TITLE "..."            optional
//   LUT_3D_SIZE N          2 <= N <= 256
//   DOMAIN_MIN r g b       optional, default 0 0 0
//   DOMAIN_MAX r g b       optional, default 1 1 1
//   N^3 lines "r g b", red varying fastest
// Lines starting with '#' are comments. 1D LUTs (LUT_1D_SIZE) are refused.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace compdisp::filmic {

struct CubeLut {
    std::string title;
    int size = 0;  // N
    std::array<float, 3> domain_min{0, 0, 0}, domain_max{1, 1, 1};
    std::vector<float> table;  // N^3 RGB triples, index ((b·N + g)·N + r)·3

    // Trilinear interpolation; inputs outside the domain are clamped to it.
    std::array<float, 3> apply(const std::array<float, 3>& rgb) const;
    // The identity LUT of size n (tests, and the shape of a neutral grade).
    static CubeLut identity(int n);
};

// Parses .cube text; errors are UserErrors naming `source`, the line and what was expected.
CubeLut parse_cube(const std::string& text, const std::string& source);
CubeLut read_cube(const std::filesystem::path& path);
// .cube text of a LUT (9 significant digits), for tests and examples.
std::string format_cube(const CubeLut& lut);

}  // namespace compdisp::filmic
