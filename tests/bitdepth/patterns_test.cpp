// Threshold patterns and error diffusion: permutations, spectra (computed here
// with a naive DFT), cache behaviour, and the properties error diffusion must have.
#include "displays/bitdepth/error_diffusion.h"
#include "displays/bitdepth/patterns.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <unistd.h>

#include "core/cpu_dispatch.h"
#include "core/error.h"
#include "core/parallel.h"

namespace compdisp::bitdepth {
namespace {

namespace fs = std::filesystem;

// A fresh directory under the system temp dir, removed at scope exit.
class TempDir {
public:
    TempDir() {
        static int counter = 0;
        path_ = fs::temp_directory_path() /
                ("compdisp_patterns_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
        fs::remove_all(path_);
        fs::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    const fs::path& path() const { return path_; }

private:
    fs::path path_;
};

template <class C>
double dsize(const C& c) {
    return static_cast<double>(c.size());
}

std::vector<std::uint16_t> phase_values(const ThresholdMap& m, int phase) {
    std::vector<std::uint16_t> v;
    for (int y = 0; y < m.height(); ++y)
        for (int x = 0; x < m.width(); ++x) v.push_back(m.at16(x, y, phase));
    return v;
}

// Ranks recovered from the thresholds (their order within the phase).
std::vector<int> phase_ranks(const ThresholdMap& m, int phase) {
    const std::vector<std::uint16_t> v = phase_values(m, phase);
    std::vector<int> order(v.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return v[a] < v[b]; });
    std::vector<int> rank(v.size());
    for (std::size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int>(i);
    return rank;
}

// Every phase: all thresholds distinct, each exactly round((rank + 0.5) / n * 65536),
// so that a 16-bin histogram of the thresholds is flat.
void expect_every_phase_a_permutation(const ThresholdMap& m) {
    const int n = m.width() * m.height();
    for (int p = 0; p < m.phases(); ++p) {
        const std::vector<std::uint16_t> v = phase_values(m, p);
        const std::set<std::uint16_t> distinct(v.begin(), v.end());
        ASSERT_EQ(distinct.size(), v.size()) << "phase " << p;
        std::vector<std::uint16_t> sorted(v.begin(), v.end());
        std::sort(sorted.begin(), sorted.end());
        for (int r = 0; r < n; ++r) {
            const double t = (r + 0.5) / n;
            ASSERT_EQ(sorted[r], static_cast<std::uint16_t>(std::min(65535.0, std::round(t * 65536.0))))
                << "phase " << p << " rank " << r;
        }
        if (n % 16 == 0) {
            std::vector<int> hist(16, 0);
            for (int y = 0; y < m.height(); ++y)
                for (int x = 0; x < m.width(); ++x) ++hist[std::min(15, static_cast<int>(m.at(x, y, p) * 16.0f))];
            for (int b = 0; b < 16; ++b) EXPECT_EQ(hist[b], n / 16) << "phase " << p << " bin " << b;
        }
    }
}

// |DFT|^2 of a real w x h image (naive, separable).
std::vector<double> power_spectrum(const std::vector<double>& img, int w, int h) {
    const double pi = std::acos(-1.0);
    std::vector<std::complex<double>> rows(static_cast<std::size_t>(w) * h), full(rows.size());
    for (int y = 0; y < h; ++y)
        for (int u = 0; u < w; ++u) {
            std::complex<double> s = 0;
            for (int x = 0; x < w; ++x) s += img[y * w + x] * std::polar(1.0, -2 * pi * u * x / w);
            rows[y * w + u] = s;
        }
    for (int u = 0; u < w; ++u)
        for (int v = 0; v < h; ++v) {
            std::complex<double> s = 0;
            for (int y = 0; y < h; ++y) s += rows[y * w + u] * std::polar(1.0, -2 * pi * v * y / h);
            full[v * w + u] = s;
        }
    std::vector<double> p(full.size());
    for (std::size_t i = 0; i < full.size(); ++i) p[i] = std::norm(full[i]);
    return p;
}

// Mean power at radial frequencies 0 < |f| <= fmax (cycles/pixel) of the binary
// pattern "threshold < level", mean removed.
double low_frequency_power(const std::vector<double>& pattern, int w, int h, double fmax) {
    const double mean = std::accumulate(pattern.begin(), pattern.end(), 0.0) / dsize(pattern);
    std::vector<double> centred(pattern.size());
    for (std::size_t i = 0; i < pattern.size(); ++i) centred[i] = pattern[i] - mean;
    const std::vector<double> p = power_spectrum(centred, w, h);
    double sum = 0;
    int count = 0;
    for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
            const double fu = (u <= w / 2 ? u : u - w) / static_cast<double>(w);
            const double fv = (v <= h / 2 ? v : v - h) / static_cast<double>(h);
            const double f = std::hypot(fu, fv);
            if (f > 0 && f <= fmax) sum += p[v * w + u], ++count;
        }
    return sum / count;
}

std::vector<double> binary_pattern(const ThresholdMap& m, int phase, float level) {
    std::vector<double> out;
    for (int y = 0; y < m.height(); ++y)
        for (int x = 0; x < m.width(); ++x) out.push_back(m.at(x, y, phase) < level ? 1.0 : 0.0);
    return out;
}

// The same density from a random permutation: white noise.
std::vector<double> white_pattern(int w, int h, double density, unsigned seed) {
    std::vector<double> out(static_cast<std::size_t>(w) * h, 0.0);
    std::vector<int> idx(out.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::mt19937 rng(seed);
    std::shuffle(idx.begin(), idx.end(), rng);
    for (std::size_t i = 0; i < static_cast<std::size_t>(std::llround(density * dsize(out))); ++i) out[idx[i]] = 1.0;
    return out;
}

void expect_user_error(const std::function<void()>& f, const std::string& field, const std::string& allowed_part) {
    try {
        f();
        ADD_FAILURE() << "no UserError for field " << field;
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, field);
        EXPECT_NE(e.where().allowed.find(allowed_part), std::string::npos) << e.where().allowed;
    }
}

// ---------------------------------------------------------------------------------
// ThresholdMap

TEST(ThresholdMap, FixedPointWrappingAndLayout) {
    ThresholdMap m(3, 2, 2);
    for (int p = 0; p < 2; ++p)
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 3; ++x) m.set_rank(x, y, p, (p * 6 + y * 3 + x) % 6, 6);
    EXPECT_EQ(m.at16(0, 0, 0), static_cast<std::uint16_t>(std::round(0.5 / 6 * 65536)));
    EXPECT_EQ(m.at16(2, 1, 0), static_cast<std::uint16_t>(std::round(5.5 / 6 * 65536)));
    EXPECT_FLOAT_EQ(m.at(1, 0, 0), m.at16(1, 0, 0) / 65536.0f);
    // Wrapping in all three coordinates, negative ones included.
    EXPECT_EQ(m.at16(-1, -1, -1), m.at16(2, 1, 1));
    EXPECT_EQ(m.at16(4, 3, 5), m.at16(1, 1, 1));
    // row16: width() contiguous values, phase-major then row-major.
    const std::uint16_t* row = m.row16(1, 1);
    for (int x = 0; x < 3; ++x) EXPECT_EQ(row[x], m.at16(x, 1, 1));
    EXPECT_EQ(m.row16(1, 1), m.row16(0, 0) + (1 * 2 + 1) * 3);
    EXPECT_EQ(m.row16(-1, 3), m.row16(1, 1));
    // A phase of 65536 values stays distinct in 16 bits.
    ThresholdMap big(256, 256, 1);
    big.set_rank(0, 0, 0, 65535, 65536);
    big.set_rank(1, 0, 0, 65534, 65536);
    EXPECT_EQ(big.at16(0, 0, 0), 65535);
    EXPECT_EQ(big.at16(1, 0, 0), 65534);
    EXPECT_EQ(ThresholdMap().width(), 0);
}

// ---------------------------------------------------------------------------------
// Bayer

TEST(Bayer, TwoByTwoOrder) {
    const ThresholdMap m = bayer_map(2);
    const std::vector<int> r = phase_ranks(m, 0);
    EXPECT_EQ(r, (std::vector<int>{0, 2, 3, 1}));  // [[0, 2], [3, 1]], row by row
    EXPECT_FLOAT_EQ(m.at(0, 0, 0), 0.125f);
    EXPECT_FLOAT_EQ(m.at(1, 0, 0), 0.625f);
}

TEST(Bayer, RecursiveStructure) {
    const std::vector<int> m4 = phase_ranks(bayer_map(4), 0);
    EXPECT_EQ(m4, (std::vector<int>{0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5}));
    const std::vector<int> m2 = phase_ranks(bayer_map(2), 0);
    for (int n = 2; n <= 8; n *= 2) {
        const std::vector<int> small = phase_ranks(bayer_map(n), 0);
        const std::vector<int> large = phase_ranks(bayer_map(2 * n), 0);
        for (int y = 0; y < 2 * n; ++y)
            for (int x = 0; x < 2 * n; ++x)
                ASSERT_EQ(large[y * 2 * n + x], 4 * small[(y % n) * n + x % n] + m2[(y / n) * 2 + x / n])
                    << "n " << n << " at " << x << "," << y;
    }
}

TEST(Bayer, PermutationsAndErrors) {
    for (int n : {2, 4, 8, 16}) expect_every_phase_a_permutation(bayer_map(n));
    for (int n : {0, 1, 3, 6, 32, -4})
        expect_user_error([n] { bayer_map(n); }, "bayer_size", "16");
}

// ---------------------------------------------------------------------------------
// Blue noise

TEST(BlueNoise, PermutationAndSpectrum) {
    TempDir dir;
    const ThresholdMap m = blue_noise_map(64, 1, dir.path());
    ASSERT_EQ(m.width(), 64);
    ASSERT_EQ(m.height(), 64);
    ASSERT_EQ(m.phases(), 1);
    expect_every_phase_a_permutation(m);
    // Low frequencies (radius up to 1/8 of Nyquist, and up to 1/4) of thresholded
    // patterns against white noise of the same density: blue noise has little there
    // (measured: about 2% of white noise's power for the 50% pattern, 3-6% at 10%, 75%).
    for (const float level : {0.5f, 0.1f, 0.75f}) {
        const std::vector<double> blue = binary_pattern(m, 0, level);
        const std::vector<double> white = white_pattern(64, 64, level, 7);
        for (const double fmax : {0.0625, 0.125}) {
            const double pb = low_frequency_power(blue, 64, 64, fmax);
            const double pw = low_frequency_power(white, 64, 64, fmax);
            EXPECT_LT(pb, (level == 0.5f ? 0.05 : 0.1) * pw) << "level " << level << " fmax " << fmax << ": blue " << pb << " white " << pw;
        }
    }
}

TEST(BlueNoise, DeterministicForASeed) {
    TempDir a, b;
    const ThresholdMap m1 = blue_noise_map(32, 5, a.path());
    clear_pattern_memory_cache();
    const ThresholdMap m2 = blue_noise_map(32, 5, b.path());  // regenerated: another, empty cache
    EXPECT_TRUE(m1 == m2);
    EXPECT_FALSE(m1 == blue_noise_map(32, 6, a.path()));
}

TEST(BlueNoise, OtherSizes) {
    TempDir dir;
    for (int size : {2, 4, 8, 12, 17}) {
        const ThresholdMap m = blue_noise_map(size, 1, dir.path());
        EXPECT_EQ(m.width(), size);
        expect_every_phase_a_permutation(m);
    }
    for (int size : {0, 3, 5, 7, 257, -1})
        expect_user_error([&] { blue_noise_map(size, 1, dir.path()); }, "blue_noise_size", "256");
}

fs::path only_file_in(const fs::path& dir) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
    EXPECT_EQ(files.size(), 1u);
    return files.empty() ? fs::path() : files.front();
}

std::vector<char> read_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_bytes(const fs::path& p, const std::vector<char>& bytes) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(BlueNoise, DiskCacheRoundTrips) {
    TempDir dir;
    clear_pattern_memory_cache();
    const ThresholdMap generated = blue_noise_map(32, 3, dir.path());
    const fs::path file = only_file_in(dir.path());  // written atomically: no temporary left
    ASSERT_TRUE(fs::exists(file));
    EXPECT_EQ(fs::file_size(file), 36u + 2u * 32 * 32 + 8u);
    const std::vector<char> good = read_bytes(file);
    // A valid file is read, not rewritten: its old timestamp stays.
    const auto old_time = fs::file_time_type::clock::now() - std::chrono::hours(24);
    fs::last_write_time(file, old_time);
    clear_pattern_memory_cache();
    EXPECT_TRUE(blue_noise_map(32, 3, dir.path()) == generated);
    EXPECT_EQ(fs::last_write_time(file), old_time);
    EXPECT_EQ(read_bytes(file), good);
}

TEST(BlueNoise, CorruptOrMismatchedCacheIsRegenerated) {
    TempDir dir;
    clear_pattern_memory_cache();
    const ThresholdMap expected = blue_noise_map(32, 4, dir.path());
    const fs::path file = only_file_in(dir.path());
    const std::vector<char> good = read_bytes(file);

    std::vector<std::vector<char>> bad;
    std::vector<char> flipped = good;  // one rank changed: checksum fails
    flipped[100] ^= 0x01;
    bad.push_back(flipped);
    bad.emplace_back(good.begin(), good.begin() + static_cast<long>(good.size() / 2));  // truncated
    std::vector<char> magic = good;
    magic[0] = 'X';
    bad.push_back(magic);
    bad.emplace_back();  // empty
    for (std::size_t i = 0; i < bad.size(); ++i) {
        write_bytes(file, bad[i]);
        clear_pattern_memory_cache();
        EXPECT_TRUE(blue_noise_map(32, 4, dir.path()) == expected) << "case " << i;
        EXPECT_EQ(read_bytes(file), good) << "case " << i << ": the cache file is rewritten";
    }
    // Another seed's (valid) file under this seed's name.
    TempDir other;
    blue_noise_map(32, 9, other.path());
    fs::copy_file(only_file_in(other.path()), file, fs::copy_options::overwrite_existing);
    clear_pattern_memory_cache();
    EXPECT_TRUE(blue_noise_map(32, 4, dir.path()) == expected);
    EXPECT_EQ(read_bytes(file), good);
}

TEST(BlueNoise, UnwritableCacheIsSkipped) {
    TempDir dir;
    const fs::path blocker = dir.path() / "a_file";
    write_bytes(blocker, {'x'});
    clear_pattern_memory_cache();
    const ThresholdMap m = blue_noise_map(16, 2, blocker / "cache");  // cannot be a directory
    expect_every_phase_a_permutation(m);
    TempDir fresh;
    clear_pattern_memory_cache();
    EXPECT_TRUE(m == blue_noise_map(16, 2, fresh.path()));
}

TEST(BlueNoise, DefaultCacheDirFollowsXdg) {
    TempDir dir;
    const char* old = std::getenv("XDG_CACHE_HOME");
    const std::string saved = old ? old : "";
    ::setenv("XDG_CACHE_HOME", dir.path().c_str(), 1);
    clear_pattern_memory_cache();
    blue_noise_map(8, 77);
    EXPECT_TRUE(fs::is_directory(dir.path() / "compdisp"));
    EXPECT_FALSE(fs::is_empty(dir.path() / "compdisp"));
    if (old)
        ::setenv("XDG_CACHE_HOME", saved.c_str(), 1);
    else
        ::unsetenv("XDG_CACHE_HOME");
}

// ---------------------------------------------------------------------------------
// Temporal blue noise

TEST(TemporalBlueNoise, LibplaceboRotationsAndMirrors) {
    TempDir dir;
    const ThresholdMap mask = blue_noise_map(16, 1, dir.path());
    const ThresholdMap t = temporal_blue_noise_map(mask, 8);
    ASSERT_EQ(t.phases(), 8);
    expect_every_phase_a_permutation(t);
    const int n = 16;
    const double pi = std::acos(-1.0);
    for (int p = 0; p < 8; ++p) {
        // libplacebo: pos' = fract(M pos + 1) with M its column-major mat2
        // {{cos r, -sin r}, {m sin r, m cos r}}, r = p pi/2, m = p < 4 ? 1 : -1,
        // evaluated here independently on pixel centres.
        const double r = p * pi / 2, m = p < 4 ? 1.0 : -1.0;
        const double c = std::cos(r), s = std::sin(r);
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                const double px = (x + 0.5) / n, py = (y + 0.5) / n;
                const double qx = c * px + m * s * py, qy = -s * px + m * c * py;
                const int u = static_cast<int>(std::floor((qx + 1.0 - std::floor(qx + 1.0)) * n));
                const int v = static_cast<int>(std::floor((qy + 1.0 - std::floor(qy + 1.0)) * n));
                ASSERT_EQ(t.at16(x, y, p), mask.at16(u, v, 0)) << "phase " << p << " at " << x << "," << y;
            }
    }
    for (int p = 1; p < 8; ++p) EXPECT_NE(phase_values(t, p), phase_values(t, 0)) << p;
    EXPECT_EQ(temporal_blue_noise_map(mask, 3).phases(), 3);
}

