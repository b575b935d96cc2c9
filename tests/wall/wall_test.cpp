// The wall family's parts without a GL context: the layout and Kooima
// frusta, the bezel correction's seam, the OBB / BVH / frustum-quadtree cull
// against the brute force, the protocol's checksums, and sessions over the
// in-process transport (what is sent, the LRU cache, the faults).
#include <gtest/gtest.h>

#include <cstring>

#include <chrono>
#include <mutex>
#include <cmath>
#include <set>

#include "core/config.h"
#include "core/error.h"
#include "displays/wall/city.h"
#include "displays/wall/cull.h"
#include "displays/wall/geometry.h"
#include "displays/wall/params.h"
#include "displays/wall/protocol.h"
#include "displays/wall/session.h"

using namespace compdisp;
using namespace compdisp::wall;

namespace {

WallJob parse_text(const std::string& text) { return parse_job(Config::parse(text, "wall.json").root()); }

std::string grid_text(const std::string& extra, const std::string& network = "") {
    return R"({"type": "wall", "grid": {"columns": 2, "rows": 2, "tile_width": 64, "tile_height": 40,
               "width_m": 0.52, "height_m": 0.325, "bezel": {"all": 0.013}})" +
           extra + R"(, "camera_path": {"builtin": "slow_pan", "frames": 4},
               "scene": {"builtin": "city", "objects": 1500, "seed": 5}, "network": {"timeout_s": 5)" + network + "}}";
}

void expect_user_error(const std::string& text, const std::string& field, const std::string& words) {
    try {
        parse_text(text);
        FAIL() << "accepted: " << text;
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
}

Vec3 bounds_lo(const render::Scene& s, Vec3* hi) {
    Vec3 lo = Vec3::Constant(1e300);
    *hi = Vec3::Constant(-1e300);
    for (const Obb& b : object_boxes(s, 0))
        for (const Vec3& q : b.corners()) lo = lo.cwiseMin(q), *hi = hi->cwiseMax(q);
    return lo;
}

}  // namespace

TEST(WallGeometry, TileFrustumIsKooimasProjection) {
    const WallJob job = parse_text(monitors_description());
    ASSERT_EQ(job.tiles.size(), 4u);
    const Tile& t = job.tiles[1];
    const Mat4 vp = tile_view_projection(t.content, job.eye, 0.1, 100, Mat4::Identity());
    const Mat4 kooima = render::off_axis_projection(t.content, job.eye, 0.1, 100).view_projection();
    EXPECT_LT((vp - kooima).norm(), 1e-12);
    // By definition the tile's corners land on the corners of clip space.
    auto ndc = [&](const Vec3& p) { return Vec3((vp * p.homogeneous()).hnormalized()); };
    EXPECT_NEAR(ndc(t.content.pa).x(), -1, 1e-9);
    EXPECT_NEAR(ndc(t.content.pa).y(), -1, 1e-9);
    EXPECT_NEAR(ndc(t.content.corner_upper_right()).x(), 1, 1e-9);
    EXPECT_NEAR(ndc(t.content.corner_upper_right()).y(), 1, 1e-9);
}

TEST(WallGeometry, GridLeavesTheBezelsBetweenTiles) {
    const WallJob job = parse_text(monitors_description());
    const Tile &a = job.tiles[0], &b = job.tiles[1], &c = job.tiles[2];
    EXPECT_EQ(a.column, 0);
    EXPECT_EQ(b.column, 1);
    EXPECT_EQ(c.row, 1);
    EXPECT_NEAR(b.screen.pa.x() - a.screen.pb.x(), 0.026, 1e-12);  // right bezel of a + left bezel of b
    EXPECT_NEAR(a.screen.pa.y() - c.screen.pc.y(), 0.026, 1e-12);
    EXPECT_NEAR(a.screen.width(), 0.52, 1e-12);
    // The wall is centred: the outer bezels included, it spans ±(2 · 0.546) / 2.
    EXPECT_NEAR(a.screen.pa.x(), -0.546 + 0.013, 1e-12);
}

