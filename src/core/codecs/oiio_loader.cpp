// Loads the OpenImageIO module (oiio_plugin.h) on first use (core/module_loader.h).
#include "core/codecs/oiio_plugin.h"
#include "core/module_loader.h"

namespace compdisp::codecs {

const CompdispOiioApi& oiio_plugin() {
    static const ModuleSpec spec{"compdisp_oiio.so", "COMPDISP_OIIO_PLUGIN", COMPDISP_OIIO_PLUGIN_BUILD_PATH,
                                 COMPDISP_OIIO_PLUGIN_INSTALL_PATH, "compdisp_oiio_api",
                                 "the OpenImageIO module (formats other than PNG and OpenEXR, and --fit)"};
    return module_api<CompdispOiioApi>(spec, kCompdispOiioAbi);
}

}  // namespace compdisp::codecs