TEST(TemporalBlueNoise, Errors) {
    const ThresholdMap mask = bayer_map(4);
    for (int phases : {0, 9, -1})
        expect_user_error([&] { temporal_blue_noise_map(mask, phases); }, "temporal_phases", "8");
    expect_user_error([] { temporal_blue_noise_map(ThresholdMap(4, 8, 1), 8); }, "mask", "square");
    expect_user_error([] { temporal_blue_noise_map(ThresholdMap(4, 4, 2), 8); }, "mask", "one phase");
}

// ---------------------------------------------------------------------------------
// Spatiotemporal blue noise

// Mean power of the lowest temporal frequency (1 cycle per period) of each
// pixel's threshold sequence, over all pixels.
double temporal_low_power(const std::vector<std::vector<double>>& seqs) {
    const double pi = std::acos(-1.0);
    double sum = 0;
    for (const auto& s : seqs) {
        const double mean = std::accumulate(s.begin(), s.end(), 0.0) / dsize(s);
        std::complex<double> acc = 0;
        for (std::size_t t = 0; t < s.size(); ++t)
            acc += (s[t] - mean) * std::polar(1.0, -2 * pi * static_cast<double>(t) / dsize(s));
        sum += std::norm(acc);
    }
    return sum / dsize(seqs);
}