TEST(WallGeometry, SeamIsZeroCorrectedAndTheBezelsUncorrected) {
    WallJob job = parse_text(monitors_description());
    EXPECT_LT(max_seam_discontinuity_px(job), 1e-6);
    job.bezel_corrected = false;
    job.tiles = layout_tiles(job);
    // The hidden gap (two bezels of 13 mm) in pixels of 0.52 m / 320 px.
    EXPECT_NEAR(max_seam_discontinuity_px(job), 0.026 / (0.52 / 320), 1e-6);
}

TEST(WallGeometry, CurvedRowFacesTheEye) {
    const WallJob job = parse_text(curved_description());
    ASSERT_EQ(job.tiles.size(), 5u);
    for (const Tile& t : job.tiles) {
        const Vec3 centre = 0.5 * (t.screen.pb + t.screen.pc);
        const Vec3 to_eye = job.eye - centre;
        EXPECT_NEAR(to_eye.norm(), 1.5, 1e-9);
        EXPECT_NEAR(t.screen.normal().dot(to_eye.normalized()), 1.0, 1e-9);
    }
    // The upside-down tile: its up axis points down.
    EXPECT_NEAR(job.tiles[4].screen.up().y(), -1.0, 1e-9);
}

TEST(WallGeometry, BadDescriptionsAreRefused) {
    // A 4:3 tile turned a quarter runs into its neighbours.
    expect_user_error(grid_text(R"(, "tiles": [{"column": 0, "row": 0, "rotate_deg": 90}])"), "/tiles", "overlap");
    // An explicit frame on top of another tile.
    expect_user_error(grid_text(R"(, "tiles": [{"column": 1, "row": 1, "frame": {"pa": [-0.5, 0.05, 0], "pb": [0.0, 0.05, 0], "pc": [-0.5, 0.3, 0]}}])"),
                      "/tiles", "overlap");
    expect_user_error(R"({"type": "wall", "grid": {"width_m": 0.2, "bezel": {"left": 0.15, "right": 0.1}}})", "/grid/bezel",
                      "wider than the tile");
    expect_user_error(R"({"type": "wall", "grid": {"width_m": 0}})", "/grid/width_m", "");
    expect_user_error(R"({"type": "wall", "grid": {"tile_width": 0}})", "/grid/tile_width", "");
    expect_user_error(grid_text("", R"(, "ranks": 4)"), "/network/ranks", "more tiles than ranks");
    expect_user_error(R"({"type": "wall", "viewer": {"eye": [0, 0, -1]}})", "/viewer/eye", "behind");
    // A missing tile is no error: three tiles remain.
    EXPECT_EQ(parse_text(grid_text(R"(, "tiles": [{"column": 1, "row": 0, "missing": true}])")).tiles.size(), 3u);
}

TEST(WallCull, ObbFollowsThePrincipalAxes) {
    // Points along a rotated segment with a little thickness.
    std::vector<Vec3> pts;
    const Vec3 dir = Vec3(1, 2, -0.5).normalized();
    for (int i = 0; i <= 40; ++i)
        for (int k = 0; k < 4; ++k) pts.push_back(Vec3(3, -1, 2) + (i - 20) * 0.25 * dir + 0.01 * Vec3(k & 1, k >> 1, 0));
    const Obb b = fit_obb(pts);
    int major = 0;
    b.half.maxCoeff(&major);
    EXPECT_NEAR(std::abs(b.axes.col(major).dot(dir)), 1.0, 1e-4);
    EXPECT_NEAR(b.half[major], 5.0, 0.02);
    for (const Vec3& p : pts) {
        const Vec3 q = b.axes.transpose() * (p - b.center);
        for (int c = 0; c < 3; ++c) EXPECT_LE(std::abs(q[c]), b.half[c] + 1e-9);
    }
}

