// Built-in content of the perceptual family (docs/perceptual.md): a text chart
// and a fine natural-like texture as high-resolution targets for apparent
// resolution, deterministic and procedural so nothing has to be downloaded.
#pragma once

#include <string>

#include "core/image.h"

namespace compdisp::perceptual {

// Dark 5x7-dot capitals (strokes `dot` target pixels wide) on a light ground,
// line after line, 1 channel, linear [0, 1]: detail at the target's Nyquist.
Image text_chart(int width, int height, int dot = 1);

// A fur-like texture: value noise summed over octaves from 64 down to 2
// target pixels with amplitude ~ period^0.7 plus thin slanted strands, 1
// channel, linear [0.05, 0.95].
Image fine_texture(int width, int height, unsigned seed = 7);

}  // namespace compdisp::perceptual