TEST(SpatiotemporalBlueNoise, PermutationsAndBlueInSpaceAndTime) {
    TempDir dir;
    const int size = 32, depth = 16;
    const ThresholdMap m = spatiotemporal_blue_noise_map(size, depth, 1, dir.path());
    ASSERT_EQ(m.width(), size);
    ASSERT_EQ(m.phases(), depth);
    expect_every_phase_a_permutation(m);
    // Time: each pixel's sequence against random sequences (white in time).
    std::vector<std::vector<double>> stbn, white;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            std::vector<double> s, w;
            for (int t = 0; t < depth; ++t) s.push_back(m.at(x, y, t)), w.push_back(uni(rng));
            stbn.push_back(s);
            white.push_back(w);
        }
    const double ps = temporal_low_power(stbn), pw = temporal_low_power(white);
    EXPECT_LT(ps, 0.1 * pw) << "stbn " << ps << " white " << pw;
    // Space: every phase thresholded at 50% is blue.
    const std::vector<double> wp = white_pattern(size, size, 0.5, 11);
    const double pwhite = low_frequency_power(wp, size, size, 0.125);
    for (int t = 0; t < depth; ++t) {
        const double pb = low_frequency_power(binary_pattern(m, t, 0.5f), size, size, 0.125);
        EXPECT_LT(pb, 0.1 * pwhite) << "phase " << t;
    }
    // And the temporal mean at each pixel stays close to 1/2 (no pixel stuck high or low).
    for (const auto& s : stbn) {
        const double mean = std::accumulate(s.begin(), s.end(), 0.0) / dsize(s);
        EXPECT_NEAR(mean, 0.5, 0.2);
    }
}

