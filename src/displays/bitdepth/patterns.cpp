// Threshold patterns (Bayer, void-and-cluster blue noise, libplacebo's temporal
// blue noise, spatiotemporal blue noise). See patterns.h.
//
// Void and cluster (Ulichney, "The void-and-cluster method for dither array
// generation", SPIE 1913, 1993) runs here on a W x H x D torus with an energy
// that is kept up to date incrementally: flipping a pixel adds or subtracts a
// precomputed, truncated toroidal Gaussian around it. Energies are 64-bit
// integers (the Gaussian in units of 2^-36), so adding and removing a pixel is
// exact and the result is bit for bit reproducible; the low 20 bits of every
// key hold a seeded random permutation that breaks ties (otherwise the sparsest
// ranks, whose pixels are too far apart to interact, would be handed out in
// scan order). The tightest cluster and the largest void are found through
// per-row and per-phase maxima/minima that are maintained incrementally, so a
// step costs about the kernel area instead of the mask size.
//
// Spatiotemporal blue noise follows Wolfe, Morrical, Akenine-Möller and
// Ramamoorthi, "Spatiotemporal Blue Noise Masks" (EGSR 2022) and their
// reference code (NVIDIAGameWorks/SpatiotemporalBlueNoiseSDK): the energy
// between two voxels is a 2-D Gaussian when they are in the same phase, a 1-D
// Gaussian when they are the same pixel at different times, and zero otherwise
// (sigma 1.9 for both, the SDK's c_energySigma). A separable 3-D kernel
// exp(-r^2 / 2 s^2) exp(-t^2 / 2 s^2) would give 3-D blue noise, whose 2-D
// slices are poor blue noise (the paper's motivation), so it is not used.
#include "displays/bitdepth/patterns.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <tuple>

#include <unistd.h>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::bitdepth {

namespace fs = std::filesystem;

namespace {

int wrap(int v, int n) {
    const int r = v % n;
    return r < 0 ? r + n : r;
}

}  // namespace

// --------------------------------------------------------------------------------------
// ThresholdMap

ThresholdMap::ThresholdMap(int width, int height, int phases) : width_(width), height_(height), phases_(phases) {
    CD_ASSERT(width > 0 && height > 0 && phases > 0, "threshold map {}x{}x{}", width, height, phases);
    t16_.assign(static_cast<std::size_t>(width) * height * phases, 32768);
}

float ThresholdMap::at(int x, int y, int phase) const { return static_cast<float>(at16(x, y, phase)) / 65536.0f; }

std::uint16_t ThresholdMap::at16(int x, int y, int phase) const {
    CD_ASSERT(!t16_.empty(), "empty threshold map");
    return row16(y, phase)[wrap(x, width_)];
}

const std::uint16_t* ThresholdMap::row16(int y, int phase) const {
    CD_ASSERT(!t16_.empty(), "empty threshold map");
    const std::size_t row = static_cast<std::size_t>(wrap(phase, phases_)) * height_ + wrap(y, height_);
    return t16_.data() + row * width_;
}

void ThresholdMap::set16(int x, int y, int phase, std::uint16_t t16) {
    CD_ASSERT(x >= 0 && x < width_ && y >= 0 && y < height_ && phase >= 0 && phase < phases_,
              "({}, {}, {}) outside {}x{}x{}", x, y, phase, width_, height_, phases_);
    t16_[(static_cast<std::size_t>(phase) * height_ + y) * width_ + x] = t16;
}

void ThresholdMap::set_rank(int x, int y, int phase, int rank, int count) {
    CD_ASSERT(count > 0 && rank >= 0 && rank < count, "rank {} of {}", rank, count);
    std::int64_t v = 0;
    if (count >= 65536) {
        v = (static_cast<std::int64_t>(rank) * 65536 + 32768) / count;  // floor((rank + 0.5) / count * 65536)
    } else {
        // round((rank + 0.5) / count * 65536) in integers: (2 rank + 1) * 32768 / count, rounded.
        v = ((2 * static_cast<std::int64_t>(rank) + 1) * 32768 * 2 + count) / (2 * static_cast<std::int64_t>(count));
    }
    set16(x, y, phase, static_cast<std::uint16_t>(std::clamp<std::int64_t>(v, 0, 65535)));
}

