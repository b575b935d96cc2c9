// The `compdisp` Python module (pybind11): image I/O, transfer functions,
// metrics, solvers with a per-iteration callback, and every display family's
// verbs (families.cpp, bind_family.h). docs/python.md is the guide.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cmath>
#include <span>

#include <fmt/format.h>
#include <optional>
#include <string>
#include <vector>

#include "core/color.h"
#include "core/content_options.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/parallel.h"
#include "json_bridge.h"
#include "numpy_image.h"
#include "perception/flip.h"
#include "perception/gsdf.h"
#include "perception/metrics.h"
#include "perception/pu21.h"
#include "solvers/projected_gradient.h"
#include "solvers/sart.h"

namespace compdisp::py_bind {
void bind_families(py::module_& m);

namespace {

// A Python callable with float(float) shape over any array (a copy out).
template <class Fn>
py::array_t<double> map_array(const py::array_t<double, py::array::c_style | py::array::forcecast>& in, Fn fn) {
    py::array_t<double> out(std::vector<py::ssize_t>(in.shape(), in.shape() + in.ndim()));
    const double* src = in.data();
    double* dst = out.mutable_data();
    const py::ssize_t n = in.size();
    {
        py::gil_scoped_release release;
        for (py::ssize_t i = 0; i < n; ++i) dst[i] = fn(src[i]);
    }
    return out;
}

void bind_io(py::module_& m) {
    m.def(
        "read_image",
        [](const std::filesystem::path& path, const std::optional<std::string>& encoding, bool allow_nonfinite) {
            ReadOptions o;
            o.allow_nonfinite = allow_nonfinite;
            if (encoding) o.encoding = compdisp::parse_encoding(*encoding, path.string(), "encoding");
            return to_array(read_image(path, nullptr, o));
        },
        py::arg("path"), py::arg("encoding") = py::none(), py::arg("allow_nonfinite") = false,
        "read_image(path: str, encoding: str | None = None, allow_nonfinite: bool = False) -> numpy.ndarray\n\n"
        "Any image file as float32 H x W (x C): integer files as code / (2^bits - 1), float files as stored. "
        "encoding as --encoding (linear, srgb, gamma:G, pq, hlg) applies to the values; see image_encoding().");
    m.def(
        "image_encoding",
        [](const std::filesystem::path& path, const std::optional<std::string>& encoding) {
            ReadOptions o;
            if (encoding) o.encoding = compdisp::parse_encoding(*encoding, path.string(), "encoding");
            return to_string(read_image(path, nullptr, o).encoding());
        },
        py::arg("path"), py::arg("encoding") = py::none(),
        "image_encoding(path: str, encoding: str | None = None) -> str\n\nThe encoding read_image gives the file's "
        "values: 'srgb' for integer files, 'linear' for float files, unless encoding says otherwise.");
    m.def(
        "probe_image",
        [](const std::filesystem::path& path) {
            const ImageFileInfo i = probe_image(path);
            py::dict d;
            d["format"] = i.format;
            d["width"] = i.width;
            d["height"] = i.height;
            d["channels"] = i.channels;
            d["bits_per_sample"] = i.bits_per_sample;
            d["is_float"] = i.is_float;
            return d;
        },
        py::arg("path"), "probe_image(path: str) -> dict\n\nFormat, size, channels and sample type, no pixels read.");
    m.def(
        "read_codes",
        [](const std::filesystem::path& path) {
            CodeImage c = read_codes(path);
            const int bits = c.bits();
            return py::make_tuple(to_array(std::move(c)), bits);
        },
        py::arg("path"),
        "read_codes(path: str) -> tuple[numpy.ndarray, int]\n\nAn integer file's exact codes (uint16) and significant bits.");
    m.def(
        "write_png",
        [](const std::filesystem::path& path, const CodeArray& codes, int bits) {
            write_png(path, to_codes(codes, bits, "codes"));
        },
        py::arg("path"), py::arg("codes"), py::arg("bits"),
        "write_png(path: str, codes: numpy.ndarray[uint16], bits: int) -> None\n\nCodes of `bits` (1..16) as PNG "
        "(8- or 16-bit container, significant bits recorded); written atomically.");
    m.def(
        "write_png_values",
        [](const std::filesystem::path& path, const FloatArray& values, int bits) {
            write_png(path, to_image(values, Encoding::linear, "values"), bits);
        },
        py::arg("path"), py::arg("values"), py::arg("bits") = 8,
        "write_png_values(path: str, values: numpy.ndarray[float32], bits: int = 8) -> None\n\n"
        "[0, 1] values quantized to `bits` and written as they are (encode first for a viewable preview).");
    m.def(
        "write_exr",
        [](const std::filesystem::path& path, const FloatArray& values, bool half) {
            write_exr(path, to_image(values, Encoding::linear, "values"), half ? ExrPixelType::half : ExrPixelType::float32);
        },
        py::arg("path"), py::arg("values"), py::arg("half") = true,
        "write_exr(path: str, values: numpy.ndarray[float32], half: bool = True) -> None\n\nOpenEXR, half or float.");
    m.def("quantize", [](const FloatArray& values, int bits) {
              return to_array(quantize(to_image(values, Encoding::linear, "values"), bits));
          },
          py::arg("values"), py::arg("bits"),
          "quantize(values: numpy.ndarray, bits: int) -> numpy.ndarray[uint16]\n\nround(clamp(v, 0, 1) * (2^bits - 1)).");
    m.def("set_threads", [](int n) { set_thread_count(n); }, py::arg("count"),
          "set_threads(count: int) -> None\n\nThe parallel loops' thread count (as --threads).");
}

void bind_transfer(py::module_& m) {
    m.def("srgb_to_linear", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
        return map_array(v, [](double x) { return double(srgb_to_linear(float(x))); });
    }, py::arg("v"), "srgb_to_linear(v: ArrayLike) -> numpy.ndarray\n\nIEC 61966-2-1 sRGB decoding.");
    m.def("linear_to_srgb", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
        return map_array(v, [](double x) { return double(linear_to_srgb(float(x))); });
    }, py::arg("linear"), "linear_to_srgb(linear: ArrayLike) -> numpy.ndarray\n\nsRGB encoding.");
    m.def("gamma_decode", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v, double g) {
        return map_array(v, [g](double x) { return double(gamma_decode(float(x), float(g))); });
    }, py::arg("v"), py::arg("gamma"), "gamma_decode(v: ArrayLike, gamma: float) -> numpy.ndarray\n\nv^gamma.");
    m.def("gamma_encode", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v, double g) {
        return map_array(v, [g](double x) { return double(gamma_encode(float(x), float(g))); });
    }, py::arg("linear"), py::arg("gamma"), "gamma_encode(linear: ArrayLike, gamma: float) -> numpy.ndarray\n\nl^(1/gamma).");
    m.def("pq_eotf", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
        return map_array(v, [](double x) { return pq_eotf(x); });
    }, py::arg("signal"), "pq_eotf(signal: ArrayLike) -> numpy.ndarray\n\nSMPTE ST 2084: signal in [0, 1] -> cd/m².");
    m.def("pq_inverse_eotf", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
        return map_array(v, [](double x) { return pq_inverse_eotf(x); });
    }, py::arg("nits"), "pq_inverse_eotf(nits: ArrayLike) -> numpy.ndarray\n\ncd/m² -> PQ signal.");
    m.def("hlg_oetf", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
        return map_array(v, [](double x) { return hlg_oetf(x); });
    }, py::arg("scene"), "hlg_oetf(scene: ArrayLike) -> numpy.ndarray\n\nBT.2100 HLG: scene light [0, 1] -> signal.");
    m.def("hlg_inverse_oetf", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
        return map_array(v, [](double x) { return hlg_inverse_oetf(x); });
    }, py::arg("signal"), "hlg_inverse_oetf(signal: ArrayLike) -> numpy.ndarray\n\nHLG signal -> scene light.");
    m.def("hlg_system_gamma", &hlg_system_gamma, py::arg("peak_nits"),
          "hlg_system_gamma(peak_nits: float) -> float\n\nThe HLG OOTF's system gamma (BT.2100 note 5f).");
    py::class_<GainGammaOffset>(m, "GainGammaOffset",
                                "Gain-gamma-offset display: L(V) = (peak - black) V^gamma + black + ambient * reflectivity / pi.")
        .def(py::init([](double peak, double black, double gamma, double ambient, double refl) {
                 return GainGammaOffset{peak, black, gamma, ambient, refl};
             }),
             py::arg("peak_nits") = 100.0, py::arg("black_nits") = 0.1, py::arg("gamma") = 2.2,
             py::arg("ambient_lux") = 0.0, py::arg("reflectivity") = 0.005)
        .def_readwrite("peak_nits", &GainGammaOffset::peak_nits)
        .def_readwrite("black_nits", &GainGammaOffset::black_nits)
        .def_readwrite("gamma", &GainGammaOffset::gamma)
        .def_readwrite("ambient_lux", &GainGammaOffset::ambient_lux)
        .def_readwrite("reflectivity", &GainGammaOffset::reflectivity)
        .def("luminance", [](const GainGammaOffset& d, const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
            return map_array(v, [&d](double x) { return d.luminance(x); });
        }, py::arg("v"), "luminance(v: ArrayLike) -> numpy.ndarray\n\nDrive value V in [0, 1] -> cd/m².")
        .def("drive_value", [](const GainGammaOffset& d, const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
            return map_array(v, [&d](double x) { return d.drive_value(x); });
        }, py::arg("nits"), "drive_value(nits: ArrayLike) -> numpy.ndarray\n\ncd/m² -> V, clamped to the displayable range.");
    m.def(
        "luminance",
        [](const FloatArray& img, const std::string& primaries) {
            if (primaries != "rec709" && primaries != "rec2020")
                throw py::value_error("primaries: rec709 or rec2020; found \"" + primaries + "\"");
            return to_array(luminance(to_image(img, Encoding::linear, "image"),
                                      primaries == "rec709" ? Primaries::rec709 : Primaries::rec2020));
        },
        py::arg("linear"), py::arg("primaries") = "rec709",
        "luminance(linear: numpy.ndarray, primaries: str = 'rec709') -> numpy.ndarray\n\nY of linear RGB (H x W).");
    m.def(
        "to_linear",
        [](const FloatArray& img, const std::string& encoding) {
            return to_array(to_linear(to_image(img, encoding_arg(encoding), "image")));
        },
        py::arg("image"), py::arg("encoding"),
        "to_linear(image: numpy.ndarray, encoding: str) -> numpy.ndarray\n\nDecodes srgb / pq (to cd/m²) / hlg to linear.");
    m.def(
        "from_linear",
        [](const FloatArray& img, const std::string& encoding, std::optional<float> nits_per_unit) {
            Image lin = to_image(img, Encoding::linear, "image");
            lin.set_nits_per_unit(nits_per_unit);
            return to_array(from_linear(lin, encoding_arg(encoding)));
        },
        py::arg("linear"), py::arg("encoding"), py::arg("nits_per_unit") = py::none(),
        "from_linear(linear: numpy.ndarray, encoding: str, nits_per_unit: float | None = None) -> numpy.ndarray\n\n"
        "Encodes linear values (PQ: in cd/m², or times nits_per_unit).");
}

