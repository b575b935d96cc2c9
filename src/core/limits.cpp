#include "core/limits.h"

#include <cstdlib>

#include "core/error.h"

namespace compdisp {

namespace {

struct LimitInfo {
    const char* variable;
    std::uint64_t fallback;
    const char* unit;
};

// Defaults: far above any real content, far below what breaks a workstation.
LimitInfo info(Limit which) {
    switch (which) {
    case Limit::image_values: return {"COMPDISP_MAX_IMAGE_VALUES", 8192ull * 8192 * 4, "values"};  // 1 GiB of float
    case Limit::text_bytes: return {"COMPDISP_MAX_TEXT_BYTES", 64ull << 20, "bytes"};
    case Limit::lightfield_views: return {"COMPDISP_MAX_LIGHTFIELD_VIEWS", 4096, "views"};
    case Limit::mesh_vertices: return {"COMPDISP_MAX_MESH_VERTICES", 16ull << 20, "vertices"};
    case Limit::lut_entries: return {"COMPDISP_MAX_LUT_ENTRIES", 1u << 16, "entries"};
    }
    CD_ASSERT(false, "unknown limit {}", int(which));
}

}  // namespace

std::string limit_variable(Limit which) { return info(which).variable; }

std::uint64_t input_limit(Limit which) {
    const LimitInfo li = info(which);
    const char* text = std::getenv(li.variable);
    if (!text || !*text) return li.fallback;
    char* end = nullptr;
    const unsigned long long v = std::strtoull(text, &end, 10);
    if (*end != '\0' || v == 0 || text[0] == '-')
        throw_user_error("", li.variable, "a positive integer", text, "bad limit in the environment");
    return v;
}

void require_within_limit(Limit which, std::uint64_t claimed, const std::string& file, const std::string& what) {
    const std::uint64_t limit = input_limit(which);
    if (claimed <= limit) return;
    const LimitInfo li = info(which);
    throw_user_error(file, what, fmt::format("at most {} {} (raise with {})", limit, li.unit, li.variable),
                     fmt::format("{} {}", claimed, li.unit), "size over the limit");
}

}  // namespace compdisp
