// LightField: a rows x columns grid of views of one scene, with the geometry
// that ties the views to rays (DESIGN §2.3): views evenly spaced over the field
// of view, rays parametrized at the display plane.
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include "core/image.h"
#include "core/image_io.h"

namespace compdisp {

struct LightFieldGeometry {
    double fov_x_deg = 10.0;  // full horizontal field of view spanned by the view columns
    double fov_y_deg = 10.0;  // full vertical field of view spanned by the view rows
    std::optional<double> width_mm, height_mm;  // physical size of the display plane, when known
    std::optional<double> pitch_mm;             // pixel pitch of the views at the display plane, when known
    bool fov_given = false;                     // the fields of view came from the content (not the defaults)
};

class LightField {
public:
    LightField() = default;
    LightField(int rows, int cols, std::vector<Image> views, LightFieldGeometry geometry = {});

    int rows() const { return rows_; }
    int cols() const { return cols_; }
    int view_count() const { return rows_ * cols_; }
    int width() const { return views_.empty() ? 0 : views_[0].width(); }
    int height() const { return views_.empty() ? 0 : views_[0].height(); }
    int channels() const { return views_.empty() ? 0 : views_[0].channels(); }

    const Image& view(int row, int col) const { return views_[index(row, col)]; }
    Image& view(int row, int col) { return views_[index(row, col)]; }
    const std::vector<Image>& views() const { return views_; }
    const LightFieldGeometry& geometry() const { return geometry_; }
    void set_geometry(const LightFieldGeometry& g) { geometry_ = g; }

    // Direction tan(theta) of a view column / row: evenly spaced over the field of
    // view, 0 at the centre (a single view looks straight ahead).
    double view_slope_x(int col) const;
    double view_slope_y(int row) const;

private:
    std::size_t index(int row, int col) const {
        CD_ASSERT(row >= 0 && row < rows_ && col >= 0 && col < cols_, "view ({}, {}) outside {}x{}", row, col, rows_, cols_);
        return static_cast<std::size_t>(row) * cols_ + col;
    }
    int rows_ = 0, cols_ = 0;
    std::vector<Image> views_;
    LightFieldGeometry geometry_;
};

// Parses the row and column out of a view file name: the first two numbers of
// the name, separated by '_' or '-' with optional letters ("view_03_05.png",
// "r03_c05.png", "out_03_05_-381.7_1131.5_.png" from the Stanford archive).
std::optional<std::pair<int, int>> parse_view_name(const std::string& filename);

// Loads every view image in `folder` (named as above); the views must form a
// full grid and share size and channels. Geometry comes from `geometry`; `read`
// goes to read_image for every view (e.g. an encoding for integer views).
LightField load_lightfield_folder(const std::filesystem::path& folder, LightFieldGeometry geometry = {},
                                  const ReadOptions& read = {});

// Loads a JSON manifest: {"rows", "cols", "views": [file, ...] row-major, or
// "folder": "dir", "fov_deg": [x, y] or a number, "size_mm": [w, h],
// "pitch_mm": p, "encoding": "srgb" | "gamma:2.2" | ...} (docs/formats.md).
// The geometry records what the manifest gave: pitch_mm from "pitch_mm" or
// size_mm / the views' size (the two must agree within 1 %, and size_mm must
// give square pixels), fov_given when "fov_deg" is present. `read.encoding`,
// when set, overrides the manifest's "encoding".
LightField load_lightfield_manifest(const std::filesystem::path& manifest, const ReadOptions& read = {});

// A folder or a .json manifest.
LightField load_lightfield(const std::filesystem::path& source, const ReadOptions& read = {});

}  // namespace compdisp