Image image_arg(const FloatArray& a, const std::string& encoding, const char* name) {
    return to_image(a, encoding_arg(encoding), name);
}

void bind_metrics(py::module_& m) {
    m.def("mse", [](const FloatArray& r, const FloatArray& t) {
        return mse(to_image(r, Encoding::linear, "reference"), to_image(t, Encoding::linear, "test"));
    }, py::arg("reference"), py::arg("test"), "mse(reference, test) -> float\n\nMean squared error over all values.");
    m.def("psnr", [](const FloatArray& r, const FloatArray& t, double peak) {
        return psnr(to_image(r, Encoding::linear, "reference"), to_image(t, Encoding::linear, "test"), peak);
    }, py::arg("reference"), py::arg("test"), py::arg("peak") = 1.0,
          "psnr(reference, test, peak: float = 1.0) -> float\n\n10 log10(peak² / MSE) in dB; inf for identical arrays.");
    m.def("ssim", [](const FloatArray& r, const FloatArray& t, double dynamic_range) {
        SsimParams p;
        p.dynamic_range = dynamic_range;
        return ssim(to_image(r, Encoding::linear, "reference"), to_image(t, Encoding::linear, "test"), p).mean;
    }, py::arg("reference"), py::arg("test"), py::arg("dynamic_range") = 1.0,
          "ssim(reference, test, dynamic_range: float = 1.0) -> float\n\nWang et al. 2004, 11x11 Gaussian window (sigma 1.5).");
    m.def("ssim_map", [](const FloatArray& r, const FloatArray& t, double dynamic_range) {
        SsimParams p;
        p.dynamic_range = dynamic_range;
        return to_array(std::move(ssim(to_image(r, Encoding::linear, "reference"), to_image(t, Encoding::linear, "test"), p).map));
    }, py::arg("reference"), py::arg("test"), py::arg("dynamic_range") = 1.0,
          "ssim_map(reference, test, dynamic_range: float = 1.0) -> numpy.ndarray\n\nPer-pixel SSIM (H x W).");
    m.def("flip", [](const FloatArray& r, const FloatArray& t, double ppd, const std::string& encoding) {
        FlipParams p;
        p.pixels_per_degree = ppd;
        return flip(image_arg(r, encoding, "reference"), image_arg(t, encoding, "test"), p).mean;
    }, py::arg("reference"), py::arg("test"), py::arg("ppd") = 67.02, py::arg("encoding") = "srgb",
          "flip(reference, test, ppd: float = 67.02, encoding: str = 'srgb') -> float\n\nLDR-FLIP mean (Andersson et al. 2020); "
          "linear arrays are sRGB-encoded first.");
    m.def("flip_map", [](const FloatArray& r, const FloatArray& t, double ppd, const std::string& encoding) {
        FlipParams p;
        p.pixels_per_degree = ppd;
        return to_array(std::move(flip(image_arg(r, encoding, "reference"), image_arg(t, encoding, "test"), p).error_map));
    }, py::arg("reference"), py::arg("test"), py::arg("ppd") = 67.02, py::arg("encoding") = "srgb",
          "flip_map(reference, test, ppd: float = 67.02, encoding: str = 'srgb') -> numpy.ndarray\n\nThe FLIP error map (H x W).");
    m.def("hdr_flip", [](const FloatArray& r, const FloatArray& t, double ppd) {
        HdrFlipParams p;
        p.pixels_per_degree = ppd;
        return hdr_flip(to_image(r, Encoding::linear, "reference"), to_image(t, Encoding::linear, "test"), p).mean;
    }, py::arg("reference"), py::arg("test"), py::arg("ppd") = 67.02,
          "hdr_flip(reference, test, ppd: float = 67.02) -> float\n\nHDR-FLIP mean (Andersson et al. 2021) of linear arrays.");
    m.def("pu21_encode", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
        return map_array(v, [](double x) { return pu21_encode(x); });
    }, py::arg("nits"), "pu21_encode(nits: ArrayLike) -> numpy.ndarray\n\nPU21 (banding_glare) of cd/m², clamped to [0.005, 10000].");
    m.def("pu21_psnr", [](const FloatArray& r, const FloatArray& t) {
        return pu21_psnr(to_image(r, Encoding::linear, "reference"), to_image(t, Encoding::linear, "test"));
    }, py::arg("reference_nits"), py::arg("test_nits"),
          "pu21_psnr(reference_nits, test_nits) -> float\n\nPSNR of PU21 values, peak 256 (arrays in cd/m²).");
    m.def("pu21_ssim", [](const FloatArray& r, const FloatArray& t) {
        return pu21_ssim(to_image(r, Encoding::linear, "reference"), to_image(t, Encoding::linear, "test"));
    }, py::arg("reference_nits"), py::arg("test_nits"),
          "pu21_ssim(reference_nits, test_nits) -> float\n\nSSIM of PU21 luminance (arrays in cd/m²).");
    m.def("jnd", [](const FloatArray& r, const FloatArray& t) {
        return mean_jnd_difference(to_image(r, Encoding::linear, "reference"), to_image(t, Encoding::linear, "test"));
    }, py::arg("reference_nits"), py::arg("test_nits"),
          "jnd(reference_nits, test_nits) -> float\n\nMean |ΔJND| of DICOM GSDF indices of the luminances.");
    m.def("gsdf_jnd", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& v) {
        return map_array(v, [](double x) { return gsdf_jnd(x); });
    }, py::arg("nits"), "gsdf_jnd(nits: ArrayLike) -> numpy.ndarray\n\nDICOM GSDF JND index of cd/m².");
    m.def("to_absolute", [](const FloatArray& img, const std::string& encoding, std::optional<double> peak) {
        return to_array(to_absolute(image_arg(img, encoding, "image"), peak));
    }, py::arg("image"), py::arg("encoding") = "srgb", py::arg("peak_nits") = py::none(),
          "to_absolute(image, encoding: str = 'srgb', peak_nits: float | None = None) -> numpy.ndarray\n\n"
          "cd/m² as compare uses them for PU21 / JND: sRGB through a 2.2-gamma display of peak_nits (100) at 1000:1, "
          "PQ decoded, HLG decoded and scaled by peak_nits (1000), linear scaled by peak_nits (else read as cd/m²).");
    m.def("compare", [](const FloatArray& r, const FloatArray& t, std::vector<std::string> metrics,
                        const std::string& encoding, double ppd, std::optional<double> peak) {
        CompareOptions o;
        for (auto& name : metrics) std::replace(name.begin(), name.end(), '_', '-');
        if (!metrics.empty()) o.metrics = metrics;
        o.pixels_per_degree = ppd;
        o.peak_nits = peak;
        const Json j = compare_images(image_arg(r, encoding, "reference"), image_arg(t, encoding, "test"), o).metrics;
        py::dict d;
        for (const auto& [k, v] : j.items()) {
            std::string key = k;
            std::replace(key.begin(), key.end(), '-', '_');
            d[py::str(key)] = v.get<double>();
        }
        return d;
    }, py::arg("reference"), py::arg("test"), py::arg("metrics") = std::vector<std::string>{},
          py::arg("encoding") = "srgb", py::arg("ppd") = 67.02, py::arg("peak_nits") = py::none(),
          "compare(reference, test, metrics: list[str] = [], encoding: str = 'srgb', ppd: float = 67.02, "
          "peak_nits: float | None = None) -> dict\n\nThe metric set of `compdisp compare` (default psnr, ssim, flip).");
}