TEST(WallCull, ExactTestAgreesWithPointSamples) {
    const WallJob job = parse_text(monitors_description());
    const Mat4 view = Mat4::Identity();
    const Frustum f = tile_frustum(job.tiles[0].content, job.eye, 0.1, 6, view);
    std::uint64_t state = 12345;
    auto rnd = [&] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) * 0x1.0p-53;
    };
    int disjoint = 0, met = 0;
    for (int trial = 0; trial < 400; ++trial) {
        Obb b;
        b.center = Vec3(-3 + 4 * rnd(), -2 + 4 * rnd(), -6 + 7 * rnd());
        b.axes = Eigen::AngleAxisd(6.28 * rnd(), Vec3(rnd(), rnd(), rnd() + 0.1).normalized()).toRotationMatrix();
        b.half = Vec3(0.05 + 0.4 * rnd(), 0.05 + 0.4 * rnd(), 0.05 + 0.4 * rnd());
        // Independent reference: any of 9^3 points of the box inside all six planes?
        bool sampled = false;
        for (int i = 0; i < 9 && !sampled; ++i)
            for (int j = 0; j < 9 && !sampled; ++j)
                for (int k = 0; k < 9 && !sampled; ++k) {
                    const Vec3 s = Vec3(i / 4.0 - 1, j / 4.0 - 1, k / 4.0 - 1);
                    const Vec3 p = b.center + b.axes * s.cwiseProduct(b.half);
                    bool in = true;
                    for (const Plane& pl : f.planes) in = in && pl.distance(p) >= 0;
                    sampled = in;
                }
        const bool exact = intersects(b, f);
        if (sampled) {
            EXPECT_TRUE(exact) << "trial " << trial;
        }
        (exact ? met : disjoint) += 1;
    }
    EXPECT_GT(disjoint, 50);
    EXPECT_GT(met, 50);
}

TEST(WallCull, HierarchyGivesTheBruteForceSets) {
    WallJob job = parse_text(garuda_description());
    const render::Scene city = city_scene(4000, 12, 9, 0.0);
    Vec3 hi;
    const Vec3 lo = bounds_lo(city, &hi);
    const ObjectBvh bvh = build_bvh(object_boxes(city, 0));
    for (const char* path : {"slow_pan", "zoom_out", "fly_through"}) {
        job.path.builtin = path;
        job.path.frames = 3;
        for (const FrameView& v : camera_frames(job, lo, hi)) {
            const FrustumTree tree = build_frustum_tree(job, v.world_to_wall);
            CullStats hs, bs;
            const VisibleSets h = cull_hierarchical(bvh, tree, &hs), b = cull_brute_force(bvh.boxes, tree.frusta, &bs);
            ASSERT_EQ(h.size(), 20u);
            std::size_t visible = 0;
            for (std::size_t t = 0; t < h.size(); ++t) {
                EXPECT_EQ(h[t], b[t]) << path << " frame " << v.index << " tile " << t;
                visible += h[t].size();
            }
            EXPECT_GT(visible, 0u) << path;
            EXPECT_LT(hs.pair_tests, bs.pair_tests / 4) << path;
        }
    }
}

TEST(WallProtocol, ObjectsRoundTripAndBadMessagesAreRefused) {
    const render::Scene city = city_scene(20, 12, 1, 0.0);
    Writer w;
    const WireObject o = wire_object(city, 3, 0);
    write_object(w, o);
    const Bytes msg = encode_message(MsgType::object, 7, w.bytes);
    const Message m = decode_message(msg);
    EXPECT_EQ(m.type, MsgType::object);
    EXPECT_EQ(m.frame, 7u);
    Reader r(m.payload.data(), m.payload.size());
    const WireObject back = read_object(r);
    EXPECT_EQ(back.id, 3u);
    EXPECT_EQ(back.mesh.indices, o.mesh.indices);
    EXPECT_LT((back.transform - o.transform).norm(), 1e-12);
    EXPECT_NEAR((back.mesh.positions[5] - o.mesh.positions[5]).norm(), 0, 1e-6);
    auto refused = [](Bytes b, const char* words) {
        try {
            decode_message(b);
            ADD_FAILURE() << "accepted";
        } catch (const ProtocolError& e) {
            EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
        }
    };
    Bytes flipped = msg;
    flipped[kHeaderBytes + 40] ^= 0x10;
    refused(flipped, "checksum");
    refused(Bytes(msg.begin(), msg.begin() + std::ptrdiff_t(msg.size() / 2)), "truncated");
    refused(Bytes(msg.begin(), msg.begin() + 10), "truncated");
    Bytes version = msg;
    version[4] = 9;
    refused(version, "version");
}

