#include "core/lightfield.h"

#include <charconv>
#include <cmath>
#include <map>
#include <numbers>
#include <regex>

#include "core/config.h"
#include "core/image_io.h"
#include "core/limits.h"
#include "core/parallel.h"
#include "core/sequence.h"

namespace compdisp {

namespace fs = std::filesystem;

LightField::LightField(int rows, int cols, std::vector<Image> views, LightFieldGeometry geometry)
    : rows_(rows), cols_(cols), views_(std::move(views)), geometry_(geometry) {
    CD_ASSERT(rows > 0 && cols > 0 && views_.size() == std::size_t(rows) * cols, "light field {}x{} with {} views",
              rows, cols, views_.size());
    for (const auto& v : views_) CD_ASSERT(v.same_shape(views_[0]), "light field views differ in shape");
}

namespace {
double slope(int i, int n, double fov_deg) {
    if (n <= 1) return 0.0;
    const double half = std::tan(fov_deg * 0.5 * std::numbers::pi / 180.0);
    return -half + 2.0 * half * double(i) / double(n - 1);
}
}  // namespace

double LightField::view_slope_x(int col) const { return slope(col, cols_, geometry_.fov_x_deg); }
double LightField::view_slope_y(int row) const { return slope(row, rows_, geometry_.fov_y_deg); }

std::optional<std::pair<int, int>> parse_view_name(const std::string& filename) {
    static const std::regex re(R"(^[A-Za-z]*[_-]?(\d+)[_-][A-Za-z]*(\d+)(?:[_.-].*)?$)");
    std::smatch m;
    const std::string stem = fs::path(filename).stem().string();
    if (!std::regex_match(stem, m, re)) return std::nullopt;
    // from_chars, not stoi: digits beyond int ("view_99999999999_0") are no
    // view name rather than an escaping std::out_of_range.
    const auto number = [](const std::ssub_match& digits) -> std::optional<int> {
        int v = 0;
        const char* end = &*digits.second;
        const auto [ptr, ec] = std::from_chars(&*digits.first, end, v);
        if (ec != std::errc() || ptr != end) return std::nullopt;
        return v;
    };
    const auto row = number(m[1]), col = number(m[2]);
    if (!row || !col) return std::nullopt;
    return std::make_pair(*row, *col);
}

namespace {
LightField assemble(const std::map<std::pair<int, int>, fs::path>& files, int rows, int cols,
                    const LightFieldGeometry& geometry, const std::string& source, const ReadOptions& read) {
    // Before the grid is walked or reserved: a file named view_40000_40000.png
    // (or a manifest's rows x cols) claims 1.6e9 views.
    require_within_limit(Limit::lightfield_views, std::uint64_t(rows) * std::uint64_t(cols), source,
                         fmt::format("views {}x{}", rows, cols));
    std::vector<fs::path> paths;
    paths.reserve(std::size_t(rows) * cols);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            auto it = files.find({r, c});
            if (it == files.end())
                throw_user_error(source, fmt::format("view ({}, {})", r, c),
                                 fmt::format("a full {}x{} grid of views", rows, cols), "missing", "view is missing");
            paths.push_back(it->second);
        }
    // Decoding dominates loading (a 7x7 grid of 512x384 EXRs: ~1.8 s serially),
    // so the views are read in parallel; the first failure is rethrown and the
    // shapes are checked afterwards, in grid order.
    std::vector<Image> views(paths.size());
    parallel_for(0, std::int64_t(paths.size()),
                 [&](std::int64_t i) { views[std::size_t(i)] = read_image(paths[std::size_t(i)], nullptr, read); });
    for (std::size_t i = 1; i < views.size(); ++i)
        require_same_shape(views.front(), views[i], paths.front().string(), paths[i].string());
    return LightField(rows, cols, std::move(views), geometry);
}
}  // namespace

LightField load_lightfield_folder(const fs::path& folder, LightFieldGeometry geometry, const ReadOptions& read) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) throw_file_error(folder.string(), "not a folder of light field views");
    std::map<std::pair<int, int>, fs::path> files;
    std::int64_t rows = 0, cols = 0;
    for (const auto& e : fs::directory_iterator(folder)) {
        const std::string name = e.path().filename().string();
        if (!e.is_regular_file() || name[0] == '.' || !is_image_file(e.path())) continue;
        const auto rc = parse_view_name(name);
        if (!rc)
            throw_user_error(e.path().string(), "file name", "<prefix>_<row>_<col>.<ext>, e.g. view_03_05.png", name,
                             "cannot tell the view's row and column");
        if (!files.emplace(*rc, e.path()).second)
            throw_user_error(e.path().string(), "file name", "one file per (row, col)", name,
                             fmt::format("second file for view ({}, {})", rc->first, rc->second));
        // 64-bit: a name may carry any int, and the grid it implies is checked as the names come.
        rows = std::max<std::int64_t>(rows, std::int64_t(rc->first) + 1);
        cols = std::max<std::int64_t>(cols, std::int64_t(rc->second) + 1);
        require_within_limit(Limit::lightfield_views, std::uint64_t(rows * cols), e.path().string(),
                             fmt::format("views {}x{} (from the file names)", rows, cols));
    }
    if (files.empty()) throw_file_error(folder.string(), "no view images found");
    return assemble(files, int(rows), int(cols), geometry, folder.string(), read);
}

