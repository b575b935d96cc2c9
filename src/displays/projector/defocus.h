// Defocus compensation (docs/projector.md, "Defocus compensation"; after
// Grosse et al. 2010 and Zhang & Nayar 2006): a defocused projector blurs its
// image with its PSF, so the drive is pre-filtered with the PSF's inverse —
// the box-constrained least squares  min ‖G x − b‖²,  0 ≤ x ≤ 1,  G the
// Gaussian blur, x and b the projector's light as a fraction of its range,
// solved by the solvers module's projected gradient (Nesterov momentum).
#pragma once

#include "core/image.h"
#include "solvers/solver.h"

namespace compdisp::projector {

struct DefocusParams {
    int iterations = 40;    // projected-gradient iterations
    double psf_sigma = -1;  // the PSF (projector pixels) the method assumes; < 0: the description's defocus_sigma
};

struct DefocusResult {
    Image fractions;  // x: projector size, RGB, in [0, 1]
    int iterations = 0;
    double residual_psnr_db = 0;  // of G x against b, the solver's own (peak 1)
};

// `target`: b, projector size, RGB linear fractions of the projector's light.
DefocusResult precompensate_defocus(const Image& target, double sigma, const DefocusParams& p);

}  // namespace compdisp::projector