// A LinearOperator implemented in Python (apply / apply_adjoint on float32 arrays).
class PyLinearOperator : public solvers::LinearOperator {
public:
    std::size_t rows() const override { PYBIND11_OVERRIDE_PURE(std::size_t, solvers::LinearOperator, rows, ); }
    std::size_t cols() const override { PYBIND11_OVERRIDE_PURE(std::size_t, solvers::LinearOperator, cols, ); }
    void apply(std::span<const float> x, std::span<float> y) const override { call("apply", x, y); }
    void apply_adjoint(std::span<const float> y, std::span<float> x) const override { call("apply_adjoint", y, x); }

private:
    void call(const char* name, std::span<const float> in, std::span<float> out) const {
        py::gil_scoped_acquire gil;
        py::function f = py::get_override(static_cast<const solvers::LinearOperator*>(this), name);
        if (!f) throw py::type_error(std::string("LinearOperator subclass must define ") + name);
        py::array_t<float> arg(py::ssize_t(in.size()), in.data());  // a copy the callee may keep
        const auto result = py::array_t<float, py::array::c_style | py::array::forcecast>(f(arg));
        if (std::size_t(result.size()) != out.size())
            throw py::value_error(fmt::format("LinearOperator.{} returned {} values; expected {}", name, result.size(),
                                              out.size()));
        std::copy(result.data(), result.data() + result.size(), out.begin());
    }
};