// Found by fuzz_wall_messages: an object with no vertices or indices made
// Reader::get_array call memcpy with the empty vector's null data pointer
// (undefined behaviour; the sanitizer build's UBSan stops on it).
TEST(WallProtocol, AnEmptyMeshRoundTrips) {
    WireObject o;
    o.id = 11;
    Writer w;
    write_object(w, o);
    Reader r(w.bytes.data(), w.bytes.size());
    const WireObject back = read_object(r);
    EXPECT_EQ(back.id, 11u);
    EXPECT_TRUE(back.mesh.positions.empty());
    EXPECT_TRUE(back.mesh.indices.empty());
    EXPECT_EQ(r.left(), 0u);
}

// An object whose texture claims 2^31 x 2^31 pixels: as ints both sizes were
// negative and the size check's 64-bit product wrapped to 0, so a sender's
// bug became a texture of negative size. Such sizes, and 0, are refused.
TEST(WallProtocol, ObjectTextureSizesAreCheckedBeforeTheyBecomeInts) {
    WireObject o;
    o.id = 5;
    o.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    o.mesh.normals.assign(3, render::Vec3(0, 0, 1));
    o.mesh.uvs.assign(3, render::Vec2(0, 0));
    o.mesh.indices = {0, 1, 2};
    render::Texture t;
    t.width = 2, t.height = 2;
    t.srgb8.assign(16, 200);
    o.texture = t;
    Writer w;
    write_object(w, o);
    Reader ok(w.bytes.data(), w.bytes.size());
    EXPECT_EQ(read_object(ok).texture->width, 2);
    // The texture's width field: after id, counts, uv flag, 3 x 8 floats, 3 indices, colour, flag.
    const std::size_t at = 4 + 4 + 4 + 1 + 3 * 8 * 4 + 3 * 4 + 3 * 4 + 1;
    // 2^31 x 2^31: as ints both negative, and (size_t) w * h * 4 wrapped to 0.
    const std::pair<std::uint32_t, std::uint32_t> sizes[] = {
        {0x80000000u, 0x80000000u}, {0x80000000u, 2}, {0xffffffffu, 2}, {0, 2}, {70000u, 2}};
    for (const auto& [width, height] : sizes) {
        Bytes b = w.bytes;
        std::memcpy(b.data() + at, &width, 4);
        std::memcpy(b.data() + at + 4, &height, 4);
        Reader r(b.data(), b.size());
        try {
            (void)read_object(r);
            ADD_FAILURE() << width << "x" << height << " accepted";
        } catch (const ProtocolError& e) {
            EXPECT_NE(std::string(e.what()).find("texture does not fit the payload"), std::string::npos) << e.what();
        }
    }
}

namespace {

struct WallRun {
    WallJob job;
    render::Scene scene;
    std::vector<FrameView> frames;
};

WallRun small_run(Method m, double cache_mib = 256, int objects = 1500, double animated = 0.0) {
    WallRun r{parse_text(grid_text("")), city_scene(objects, 12, 5, animated), {}};
    r.job.method = m;
    r.job.network.cache_bytes = std::size_t(cache_mib * (1 << 20));
    Vec3 hi;
    const Vec3 lo = bounds_lo(r.scene, &hi);
    r.frames = camera_frames(r.job, lo, hi);
    return r;
}

// Per frame and tile, the visible sets by the brute force (the independent reference).
std::vector<VisibleSets> reference_sets(const WallRun& r) {
    const std::vector<Obb> boxes = object_boxes(r.scene, 0);
    std::vector<VisibleSets> out;
    for (const FrameView& v : r.frames) out.push_back(cull_brute_force(boxes, build_frustum_tree(r.job, v.world_to_wall).frusta));
    return out;
}

}  // namespace

