// The LCD LUT / response-curve text reader (hdr::parse_lut_text): numbers
// separated by space, ',' or ';', '#' comments, one value per code. The first
// byte picks the drive bit depth (1..16), the rest is the file.
#include <string>

#include "displays/hdr/params.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace compdisp;
    if (size == 0) return 0;
    const int bits = 1 + data[0] % 16;
    const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
    fuzz::expect_user_errors_only([&] { (void)hdr::parse_lut_text(text, "lut.txt", bits); });
    return 0;
}
