// Loads the FFmpeg video module (video_plugin.h) on first use (core/module_loader.h).
#include "core/codecs/video_plugin.h"
#include "core/module_loader.h"

namespace compdisp::codecs {

const CompdispVideoApi& video_plugin() {
    static const ModuleSpec spec{"compdisp_video.so", "COMPDISP_VIDEO_PLUGIN", COMPDISP_VIDEO_PLUGIN_BUILD_PATH,
                                 COMPDISP_VIDEO_PLUGIN_INSTALL_PATH, "compdisp_video_api",
                                 "the FFmpeg video module (video input and output)"};
    return module_api<CompdispVideoApi>(spec, kCompdispVideoAbi);
}

}  // namespace compdisp::codecs
