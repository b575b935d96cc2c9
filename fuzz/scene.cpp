// Scene JSON (render::parse_scene), as load_scene reads it: objects, shapes,
// animation keyframes, light, built-in scenes, then the unknown-key check.
#include <string>

#include "core/config.h"
#include "fuzz_util.h"
#include "render/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace compdisp;
    const std::string text(reinterpret_cast<const char*>(data), size);
    fuzz::expect_user_errors_only([&] {
        const Config cfg = Config::parse(text, (fuzz::scratch_dir() / "scene.json").string());
        const render::Scene scene = render::parse_scene(cfg.root());
        cfg.require_all_keys_known();
        (void)render::flatten(scene, 0.5);
    });
    return 0;
}
