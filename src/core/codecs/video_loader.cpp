// Loads the FFmpeg video module (video_plugin.h) on first use (as oiio_loader.cpp does for OpenImageIO).
#include <dlfcn.h>

#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "core/codecs/video_plugin.h"
#include "core/error.h"

namespace compdisp::codecs {

namespace {

// Where the module is looked for, in order: $COMPDISP_VIDEO_PLUGIN (a file),
// the build tree that built this library, the install prefix.
std::vector<std::string> candidates() {
    std::vector<std::string> c;
    if (const char* env = std::getenv("COMPDISP_VIDEO_PLUGIN"); env && *env) c.emplace_back(env);
    c.emplace_back(COMPDISP_VIDEO_PLUGIN_BUILD_PATH);
    c.emplace_back(COMPDISP_VIDEO_PLUGIN_INSTALL_PATH);
    return c;
}

const CompdispVideoApi* load() {
    std::string tried;
    for (const std::string& path : candidates()) {
        void* lib = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!lib) {
            const char* why = ::dlerror();
            tried += (tried.empty() ? "" : "; ") + (why ? std::string(why) : path);
            continue;
        }
        using Entry = const CompdispVideoApi* (*)();
        auto entry = reinterpret_cast<Entry>(::dlsym(lib, "compdisp_video_api"));
        const CompdispVideoApi* api = entry ? entry() : nullptr;
        if (api && api->abi == kCompdispVideoAbi) return api;  // kept loaded for the process
        tried += (tried.empty() ? "" : "; ") + path + ": not a compdisp video module of this version";
        ::dlclose(lib);
    }
    throw_file_error("compdisp_video.so",
                     "cannot load the FFmpeg video module (video input and output): " + tried +
                         " (set COMPDISP_VIDEO_PLUGIN to its path)");
}

}  // namespace

const CompdispVideoApi& video_plugin() {
    static std::once_flag once;
    static const CompdispVideoApi* api = nullptr;
    std::call_once(once, [] { api = load(); });  // a throw leaves the flag unset: the next call tries again
    return *api;
}

}  // namespace compdisp::codecs