// --------------------------------------------------------------------------------------
// Bayer

ThresholdMap bayer_map(int n) {
    if (n != 2 && n != 4 && n != 8 && n != 16)
        throw_user_error("", "bayer_size", "2, 4, 8 or 16", std::to_string(n),
                         "the Bayer matrix size must be a power of two in [2, 16]");
    static constexpr int m2[2][2] = {{0, 2}, {3, 1}};  // [y][x]
    std::vector<int> index{0};
    for (int size = 1; size < n; size *= 2) {
        std::vector<int> next(static_cast<std::size_t>(4) * size * size);
        const int s2 = 2 * size;
        for (int y = 0; y < s2; ++y)
            for (int x = 0; x < s2; ++x)
                next[static_cast<std::size_t>(y) * s2 + x] =
                    4 * index[static_cast<std::size_t>(y % size) * size + x % size] + m2[y / size][x / size];
        index = std::move(next);
    }
    ThresholdMap map(n, n, 1);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) map.set_rank(x, y, 0, index[static_cast<std::size_t>(y) * n + x], n * n);
    return map;
}

// --------------------------------------------------------------------------------------
// Void and cluster

namespace {

// SplitMix64 (Steele, Lea, Flood 2014): tiny, and the same sequence everywhere,
// unlike the distributions of <random>.
class SplitMix64 {
public:
    explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
    std::uint64_t next() {
        std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    // Uniform in [0, n), n < 2^32 (multiply-shift; bias below 2^-32 * n).
    std::uint32_t below(std::uint32_t n) { return static_cast<std::uint32_t>(((next() >> 32) * n) >> 32); }

private:
    std::uint64_t state_;
};

class VoidAndCluster {
public:
    static constexpr int kPrioBits = 20;  // tie-break permutation; voxel count <= 2^20
    static constexpr double kScale = 68719476736.0;  // 2^36 energy units per unit Gaussian
    static constexpr double kInitialDensity = 0.1;
    // Added to the key of every minority ("on") voxel. Keys stay below 2^61 (energy
    // below 2^41 units, times 2^20), so on voxels are exactly those with key >= kOn:
    // the maximum of a row is its tightest on voxel when it has one, its minimum the
    // largest off void when it has one, and all scans are branch-free.
    static constexpr std::int64_t kOn = std::int64_t{1} << 62;

    // sigma_t <= 0: no temporal term (each phase independent; for D = 1, plain 2-D).
    VoidAndCluster(int w, int h, int d, double sigma_s, double sigma_t, std::uint64_t seed)
        : w_(w), h_(h), d_(d), n_(static_cast<std::int64_t>(w) * h * d) {
        CD_ASSERT(n_ >= 2 && n_ <= (std::int64_t{1} << kPrioBits), "void and cluster over {} voxels", n_);
        build_kernels(sigma_s, sigma_t);
        SplitMix64 rng(seed);
        std::vector<std::int32_t> perm(static_cast<std::size_t>(n_));
        std::iota(perm.begin(), perm.end(), 0);
        for (std::int64_t i = n_ - 1; i > 0; --i)
            std::swap(perm[static_cast<std::size_t>(i)], perm[rng.below(static_cast<std::uint32_t>(i + 1))]);
        prio_.assign(perm.begin(), perm.end());
        // The initial binary pattern: a partial Fisher-Yates draw of distinct voxels.
        std::iota(perm.begin(), perm.end(), 0);
        const std::int64_t initial_count =
            std::max<std::int64_t>(1, std::llround(static_cast<double>(n_) * kInitialDensity));
        initial_.resize(static_cast<std::size_t>(initial_count));
        for (std::int64_t i = 0; i < initial_count; ++i) {
            const auto j = i + rng.below(static_cast<std::uint32_t>(n_ - i));
            std::swap(perm[static_cast<std::size_t>(i)], perm[static_cast<std::size_t>(j)]);
            initial_[static_cast<std::size_t>(i)] = perm[static_cast<std::size_t>(i)];
        }
    }