namespace {
// Relative agreement of two lengths given in the same manifest (rounded sizes).
constexpr double kGeometryAgreement = 0.01;
bool agree(double a, double b) { return std::abs(a - b) <= kGeometryAgreement * std::max(std::abs(a), std::abs(b)); }

// The manifest's pitch: "pitch_mm", or size_mm / the views' size; both must agree.
void resolve_pitch(LightFieldGeometry& g, std::optional<double> pitch, const LightField& lf, const ConfigNode& root) {
    g.pitch_mm = pitch;
    if (!g.width_mm) return;
    const double px = *g.width_mm / lf.width(), py = *g.height_mm / lf.height();
    if (!agree(px, py))
        root.fail("size_mm",
                  fmt::format("square pixels: [w, h] in the views' aspect {}x{} (within 1 %), e.g. [{:.6g}, {:.6g}]", lf.width(),
                              lf.height(), *g.width_mm, px * lf.height()),
                  fmt::format("[{:.6g}, {:.6g}] ({:.6g} x {:.6g} mm pixels)", *g.width_mm, *g.height_mm, px, py),
                  "size_mm does not match the views' aspect ratio");
    if (pitch && !agree(*pitch, px))
        root.fail("pitch_mm", fmt::format("{:.6g} (size_mm {:.6g} mm / {} pixels), within 1 %", px, *g.width_mm, lf.width()),
                  fmt::format("{:.6g}", *pitch), "pitch_mm contradicts size_mm");
    if (!pitch) g.pitch_mm = px;
}
}  // namespace

LightField load_lightfield_manifest(const fs::path& manifest, const ReadOptions& read_in) {
    const Config cfg = Config::load(manifest);
    const ConfigNode root = cfg.root();
    root.string("type", "lightfield", {"lightfield"});
    ReadOptions read = read_in;
    if (root.has("encoding")) {
        const TransferSpec e = parse_encoding(root.string("encoding", "srgb"), manifest.string(), root.path_of("encoding"));
        if (!read.encoding) read.encoding = e;
    }
    std::optional<double> pitch;
    if (root.has("pitch_mm")) pitch = root.number("pitch_mm", 0.25, Range::positive());
    LightFieldGeometry g;
    g.fov_given = root.has("fov_deg");
    if (const Json* fov_value = root.raw("fov_deg"); fov_value && fov_value->is_number()) {
        g.fov_x_deg = g.fov_y_deg = root.number("fov_deg", 10.0, {0.0, 179.0, true});
    } else {
        const auto fov = root.numbers("fov_deg", {10.0, 10.0}, 2, {0.0, 179.0, true});
        g.fov_x_deg = fov[0];
        g.fov_y_deg = fov[1];
    }
    if (root.has("size_mm")) {
        const auto size = root.numbers("size_mm", {}, 2, Range::positive());
        g.width_mm = size[0];
        g.height_mm = size[1];
    }
    LightField lf;
    if (root.has("folder")) {
        lf = load_lightfield_folder(root.file_path("folder"), g, read);
        if (root.has("rows") && root.integer("rows", 1, 1, 4096) != lf.rows())
            root.fail("rows", fmt::format("{} (the folder's grid)", lf.rows()), std::to_string(lf.rows()), "mismatch");
        if (root.has("cols") && root.integer("cols", 1, 1, 4096) != lf.cols())
            root.fail("cols", fmt::format("{} (the folder's grid)", lf.cols()), std::to_string(lf.cols()), "mismatch");
    } else {
        const int rows = root.require_integer("rows", 1, 4096);
        const int cols = root.require_integer("cols", 1, 4096);
        const Json* found = root.raw("views");
        const Json list = found ? *found : Json();
        if (!list.is_array() || list.size() != std::size_t(rows) * cols)
            root.fail("views", fmt::format("an array of {} file names (rows x cols, row-major)", rows * cols),
                      list.is_null() ? "nothing" : describe_json_value(list), "wrong view list");
        std::map<std::pair<int, int>, fs::path> files;
        for (std::size_t i = 0; i < list.size(); ++i) {
            if (!list[i].is_string())
                root.fail("views/" + std::to_string(i), "a file name", describe_json_value(list[i]), "wrong type");
            fs::path p = list[i].get<std::string>();
            files[{int(i) / cols, int(i) % cols}] = p.is_absolute() ? p : cfg.directory() / p;
        }
        lf = assemble(files, rows, cols, g, manifest.string(), read);
    }
    resolve_pitch(g, pitch, lf, root);
    lf.set_geometry(g);
    cfg.require_all_keys_known();
    return lf;
}

LightField load_lightfield(const fs::path& source, const ReadOptions& read) {
    if (source.extension() == ".json") return load_lightfield_manifest(source, read);
    return load_lightfield_folder(source, {}, read);
}

}  // namespace compdisp
