// Light-field manifests (load_lightfield_manifest) next to a 2x2 grid of tiny
// views, which the manifest may list or name as a "folder"; and the view-name
// parser of the folder loader on the same bytes.
#include <string>

#include "core/image_io.h"
#include "core/lightfield.h"
#include "fuzz_util.h"

namespace {

// views/v_R_C.png and v_R_C.png beside the manifest: 4x3 grey codes.
void write_views() {
    namespace fs = std::filesystem;
    const fs::path dir = compdisp::fuzz::scratch_dir();
    fs::create_directories(dir / "views");
    compdisp::CodeImage codes(4, 3, 1, 8);
    for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c) {
            const std::string name = "v_" + std::to_string(r) + "_" + std::to_string(c) + ".png";
            compdisp::write_png(dir / name, codes);
            compdisp::write_png(dir / "views" / name, codes);
        }
}

}  // namespace

void compdisp::fuzz::setup() { write_views(); }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace compdisp;
    const std::string text(reinterpret_cast<const char*>(data), size);
    (void)parse_view_name(text.substr(0, 256));
    const auto path = fuzz::write_scratch("manifest.json", data, size);
    fuzz::expect_user_errors_only([&] { (void)load_lightfield_manifest(path); });
    return 0;
}