    // Rank of every voxel (index (t * h + y) * w + x), a permutation of 0 .. n-1.
    std::vector<std::int32_t> run() {
        const auto n = static_cast<std::size_t>(n_);
        std::vector<std::int32_t> rank(n, -1);
        // Initial pattern, relaxed: move the tightest cluster into the largest void
        // until the voxel removed is the one the void search picks again.
        reset_pattern(initial_);
        for (std::int64_t iter = 0, cap = 4 * n_ + 100; iter < cap; ++iter) {
            const std::int32_t cluster = tightest_cluster();
            flip(cluster, false);
            const std::int32_t hole = largest_void();
            flip(hole, true);
            if (hole == cluster) break;
        }
        std::vector<std::int32_t> prototype;
        for (std::size_t i = 0; i < n; ++i)
            if (key_[i] >= kOn) prototype.push_back(static_cast<std::int32_t>(i));
        const auto ones = static_cast<std::int64_t>(prototype.size());
        // Phase 1: remove tightest clusters; each takes the number of ones left.
        for (std::int64_t left = ones; left > 0;) {
            const std::int32_t cluster = tightest_cluster();
            flip(cluster, false);
            rank[static_cast<std::size_t>(cluster)] = static_cast<std::int32_t>(--left);
        }
        // Phase 2 (up to half) and phase 3 (the rest): from the prototype, insert
        // into the largest void; the rank is the number of ones before. Phase 3's
        // "tightest cluster of zeros" under the zeros' energy E0 is the largest
        // void of the ones, because E0 = S - E1 on the torus (S, the kernel sum, is
        // the same at every voxel) and the integer energies make that exact.
        reset_pattern(prototype);
        for (std::int64_t count = ones; count < n_; ++count) {
            const std::int32_t hole = largest_void();
            flip(hole, true);
            rank[static_cast<std::size_t>(hole)] = static_cast<std::int32_t>(count);
        }
        return rank;
    }

private:
    struct Tap {
        int d;
        std::int64_t k;  // energy << kPrioBits
    };
    struct SpatialRow {
        int dy = 0;
        std::vector<std::int64_t> k;  // one per column offset kx_lo_ .. kx_lo_ + kx_n_ - 1
    };

    // Offsets of a Gaussian truncated where it falls below one energy unit (2^-37
    // relative), each torus offset once.
    static std::vector<int> gaussian_offsets(double sigma, int size, bool skip_centre) {
        std::vector<int> d;
        const int radius = static_cast<int>(std::floor(sigma * std::sqrt(2.0 * 37.0 * std::log(2.0))));
        const int lo = -std::min(radius, size / 2);
        const int hi = std::min(radius, size - size / 2 - 1);
        for (int i = lo; i <= hi; ++i)
            if (!(skip_centre && i == 0)) d.push_back(i);
        return d;
    }

    static std::int64_t energy(double r2, double sigma) {
        return static_cast<std::int64_t>(std::llround(std::exp(-r2 / (2 * sigma * sigma)) * kScale)) << kPrioBits;
    }

    void build_kernels(double sigma_s, double sigma_t) {
        const std::vector<int> tx = gaussian_offsets(sigma_s, w_, false);
        const std::vector<int> ty = gaussian_offsets(sigma_s, h_, false);
        kx_lo_ = tx.front();
        kx_n_ = static_cast<int>(tx.size());
        for (const int dy : ty) {
            SpatialRow sr;
            sr.dy = dy;
            for (const int dx : tx) sr.k.push_back(energy(static_cast<double>(dx) * dx + static_cast<double>(dy) * dy, sigma_s));
            spatial_.push_back(std::move(sr));
        }
        if (d_ > 1 && sigma_t > 0) {
            for (const int dt : gaussian_offsets(sigma_t, d_, true)) {
                const std::int64_t k = energy(static_cast<double>(dt) * dt, sigma_t);
                if (k > 0) temporal_.push_back({dt, k});
            }
        }
    }

