// Display descriptions of every family: JSON text -> Family::parse -> validate
// -> the unknown-key check, as the runner's load_display does. The family is
// the one the text's "type" names; without a known "type", the input length
// picks one, so every family also sees descriptions without the key.
#include <cstdlib>
#include <filesystem>
#include <cstdio>
#include <string>

#include "core/config.h"
#include "displays/bitdepth/family.h"
#include "displays/curved/family.h"
#include "displays/filmic/family.h"
#include "displays/hdr/family.h"
#include "displays/lightfield/family.h"
#include "displays/multiplanar/family.h"
#include "displays/projector/family.h"
#include "displays/perceptual/family.h"
#include "displays/tonemap/family.h"
#include "displays/wall/family.h"
#include "framework/registry.h"
#include "fuzz_util.h"

namespace {

using namespace compdisp;

template <class F>
void parse_and_validate(const Config& cfg) {
    auto params = F::parse(cfg.root());
    F::validate(params);
    (void)F::label(params);
    cfg.require_all_keys_known();
}

struct Entry {
    const char* type;
    void (*run)(const Config&);
};

constexpr Entry kFamilies[] = {
    {"bitdepth", parse_and_validate<bitdepth::Family>},   {"hdr", parse_and_validate<hdr::Family>},
    {"tonemap", parse_and_validate<tonemap::Family>},     {"lightfield", parse_and_validate<lightfield::Family>},
    {"multiplanar", parse_and_validate<multiplanar::Family>}, {"curved", parse_and_validate<curved::Family>},
    {"filmic", parse_and_validate<filmic::Family>},       {"projector", parse_and_validate<projector::Family>},
    {"perceptual", parse_and_validate<perceptual::Family>},
    {"wall", parse_and_validate<wall::Family>},
};
constexpr std::size_t kCount = sizeof(kFamilies) / sizeof(kFamilies[0]);

const Entry& pick(const Config& cfg, std::size_t size) {
    const Json& doc = cfg.json();
    if (auto it = doc.find("type"); it != doc.end() && it->is_string())
        for (const Entry& e : kFamilies)
            if (*it == e.type) return e;
    return kFamilies[size % kCount];
}

// A family added to the registry without a line here would go unfuzzed: refuse to start.
void require_every_family_covered() {
    register_builtin_families();
    for (const std::string& type : FamilyRegistry::instance().types()) {
        bool found = false;
        for (const Entry& e : kFamilies) found = found || type == e.type;
        if (!found) {
            std::fprintf(stderr, "fuzz_display: family '%s' is registered but not fuzzed; add it to kFamilies\n",
                         type.c_str());
            std::abort();
        }
    }
}

// The examples' side files (LUTs, head tracks) beside the fuzzed description,
// so that "file": "miniled_va_response.txt" in a seed reaches its reader.
void copy_example_files() {
    namespace fs = std::filesystem;
    for (const auto& family : fs::directory_iterator(fs::path(COMPDISP_SOURCE_DIR) / "examples"))
        for (const auto& f : fs::directory_iterator(family.path()))
            if (f.is_directory())  // a folder of side files (projector/interop: Splash, MPCDI)
                fs::copy(f.path(), compdisp::fuzz::scratch_dir() / f.path().filename(),
                         fs::copy_options::recursive | fs::copy_options::overwrite_existing);
            else if (f.path().extension() != ".json")
                fs::copy_file(f.path(), compdisp::fuzz::scratch_dir() / f.path().filename(),
                              fs::copy_options::overwrite_existing);
}

}  // namespace

void compdisp::fuzz::setup() {
    require_every_family_covered();
    copy_example_files();
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    compdisp::fuzz::expect_user_errors_only([&] {
        // The description's folder is the scratch folder: relative paths (LUTs, PSFs, tracks) resolve there.
        const Config cfg = Config::parse(text, (compdisp::fuzz::scratch_dir() / "display.json").string());
        pick(cfg, size).run(cfg);
    });
    return 0;
}
