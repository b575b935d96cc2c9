#include "core/codecs/exr.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfThreading.h>
#include <Imath/half.h>

#include <algorithm>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace compdisp::codecs {

namespace {

// OpenEXR decodes and encodes chunks on its own thread pool (as OpenImageIO
// sets it up): one thread per core.
void start_threads() {
    static std::once_flag once;
    std::call_once(once, [] { Imf::setGlobalThreadCount(int(std::max(1u, std::thread::hardware_concurrency()))); });
}

std::string first_line(std::string text) {
    const auto nl = text.find('\n');
    return nl == std::string::npos ? text : text.substr(0, nl);
}

// Channels in OpenImageIO's order: by layer ("ViewLayer.Combined." of
// "ViewLayer.Combined.R"; "" for plain names), and within a layer R, G, B, A
// (or X, Y, Z, W) first, then the rest by name (OpenEXR lists them
// alphabetically).
std::vector<std::string> channel_order(const Imf::ChannelList& list) {
    std::vector<std::string> names;
    for (auto it = list.begin(); it != list.end(); ++it) names.emplace_back(it.name());
    auto layer = [](const std::string& n) {
        const auto dot = n.rfind('.');
        return dot == std::string::npos ? std::string() : n.substr(0, dot + 1);
    };
    auto rank = [&](const std::string& n) {
        const std::string last = n.substr(layer(n).size());
        static const char* kFirst[] = {"R", "G", "B", "A"};
        static const char* kVector[] = {"X", "Y", "Z", "W"};
        for (int i = 0; i < 4; ++i)
            if (last == kFirst[i] || last == kVector[i]) return i;
        return 4;
    };
    std::stable_sort(names.begin(), names.end(), [&](const std::string& a, const std::string& b) {
        const std::string la = layer(a), lb = layer(b);
        if (la != lb) return la < lb;
        return rank(a) < rank(b);
    });
    return names;
}

class ExrReader final : public Reader {
public:
    explicit ExrReader(const std::filesystem::path& path) : file_(path.c_str()) {
        const Imf::Header& h = file_.header();
        window_ = h.dataWindow();
        names_ = channel_order(h.channels());
        // Luminance/chroma files (Y, RY, BY, often subsampled) would read as
        // three colour channels of the wrong meaning: refused, not guessed.
        for (const auto& n : names_)
            if (n == "RY" || n == "BY")
                throw std::runtime_error("luminance/chroma (Y, RY, BY) OpenEXR files are not supported; "
                                         "write RGB channels instead");
        header_.format = "openexr";
        header_.width = window_.max.x - window_.min.x + 1;
        header_.height = window_.max.y - window_.min.y + 1;
        header_.channels = int(names_.size());
        header_.channel_names = names_;
        // The widest channel type names the file's sample type, as OpenImageIO reports it.
        bool any_float = false, any_uint = false;
        for (const auto& n : names_) {
            const Imf::PixelType t = h.channels().find(n).channel().type;
            any_float |= t == Imf::FLOAT;
            any_uint |= t == Imf::UINT;
        }
        header_.is_float = !any_uint;
        header_.sample_type = any_uint ? "uint" : any_float ? "float" : "half";
        header_.container_bits = any_uint || any_float ? 32 : 16;
        header_.significant_bits = header_.container_bits;
    }

    std::string read(Sample sample, void* out) override {
        if (sample != Sample::f32) return "OpenEXR files are read as floating point";
        const std::size_t nc = names_.size();
        const std::size_t xs = sizeof(float) * nc, ys = xs * std::size_t(header_.width);
        // Slices address pixel (x, y) of the data window at base + x * xs + y * ys.
        char* base = static_cast<char*>(out) - std::ptrdiff_t(window_.min.x) * std::ptrdiff_t(xs) -
                     std::ptrdiff_t(window_.min.y) * std::ptrdiff_t(ys);
        Imf::FrameBuffer fb;
        for (std::size_t c = 0; c < nc; ++c)
            fb.insert(names_[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys));
        try {
            file_.setFrameBuffer(fb);
            file_.readPixels(window_.min.y, window_.max.y);
        } catch (const std::exception& e) {
            return first_line(e.what());
        }
        if (header_.sample_type == "uint") {  // OpenImageIO's integer convention: v / (2^32 - 1)
            float* v = static_cast<float*>(out);
            const std::size_t n = nc * std::size_t(header_.width) * std::size_t(header_.height);
            for (std::size_t i = 0; i < n; ++i) v[i] = float(double(v[i]) / 4294967295.0);
        }
        return {};
    }

private:
    Imf::InputFile file_;
    Imath::Box2i window_;
    std::vector<std::string> names_;
};

}  // namespace

std::unique_ptr<Reader> open_exr(const std::filesystem::path& path, std::string& error) {
    start_threads();
    try {
        return std::make_unique<ExrReader>(path);
    } catch (const std::exception& e) {
        error = first_line(e.what());
        return nullptr;
    }
}

std::string write_exr_file(const std::filesystem::path& path, const float* pixels, int width, int height,
                           const std::vector<std::string>& names, bool half, double nits_per_unit) {
    start_threads();
    try {
        Imf::Header header(width, height);
        header.compression() = Imf::ZIP_COMPRESSION;
        if (nits_per_unit > 0) Imf::addWhiteLuminance(header, float(nits_per_unit));
        Imf::FrameBuffer fb;
        const std::size_t channels = names.size(), n = channels * std::size_t(width) * std::size_t(height);
        // OpenEXR writes a channel from a slice of its own type only: half
        // channels from a half copy (rounded to nearest, as OpenImageIO does).
        std::vector<Imath::half> halves(half ? n : 0);
        for (std::size_t i = 0; i < halves.size(); ++i) halves[i] = Imath::half(pixels[i]);
        const std::size_t size = half ? sizeof(Imath::half) : sizeof(float);
        const std::size_t xs = size * channels, ys = xs * std::size_t(width);
        const char* base = half ? reinterpret_cast<const char*>(halves.data()) : reinterpret_cast<const char*>(pixels);
        for (std::size_t c = 0; c < channels; ++c) {
            header.channels().insert(names[c], Imf::Channel(half ? Imf::HALF : Imf::FLOAT));
            fb.insert(names[c], Imf::Slice(half ? Imf::HALF : Imf::FLOAT, const_cast<char*>(base + c * size), xs, ys));
        }
        Imf::OutputFile file(path.c_str(), header);
        file.setFrameBuffer(fb);
        file.writePixels(height);
    } catch (const std::exception& e) {
        return first_line(e.what());
    }
    return {};
}

}  // namespace compdisp::codecs
