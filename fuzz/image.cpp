// The image loading wrapper (core/image_io): probe, read as float with the
// content checks (NaN/Inf, size, channels, bit depth), read as integer codes.
// The first byte picks the file's extension, so OpenImageIO's reader for that
// format sees the rest; the sizes claimed by headers meet the (small) limits.
#include <string>

#include <OpenImageIO/imageio.h>

#include "core/image_io.h"
#include "fuzz_util.h"

void compdisp::fuzz::setup() {
    // Only the reader the extension names: a file that it refuses would
    // otherwise go through every reader OpenImageIO has (LibRaw's set-up alone
    // costs ~50 ms under ASan), which is OpenImageIO's code, not the wrapper's.
    OIIO::attribute("try_all_readers", 0);
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace compdisp;
    if (size == 0) return 0;
    static const char* const kNames[] = {"in.png", "in.exr", "in.tif", "in.hdr", "in.jpg"};
    const auto path = fuzz::write_scratch(kNames[data[0] % 5], data + 1, size - 1);
    fuzz::expect_user_errors_only([&] { (void)probe_image(path); });
    fuzz::expect_user_errors_only([&] {
        ImageFileInfo info;
        const Image img = read_image(path, &info);
        if (img.width() != info.width || img.height() != info.height) std::abort();
    });
    fuzz::expect_user_errors_only([&] { (void)read_codes(path); });
    return 0;
}
