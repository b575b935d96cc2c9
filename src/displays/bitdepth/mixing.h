// Sub-frame generation: every method of the family turns N-bit content into
// M-bit sub-frames (docs/bitdepth.md). In linear light the content value T
// lies between two panel levels Y(b) <= T < Y(b+1); f = (T - Y(b)) / (Y(b+1) - Y(b))
// is the fraction of "b+1" the viewer must integrate. Ordered methods show
// b+1 where f exceeds a threshold t(x, y, phase) from a ThresholdMap; error
// diffusion spreads the rounding error instead.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/memory.h"
#include "core/quantize.h"
#include "displays/bitdepth/params.h"
#include "displays/bitdepth/error_diffusion.h"
#include "displays/bitdepth/patterns.h"

namespace compdisp::bitdepth {

// Luminance of every panel code and every content code, cd/m².
struct LuminanceTables {
    std::vector<double> panel;    // 2^M entries
    std::vector<double> content;  // 2^N entries
    static LuminanceTables make(const BitDepthDisplay& d);
    // cd/m² of one N-bit step around content code v (for errors in LSBs).
    double content_step(int v) const;
};

// The thresholds a method uses (empty for error diffusion and white noise).
ThresholdMap method_threshold_map(const BitDepthDisplay& d);

class SubframeGenerator {
public:
    explicit SubframeGenerator(const BitDepthDisplay& display);
    ~SubframeGenerator();

    const BitDepthDisplay& display() const { return display_; }
    const LuminanceTables& tables() const { return tables_; }
    int subframes_per_frame() const { return display_.subframes_per_frame(); }

    // Prepares a content frame: N-bit codes (bits must equal content_bits). The
    // generator keeps a reference: `content` must stay alive and unchanged until
    // the next set_frame (most methods read it while generating, so that a frame
    // costs one pass over its codes for all of its sub-frames).
    void set_frame(const CodeImage& content);
    // Sub-frame number `subframe` (counted from the first sub-frame of the whole
    // sequence, so patterns stay continuous across content frames) of the frame
    // set last. out: panel_bits codes, the content's shape.
    void generate(std::int64_t subframe, CodeImage& out) const;
    // `count` consecutive sub-frames in one pass over the prepared frame, into
    // 8-bit buffers (panel_bits <= 8) of width*height*channels values each: the
    // fast path, which reads the frame once for all of them.
    void generate8(std::int64_t first_subframe, int count, std::uint8_t* const* outs) const;

private:
    template <class CodeT>
    void generate_rows(std::int64_t first_subframe, int count, CodeT* const* outs) const;

    BitDepthDisplay display_;
    LuminanceTables tables_;
    ThresholdMap map_;            // tiled to at least 64 wide
    bool code_space_ = false;     // rounding and FRC mix code values, not light
    int width_ = 0, height_ = 0, channels_ = 0;
    using Plane = std::vector<std::uint16_t, LargeBufferAllocator<std::uint16_t>>;
    // b and f·65536 of every content code, packed as (b << 16) | f; depends only on the display.
    std::vector<std::uint32_t> lut_;
    const CodeImage* content_ = nullptr;  // the frame, for the methods that read it through lut_
    Plane base_, fraction_;  // spatial: per value b and f·65536 of the block's mean light
    Plane diffused_;         // error diffusion: the codes of the frame
    // White noise: random thresholds, each repeated for the frame's channels, read
    // at a pseudo-random pixel offset per row and sub-frame.
    std::vector<std::uint16_t> noise_table_;
    int noise_channels_ = 0;
};

}  // namespace compdisp::bitdepth