    std::int64_t key(std::int32_t v) const { return key_[static_cast<std::size_t>(v)]; }
    std::int32_t& rmax(int r) { return rmax_[static_cast<std::size_t>(r)]; }
    std::int32_t& rmin(int r) { return rmin_[static_cast<std::size_t>(r)]; }

    void recompute_row(int r) {
        const std::int32_t base = r * w_;
        std::int32_t best_hi = base, best_lo = base;
        std::int64_t khi = key(base), klo = khi;
        for (std::int32_t i = base + 1; i < base + w_; ++i) {
            const std::int64_t k = key(i);
            best_hi = k > khi ? i : best_hi;
            khi = k > khi ? k : khi;
            best_lo = k < klo ? i : best_lo;
            klo = k < klo ? k : klo;
        }
        rmax(r) = best_hi;
        rmin(r) = best_lo;
    }

    void recompute_slice(int t) {
        int best_hi = t * h_, best_lo = t * h_;
        for (int r = t * h_ + 1; r < (t + 1) * h_; ++r) {
            best_hi = key(rmax(r)) > key(rmax(best_hi)) ? r : best_hi;
            best_lo = key(rmin(r)) < key(rmin(best_lo)) ? r : best_lo;
        }
        smax_[static_cast<std::size_t>(t)] = best_hi;
        smin_[static_cast<std::size_t>(t)] = best_lo;
    }

    void reset_pattern(const std::vector<std::int32_t>& ones) {
        key_.assign(prio_.begin(), prio_.end());
        for (const std::int32_t v : ones) {
            key_[static_cast<std::size_t>(v)] += kOn;
            splat(v);
        }
        const int rows = h_ * d_;
        rmax_.assign(static_cast<std::size_t>(rows), 0);
        rmin_.assign(static_cast<std::size_t>(rows), 0);
        smax_.assign(static_cast<std::size_t>(d_), 0);
        smin_.assign(static_cast<std::size_t>(d_), 0);
        for (int r = 0; r < rows; ++r) recompute_row(r);
        for (int t = 0; t < d_; ++t) recompute_slice(t);
        touched_.clear();
        dirty_slice_.assign(static_cast<std::size_t>(d_), 0);
    }

    // Adds the kernel around v to the energies, without any bookkeeping.
    void splat(std::int32_t v) {
        const int x = v % w_, y = (v / w_) % h_, t = v / (w_ * h_);
        for (const auto& sr : spatial_) {
            const std::int32_t base = (t * h_ + wrap(y + sr.dy, h_)) * w_;
            int xx = wrap(x + kx_lo_, w_);
            for (int j = 0; j < kx_n_; ++j) {
                key_[static_cast<std::size_t>(base + xx)] += sr.k[static_cast<std::size_t>(j)];
                if (++xx == w_) xx = 0;
            }
        }
        for (const auto& tap : temporal_)
            key_[static_cast<std::size_t>((wrap(t + tap.d, d_) * h_ + y) * w_ + x)] += tap.k;
    }