TEST(SpatiotemporalBlueNoise, DeterministicCachedAndValidated) {
    TempDir a, b;
    clear_pattern_memory_cache();
    const ThresholdMap m1 = spatiotemporal_blue_noise_map(16, 4, 2, a.path());
    clear_pattern_memory_cache();
    EXPECT_TRUE(m1 == spatiotemporal_blue_noise_map(16, 4, 2, b.path()));
    const fs::path file = only_file_in(a.path());
    EXPECT_EQ(fs::file_size(file), 36u + 2u * 16 * 16 * 4 + 8u);
    clear_pattern_memory_cache();
    EXPECT_TRUE(m1 == spatiotemporal_blue_noise_map(16, 4, 2, a.path()));  // from disk
    std::vector<char> bytes = read_bytes(file);
    bytes[bytes.size() - 20] ^= 0x10;
    write_bytes(file, bytes);
    clear_pattern_memory_cache();
    EXPECT_TRUE(m1 == spatiotemporal_blue_noise_map(16, 4, 2, a.path()));
    EXPECT_FALSE(m1 == spatiotemporal_blue_noise_map(16, 4, 3, a.path()));
}

TEST(SpatiotemporalBlueNoise, Errors) {
    TempDir dir;
    for (int size : {8, 15, 129})
        expect_user_error([&] { spatiotemporal_blue_noise_map(size, 8, 1, dir.path()); }, "stbn_size", "128");
    for (int depth : {0, 1, 65})
        expect_user_error([&] { spatiotemporal_blue_noise_map(16, depth, 1, dir.path()); }, "stbn_depth", "64");
}

