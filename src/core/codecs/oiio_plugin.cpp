// The OpenImageIO module (oiio_plugin.h); built as compdisp_oiio.so and
// loaded by oiio_loader.cpp. No compdisp library is linked into it.
#include "core/codecs/oiio_plugin.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

namespace OIIO = OIIO_NAMESPACE;

namespace {

constexpr const char* kBitsAttribute = "compdisp:significant_bits";

void set_error(char* error, std::size_t size, std::string text) {
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    if (const auto nl = text.find('\n'); nl != std::string::npos) text.resize(nl);
    if (text.empty()) text = "unknown error";
    if (size == 0) return;
    std::strncpy(error, text.c_str(), size - 1);
    error[size - 1] = '\0';
}

struct Handle {
    std::unique_ptr<OIIO::ImageInput> in;
};

void* plugin_open(const char* path, CompdispOiioHeader* h, char* error, std::size_t error_size) {
    auto handle = std::make_unique<Handle>();
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // alpha as stored: codes must round-trip
    handle->in = OIIO::ImageInput::open(path, &config);
    if (!handle->in) {
        const std::string e = OIIO::geterror();
        set_error(error, error_size, e.empty() ? "unknown format" : e);
        return nullptr;
    }
    const OIIO::ImageSpec& spec = handle->in->spec();
    const auto base = spec.format.basetype;
    h->width = spec.width;
    h->height = spec.height;
    h->channels = spec.nchannels;
    h->is_float = base == OIIO::TypeDesc::HALF || base == OIIO::TypeDesc::FLOAT || base == OIIO::TypeDesc::DOUBLE;
    h->container_bits = int(spec.format.size()) * 8;
    int bits = spec.get_int_attribute("oiio:BitsPerSample", h->container_bits);
    const std::string ours = spec.get_string_attribute(kBitsAttribute);
    if (!ours.empty()) bits = std::atoi(ours.c_str());
    h->significant_bits = (bits >= 1 && bits <= h->container_bits) ? bits : h->container_bits;
    std::snprintf(h->format, sizeof h->format, "%s", handle->in->format_name());
    std::snprintf(h->sample_type, sizeof h->sample_type, "%s", spec.format.c_str());
    return handle.release();
}

int plugin_read(void* opaque, int sample, void* out, char* error, std::size_t error_size) {
    auto* handle = static_cast<Handle*>(opaque);
    const OIIO::TypeDesc type = sample == compdisp_oiio_u8    ? OIIO::TypeDesc::UINT8
                                : sample == compdisp_oiio_u16 ? OIIO::TypeDesc::UINT16
                                                              : OIIO::TypeDesc::FLOAT;
    const int nc = handle->in->spec().nchannels;
    if (!handle->in->read_image(0, 0, 0, nc, type, out)) {
        set_error(error, error_size, handle->in->geterror());
        return 0;
    }
    return 1;
}

void plugin_close(void* opaque) {
    auto* handle = static_cast<Handle*>(opaque);
    if (handle->in) handle->in->close();
    delete handle;
}

int plugin_resize(const float* in, int w, int h, int ch, float* out, int ow, int oh, char* error, std::size_t error_size) {
    OIIO::ImageSpec spec(w, h, ch, OIIO::TypeDesc::FLOAT);
    OIIO::ImageBuf src(spec, const_cast<float*>(in));
    const OIIO::ROI roi(0, ow, 0, oh, 0, 1, 0, ch);
    OIIO::ImageBuf dst = OIIO::ImageBufAlgo::resize(src, "lanczos3", 0.0f, roi);
    if (dst.has_error() || !dst.get_pixels(roi, OIIO::TypeDesc::FLOAT, out)) {
        set_error(error, error_size, dst.geterror());
        return 0;
    }
    return 1;
}

const CompdispOiioApi kApi = {kCompdispOiioAbi, plugin_open, plugin_read, plugin_close, plugin_resize};

}  // namespace

extern "C" __attribute__((visibility("default"))) const CompdispOiioApi* compdisp_oiio_api(void) { return &kApi; }
