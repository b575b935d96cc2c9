#include "displays/filmic/lens.h"

#include <cmath>
#include <numbers>

#include "core/parallel.h"
#include "displays/filmic/math.h"

namespace compdisp::filmic {

namespace {
constexpr double kPi = std::numbers::pi;
}

double coc_diameter_mm(const CameraParams& cam, double depth_m) {
    const double f = cam.focal_length_mm, zf = cam.focus_distance_m * 1000.0, z = depth_m * 1000.0;
    const double aperture = f / cam.f_number;
    if (!(z > 0)) return 0.0;
    return aperture * f * std::fabs(z - zf) / (z * (zf - f));
}

double coc_radius_px(const CameraParams& cam, double depth_m, int width_px) {
    const double sign = depth_m < cam.focus_distance_m ? -1.0 : 1.0;
    return sign * 0.5 * coc_diameter_mm(cam, depth_m) / cam.sensor_width_mm * width_px;
}

double image_distance_mm(const CameraParams& cam) {
    const double f = cam.focal_length_mm, zf = cam.focus_distance_m * 1000.0;
    return f * zf / (zf - f);
}

double horizontal_fov_rad(const CameraParams& cam) {
    return 2.0 * std::atan(cam.sensor_width_mm / (2.0 * image_distance_mm(cam)));
}

Image coc_map(const Image& depth_m, const CameraParams& cam) {
    Image coc(depth_m.width(), depth_m.height(), 1);
    const int w = depth_m.width();
    parallel_for_chunks(0, std::int64_t(coc.value_count()), 1 << 14, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) coc.data()[i] = float(coc_radius_px(cam, depth_m.data()[i], w));
    });
    return coc;
}

double aperture_area(int blades) { return blades < 3 ? kPi : 0.5 * blades * std::sin(2.0 * kPi / blades); }

double aperture_boundary(double angle, int blades, double rotation_rad) {
    if (blades < 3) return 1.0;
    const double sector = 2.0 * kPi / blades;
    // Angle within the blade's sector, measured from the sector's middle (the edge's normal).
    double a = std::fmod(angle - rotation_rad, sector);
    if (a < 0) a += sector;
    return std::cos(kPi / blades) / std::cos(a - 0.5 * sector);
}

std::vector<ApertureSample> aperture_samples(int count, int blades, double rotation_deg) {
    std::vector<ApertureSample> s(std::size_t(std::max(count, 1)));
    const double golden = kPi * (3.0 - std::sqrt(5.0));  // the golden angle: no two points line up
    const double rot = rotation_deg * kPi / 180.0;
    double area_sum = 0;
    for (int k = 1; k < count; ++k) {
        // Vogel: equal-area rings on the unit disk (sample 0 is the centre).
        const double r = std::sqrt((k + 0.5) / count), phi = k * golden;
        const double scale = aperture_boundary(phi, blades, rot);
        ApertureSample& p = s[std::size_t(k)];
        p.x = float(r * scale * std::cos(phi));
        p.y = float(r * scale * std::sin(phi));
        p.rho = float(r);
        p.area = float(scale * scale);  // the radial scaling stretches the point's area by scale²
        area_sum += p.area;
    }
    s[0].area = count > 1 ? float(area_sum / (count - 1)) : 1.0f;
    area_sum += s[0].area;
    for (auto& p : s) p.area = float(p.area / area_sum);
    return s;
}

void chromatic_aberration(Image& rgb, const LensParams& lens) {
    const Image src = rgb;
    const int w = rgb.width(), h = rgb.height();
    const float cx = 0.5f * float(w), cy = 0.5f * float(h);
    // The scale is given at the corner: the offset grows linearly with the radius
    // (a pure magnification difference, the classic lateral colour).
    const float sr = float(lens.radial_scale[0]), sg = float(lens.radial_scale[1]), sb = float(lens.radial_scale[2]);
    const float lr[2] = {float(lens.lateral_r_px[0]), float(lens.lateral_r_px[1])};
    const float lb[2] = {float(lens.lateral_b_px[0]), float(lens.lateral_b_px[1])};
    parallel_for(0, h, [&](std::int64_t yy) {
        const int y = int(yy);
        for (int x = 0; x < w; ++x) {
            const float dx = float(x) + 0.5f - cx, dy = float(y) + 0.5f - cy;
            float* p = rgb.pixel(x, y);
            // A channel magnified by s shows at radius r the scene from radius r / s.
            p[0] = sample_bilinear(src, cx + dx / sr - lr[0], cy + dy / sr - lr[1], 0);
            p[1] = sample_bilinear(src, cx + dx / sg, cy + dy / sg, 1);
            p[2] = sample_bilinear(src, cx + dx / sb - lb[0], cy + dy / sb - lb[1], 2);
        }
    });
}

void vignette(Image& rgb, const LensParams& lens, const CameraParams& cam) {
    const int w = rgb.width(), h = rgb.height();
    // Sensor millimetres per pixel and the lens-to-sensor distance give each pixel's field angle.
    const double mm_per_px = cam.sensor_width_mm / w, v = image_distance_mm(cam);
    const float k = float(lens.vignette);
    parallel_for(0, h, [&](std::int64_t yy) {
        const int y = int(yy);
        for (int x = 0; x < w; ++x) {
            const double rx = (x + 0.5 - 0.5 * w) * mm_per_px, ry = (y + 0.5 - 0.5 * h) * mm_per_px;
            const double cos2 = (v * v) / (v * v + rx * rx + ry * ry);
            const float gain = 1.0f - k + k * float(cos2 * cos2);
            float* p = rgb.pixel(x, y);
            for (int c = 0; c < 3; ++c) p[c] *= gain;
        }
    });
}

}  // namespace compdisp::filmic