using Callback = std::function<py::object(int, py::array_t<float>)>;

// The per-iteration callback as the solver's error metric: callback(k, x)
// returns the iterate's score in dB, or None for the residual PSNR.
solvers::SolveSettings settings_for(const solvers::LinearOperator& op, std::span<const float> b, int iterations,
                                    double tolerance_db, const std::optional<Callback>& callback, double peak,
                                    int& k) {
    solvers::SolveSettings s;
    s.max_iterations = iterations;
    s.tolerance_db = tolerance_db;
    s.error_peak = peak;
    if (callback) {
        s.error_metric = [&op, b, cb = *callback, peak, &k](std::span<const float> x) {
            py::array_t<float> view(py::ssize_t(x.size()), x.data());
            py::object r = cb(k++, view);
            if (!r.is_none()) return r.cast<double>();
            std::vector<float> y(op.rows());
            op.apply(x, y);
            double ss = 0;
            for (std::size_t i = 0; i < y.size(); ++i) ss += double(b[i] - y[i]) * double(b[i] - y[i]);
            return solvers::residual_psnr(ss, double(y.size()), peak);
        };
    }
    return s;
}

py::dict solve_result(const solvers::IterativeSolver& s, py::array_t<float> x) {
    py::dict d;
    d["x"] = x;
    d["iterations"] = s.iterations();
    d["error_db"] = s.error();
    d["status"] = solvers::to_string(s.status());
    return d;
}