TEST(WallSession, GarudaSendsEachClientOnlyWhatItDoesNotHold) {
    const WallRun r = small_run(Method::garuda);
    const auto sets = reference_sets(r);
    const SessionResult s = run_in_process(r.job, r.scene, r.frames, TileRenderFn{});
    ASSERT_FALSE(s.fault) << *s.fault;
    ASSERT_EQ(s.frames.size(), 4u);
    for (std::size_t c = 0; c < 4; ++c) {
        std::set<std::uint32_t> seen;
        for (std::size_t f = 0; f < 4; ++f) {
            std::size_t fresh = 0;
            for (std::uint32_t id : sets[f][c]) fresh += seen.insert(id).second;
            EXPECT_EQ(s.frames[f].server.objects_sent[c], fresh) << "frame " << f << " client " << c;
            EXPECT_EQ(s.frames[f].clients[c].drawn, sets[f][c].size());
            EXPECT_EQ(s.frames[f].clients[c].misses, fresh);
            EXPECT_EQ(s.frames[f].clients[c].evictions, 0u);
        }
    }
    // The slow pan's steady state costs a few per cent of the first frame.
    EXPECT_LT(double(s.frames[3].server.bytes), 0.1 * double(s.frames[0].server.bytes));
}

TEST(WallSession, BaselinesSendWhatTheyShould) {
    const WallRun nc = small_run(Method::garuda_no_cache);
    const auto sets = reference_sets(nc);
    const SessionResult s = run_in_process(nc.job, nc.scene, nc.frames, TileRenderFn{});
    ASSERT_FALSE(s.fault) << *s.fault;
    for (std::size_t f = 0; f < 4; ++f)
        for (std::size_t c = 0; c < 4; ++c) {
            EXPECT_EQ(s.frames[f].server.objects_sent[c], sets[f][c].size());  // everything visible, every frame
            EXPECT_EQ(s.frames[f].clients[c].objects_held, 0u);
        }
    const WallRun rep = small_run(Method::replicate);
    const SessionResult sr = run_in_process(rep.job, rep.scene, rep.frames, TileRenderFn{});
    ASSERT_FALSE(sr.fault);
    EXPECT_EQ(sr.frames[0].server.objects_sent[2], rep.scene.objects.size());
    EXPECT_EQ(sr.frames[2].server.objects_sent[2], 0u);
    const WallRun ps = small_run(Method::primitive_stream);
    const SessionResult sp = run_in_process(ps.job, ps.scene, ps.frames, TileRenderFn{});
    ASSERT_FALSE(sp.fault);
    // The stream: world-space triangles, 3 vertices of 32 bytes each, more than the indexed objects.
    EXPECT_GT(sp.frames[1].server.bytes, s.frames[1].server.bytes);
}

TEST(WallSession, LruCacheStaysWithinItsBudgetAndTheServerResends) {
    // A budget of about 60 box objects (~1.2 kB each) for ~300 visible per tile: evictions every frame.
    const WallRun r = small_run(Method::garuda, 0.07);
    const SessionResult s = run_in_process(r.job, r.scene, r.frames, TileRenderFn{});
    ASSERT_FALSE(s.fault) << *s.fault;  // a visible object missing from a cache would be a fault
    std::uint64_t evictions = 0;
    for (const auto& f : s.frames)
        for (const auto& c : f.clients) {
            EXPECT_LE(c.cache_bytes, r.job.network.cache_bytes);
            evictions += c.evictions;
        }
    EXPECT_GT(evictions, 0u);
    // What was evicted is sent again when it is visible again.
    EXPECT_GT(s.frames[1].server.objects_sent[0], 0u);
}