// ---------------------------------------------------------------------------------
// Error diffusion

const std::vector<DiffusionKernel> kAllKernels = {DiffusionKernel::floyd_steinberg, DiffusionKernel::sierra_lite,
                                                  DiffusionKernel::jarvis_judice_ninke, DiffusionKernel::stucki,
                                                  DiffusionKernel::atkinson};
const std::vector<DiffusionKernel> kConservingKernels = {DiffusionKernel::floyd_steinberg,
                                                         DiffusionKernel::sierra_lite,
                                                         DiffusionKernel::jarvis_judice_ninke, DiffusionKernel::stucki};

std::vector<float> gamma_levels(int bits, double gamma) {
    const int n = 1 << bits;
    std::vector<float> l(n);
    for (int i = 0; i < n; ++i) l[i] = static_cast<float>(std::pow(i / double(n - 1), gamma));
    return l;
}

CodeImage diffuse(const Image& target, const std::vector<float>& levels, DiffusionKernel k, bool serpentine) {
    CodeImage out(target.width(), target.height(), target.channels(), std::countr_zero(levels.size()));
    error_diffuse(target, levels, {k, serpentine}, out);
    return out;
}

// A smooth gradient with mild noise, in linear light: every channel different.
Image test_image(int w, int h, int c, unsigned seed = 1) {
    Image img(w, h, c);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> noise(-0.02f, 0.02f);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int ch = 0; ch < c; ++ch) {
                const float g = 0.5f + 0.45f * std::sin(0.05f * static_cast<float>(x) + 0.031f * static_cast<float>(y) + 1.7f * static_cast<float>(ch)) + noise(rng);
                img.at(x, y, ch) = std::pow(std::clamp(g, 0.0f, 1.0f), 2.2f);
            }
    return img;
}

