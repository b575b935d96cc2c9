// The observer: what a viewer perceives of a display that shows K sub-frames
// per content frame (at refresh_hz) and/or mixes neighbouring pixels, and how
// visible the leftover patterns are. All images are linear light in absolute
// cd/m² (the panel's EOTF already applied); colour images are reduced to
// luminance (Rec.709 weights, alpha ignored) wherever a single visibility
// number is computed.
//
// Pipeline: integrate_subframes (temporal integration along the line of sight,
// with smooth pursuit, then the eye's optical blur) gives the percept of one
// content frame; count_distinct_levels and csf_weighted_noise score it;
// flicker_energy scores what temporal integration does not remove.
#pragma once

#include <span>
#include <vector>

#include "core/image.h"
#include "perception/csf.h"

namespace compdisp {

enum class TemporalFilter {
    box,          // the mean of the sub-frames (Talbot-Plateau law)
    exponential,  // a causal first-order low-pass, sampled at the end of the content frame
};

struct ObserverParams {
    TemporalFilter filter = TemporalFilter::box;
    // Time constant of the exponential filter, seconds. 17.5 ms: the first-order
    // low-pass with the same -3 dB frequency (9.1 Hz) as the sustained stage of
    // Watson's (1986) temporal model (nine cascaded stages of 4.94 ms; Watson,
    // "Temporal sensitivity", Handbook of Perception and Human Performance, ch. 6).
    double tau_s = 0.0175;
    // Pixels per degree of visual angle. 60: one pixel per arcminute (the
    // 20/20 acuity limit); a 3840x2160 screen seen from about 1.5 picture
    // heights (the UHDTV design viewing distance of ITU-R BT.2246) gives ~59.
    double pixels_per_degree = 60.0;
    // Horizontal smooth pursuit, pixels per CONTENT frame (positive: rightwards).
    // The eye is where it would be at time k / refresh_hz when sub-frame k is
    // shown; the motion of the eye during one sub-frame is not modelled.
    double pursuit_px_per_frame = 0.0;
    // Vertical smooth pursuit, pixels per content frame (positive: downwards),
    // sampled the same way (sub-frame k at y + pursuit_y k / K). 0 by default:
    // the horizontal-only observer, unchanged.
    double pursuit_y_px_per_frame = 0.0;
    // Blur the integrated image by the eye's line-spread function.
    bool spatial_pooling = true;
    // Standard deviation of that Gaussian, arcminutes. 0.555: Barten's (1999)
    // sigma = sqrt(0.5² + (0.08 d)²) for the 3.0 mm pupil at 100 cd/m² over a
    // 40-degree field (barten_psf_sigma_arcmin(barten_pupil_diameter_mm(100))).
    double psf_sigma_arcmin = 0.555;
};

// Weight of sub-frame k in the percept; the weights sum to 1.
// box: 1/K each. exponential: the steady-state response of h(t) = e^{-t/tau}/tau
// to the periodic sequence (each sub-frame held for 1/refresh_hz, the sequence
// repeating every content frame), sampled at the END of the content frame:
//   w_k = e^{-(K-1-k) dt/tau} (1 - e^{-dt/tau}) / (1 - e^{-K dt/tau}), dt = 1/refresh_hz.
// (The average of that response over the whole period would be the plain mean
// again, the filter's DC gain being 1; sampling at the end keeps the filter's
// recency: later sub-frames weigh more, the last one most.)
std::vector<double> subframe_weights(int count, double refresh_hz, const ObserverParams& params = {});

// The percept of one content frame: sub-frame k is sampled along the line of
// sight, i.e. shifted by -pursuit * k / K pixels (retinal(x) = subframe(x +
// pursuit k/K), linear interpolation, edge pixels repeated; with vertical
// pursuit also y + pursuit_y k/K, the rows interpolated first), weighted by
// subframe_weights and summed (in double); then, with spatial_pooling, blurred
// by a Gaussian of sigma = psf_sigma_arcmin / 60 * pixels_per_degree pixels
// (radius ceil(3 sigma), edges repeated). All sub-frames must have the same
// shape; the result has that shape and the first sub-frame's nits_per_unit.
// UserError: empty span, mismatched shapes, empty images, refresh_hz <= 0,
// pixels_per_degree <= 0, tau_s <= 0 (exponential), non-finite pursuit.
void integrate_subframes_into(std::span<const Image> subframes, double refresh_hz, const ObserverParams& params,
                              Image& dst);
Image integrate_subframes(std::span<const Image> subframes, double refresh_hz, const ObserverParams& params = {});

// Mean luminance of each column: the profile of a horizontal ramp.
std::vector<double> column_mean_luminance(const Image& img);

// The number of distinct perceived levels along a ramp profile. The first
// sample starts a level; walking right, a new level starts at the first
// sample that lies more than min_step above the value at which the current
// level started (that sample's value is the new reference). So:
// - a staircase whose steps exceed min_step (plus the plateaus' peak-to-peak
//   noise) counts steps + 1, exactly;
// - noise or wiggles with a peak-to-peak range below min_step count nothing;
// - decreasing parts count nothing, and climbing back to where the profile
//   already was counts nothing either: the reference only ever rises, so an
//   oscillation counts no more than its rising envelope;
// - a smooth ramp counts one level per accumulated rise of min_step, about
//   rise / min_step + 1: with a profile in JNDs (gsdf_jnd of each column's
//   luminance) and min_step = 1, the number of just-noticeably different levels.
// UserError: empty profile, non-finite values, min_step negative or not finite.
int count_distinct_levels(std::span<const double> profile, double min_step);

// Visibility of the static spatial error pattern perceived - reference, in
// JND-like units (1.0 ~ threshold).
// 1. e = Y(perceived) - Y(reference), in contrast: c = e / mean_nits, less its
//    mean (a uniform offset is a tone error, not a pattern).
// 2. c is split into octave bands by a difference-of-Gaussians stack at full
//    resolution: L0 = c, Lk = G(sigma_k) * c with sigma_k = 0.5 * 2^(k-1) px,
//    band k = L(k-1) - Lk, and a low-pass residual; the bands and the residual
//    sum back to c exactly. Band 1 (c - G(0.5) c) is centred at Nyquist,
//    0.5 cycles/px; band k >= 2 at the peak of its DoG response,
//    sqrt(ln 4 / 6) / (pi sigma_(k-1)) = 0.153 / sigma_(k-1) cycles/px; the
//    residual at 0.153 / sigma_N. Bands are added until the next centre would
//    fall below 0.25 cycles/degree or sigma would exceed a quarter of the image.
// 3. r = sum over bands of spatial_csf(centre_k * ppd, mean_nits) * band_k: a
//    CSF-filtered contrast image in threshold units.
// 4. The result is sqrt(2 * mean(r²)): the RMS of r scaled so that a sinusoidal
//    grating at its detection threshold (amplitude 1/S) scores about 1.
// UserError: mismatched shapes, empty images, ppd <= 0, mean_nits <= 0.
double csf_weighted_noise(const Image& perceived, const Image& reference, double ppd, double mean_nits,
                          const SpatialCsfParams& csf = {});

struct FlickerParams {
    // 0: every pixel on its own (the worst case). > 0: pixels per degree, and
    // each sub-frame is first blurred by the eye's line-spread function (sigma
    // psf_sigma_arcmin), so that pixel-scale patterns which cancel within the
    // blur (complementary dither phases on neighbours) flicker less.
    double pixels_per_degree = 0.0;
    double psf_sigma_arcmin = 0.555;  // see ObserverParams::psf_sigma_arcmin
    TemporalCsfParams csf;            // field size of the flickering region
};

// Visible flicker energy of a periodic sub-frame sequence (K sub-frames that
// repeat every content frame). Per pixel: the luminance's DFT over the K
// sub-frames, X_j at f_j = j refresh_hz / K for j = 1 .. floor(K/2); the
// amplitude of each harmonic, a_j = 2|X_j|/K (|X_j|/K for the Nyquist term of
// even K), as a contrast c_j = a_j / mean_nits (the eye is adapted to the
// image's mean, so dark pixels are not given a huge contrast); then the energy
// sum_j (temporal_csf(f_j, mean_nits) c_j)². The result is the mean over
// pixels. A single harmonic at threshold contributes exactly 1, so >= 1 means
// that the average pixel flickers visibly. 0 for K = 1 or a constant sequence;
// proportional to the square of the modulation depth.
// UserError: empty span, mismatched shapes, empty images, refresh_hz <= 0,
// mean_nits <= 0, pixels_per_degree < 0.
double flicker_energy(std::span<const Image> subframes, double refresh_hz, double mean_nits,
                      const FlickerParams& params = {});

}  // namespace compdisp