    // Turns v on (adds the kernel) or off (removes it) and keeps the row and phase
    // extrema exact. All keys move the same way in one flip, so in every touched
    // row one extremum can only improve (compared as each key is updated) and the
    // other can only worsen (the row is rescanned when its extremum was touched;
    // the phase only when that row was its best).
    void flip(std::int32_t v, bool turn_on) {
        const int x = v % w_, y = (v / w_) % h_, t = v / (w_ * h_);
        key_[static_cast<std::size_t>(v)] += turn_on ? kOn : -kOn;
        touched_.clear();
        const int xlo = wrap(x + kx_lo_, w_);
        auto in_window = [&](std::int32_t idx) { return wrap(idx % w_ - xlo, w_) < kx_n_; };
        for (const auto& sr : spatial_) {
            const int r = t * h_ + wrap(y + sr.dy, h_);
            const std::int32_t base = r * w_;
            const std::int64_t* k = sr.k.data();
            std::int64_t* kp = key_.data() + base;
            int xx = xlo;
            bool worse;
            if (turn_on) {
                std::int32_t best = rmax(r);
                std::int64_t kb = key(best);
                for (int j = 0; j < kx_n_; ++j) {
                    const std::int64_t nk = kp[xx] + k[j];
                    kp[xx] = nk;
                    best = nk > kb ? base + xx : best;
                    kb = nk > kb ? nk : kb;
                    if (++xx == w_) xx = 0;
                }
                rmax(r) = best;
                worse = in_window(rmin(r));
            } else {
                std::int32_t best = rmin(r);
                std::int64_t kb = key(best);
                for (int j = 0; j < kx_n_; ++j) {
                    const std::int64_t nk = kp[xx] - k[j];
                    kp[xx] = nk;
                    best = nk < kb ? base + xx : best;
                    kb = nk < kb ? nk : kb;
                    if (++xx == w_) xx = 0;
                }
                rmin(r) = best;
                worse = in_window(rmax(r));
            }
            if (worse) recompute_row(r);
            touched_.push_back({r, worse});
        }
        for (const auto& tap : temporal_) {
            const int r = wrap(t + tap.d, d_) * h_ + y;
            const std::int32_t u = r * w_ + x;
            bool worse;
            if (turn_on) {
                key_[static_cast<std::size_t>(u)] += tap.k;
                if (key(u) > key(rmax(r))) rmax(r) = u;
                worse = rmin(r) == u;
            } else {
                key_[static_cast<std::size_t>(u)] -= tap.k;
                if (key(u) < key(rmin(r))) rmin(r) = u;
                worse = rmax(r) == u;
            }
            if (worse) recompute_row(r);
            touched_.push_back({r, worse});
        }
        for (const auto& [r, worse] : touched_) {
            const auto s = static_cast<std::size_t>(r / h_);
            std::int32_t& smax = smax_[s];
            std::int32_t& smin = smin_[s];
            if (turn_on) {
                if (key(rmax(r)) > key(rmax(smax))) smax = r;
                if (worse && smin == r) dirty_slice_[s] = 1;
            } else {
                if (key(rmin(r)) < key(rmin(smin))) smin = r;
                if (worse && smax == r) dirty_slice_[s] = 1;
            }
        }
        for (const auto& entry : touched_) {
            const auto s = static_cast<std::size_t>(entry.first / h_);
            if (dirty_slice_[s]) {
                dirty_slice_[s] = 0;
                recompute_slice(static_cast<int>(s));
            }
        }
    }

    std::int32_t tightest_cluster() {
        std::int32_t best = rmax(smax_[0]);
        for (int s = 1; s < d_; ++s) {
            const std::int32_t v = rmax(smax_[static_cast<std::size_t>(s)]);
            if (key(v) > key(best)) best = v;
        }
        CD_ASSERT(key(best) >= kOn, "void and cluster: no minority pixel left");
        return best;
    }

    std::int32_t largest_void() {
        std::int32_t best = rmin(smin_[0]);
        for (int s = 1; s < d_; ++s) {
            const std::int32_t v = rmin(smin_[static_cast<std::size_t>(s)]);
            if (key(v) < key(best)) best = v;
        }
        CD_ASSERT(key(best) < kOn, "void and cluster: no majority pixel left");
        return best;
    }

    int w_, h_, d_;
    std::int64_t n_;
    std::vector<SpatialRow> spatial_;
    int kx_lo_ = 0, kx_n_ = 0;
    std::vector<Tap> temporal_;
    std::vector<std::int64_t> prio_;
    std::vector<std::int32_t> initial_;

