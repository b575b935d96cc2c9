#include "displays/filmic/cube_lut.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "core/error.h"
#include "core/image_io.h"

namespace compdisp::filmic {

namespace {

// One clear line per problem: the file, "line N", what is allowed, what was found.
[[noreturn]] void bad_line(const std::string& source, int line, const std::string& allowed, const std::string& found,
                           const std::string& problem) {
    throw_user_error(source, fmt::format("line {}", line), allowed, found, problem);
}

// Reads exactly three finite numbers from the rest of a line.
std::array<float, 3> three_numbers(std::istringstream& in, const std::string& source, int line,
                                   const std::string& text) {
    std::array<float, 3> v{};
    for (float& x : v)
        if (!(in >> x) || !std::isfinite(x)) bad_line(source, line, "three finite numbers", '"' + text + '"', "bad triple");
    std::string extra;
    if (in >> extra) bad_line(source, line, "three numbers", '"' + text + '"', "extra text after the triple");
    return v;
}

}  // namespace

std::array<float, 3> CubeLut::apply(const std::array<float, 3>& rgb) const {
    // Position in lattice units per axis, clamped to the domain.
    std::array<int, 3> i0{};
    std::array<float, 3> f{};
    const int n = size;
    for (int c = 0; c < 3; ++c) {
        const float span = domain_max[c] - domain_min[c];
        const float t = std::clamp((rgb[c] - domain_min[c]) / span, 0.0f, 1.0f) * float(n - 1);
        i0[c] = std::min(int(t), n - 2);
        f[c] = t - float(i0[c]);
    }
    auto at = [&](int r, int g, int b, int c) { return table[(std::size_t((b * n + g) * n + r)) * 3 + std::size_t(c)]; };
    std::array<float, 3> out{};
    for (int c = 0; c < 3; ++c) {
        float acc = 0;
        // The eight corners of the cell, each weighted by the product of its axis weights.
        for (int k = 0; k < 8; ++k) {
            const int dr = k & 1, dg = (k >> 1) & 1, db = (k >> 2) & 1;
            const float w = (dr ? f[0] : 1 - f[0]) * (dg ? f[1] : 1 - f[1]) * (db ? f[2] : 1 - f[2]);
            acc += w * at(i0[0] + dr, i0[1] + dg, i0[2] + db, c);
        }
        out[c] = acc;
    }
    return out;
}

CubeLut CubeLut::identity(int n) {
    CubeLut lut;
    lut.size = n;
    lut.title = "identity";
    lut.table.resize(std::size_t(n) * n * n * 3);
    std::size_t k = 0;
    for (int b = 0; b < n; ++b)
        for (int g = 0; g < n; ++g)
            for (int r = 0; r < n; ++r) {
                lut.table[k++] = float(r) / float(n - 1);
                lut.table[k++] = float(g) / float(n - 1);
                lut.table[k++] = float(b) / float(n - 1);
            }
    return lut;
}

CubeLut parse_cube(const std::string& text, const std::string& source) {
    CubeLut lut;
    std::istringstream all(text);
    std::string raw;
    int line = 0, last_data_line = 0;
    while (std::getline(all, raw)) {
        ++line;
        if (!raw.empty() && raw.back() == '\r') raw.pop_back();
        const auto first = raw.find_first_not_of(" \t");
        if (first == std::string::npos || raw[first] == '#') continue;
        std::istringstream in(raw);
        std::string word;
        in >> word;
        if (word == "TITLE") {
            std::getline(in, lut.title);
            // The title is quoted text: keep what is between the quotes.
            const auto q0 = lut.title.find('"'), q1 = lut.title.rfind('"');
            lut.title = q0 != std::string::npos && q1 > q0 ? lut.title.substr(q0 + 1, q1 - q0 - 1) : lut.title;
        } else if (word == "LUT_3D_SIZE") {
            if (lut.size) bad_line(source, line, "one LUT_3D_SIZE", '"' + raw + '"', "LUT_3D_SIZE given twice");
            int n = 0;
            if (!(in >> n) || n < 2 || n > 256)
                bad_line(source, line, "LUT_3D_SIZE 2..256", '"' + raw + '"', "bad LUT size");
            lut.size = n;
            lut.table.reserve(std::size_t(n) * n * n * 3);
        } else if (word == "LUT_1D_SIZE") {
            bad_line(source, line, "a 3D LUT (LUT_3D_SIZE)", '"' + raw + '"', "1D LUTs are not supported");
        } else if (word == "DOMAIN_MIN") {
            lut.domain_min = three_numbers(in, source, line, raw);
        } else if (word == "DOMAIN_MAX") {
            lut.domain_max = three_numbers(in, source, line, raw);
        } else if (std::isdigit(static_cast<unsigned char>(word[0])) || word[0] == '-' || word[0] == '+' ||
                   word[0] == '.') {
            if (!lut.size) bad_line(source, line, "LUT_3D_SIZE before the table", '"' + raw + '"', "table before its size");
            std::istringstream row(raw);
            const auto v = three_numbers(row, source, line, raw);
            if (lut.table.size() >= std::size_t(lut.size) * lut.size * lut.size * 3)
                bad_line(source, line, fmt::format("{} table rows (LUT_3D_SIZE {} cubed)", lut.size * lut.size * lut.size,
                                                   lut.size),
                         "more rows", "too many table rows");
            lut.table.insert(lut.table.end(), v.begin(), v.end());
            last_data_line = line;
        } else {
            bad_line(source, line, "TITLE, LUT_3D_SIZE, DOMAIN_MIN, DOMAIN_MAX, a comment (#) or a row \"r g b\"",
                     '"' + raw + '"', "unknown keyword");
        }
    }
    if (!lut.size) throw_user_error(source, "LUT_3D_SIZE", "a LUT_3D_SIZE line (2..256)", "none", "not a 3D .cube LUT");
    const std::size_t rows = lut.table.size() / 3, want = std::size_t(lut.size) * lut.size * lut.size;
    if (rows != want)
        throw_user_error(source, fmt::format("line {}", last_data_line), fmt::format("{} rows (LUT_3D_SIZE {} cubed)", want, lut.size),
                         fmt::format("{} rows", rows), "table ends early");
    for (int c = 0; c < 3; ++c)
        if (!(lut.domain_max[c] > lut.domain_min[c]))
            throw_user_error(source, "DOMAIN_MAX", "DOMAIN_MAX > DOMAIN_MIN on every channel",
                             fmt::format("{} <= {}", lut.domain_max[c], lut.domain_min[c]), "empty domain");
    return lut;
}

CubeLut read_cube(const std::filesystem::path& path) { return parse_cube(read_text_file(path), path.string()); }

std::string format_cube(const CubeLut& lut) {
    std::string s = fmt::format("TITLE \"{}\"\nLUT_3D_SIZE {}\n", lut.title, lut.size);
    s += fmt::format("DOMAIN_MIN {} {} {}\nDOMAIN_MAX {} {} {}\n", lut.domain_min[0], lut.domain_min[1],
                     lut.domain_min[2], lut.domain_max[0], lut.domain_max[1], lut.domain_max[2]);
    for (std::size_t i = 0; i + 2 < lut.table.size(); i += 3)
        s += fmt::format("{:.9g} {:.9g} {:.9g}\n", lut.table[i], lut.table[i + 1], lut.table[i + 2]);
    return s;
}

}  // namespace compdisp::filmic