TEST(ErrorDiffusion, KernelNamesAndWeights) {
    const std::vector<std::string> names = diffusion_kernel_names();
    ASSERT_EQ(names.size(), 5u);
    for (std::size_t i = 0; i < names.size(); ++i) EXPECT_EQ(diffusion_kernel_from_name(names[i]), kAllKernels[i]);
    expect_user_error([] { diffusion_kernel_from_name("burkes"); }, "kernel", "floyd-steinberg");
    for (const DiffusionKernel k : kAllKernels) {
        double sum = 0;
        for (const DiffusionTap& t : diffusion_kernel_taps(k)) {
            EXPECT_TRUE(t.dy > 0 || (t.dy == 0 && t.dx > 0)) << "taps go to unvisited pixels only";
            EXPECT_GT(t.weight, 0.0f);
            sum += t.weight;
        }
        EXPECT_NEAR(sum, k == DiffusionKernel::atkinson ? 0.75 : 1.0, 1e-6) << static_cast<int>(k);
    }
    const std::vector<DiffusionTap> fs = diffusion_kernel_taps(DiffusionKernel::floyd_steinberg);
    ASSERT_EQ(fs.size(), 4u);
    EXPECT_FLOAT_EQ(fs[0].weight, 7.0f / 16);
    EXPECT_EQ(diffusion_kernel_taps(DiffusionKernel::jarvis_judice_ninke).size(), 12u);
    EXPECT_EQ(diffusion_kernel_taps(DiffusionKernel::stucki).size(), 12u);
    EXPECT_EQ(diffusion_kernel_taps(DiffusionKernel::sierra_lite).size(), 3u);
    EXPECT_EQ(diffusion_kernel_taps(DiffusionKernel::atkinson).size(), 6u);
}

TEST(ErrorDiffusion, ConstantTargetBetweenTwoLevelsAveragesToIt) {
    const std::vector<float> levels = gamma_levels(4, 2.2);
    for (const double frac : {0.1, 0.5, 0.77}) {
        const float target = static_cast<float>(levels[7] + frac * (levels[8] - levels[7]));
        const Image img(128, 128, 3, target);
        for (const DiffusionKernel k : kConservingKernels)
            for (const bool serpentine : {false, true}) {
                const CodeImage out = diffuse(img, levels, k, serpentine);
                for (std::size_t i = 0; i < out.value_count(); ++i)
                    ASSERT_TRUE(out.data()[i] == 7 || out.data()[i] == 8) << "only the two bracketing levels";
                for (int by = 0; by < 128; by += 16)
                    for (int bx = 0; bx < 128; bx += 16)
                        for (int c = 0; c < 3; ++c) {
                            double sum = 0;
                            for (int y = by; y < by + 16; ++y)
                                for (int x = bx; x < bx + 16; ++x) sum += levels[out.at(x, y, c)];
                            // Blocks on the top edge also hold the start-up transient
                            // (no error has accumulated yet): 2% there, 1% elsewhere.
                            EXPECT_NEAR(sum / 256, target, (by == 0 ? 0.02 : 0.01) * target)
                                << "kernel " << static_cast<int>(k) << " serpentine " << serpentine << " block " << bx
                                << "," << by << " frac " << frac;
                        }
            }
    }
}

TEST(ErrorDiffusion, MeanIsPreserved) {
    const std::vector<float> levels = gamma_levels(8, 2.2);
    const Image img = test_image(301, 97, 3);
    double mt = 0;
    for (const float v : img.values()) mt += v;
    mt /= static_cast<double>(img.value_count());
    for (const DiffusionKernel k : kConservingKernels)
        for (const bool serpentine : {false, true}) {
            const CodeImage out = diffuse(img, levels, k, serpentine);
            double mo = 0;
            for (std::size_t i = 0; i < out.value_count(); ++i) mo += levels[out.data()[i]];
            mo /= static_cast<double>(out.value_count());
            EXPECT_NEAR(mo, mt, 1e-3) << "kernel " << static_cast<int>(k) << " serpentine " << serpentine;
            EXPECT_NEAR(mo, mt, 2e-5) << "kernel " << static_cast<int>(k) << " serpentine " << serpentine;
        }
}

TEST(ErrorDiffusion, SerpentineDiffersFromRaster) {
    const std::vector<float> levels = gamma_levels(4, 2.2);
    const Image img = test_image(64, 48, 3);
    for (const DiffusionKernel k : kAllKernels)
        EXPECT_FALSE(diffuse(img, levels, k, true) == diffuse(img, levels, k, false)) << static_cast<int>(k);
}

TEST(ErrorDiffusion, TargetOnALevelIsReproducedExactly) {
    for (const int bits : {1, 4, 8, 10}) {
        const std::vector<float> levels = gamma_levels(bits, bits == 10 ? 1.0 : 2.2);
        for (const int c : {1, 3, 4}) {
            Image img(45, 23, c);
            std::mt19937 rng(static_cast<unsigned>(bits * 10 + c));
            std::uniform_int_distribution<int> code(0, (1 << bits) - 1);
            std::vector<std::uint16_t> expected(img.value_count());
            for (std::size_t i = 0; i < img.value_count(); ++i) {
                expected[i] = static_cast<std::uint16_t>(code(rng));
                img.data()[i] = levels[expected[i]];
            }
            for (const DiffusionKernel k : kAllKernels)
                for (const bool serpentine : {false, true}) {
                    const CodeImage out = diffuse(img, levels, k, serpentine);
                    ASSERT_TRUE(std::equal(expected.begin(), expected.end(), out.data()))
                        << bits << " bits, " << c << " channels, kernel " << static_cast<int>(k) << " serpentine "
                        << serpentine;
                }
        }
    }
}