void bind_solvers(py::module_& m) {
    py::class_<solvers::LinearOperator, PyLinearOperator>(
        m, "LinearOperator",
        "A matrix-free operator A: R^cols -> R^rows. Subclass it and define rows(), cols(), apply(x) -> A x and "
        "apply_adjoint(y) -> Aᵀ y on 1-D float32 arrays.")
        .def(py::init<>())
        .def("rows", &solvers::LinearOperator::rows, "rows() -> int")
        .def("cols", &solvers::LinearOperator::cols, "cols() -> int");
    m.def(
        "sart",
        [](const solvers::LinearOperator& op, const FloatArray& b, std::optional<FloatArray> x0, float lower,
           float upper, int iterations, double tolerance_db, std::optional<Callback> callback, double peak) {
            if (std::size_t(b.size()) != op.rows())
                throw py::value_error(fmt::format("b: {} values (rows()); found {}", op.rows(), b.size()));
            py::array_t<float> x(py::ssize_t(op.cols()));
            if (x0) {
                if (std::size_t(x0->size()) != op.cols())
                    throw py::value_error(fmt::format("x0: {} values (cols()); found {}", op.cols(), x0->size()));
                std::copy(x0->data(), x0->data() + x0->size(), x.mutable_data());
            } else {
                std::fill(x.mutable_data(), x.mutable_data() + x.size(), 0.0f);
            }
            const std::span<const float> bs(b.data(), std::size_t(b.size()));
            int k = 0;
            solvers::Sart sart(op);
            sart.set_bounds(lower, upper);
            sart.set_settings(settings_for(op, bs, iterations, tolerance_db, callback, peak, k));
            sart.solve(bs, std::span<float>(x.mutable_data(), std::size_t(x.size())));
            return solve_result(sart, x);
        },
        py::arg("op"), py::arg("b"), py::arg("x0") = py::none(), py::arg("lower") = -1e30f, py::arg("upper") = 1e30f,
        py::arg("iterations") = 15, py::arg("tolerance_db") = 0.0, py::arg("callback") = py::none(),
        py::arg("peak") = 1.0,
        "sart(op, b, x0=None, lower=-1e30, upper=1e30, iterations=15, tolerance_db=0, callback=None, peak=1) -> dict\n\n"
        "SART with box constraints: x <- clamp(x + V ∘ Aᵀ(W ∘ (b - A x))), W = 1/(A·1), V = 1/(Aᵀ·1). "
        "callback(k: int, x: numpy.ndarray) -> float | None is called on the initial guess (k = 0) and after every "
        "iteration with the iterate; it returns the score in dB to record (None: the residual PSNR with `peak`). "
        "Returns {'x', 'iterations', 'error_db' (one per callback), 'status'}.");
    m.def(
        "projected_gradient",
        [](const solvers::LinearOperator& op, const FloatArray& b, std::optional<FloatArray> x0, float lower,
           float upper, int iterations, double tolerance_db, std::optional<Callback> callback, double peak,
           bool momentum) {
            if (std::size_t(b.size()) != op.rows())
                throw py::value_error(fmt::format("b: {} values (rows()); found {}", op.rows(), b.size()));
            py::array_t<float> x(py::ssize_t(op.cols()));
            if (x0) {
                if (std::size_t(x0->size()) != op.cols())
                    throw py::value_error(fmt::format("x0: {} values (cols()); found {}", op.cols(), x0->size()));
                std::copy(x0->data(), x0->data() + x0->size(), x.mutable_data());
            } else {
                std::fill(x.mutable_data(), x.mutable_data() + x.size(), 0.0f);
            }
            const std::span<const float> bs(b.data(), std::size_t(b.size()));
            int k = 0;
            solvers::ProjectedGradient pg(op);
            pg.set_bounds(lower, upper);
            pg.set_momentum(momentum);
            pg.set_settings(settings_for(op, bs, iterations, tolerance_db, callback, peak, k));
            pg.solve(bs, std::span<float>(x.mutable_data(), std::size_t(x.size())));
            return solve_result(pg, x);
        },
        py::arg("op"), py::arg("b"), py::arg("x0") = py::none(), py::arg("lower") = -1e30f, py::arg("upper") = 1e30f,
        py::arg("iterations") = 15, py::arg("tolerance_db") = 0.0, py::arg("callback") = py::none(),
        py::arg("peak") = 1.0, py::arg("momentum") = true,
        "projected_gradient(op, b, x0=None, lower, upper, iterations=15, tolerance_db=0, callback=None, peak=1, "
        "momentum=True) -> dict\n\nProjected gradient (Nesterov momentum) on ||b - A x||², step 1/L by power "
        "iteration; callback as for sart().");
}

}  // namespace

}  // namespace compdisp::py_bind

PYBIND11_MODULE(_compdisp, m) {
    namespace pb = compdisp::py_bind;
    m.doc() = "compdisp: computational displays (image I/O, transfer functions, metrics, solvers, display families)";
    m.attr("__version__") = COMPDISP_VERSION;
    static pybind11::exception<compdisp::UserError> user_error(m, "UserError", PyExc_ValueError);
    pybind11::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const compdisp::UserError& e) {
            user_error(e.what());  // pybind11 2.10: sets the Python error
        }
    });
    pb::bind_io(m);
    auto transfer = m.def_submodule("transfer", "Transfer functions and display models");
    pb::bind_transfer(transfer);
    auto metrics = m.def_submodule("metrics", "Image quality metrics (docs/metrics.md)");
    pb::bind_metrics(metrics);
    auto solvers = m.def_submodule("solvers", "Iterative solvers over matrix-free operators");
    pb::bind_solvers(solvers);
    pb::bind_families(m);
}