    std::vector<std::int64_t> key_;  // energy << kPrioBits | tie-break priority, + kOn when on
    std::vector<std::int32_t> rmax_, rmin_;  // per row: voxel of the largest / smallest key
    std::vector<std::int32_t> smax_, smin_;  // per phase: row holding the largest / smallest
    std::vector<std::pair<int, bool>> touched_;  // rows changed by a flip; whether their worse side moved
    std::vector<std::uint8_t> dirty_slice_;
};

// --------------------------------------------------------------------------------------
// Caches

enum class PatternKind : std::uint32_t { blue_noise = 1, spatiotemporal = 2 };

// Bump when the generator changes, so that old cache files are regenerated.
constexpr std::uint32_t kGeneratorVersion = 1;
constexpr char kCacheMagic[8] = {'C', 'D', 'T', 'H', 'R', 'M', 'A', 'P'};
constexpr std::uint32_t kCacheFormat = 1;

struct PatternKey {
    PatternKind kind;
    int size, depth;
    unsigned seed;
    auto operator<=>(const PatternKey&) const = default;
};

std::mutex& cache_mutex() {
    static std::mutex m;
    return m;
}
std::map<PatternKey, ThresholdMap>& memory_cache() {
    static std::map<PatternKey, ThresholdMap> cache;
    return cache;
}

std::optional<fs::path> default_cache_dir() {
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg && fs::path(xdg).is_absolute())
        return fs::path(xdg) / "compdisp";
    if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache" / "compdisp";
    return std::nullopt;
}

std::string cache_file_name(const PatternKey& k) {
    if (k.kind == PatternKind::blue_noise)
        return fmt::format("bluenoise-v{}-{}x{}-seed{}.bin", kGeneratorVersion, k.size, k.size, k.seed);
    return fmt::format("stbn-v{}-{}x{}x{}-seed{}.bin", kGeneratorVersion, k.size, k.size, k.depth, k.seed);
}

std::uint64_t fnv1a(const unsigned char* p, std::size_t n) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
    return h;
}

