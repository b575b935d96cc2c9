// The `hdr` display family: a dual-modulation display, an LCD in front of a
// locally dimmed LED backlight (docs/hdr.md), on the family contract
// (framework/family.h). The kernels live in dual_modulation.h, the metrics in
// evaluate.h; this file only says what the four verbs are.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/content_options.h"
#include "core/config.h"
#include "core/image.h"
#include "displays/hdr/dual_modulation.h"
#include "displays/hdr/params.h"
#include "framework/family.h"

namespace compdisp::hdr {

std::vector<std::string> scene_names();
// A built-in scene at the panel's resolution, cd/m².
Image builtin_scene(const std::string& name, int width, int height);

// A run's description: the display, and how to read the content (its "content"
// object: "scene", the built-in content without INPUT; "nits", for PNG etc. the
// peak of the SDR display they are shown on, for EXR cd/m² per unit).
struct HdrJob {
    HdrDisplay display;
    std::string scene = "sunlit";       // /content/scene (--scene)
    std::optional<double> content_nits; // /content/nits (--content-nits)
};
HdrJob parse_job(const ConfigNode& root);

// Mean and largest absolute change of the LED drive values from the frame
// before: as shown (filtered) and as solved. (At namespace scope: clang does
// not see a nested struct's default member initializers as constructible
// inside its enclosing class, and std::optional<LedChange>::emplace fails.)
struct LedChange {
    double mean = 0, max = 0, unfiltered_mean = 0;
};

struct Family {
    using Params = HdrJob;
    struct Content {
        std::string label;
        // cd/m², 1 or 3 channels, panel size; one or more frames (a sequence is
        // one content: generate runs the temporal LED filter across its frames).
        // Shared so that the signals can keep the target for its preview.
        std::shared_ptr<const std::vector<Image>> frames;
        HdrCleanReport clean;  // negatives clamped over all frames
        Json mapping;          // what the content mapping into the display's range did
        const Image& frame(std::size_t f) const { return (*frames)[f]; }
        std::size_t frame_count() const { return frames ? frames->size() : 0; }
    };
    // One frame of signals. `drive`/`codes` of `leds` and `fused.lcd` are what the
    // hardware is driven with. The LCD compensation and the forward model are one
    // fused, vectorized pass over the frame (DualModulation::compensate_into, the
    // hot path of bench_hdr): computing the codes alone and simulating them again
    // (DualModulation::simulate, which gives the same bits) would read the frame
    // twice. So generate keeps that pass, and `fused.perceived`,
    // `fused.backlight_grid` and `fused.stats` are only a cache of the simulation
    // of these signals, which simulate() returns (it does no work) and nothing
    // else reads.
    struct SignalFrame {
        LedFrame leds;                    // after the temporal filter, power cap and quantization
        std::vector<float> unfiltered;    // the solve's drive values before the temporal filter
        FrameResult fused;                // lcd: the LCD codes; the rest: the simulation cache
        std::optional<LedChange> change;  // none for the first frame of a run
    };
    struct Signals {
        std::shared_ptr<const DualModulation> model;
        std::shared_ptr<const std::vector<SignalFrame>> frames;
        std::shared_ptr<const std::vector<Image>> target;  // the content, for the target preview
        double solve_ms = 0, compensate_ms = 0;             // totals over the frames
        int iterations = 0;                                  // solver iterations, total
        const SignalFrame& frame(std::size_t f) const { return (*frames)[f]; }
        std::size_t frame_count() const { return frames->size(); }
    };
    // Per frame: luminance (cd/m², reflected ambient light included), the
    // backlight on the simulation grid and the LCD's clipping counts, shared
    // with the signals they simulate; and the generation's timing, reported
    // among the metrics.
    struct Perceived {
        std::shared_ptr<const DualModulation> model;
        std::shared_ptr<const std::vector<SignalFrame>> frames;
        double solve_ms = 0, compensate_ms = 0;
        int iterations = 0;
        const Image& luminance(std::size_t f) const { return (*frames)[f].fused.perceived; }
        std::size_t frame_count() const { return frames->size(); }
    };
    // A streamed sequence's state (framework/family.h, HasStream): the model,
    // built once, and the drive values of the frame before, for the temporal filter.
    struct Stream {
        std::shared_ptr<const DualModulation> model;
        std::vector<float> previous, previous_unfiltered;
        bool has_previous = false;
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   load: an image, folder or frame pattern in cd/m² (display-encoded files through
    //     "nits"), or the built-in scene; checked, fitted to the panel, then mapped
    //     into the display's range (the description's "content_mapping").
    //   generate: per frame: the LED solve, the temporal filter (from the second frame on),
    //     the power cap and quantization, the LCD compensation.
    //   simulate: B(x) (leak + (1 - leak) r(LCD code)) + reflected ambient light, per frame.
    //   evaluate: means over the frames of PU21-PSNR/SSIM, HDR-FLIP (full only: --eval fast
    //     skips it, and the key is absent), clipping, halo and power; the method's
    //     contrast; for sequences the per-frame metrics and the LED changes.
    //   demo_cases: both built-in scenes on a SIM2-like display, every method compared
    //     (quick: 240x135, --eval fast).
    COMPDISP_FAMILY_VERBS;

    // One frame of a sequence (a folder or a %0Nd pattern), streamed: load
    // maps each frame into the display's range on its own (a whole-sequence
    // load maps with the maximum over all frames).
    static Content load_frame(const ContentRequest& frame, const Params& p) { return load(frame, p); }
    static Stream start_stream(const Params& p);
    // generate for the frames of `content` after those the stream has seen.
    static Signals generate_next(const Content& content, const Params& p, Stream& stream, std::size_t index);

private:
    static SignalFrame next_frame(const Image& target, const Params& p, Stream& stream, double& solve_ms,
                                  double& compensate_ms);
};

// The demo display: SIM2 HDR47-like (2202 LEDs in 37 hex rows of 60/59, 4250
// cd/m², leakage 0.005) on a panel of the given size.
HdrDisplay demo_display(int width, int height);

}  // namespace compdisp::hdr
