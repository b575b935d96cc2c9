// The LCD LUT / response-curve reader (hdr::parse_lut_text, the "lut"
// response of a description): the length is checked while reading, so a file
// with far more numbers than codes, or a device, is refused early.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "core/config.h"
#include "core/error.h"
#include "displays/hdr/params.h"

using namespace compdisp;

namespace {

std::string error_of(const std::string& text, int bits) {
    try {
        (void)hdr::parse_lut_text(text, "lut.txt", bits);
    } catch (const UserError& e) {
        return e.what();
    }
    return "no error";
}

}  // namespace

TEST(HdrLut, ParsesSeparatorsAndCommentsAndNormalizes) {
    const auto v = hdr::parse_lut_text("# 2-bit\n0.1, 0.2; 0.3 # comment\n0.5\n", "lut.txt", 2);
    ASSERT_EQ(v.size(), 4u);
    EXPECT_DOUBLE_EQ(v.front(), 0.0);
    EXPECT_DOUBLE_EQ(v[1], 0.25);
    EXPECT_DOUBLE_EQ(v.back(), 1.0);
}

TEST(HdrLut, TooManyEntriesStopAtTheFirstExtraOne) {
    std::string many;
    for (int i = 0; i < 100000; ++i) many += std::to_string(i) + " ";
    EXPECT_NE(error_of(many, 2).find("entries: LCD LUT has the wrong number of entries; allowed: 4 values (one per "
                                     "2-bit code); found: more than 4"),
              std::string::npos)
        << error_of(many, 2);
    ::setenv("COMPDISP_MAX_LUT_ENTRIES", "3", 1);
    const std::string e = error_of("0 1 2 3", 2);
    ::unsetenv("COMPDISP_MAX_LUT_ENTRIES");
    EXPECT_NE(e.find("lut.txt: entries: size over the limit"), std::string::npos) << e;
    EXPECT_NE(e.find("COMPDISP_MAX_LUT_ENTRIES"), std::string::npos) << e;
}

TEST(HdrLut, BadEntriesNameTheirIndex) {
    EXPECT_NE(error_of("0 1 nan 3", 2).find("entry 2"), std::string::npos);
    EXPECT_NE(error_of("0 1 1e999 3", 2).find("entry 2"), std::string::npos);
    EXPECT_NE(error_of("0 2 1 3", 2).find("non-decreasing"), std::string::npos);
    EXPECT_NE(error_of("1 1 1 1", 2).find("flat"), std::string::npos);
}

TEST(HdrLut, ADeviceAsTheLutFileIsRefusedNotReadForever) {
    const Config cfg = Config::parse(
        R"({"type": "hdr", "lcd": {"bits": 8, "response": {"type": "lut", "file": "/dev/zero"}}})", "d.json");
    try {
        (void)hdr::parse_display(cfg.root());
        FAIL() << "no error";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("cannot read the LCD LUT file"), std::string::npos) << e.what();
    }
}