// Atkinson spreads 3/4 of the error: on a constant t with levels {0, 1} the
// accumulated value tends to t / (1 - 3/4) = 4 t, so below t = 1/8 nothing ever
// reaches the midpoint 1/2 and the output stays black; a conserving kernel does not.
TEST(ErrorDiffusion, AtkinsonDiffusesThreeQuartersOfTheError) {
    const std::vector<float> levels{0.0f, 1.0f};
    for (const bool serpentine : {false, true}) {
        const CodeImage below = diffuse(Image(96, 96, 1, 0.12f), levels, DiffusionKernel::atkinson, serpentine);
        EXPECT_TRUE(std::all_of(below.data(), below.data() + below.value_count(), [](auto v) { return v == 0; }));
        const CodeImage above = diffuse(Image(96, 96, 1, 0.13f), levels, DiffusionKernel::atkinson, serpentine);
        const auto ones = std::count(above.data(), above.data() + above.value_count(), 1);
        EXPECT_GT(ones, 0);
        // With a quarter of every error lost, fewer pixels fire than the target asks for.
        EXPECT_LT(static_cast<double>(ones) / static_cast<double>(above.value_count()), 0.13);
        const CodeImage fs = diffuse(Image(96, 96, 1, 0.12f), levels, DiffusionKernel::floyd_steinberg, serpentine);
        const auto fs_ones = std::count(fs.data(), fs.data() + fs.value_count(), 1);
        EXPECT_NEAR(static_cast<double>(fs_ones) / static_cast<double>(fs.value_count()), 0.12, 0.005);
    }
}

TEST(ErrorDiffusion, IndependentOfThreadCountAndRepeatable) {
    const std::vector<float> levels = gamma_levels(8, 2.2);
    for (const int c : {1, 3, 4}) {
        const Image img = test_image(517, 131, c, 5);  // large enough to run threaded
        for (const DiffusionKernel k : {DiffusionKernel::floyd_steinberg, DiffusionKernel::stucki})
            for (const bool serpentine : {false, true}) {
                set_thread_count(1);
                const CodeImage one = diffuse(img, levels, k, serpentine);
                set_thread_count(2);
                const CodeImage two = diffuse(img, levels, k, serpentine);
                set_thread_count(3);
                const CodeImage three = diffuse(img, levels, k, serpentine);
                set_thread_count(0);
                EXPECT_TRUE(one == two) << c << " channels, kernel " << static_cast<int>(k);
                EXPECT_TRUE(one == three) << c << " channels, kernel " << static_cast<int>(k);
                EXPECT_TRUE(one == diffuse(img, levels, k, serpentine));
            }
    }
}

// The AVX-512 lane kernel (16 rows per vector, gather-free nearest level) must
// give the codes of the scalar AVX2 chains bit for bit: same taps in the same
// order, exact nearest level. Shapes with rows not a multiple of 16, narrow
// images, every kernel, 1/3/4 channels, several panel depths and responses.
TEST(ErrorDiffusion, VectorLanesMatchScalarChainsExactly) {
    const std::vector<std::pair<int, double>> panels = {{8, 2.2}, {6, 2.2}, {8, 1.0}, {4, 2.4}, {1, 1.0}, {7, 2.6}, {8, 0.0}};  // gamma 0: see below
    std::set<std::string> paths;
    for (const auto& [bits, gamma] : panels) {
        std::vector<float> levels = gamma_levels(bits, gamma);
        if (gamma == 0.0) {  // a measured-looking response: gamma 2.2 steps, each off by up to 30%
            std::mt19937 rng(1);
            std::uniform_real_distribution<double> jitter(0.7, 1.3);
            double acc = 0;
            std::vector<double> l(levels.size(), 0.0);
            for (std::size_t i = 1; i < l.size(); ++i)
                l[i] = acc += (std::pow(static_cast<double>(i) / 255.0, 2.2) - std::pow(static_cast<double>(i - 1) / 255.0, 2.2)) * jitter(rng);
            for (std::size_t i = 0; i < l.size(); ++i) levels[i] = static_cast<float>(l[i] / acc);
        }
        const std::string path = error_diffusion_path(levels, false);
        if (path.rfind("avx512-lanes", 0) != 0) continue;
        paths.insert(path);
        for (const int c : {1, 3, 4})
            for (const auto& [w, h] : std::vector<std::pair<int, int>>{{301, 53}, {5, 17}, {64, 16}, {130, 1}}) {
                const Image img = test_image(w, h, c, static_cast<unsigned>(w + h + c));
                for (const DiffusionKernel k : kAllKernels) {
                    const CodeImage lanes = diffuse(img, levels, k, false);
                    const CodeImage scalar = [&] {
                        const core::ScopedSimdLimit limit(core::SimdLevel::avx2);
                        return diffuse(img, levels, k, false);
                    }();
                    std::size_t differ = 0;
                    for (std::size_t i = 0; i < lanes.value_count(); ++i) differ += lanes.data()[i] != scalar.data()[i];
                    EXPECT_EQ(differ, 0u) << bits << " bits, gamma " << gamma << ", " << c << " channels, " << w << "x"
                                          << h << ", kernel " << static_cast<int>(k);
                }
            }
    }
    if (paths.empty()) GTEST_SKIP() << "the lane kernel is not used here (no AVX-512 VBMI, or COMPDISP_NO_AVX2 / COMPDISP_NO_AVX512 set)";
    EXPECT_EQ(paths.size(), 2u) << "both lane variants (one and two comparisons) are exercised";
    // The common panels take the one-comparison kernel (its prediction verifies, index range included).
    for (const int bits : {8, 6, 4}) EXPECT_EQ(error_diffusion_path(gamma_levels(bits, 2.2), false), "avx512-lanes") << bits;
    // More levels than the in-register tables hold take the scalar path.
    EXPECT_NE(error_diffusion_path(gamma_levels(10, 2.2), false), "avx512-lanes");
    EXPECT_NE(error_diffusion_path(gamma_levels(8, 2.2), true), "avx512-lanes");  // serpentine
}

