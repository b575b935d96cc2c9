// The glare illusion (Yoshida, Ihrke, Mantiuk, Seidel, APGV 2008; the eye's
// point spread after Ritschel, Ihrke, Frisvad, Coppens, Myszkowski, Seidel,
// Eurographics 2009), docs/perceptual.md "Glare".
//
// Highlights brighter than the display's peak cannot be shown, but the eye
// judges a light's brightness partly by the glare it causes: light scattered
// in the eye around the source. Painting that scattered light around the
// clipped highlight makes it look brighter than the display can show.
//
// The eye's PSF is the Fraunhofer diffraction pattern of its aperture
// (Ritschel 2009): A = pupil disk x lens-fibre gratings (radial lines of lower
// transmittance) x opaque particles (lens and vitreous, giving the ciliary
// corona); PSF_lambda(theta) = |F{A}(theta / lambda)|², normalized. One FFT
// gives |F{A}|² on a grid of spatial frequencies; each wavelength reads it at
// its own angular pitch lambda / L (L the aperture window) and is binned onto
// display pixels at the viewer's pixels per degree; wavelengths are summed
// into R, G, B with Gaussian matching weights.
//
// The painted glare, in display-relative light: for every pixel whose scene
// luminance exceeds threshold x the display's peak, the excess the display
// could not show (scene - shown, per channel, cd/m²) is convolved with the
// PSF less its central pixel (the pixel itself is the highlight), times
// `strength`, divided by the display's peak, and added; the result is
// clamped to [0, 1].
#pragma once

#include <array>
#include <vector>

#include "core/config.h"
#include "core/image.h"

namespace compdisp::tonemap {

struct GlareParams {
    bool enabled = false;          // off: tone mapping is unchanged
    double threshold = 1.0;        // highlight: scene luminance above threshold x display peak
    double strength = 1.0;         // 1: the scattered light of the excess, as the eye would add it
    double pupil_mm = 4.0;         // pupil diameter
    int fibres = 48;               // radial lens-fibre lines (Ritschel's lens gratings)
    double fibre_transmittance = 0.9;
    int particles = 120;           // opaque particles in the pupil (ciliary corona)
    unsigned seed = 1;             // particle positions
    int grid = 256;                // FFT size of the aperture (power of two, 64 .. 1024)
};
GlareParams parse_glare(const ConfigNode& node);  // the "glare" object; defaults when missing
Json to_json(const GlareParams& g);

// The eye's PSF on display pixels: (2 radius + 1)² weights per channel, each
// channel summing to 1, centre at (radius, radius).
struct GlarePsf {
    int radius = 0;
    std::array<std::vector<float>, 3> rgb;
    double core_fraction = 0;  // mean over channels of the centre pixel's weight
    double at(int c, int dx, int dy) const {
        return rgb[std::size_t(c)][std::size_t(dy + radius) * std::size_t(2 * radius + 1) + std::size_t(dx + radius)];
    }
};
GlarePsf eye_psf(const GlareParams& g, double pixels_per_degree);

// The light the eye scatters away from each pixel onto the others: `rgb`
// (any linear RGB image) convolved per channel with the PSF less its centre
// pixel (FFT convolution, zero beyond the image).
Image scatter_light(const Image& rgb, const GlarePsf& psf);

// What add_glare did, for reports.
struct GlareStats {
    std::size_t highlight_pixels = 0;
    double max_added = 0;       // largest added display-relative light
    double added_energy = 0;    // sum of the added light over the image (display-relative units x pixels)
};

// Adds the glare of `scene_nits`' highlights (RGB, cd/m²) to `relative`
// (RGB display-relative light, as the operator gave it), in place.
// `shown_nits(r)` is what the display shows for relative light r (peak at 1).
GlareStats add_glare(const Image& scene_nits, Image& relative, double peak_nits, double black_nits,
                     double pixels_per_degree, const GlareParams& g);

}  // namespace compdisp::tonemap
