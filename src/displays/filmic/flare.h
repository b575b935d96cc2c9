// Lens flare (Farouk 2013, chapter 4): bright-region detection, bloom, light
// streaks, ghosts and halo, all driven by one bright pass.
//
//   bright   = c · max(soft, m − T) / m,  m = max(R, G, B),
//              soft = clamp(m − T + k, 0, 2k)² / (4k)          (the soft knee, half-width k)
//   bloom    = a downsample chain (13-tap filter, Jimenez 2014) and a tent upsample
//              adding each level back; every level carries the whole bright energy,
//              so the sum is divided by the level count
//   streaks  = Kawase: per direction d and pass p, 4 taps x + d·b·s (s = 0..3) weighted
//              a^(b·s), b = 4^(p−1), normalised; the directions averaged
//   ghosts   = Σ_i bright(fract(uv + (½ − uv)·spacing·i)) · (1 − |½ − uv_i|/|½|)²,
//              R, G, B at their own offsets along the ghost axis
//   halo     = bright sampled on a ring of radius halo_radius towards the centre
//   out      = c − Σ shares · bright + Σ shares · effect      (energy_conserving)
//              c + Σ shares · effect                           (otherwise)
// With energy_conserving, ghosts and halo are scaled so their total equals the
// bright pass's total: the flare moves light, it does not make any.
#pragma once

#include "core/image.h"
#include "displays/filmic/params.h"

namespace compdisp::filmic {

Image bright_pass(const Image& rgb, double threshold, double knee);
// One 13-tap downsample: (w+1)/2 x (h+1)/2.
Image downsample13(const Image& src);
// The tent (3x3, 1-2-1) upsample of `low` to w x h.
Image upsample_tent(const Image& low, int w, int h);
// The bloom of `bright` at bright's own resolution (energy-preserving: mean kept).
Image bloom(const Image& bright, int levels);
Image kawase_streaks(const Image& bright, int count, double rotation_deg, int passes, double attenuation);
Image ghosts_and_halo(const Image& bright, const FlareParams& p, Image* halo_out = nullptr);

struct FlareStats {
    double bright_energy = 0;  // Σ of the bright pass over all values
};
// The whole flare stage on scene-linear RGB, in place.
void lens_flare(Image& rgb, const FlareParams& p, FlareStats* stats = nullptr);

}  // namespace compdisp::filmic