void put_u32(std::vector<unsigned char>& b, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
std::uint32_t get_u32(const unsigned char* p) {
    return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
           static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

constexpr std::size_t kHeaderBytes = 8 + 7 * 4;

// Per-phase ranks (phase-major, row-major) -> map.
ThresholdMap map_from_ranks(int w, int h, int d, const std::vector<std::uint16_t>& ranks) {
    ThresholdMap map(w, h, d);
    const int count = w * h;
    for (int t = 0; t < d; ++t)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                map.set_rank(x, y, t, ranks[(static_cast<std::size_t>(t) * h + y) * w + x], count);
    return map;
}

bool phases_are_permutations(int w, int h, int d, const std::vector<std::uint16_t>& ranks) {
    const auto count = static_cast<std::size_t>(w) * h;
    std::vector<std::uint8_t> seen(count);
    for (int t = 0; t < d; ++t) {
        std::fill(seen.begin(), seen.end(), 0);
        for (std::size_t i = 0; i < count; ++i) {
            const std::uint16_t r = ranks[static_cast<std::size_t>(t) * count + i];
            if (r >= count || seen[r]) return false;
            seen[r] = 1;
        }
    }
    return true;
}

std::vector<unsigned char> encode_cache(const PatternKey& k, const std::vector<std::uint16_t>& ranks) {
    std::vector<unsigned char> b(kCacheMagic, kCacheMagic + 8);
    put_u32(b, kCacheFormat);
    put_u32(b, kGeneratorVersion);
    put_u32(b, static_cast<std::uint32_t>(k.kind));
    put_u32(b, static_cast<std::uint32_t>(k.size));
    put_u32(b, static_cast<std::uint32_t>(k.size));
    put_u32(b, static_cast<std::uint32_t>(k.depth));
    put_u32(b, k.seed);
    for (const std::uint16_t r : ranks) {
        b.push_back(static_cast<unsigned char>(r & 0xff));
        b.push_back(static_cast<unsigned char>(r >> 8));
    }
    const std::uint64_t h = fnv1a(b.data(), b.size());
    put_u32(b, static_cast<std::uint32_t>(h));
    put_u32(b, static_cast<std::uint32_t>(h >> 32));
    return b;
}

// The ranks from a valid cache file for k, or nothing (missing, short, corrupt, other key).
std::optional<std::vector<std::uint16_t>> read_cache(const fs::path& file, const PatternKey& k) {
    const auto count = static_cast<std::size_t>(k.size) * k.size * k.depth;
    const std::size_t expected = kHeaderBytes + 2 * count + 8;
    std::error_code ec;
    const auto file_size = fs::file_size(file, ec);
    if (ec || file_size != expected) return std::nullopt;
    std::ifstream in(file, std::ios::binary);
    if (!in) return std::nullopt;
    std::vector<unsigned char> b(expected);
    if (!in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(expected))) return std::nullopt;
    if (std::memcmp(b.data(), kCacheMagic, 8) != 0) return std::nullopt;
    const unsigned char* p = b.data() + 8;
    if (get_u32(p) != kCacheFormat || get_u32(p + 4) != kGeneratorVersion ||
        get_u32(p + 8) != static_cast<std::uint32_t>(k.kind) || get_u32(p + 12) != static_cast<std::uint32_t>(k.size) ||
        get_u32(p + 16) != static_cast<std::uint32_t>(k.size) ||
        get_u32(p + 20) != static_cast<std::uint32_t>(k.depth) || get_u32(p + 24) != k.seed)
        return std::nullopt;
    const std::size_t body = expected - 8;
    const std::uint64_t h = fnv1a(b.data(), body);
    if (get_u32(b.data() + body) != static_cast<std::uint32_t>(h) ||
        get_u32(b.data() + body + 4) != static_cast<std::uint32_t>(h >> 32))
        return std::nullopt;
    std::vector<std::uint16_t> ranks(count);
    for (std::size_t i = 0; i < count; ++i)
        ranks[i] = static_cast<std::uint16_t>(b[kHeaderBytes + 2 * i] | b[kHeaderBytes + 2 * i + 1] << 8);
    if (!phases_are_permutations(k.size, k.size, k.depth, ranks)) return std::nullopt;
    return ranks;
}

// Temporary file beside the target, then rename; any failure leaves no file and is ignored.
void write_cache(const fs::path& dir, const fs::path& file, const std::vector<unsigned char>& bytes) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return;
    static std::atomic<unsigned> counter{0};
    const fs::path tmp =
        dir / fmt::format(".{}.tmp-{}-{}", file.filename().string(), static_cast<long>(::getpid()), counter++);
    bool ok = false;
    try {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (out) {
            out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
            out.close();
            ok = !out.fail();
        }
    } catch (...) {
        ok = false;
    }
    if (ok) {
        fs::rename(tmp, file, ec);
        ok = !ec;
    }
    if (!ok) fs::remove(tmp, ec);
}

template <class Generate>
ThresholdMap cached_pattern(const PatternKey& key, const std::optional<fs::path>& cache_dir, Generate&& generate) {
    std::lock_guard lock(cache_mutex());
    auto& mem = memory_cache();
    if (const auto it = mem.find(key); it != mem.end()) return it->second;
    const std::optional<fs::path> dir = cache_dir ? cache_dir : default_cache_dir();
    std::optional<std::vector<std::uint16_t>> ranks;
    fs::path file;
    if (dir) {
        file = *dir / cache_file_name(key);
        ranks = read_cache(file, key);
    }
    if (!ranks) {
        ranks = generate();
        if (dir) write_cache(*dir, file, encode_cache(key, *ranks));
    }
    ThresholdMap map = map_from_ranks(key.size, key.size, key.depth, *ranks);
    mem.emplace(key, map);
    return map;
}

std::uint64_t mix_seed(PatternKind kind, int size, int depth, unsigned seed) {
    return (static_cast<std::uint64_t>(seed) << 32) ^ (static_cast<std::uint64_t>(kind) << 24) ^
           (static_cast<std::uint64_t>(size) << 8) ^ static_cast<std::uint64_t>(depth) ^ 0x5bd1e9955bd1e995ull;
}

}  // namespace

