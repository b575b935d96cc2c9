// Loads the OpenImageIO module (oiio_plugin.h) on first use.
#include <dlfcn.h>

#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "core/codecs/oiio_plugin.h"
#include "core/error.h"

namespace compdisp::codecs {

namespace {

// Where the module is looked for, in order: $COMPDISP_OIIO_PLUGIN (a file),
// the build tree that built this library, the install prefix.
std::vector<std::string> candidates() {
    std::vector<std::string> c;
    if (const char* env = std::getenv("COMPDISP_OIIO_PLUGIN"); env && *env) c.emplace_back(env);
    c.emplace_back(COMPDISP_OIIO_PLUGIN_BUILD_PATH);
    c.emplace_back(COMPDISP_OIIO_PLUGIN_INSTALL_PATH);
    return c;
}

const CompdispOiioApi* load() {
    std::string tried;
    for (const std::string& path : candidates()) {
        void* lib = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!lib) {
            const char* why = ::dlerror();
            tried += (tried.empty() ? "" : "; ") + (why ? std::string(why) : path);
            continue;
        }
        using Entry = const CompdispOiioApi* (*)();
        auto entry = reinterpret_cast<Entry>(::dlsym(lib, "compdisp_oiio_api"));
        const CompdispOiioApi* api = entry ? entry() : nullptr;
        if (api && api->abi == kCompdispOiioAbi) return api;  // kept loaded for the process
        tried += (tried.empty() ? "" : "; ") + path + ": not a compdisp OpenImageIO module of this version";
        ::dlclose(lib);
    }
    throw_file_error("compdisp_oiio.so",
                     "cannot load the OpenImageIO module (formats other than PNG and OpenEXR, and --fit): " + tried +
                         " (set COMPDISP_OIIO_PLUGIN to its path)");
}

}  // namespace

const CompdispOiioApi& oiio_plugin() {
    static std::once_flag once;
    static const CompdispOiioApi* api = nullptr;
    std::call_once(once, [] { api = load(); });  // a throw leaves the flag unset: the next call tries again
    return *api;
}

}  // namespace compdisp::codecs