// The nearest level is the rule: with no error to diffuse (one pixel), the code is
// the nearest level to the target, ties going down; on tiny and odd shapes too.
TEST(ErrorDiffusion, NearestLevelAndOddShapes) {
    const std::vector<float> levels = gamma_levels(8, 2.2);
    for (int i = 0; i < 2000; ++i) {
        const float t = static_cast<float>(i) / 1999.0f;
        const CodeImage out = diffuse(Image(1, 1, 1, t), levels, DiffusionKernel::floyd_steinberg, true);
        std::size_t best = 0;
        for (std::size_t b = 1; b < levels.size(); ++b)
            if (std::abs(levels[b] - t) < std::abs(levels[best] - t)) best = b;
        ASSERT_EQ(out.at(0, 0, 0), best) << t;
    }
    const CodeImage tie = diffuse(Image(1, 1, 1, 0.5f), std::vector<float>{0.0f, 1.0f},
                                  DiffusionKernel::floyd_steinberg, false);
    EXPECT_EQ(tie.at(0, 0, 0), 0);
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{1, 7}, {7, 1}, {31, 2}, {33, 5}, {64, 9}, {65, 3}}) {
        const Image img = test_image(w, h, 3);
        for (const DiffusionKernel k : kConservingKernels)
            for (const bool serpentine : {false, true}) {
                const CodeImage out = diffuse(img, levels, k, serpentine);
                double mt = 0, mo = 0;
                for (std::size_t i = 0; i < out.value_count(); ++i) mt += img.data()[i], mo += levels[out.data()[i]];
                // All error but what leaves the image is kept: per value, at most a level step.
                EXPECT_LT(std::abs(mo - mt) / static_cast<double>(out.value_count()), 0.02) << w << "x" << h;
            }
    }
}

TEST(ErrorDiffusion, ClampsTargetsAndValidatesLevels) {
    const std::vector<float> levels = gamma_levels(8, 2.2);
    Image img(20, 10, 3, 0.0f);
    for (std::size_t i = 0; i < img.value_count(); ++i)
        img.data()[i] = i % 3 == 0 ? 2.0f : i % 3 == 1 ? -1.0f : std::numeric_limits<float>::quiet_NaN();
    const CodeImage out = diffuse(img, levels, DiffusionKernel::floyd_steinberg, true);
    for (std::size_t i = 0; i < out.value_count(); ++i) EXPECT_EQ(out.data()[i], i % 3 == 0 ? 255 : 0) << i;
    // An empty output is allocated.
    CodeImage empty;
    error_diffuse(test_image(8, 8, 3), levels, {}, empty);
    EXPECT_EQ(empty.width(), 8);
    EXPECT_EQ(empty.bits(), 8);
    // Bad levels.
    for (const std::vector<float>& bad : std::vector<std::vector<float>>{
             {0.0f, 0.5f, 0.4f, 1.0f}, {0.5f, 0.5f}, {-0.1f, 1.0f}, {0.0f, std::nanf("")}, {0.0f}}) {
        CodeImage o(4, 4, 1, 2);
        expect_user_error([&] { error_diffuse(Image(4, 4, 1, 0.3f), bad, {}, o); }, "levels", "ascending");
    }
    // A level table that does not match the output depth is a programming error.
    CodeImage o(4, 4, 1, 3);
    EXPECT_THROW(error_diffuse(Image(4, 4, 1, 0.3f), gamma_levels(2, 1.0), {}, o), InternalError);
}

}  // namespace
}  // namespace compdisp::bitdepth