void clear_pattern_memory_cache() {
    std::lock_guard lock(cache_mutex());
    memory_cache().clear();
}

ThresholdMap blue_noise_map(int size, unsigned seed, std::optional<std::filesystem::path> cache_dir) {
    if (!(size == 2 || size == 4 || (size >= 8 && size <= 256)))
        throw_user_error("", "blue_noise_size", "2, 4 or an integer in [8, 256]", std::to_string(size),
                         "unsupported blue-noise mask size");
    const PatternKey key{PatternKind::blue_noise, size, 1, seed};
    return cached_pattern(key, cache_dir, [&] {
        VoidAndCluster vc(size, size, 1, 1.5, 0.0, mix_seed(key.kind, size, 1, seed));
        const std::vector<std::int32_t> r = vc.run();
        return std::vector<std::uint16_t>(r.begin(), r.end());
    });
}

ThresholdMap temporal_blue_noise_map(const ThresholdMap& mask, int phases) {
    if (mask.width() <= 0 || mask.width() != mask.height() || mask.phases() != 1)
        throw_user_error("", "mask", "a square mask with one phase",
                         fmt::format("{}x{}x{}", mask.width(), mask.height(), mask.phases()),
                         "temporal blue noise rotates and mirrors a square mask");
    if (phases < 1 || phases > 8)
        throw_user_error("", "temporal_phases", "[1, 8]", std::to_string(phases),
                         "temporal blue noise has at most 8 distinct phases");
    const int n = mask.width();
    ThresholdMap out(n, n, phases);
    for (int p = 0; p < phases; ++p) {
        for (int y = 0; y < n; ++y) {
            for (int x = 0; x < n; ++x) {
                // libplacebo: pos' = M pos with M = [[c, m s], [-s, m c]] (its column-major
                // dither_rot), c = cos(p pi/2), s = sin(p pi/2), m = p < 4 ? 1 : -1, on
                // pixel centres; negating a centre coordinate a + 0.5 selects texel N-1-a.
                int u = x, v = y;
                if (p >= 4) v = n - 1 - v;  // m = -1: mirror the lookup's y ...
                for (int k = 0; k < p % 4; ++k) {  // ... then rotate (x, y) -> (y, N-1-x), p mod 4 times
                    const int nu = v, nv = n - 1 - u;
                    u = nu, v = nv;
                }
                out.set16(x, y, p, mask.at16(u, v, 0));
            }
        }
    }
    return out;
}

ThresholdMap spatiotemporal_blue_noise_map(int size, int depth, unsigned seed,
                                           std::optional<std::filesystem::path> cache_dir) {
    if (size < 16 || size > 128)
        throw_user_error("", "stbn_size", "[16, 128]", std::to_string(size),
                         "unsupported spatiotemporal blue-noise size");
    if (depth < 2 || depth > 64)
        throw_user_error("", "stbn_depth", "[2, 64]", std::to_string(depth),
                         "unsupported spatiotemporal blue-noise depth");
    const PatternKey key{PatternKind::spatiotemporal, size, depth, seed};
    return cached_pattern(key, cache_dir, [&] {
        VoidAndCluster vc(size, size, depth, 1.9, 1.9, mix_seed(key.kind, size, depth, seed));
        const std::vector<std::int32_t> global = vc.run();
        // Renumber within each phase: phase t's voxels in order of their global rank.
        const auto count = static_cast<std::size_t>(size) * size;
        std::vector<std::uint16_t> ranks(count * depth);
        std::vector<std::int32_t> order(count);
        for (int t = 0; t < depth; ++t) {
            const std::int32_t* g = global.data() + static_cast<std::size_t>(t) * count;
            std::iota(order.begin(), order.end(), 0);
            std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) { return g[a] < g[b]; });
            for (std::size_t i = 0; i < count; ++i)
                ranks[static_cast<std::size_t>(t) * count + static_cast<std::size_t>(order[i])] =
                    static_cast<std::uint16_t>(i);
        }
        return ranks;
    });
}

}  // namespace compdisp::bitdepth
