#include "displays/projector/defocus.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "perception/filter.h"
#include "solvers/linear_operator.h"
#include "solvers/projected_gradient.h"

namespace compdisp::projector {

namespace {

// The defocus blur as a matrix-free operator on an RGB image of w x h: the
// same separable Gaussian as the model (edges repeated). The kernel is
// symmetric, so the adjoint is the same blur up to the border terms.
class GaussianBlur : public solvers::LinearOperator {
public:
    GaussianBlur(int w, int h, double sigma)
        : w_(w), h_(h), kernel_(gaussian_kernel(sigma, std::max(1, int(std::ceil(3 * sigma))))) {}
    std::size_t rows() const override { return std::size_t(w_) * std::size_t(h_) * 3; }
    std::size_t cols() const override { return rows(); }
    void apply(std::span<const float> x, std::span<float> y) const override { blur(x, y); }
    void apply_adjoint(std::span<const float> y, std::span<float> x) const override { blur(y, x); }

private:
    void blur(std::span<const float> in, std::span<float> out) const {
        Image src(w_, h_, 3), dst;
        std::copy(in.begin(), in.end(), src.data());
        dst = convolve_separable(src, kernel_, kernel_);
        std::copy(dst.data(), dst.data() + dst.value_count(), out.begin());
    }
    int w_, h_;
    std::vector<float> kernel_;
};

}  // namespace

DefocusResult precompensate_defocus(const Image& target, double sigma, const DefocusParams& p) {
    CD_ASSERT(target.channels() == 3);
    DefocusResult r;
    r.fractions = target;
    if (sigma <= 0) return r;  // in focus: nothing to invert
    const GaussianBlur op(target.width(), target.height(), sigma);
    solvers::ProjectedGradient pg(op);
    pg.set_bounds(0.0f, 1.0f);
    // A normalised Gaussian's largest singular value is 1: step 1/L = 1.
    pg.set_step(1.0);
    solvers::SolveSettings settings;
    settings.max_iterations = p.iterations;
    settings.stage = "defocus";
    pg.set_settings(settings);
    std::vector<float> x(target.data(), target.data() + target.value_count());
    pg.solve({target.data(), target.value_count()}, x);
    std::copy(x.begin(), x.end(), r.fractions.data());
    r.iterations = pg.iterations();
    r.residual_psnr_db = pg.error().empty() ? 0 : pg.error().back();
    return r;
}

}  // namespace compdisp::projector