TEST(WallSession, AnimatedObjectsTravelAsTransformDeltas) {
    // 30 % of the buildings bob up and down. Watching every message on the wire: no object is sent twice
    // to a client that holds it (no evictions with this budget), transform deltas arrive from frame 1 on,
    // and each names an animated object that client was sent before.
    const WallRun r = small_run(Method::garuda, 256, 1500, 0.3);
    std::mutex m;
    std::vector<std::set<std::uint32_t>> sent(5);
    std::size_t deltas = 0, bad_deltas = 0, resent = 0;
    InProcessOptions o;
    o.tamper = [&](int from, int to, Bytes& b) {
        if (from != 0) return;
        const Message msg = decode_message(b);
        Reader rd(msg.payload.data(), msg.payload.size());
        std::lock_guard<std::mutex> lock(m);
        if (msg.type == MsgType::object) {
            resent += !sent[std::size_t(to)].insert(read_object(rd).id).second;
        } else if (msg.type == MsgType::transforms) {
            const auto n = rd.get<std::uint32_t>();
            for (std::uint32_t k = 0; k < n; ++k) {
                const auto id = rd.get<std::uint32_t>();
                (void)rd.get_mat4();
                ++deltas;
                bad_deltas += !sent[std::size_t(to)].count(id) || r.scene.objects[id].animation.empty();
            }
        }
    };
    const SessionResult s = run_in_process(r.job, r.scene, r.frames, TileRenderFn{}, o);
    ASSERT_FALSE(s.fault) << *s.fault;
    EXPECT_EQ(resent, 0u);
    EXPECT_GT(deltas, 50u);
    EXPECT_EQ(bad_deltas, 0u);
}

TEST(WallSession, SilentClientStopsTheRunWithOneMessage) {
    WallRun r = small_run(Method::garuda);
    r.job.network.timeout_s = 1;
    InProcessOptions o;
    o.server.timeout_s = 1;  // far above a frame here (ms), also under the sanitizers
    o.clients.resize(4);
    o.clients[1].stall_at_frame = 2;
    const auto t0 = std::chrono::steady_clock::now();
    const SessionResult s = run_in_process(r.job, r.scene, r.frames, TileRenderFn{}, o);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(s.fault);
    EXPECT_NE(s.fault->find("rank 2 (tile at column 1, row 0)"), std::string::npos) << *s.fault;
    EXPECT_NE(s.fault->find("frame 2"), std::string::npos) << *s.fault;
    EXPECT_EQ(s.frames.size(), 2u);  // the frames before it are kept
    EXPECT_LT(seconds, 10.0);
}

TEST(WallSession, CorruptOrTruncatedObjectIsRejectedNotRendered) {
    for (const bool truncate : {false, true}) {
        const WallRun r = small_run(Method::garuda);
        InProcessOptions o;
        bool done = false;
        o.tamper = [&](int from, int to, Bytes& b) {
            if (done || from != 0 || to != 3 || b.size() < kHeaderBytes || b[6] != std::uint8_t(MsgType::object)) return;
            if (b[8] != 1) return;  // frame 1 (little-endian u32 at offset 8)
            done = true;
            if (truncate) b.resize(b.size() - 7);
            else b[kHeaderBytes + 12] ^= 0x01;
        };
        const SessionResult s = run_in_process(r.job, r.scene, r.frames, TileRenderFn{}, o);
        ASSERT_TRUE(s.fault) << "truncate " << truncate;
        EXPECT_NE(s.fault->find("rank 3 (tile at column 0, row 1)"), std::string::npos) << *s.fault;
        EXPECT_NE(s.fault->find(truncate ? "truncated" : "checksum"), std::string::npos) << *s.fault;
        EXPECT_NE(s.fault->find("nothing of it was rendered"), std::string::npos) << *s.fault;
        EXPECT_EQ(s.frames.size(), 1u);
    }
}
