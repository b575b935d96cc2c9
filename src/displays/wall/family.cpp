#include "displays/wall/family.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "displays/common/view_signals.h"
#include "displays/wall/city.h"
#include "displays/wall/mpi_transport.h"
#include "displays/wall/renderer.h"

namespace compdisp::wall {

namespace fs = std::filesystem;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double mean_of(const std::vector<double>& v) {
    return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

}  // namespace

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const auto k = std::size_t(std::ceil(p * double(v.size()))) ;
    return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
}

Family::Params Family::parse(const ConfigNode& root) { return parse_job(root); }
std::string Family::label(const Params& p) { return method_name(p.method); }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "wall";
        i.summary = "tiled display walls (Garuda): server-side culling of an object BVH against the tiles' frustum "
                    "quadtree, objects streamed to client caches, a swap barrier; in one process or under mpirun";
        i.input = "a scene the render core loads (glTF, OBJ, scene JSON, builtin:NAME); default: the description's "
                  "scene (the procedural city)";
        i.display = "wall description (JSON, \"type\": \"wall\"); default: 2x2 monitors with bezels";
        i.default_display = monitors_description();
        i.methods = {{"garuda", "server-side culling; each client is sent only the objects newly visible to it that it "
                                "does not hold, keeps them in an LRU cache under a byte budget and reports its "
                                "evictions (default)"},
                     {"garuda_no_cache", "the same culling with no client cache: every visible object every frame"},
                     {"replicate", "the whole scene to every client once, then only the camera and transform "
                                   "deltas (Equalizer / OpenSG clusters)"},
                     {"primitive_stream", "every visible triangle every frame in world space (Chromium's stream)"}};
        return i;
    }();
    return info;
}

void Family::set_method(Params& p, const std::string& method) { p.method = method_from_name(method, "", "-m/--method"); }

std::vector<Family::Params> Family::comparison(const Params& p) {
    return view::each_method(p, {Method::garuda, Method::garuda_no_cache, Method::replicate, Method::primitive_stream});
}

void Family::validate(const Params& p) {
    CD_ASSERT(!p.tiles.empty());
    const bool mpi = p.network.transport == "mpi" || (p.network.transport == "auto" && under_mpirun());
    if (p.network.transport == "mpi" && !under_mpirun())
        throw_user_error(p.source, "/network/transport",
                         fmt::format("a run started by mpirun (mpirun --allow-run-as-root --oversubscribe -np {} "
                                     "compdisp wall ...), or \"auto\" / \"in_process\"",
                                     p.tiles.size() + 1),
                         "mpi without mpirun (no OMPI_COMM_WORLD_SIZE in the environment)", "mpirun missing");
    if (mpi) {
        const char* size = std::getenv("OMPI_COMM_WORLD_SIZE");
        const int ranks = size ? std::atoi(size) : 0;
        if (ranks > 0 && ranks < int(p.tiles.size()) + 1)
            throw_user_error(p.source, "/tiles", fmt::format("at most {} tiles for mpirun -np {} (rank 0 is the server)",
                                                             ranks - 1, ranks),
                             fmt::format("{} tiles", p.tiles.size()), "more tiles than ranks");
    }
}

render::Scene load_wall_scene(const ContentRequest& request, const WallJob& p) {
    std::string name = p.scene.builtin;
    std::optional<fs::path> file;
    if (request.path) file = *request.path;
    else if (p.scene_file) file = fs::path(*p.scene_file);
    if (file && file->string().rfind("builtin:", 0) == 0) {
        name = file->string().substr(8);
        file.reset();
    }
    if (file) return render::load_scene(*file);
    if (name == "city") return city_scene(p.scene.objects, p.scene.triangles_per_object, p.scene.seed, p.scene.animated_fraction);
    const auto names = render::builtin_scene_names();
    if (std::find(names.begin(), names.end(), name) == names.end())
        throw_user_error(p.source, "/scene/builtin", "city, " + fmt::format("{}", fmt::join(names, ", ")), name,
                         "unknown built-in scene");
    return render::builtin_scene(name, 5.0);
}

Family::Content Family::load(const ContentRequest& request, const Params& p) {
    Content c;
    render::Scene scene = load_wall_scene(request, p);
    c.label = scene.name.empty() ? (request.path ? request.path->filename().string() : p.scene.builtin) : scene.name;
    // Bounds from the objects' boxes (no flattening of a large scene).
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (const Obb& b : object_boxes(scene, 0))
        for (const Vec3& q : b.corners()) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    if (scene.objects.empty()) lo = hi = Vec3::Zero();
    c.lo = lo, c.hi = hi;
    c.scene = std::make_shared<const render::Scene>(std::move(scene));
    c.gl = view::new_gl_context();
    return c;
}

Family::Signals Family::generate(const Content& content, const Params& p) {
    Signals s;
    s.method = p.method;
    s.scene = content.scene;
    s.gl = content.gl;
    s.frames = camera_frames(p, content.lo, content.hi);
    ServerOptions so;
    so.timeout_s = p.network.timeout_s;
    const bool mpi = p.network.transport == "mpi" || (p.network.transport == "auto" && under_mpirun());
    const auto t0 = std::chrono::steady_clock::now();
    if (mpi) {
        s.transport = "mpi";
        s.session = run_server(mpi_transport(), p, *content.scene, s.frames, so);
        if (s.session.fault) abort_mpi_at_exit();
    } else {
        s.transport = "in-process";
        GlTileRenderer gl(*content.gl);
        const TileRenderFn render = [&](const render::Scene& sc, const Mat4& vp, int w, int h) { return gl.render(sc, vp, w, h); };
        InProcessOptions o;
        o.server = so;
        s.session = run_in_process(p, *content.scene, s.frames, render, o);
    }
    s.session_ms = ms_since(t0);
    return s;
}

Image stitch(const WallJob& job, const Canvas& canvas, const std::vector<Image>& tiles, Image* mask) {
    Image out(canvas.width, canvas.height, 3);
    if (mask) *mask = Image(canvas.width, canvas.height, 1);
    const Vec3& e = job.eye;
    for (int y = 0; y < canvas.height; ++y)
        for (int x = 0; x < canvas.width; ++x) {
            const Vec3 p = canvas.screen.point_at((x + 0.5) / canvas.width, (y + 0.5) / canvas.height);
            const Vec3 d = p - e;
            double best = 1e300;
            int tile = -1, tx = 0, ty = 0;
            for (std::size_t i = 0; i < job.tiles.size(); ++i) {
                const Screen& s = job.tiles[i].screen;
                const double den = s.normal().dot(d);
                if (std::abs(den) < 1e-12) continue;
                const double t = s.normal().dot(s.pa - e) / den;
                if (t <= 0 || t >= best) continue;
                const Vec3 q = e + t * d - s.pc;
                const double u = q.dot(s.right()) / s.width(), v = -q.dot(s.up()) / s.height();
                if (u < 0 || u >= 1 || v < 0 || v >= 1) continue;
                best = t, tile = int(i);
                tx = std::min(job.tiles[i].width - 1, int(u * job.tiles[i].width));
                ty = std::min(job.tiles[i].height - 1, int(v * job.tiles[i].height));
            }
            if (tile < 0 || tiles[std::size_t(tile)].empty()) continue;
            for (int c = 0; c < 3; ++c) out.at(x, y, c) = tiles[std::size_t(tile)].at(tx, ty, c);
            if (mask) mask->at(x, y, 0) = 1.0f;
        }
    return out;
}

double masked_psnr(const Image& a, const Image& b, const Image& mask) {
    double se = 0, n = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            if (!(mask.at(x, y, 0) > 0)) continue;
            for (int c = 0; c < 3; ++c) {
                const double d = std::clamp(a.at(x, y, c), 0.0f, 1.0f) - std::clamp(b.at(x, y, c), 0.0f, 1.0f);
                se += d * d, n += 1;
            }
        }
    if (n == 0) return 0;
    return se > 0 ? std::min(100.0, 10 * std::log10(n / se)) : 100.0;
}

Family::Perceived Family::simulate(const Signals& s, const Params& p) {
    Perceived q;
    q.signals = &s;
    q.canvas = wall_canvas(p);
    GlTileRenderer gl(*s.gl);
    for (const FrameRecord& f : s.session.frames) {
        q.stitched.push_back(stitch(p, q.canvas, f.tiles, q.mask.empty() ? &q.mask : nullptr));
        const Mat4 vp = tile_view_projection(q.canvas.screen, p.eye, p.near_z, p.far_z,
                                             s.frames[std::size_t(f.index)].world_to_wall);
        render::Scene at_t = *s.scene;
        // The single view sees the animated objects where they are at this frame.
        for (auto& o : at_t.objects) {
            o.transform = o.transform_at(s.frames[std::size_t(f.index)].t);
            o.animation.clear();
        }
        q.reference.push_back(gl.render(at_t, vp, q.canvas.width, q.canvas.height));
    }
    if (q.mask.empty()) q.mask = Image(q.canvas.width, q.canvas.height, 1);
    return q;
}

Metrics Family::evaluate(const Perceived& q, const Content&, const Params& p, EvalMode) {
    Metrics m = Json::object();
    const Signals& s = *q.signals;
    const auto& frames = s.session.frames;
    m["frames_completed"] = frames.size();
    if (!q.stitched.empty()) {
        std::vector<double> psnr;
        for (std::size_t i = 0; i < q.stitched.size(); ++i) psnr.push_back(masked_psnr(q.stitched[i], q.reference[i], q.mask));
        m["psnr_db_min"] = *std::min_element(psnr.begin(), psnr.end());
        m["psnr_db_mean"] = mean_of(psnr);
    }
    m["seam_discontinuity_px"] = max_seam_discontinuity_px(p);
    std::vector<double> bytes, bytes_after, skew, cull, serialize, send, wait_ready, receive, render, wait_swap, per_client;
    double hits = 0, misses = 0, evictions = 0;
    for (const FrameRecord& f : frames) {
        bytes.push_back(double(f.server.bytes));
        if (f.index > 0) bytes_after.push_back(double(f.server.bytes));
        for (auto b : f.server.bytes_to) per_client.push_back(double(b));
        skew.push_back(f.swap_skew_ms);
        cull.push_back(f.server.cull_ms), serialize.push_back(f.server.serialize_ms), send.push_back(f.server.send_ms);
        wait_ready.push_back(f.server.wait_ready_ms);
        double rmax = 0, dmax = 0, wmax = 0;
        for (const auto& c : f.clients) {
            hits += double(c.hits), misses += double(c.misses), evictions += double(c.evictions);
            rmax = std::max(rmax, c.receive_ms), dmax = std::max(dmax, c.render_ms), wmax = std::max(wmax, c.wait_swap_ms);
        }
        receive.push_back(rmax), render.push_back(dmax), wait_swap.push_back(wmax);
    }
    if (!frames.empty()) {
        m["bytes_first_frame"] = bytes.front();
        m["bytes_per_frame_mean"] = mean_of(bytes);
        // The steady state of a path: every frame after the first (which fills the caches).
        if (!bytes_after.empty()) m["bytes_per_frame_after_first"] = mean_of(bytes_after);
        m["bytes_per_client_frame_mean"] = mean_of(per_client);
        m["cache_hits"] = hits, m["cache_misses"] = misses, m["cache_evictions"] = evictions;
        m["cache_hit_rate"] = hits + misses > 0 ? hits / (hits + misses) : 0.0;
        m["swap_skew_p50_ms"] = percentile(skew, 0.5);
        m["swap_skew_p99_ms"] = percentile(skew, 0.99);
        m["cull_ms_mean"] = mean_of(cull), m["serialize_ms_mean"] = mean_of(serialize), m["send_ms_mean"] = mean_of(send);
        m["wait_ready_ms_mean"] = mean_of(wait_ready);
        m["client_receive_ms_mean"] = mean_of(receive), m["client_render_ms_mean"] = mean_of(render);
        m["client_wait_swap_ms_mean"] = mean_of(wait_swap);
        m["frame_ms_mean"] = s.session_ms / double(frames.size());
    }
    return m;
}

std::vector<Figure> Family::write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files) {
    std::vector<Figure> figs;
    for (const FrameRecord& f : s.session.frames)
        for (std::size_t t = 0; t < f.tiles.size(); ++t) {
            if (f.tiles[t].empty()) continue;
            const Tile& tile = p.tiles[t];
            write_png(files.signal(fmt::format("frame_{:03d}/tile_c{}_r{}.png", f.index, tile.column, tile.row)),
                      view::encode_signal(f.tiles[t], 8));
        }
    write_text_file(files.signal("session.json"), details(s, p).dump(2) + "\n");
    if (q && !q->stitched.empty()) {
        for (std::size_t i = 0; i < q->stitched.size(); ++i) {
            const int index = s.session.frames[i].index;
            const fs::path wall = files.perceived(fmt::format("wall_frame_{:03d}.png", index));
            write_png(wall, view::preview(q->stitched[i]));
            const fs::path ref = files.perceived(fmt::format("single_view_frame_{:03d}.png", index));
            write_png(ref, view::preview(q->reference[i]));
            if (i + 1 == q->stitched.size()) {
                figs.push_back({files.relative(wall), fmt::format("the wall as the viewer sees it, frame {} ({})", index,
                                                                  method_name(s.method))});
                figs.push_back({files.relative(ref), fmt::format("a single view of the same camera, frame {}", index)});
            }
        }
    }
    return figs;
}

Json Family::details(const Signals& s, const Params& p) {
    Json d = Json::object();
    d["method"] = method_name(s.method);
    d["transport"] = s.transport;
    d["tiles"] = p.tiles.size();
    d["objects"] = s.scene->objects.size();
    d["triangles"] = s.scene->triangle_count();
    d["session_ms"] = s.session_ms;
    d["frames_completed"] = s.session.frames.size();
    d["frames_planned"] = s.frames.size();
    d["visible_pairs"] = s.session.visible_pairs;
    if (s.session.fault) d["fault"] = *s.session.fault;
    Json frames = Json::array();
    for (const FrameRecord& f : s.session.frames) {
        Json clients = Json::array();
        for (std::size_t c = 0; c < f.clients.size(); ++c) {
            const ClientFrameStats& x = f.clients[c];
            clients.push_back({{"rank", c + 1}, {"bytes", f.server.bytes_to[c]}, {"objects_sent", f.server.objects_sent[c]},
                               {"hits", x.hits}, {"misses", x.misses}, {"evictions", x.evictions},
                               {"cache_bytes", x.cache_bytes}, {"objects_held", x.objects_held}, {"drawn", x.drawn},
                               {"receive_ms", x.receive_ms}, {"decode_ms", x.decode_ms}, {"render_ms", x.render_ms},
                               {"wait_swap_ms", x.wait_swap_ms},
                               {"swap_after_release_ms", double(x.swap_ns - f.server.release_ns) * 1e-6}});
        }
        frames.push_back({{"frame", f.index}, {"bytes", f.server.bytes}, {"cull_ms", f.server.cull_ms},
                          {"serialize_ms", f.server.serialize_ms}, {"send_ms", f.server.send_ms},
                          {"wait_ready_ms", f.server.wait_ready_ms}, {"swap_skew_ms", f.swap_skew_ms}, {"clients", clients}});
    }
    d["frames"] = frames;
    return d;
}

void Family::report(const Params& p, const Content& content, const RunSummary& summary, ReportSection& section) {
    const MethodRun& own = run_of(summary, method_name(p.method));
    if (section.title() == "wall")
        section.set_title("Tiled wall: " + own.method + (p.name.empty() ? "" : " on " + p.name) + ", " + content.label);
    section.paragraph(fmt::format(
        "{} x {} tiles of {} x {} px ({} x {} m active, bezels {}/{}/{}/{} m left/right/top/bottom){}; eye at {} m; "
        "{} objects, {} triangles; camera path {} ({} frames). Bezel {}.",
        p.grid.columns, p.grid.rows, p.grid.tile_width, p.grid.tile_height, p.grid.width_m, p.grid.height_m,
        p.grid.bezel.left, p.grid.bezel.right, p.grid.bezel.top, p.grid.bezel.bottom,
        p.grid.curve_radius_m > 0 ? fmt::format(", curved (radius {} m)", p.grid.curve_radius_m) : std::string(),
        view::fmt_eye(p.eye), content.scene->objects.size(), content.scene->triangle_count(),
        p.path.keys.empty() ? p.path.builtin : "keyframes", p.path.frames,
        p.bezel_corrected ? "corrected (the image continues behind the mullions)" : "uncorrected (the images abut)"));
    section.paragraph("Bytes: every protocol message the server sent in a frame (objects, transform deltas, frame "
                      "messages); the first frame fills the caches, the frames after it are the steady state. PSNR: "
                      "the stitched wall against a single view of the whole canvas from the same eye, bezel pixels "
                      "masked. Swap skew: latest minus earliest client swap after the barrier's release.");
    Table table;
    table.header = {"method", "bytes, frame 0", "bytes/frame after", "bytes/client/frame", "hit rate", "evictions",
                    "PSNR min (dB)", "seam (px)", "skew p50 (ms)", "skew p99 (ms)", "frame (ms)"};
    for (const auto& r : summary.runs) {
        const Metrics& m = r.metrics;
        table.rows.push_back({r.method == method_name(p.method) && summary.comparison ? r.method + " (chosen)" : r.method,
                              view::metric_cell(m, "bytes_first_frame", 4), view::metric_cell(m, "bytes_per_frame_after_first", 4),
                              view::metric_cell(m, "bytes_per_client_frame_mean", 4), view::metric_cell(m, "cache_hit_rate", 3),
                              view::metric_cell(m, "cache_evictions", 4), view::metric_cell(m, "psnr_db_min", 4),
                              view::metric_cell(m, "seam_discontinuity_px", 3), view::metric_cell(m, "swap_skew_p50_ms", 3),
                              view::metric_cell(m, "swap_skew_p99_ms", 3), view::metric_cell(m, "frame_ms_mean", 4)});
    }
    section.table(std::move(table));
    Table stages;
    stages.header = {"method", "cull", "serialize", "send", "server waits ready", "client receive", "client render",
                     "client waits swap"};
    for (const auto& r : summary.runs) {
        const Metrics& m = r.metrics;
        stages.rows.push_back({r.method, view::metric_cell(m, "cull_ms_mean", 3), view::metric_cell(m, "serialize_ms_mean", 3),
                               view::metric_cell(m, "send_ms_mean", 3), view::metric_cell(m, "wait_ready_ms_mean", 3),
                               view::metric_cell(m, "client_receive_ms_mean", 3), view::metric_cell(m, "client_render_ms_mean", 3),
                               view::metric_cell(m, "client_wait_swap_ms_mean", 3)});
    }
    section.paragraph("Per-stage times (ms per frame, mean; client columns: the slowest client of each frame).");
    section.table(std::move(stages));
    // Plots from each run's per-frame numbers (details "frames").
    Plot bytes{"Bytes sent per frame", "frame", "bytes (all clients)", {}, false, true};
    for (const auto& r : summary.runs) {
        PlotSeries line{r.method, {}, {}};
        for (const auto& f : r.details["frames"]) {
            line.x.push_back(f["frame"].get<double>());
            line.y.push_back(f["bytes"].get<double>());
        }
        bytes.series.push_back(std::move(line));
    }
    section.plot(std::move(bytes));
    Plot stage_plot{"Where the time goes (" + own.method + ")", "frame", "ms", {}, false, false};
    for (const char* key : {"cull_ms", "serialize_ms", "send_ms", "wait_ready_ms"}) {
        PlotSeries line{std::string("server ") + key, {}, {}};
        for (const auto& f : own.details["frames"]) {
            line.x.push_back(f["frame"].get<double>());
            line.y.push_back(f[key].get<double>());
        }
        stage_plot.series.push_back(std::move(line));
    }
    for (const char* key : {"render_ms", "wait_swap_ms"}) {
        PlotSeries line{std::string("slowest client ") + key, {}, {}};
        for (const auto& f : own.details["frames"]) {
            double worst = 0;
            for (const auto& c : f["clients"]) worst = std::max(worst, c[key].get<double>());
            line.x.push_back(f["frame"].get<double>());
            line.y.push_back(worst);
        }
        stage_plot.series.push_back(std::move(line));
    }
    section.plot(std::move(stage_plot));
    if (!summary.comparison) section.figures(own.figures);
    else {
        std::vector<Figure> walls;
        for (const auto& r : summary.runs)
            if (!r.figures.empty()) walls.push_back({r.figures[0].file, "wall: " + r.method});
        if (!walls.empty()) section.figures(walls);
    }
    Json& data = section.data();
    data["setup"] = to_json(p);
    put_run_data(data, own, summary);
    // A fault: the frames before it are in the output; the run then fails with the message (runner.cpp).
    for (const auto& r : summary.runs)
        if (r.details.contains("fault")) {
            data["fault"] = {{"field", "wall"},
                             {"problem", fmt::format("{} ({}: {} of {} frames completed and kept)",
                                                     r.details["fault"].get<std::string>(), r.method,
                                                     r.details["frames_completed"].get<std::size_t>(),
                                                     r.details["frames_planned"].get<std::size_t>())}};
            break;
        }
}

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    const Config cfg = Config::parse(monitors_description(), "built-in monitors_2x2");
    DemoCase c;
    c.params = parse_job(cfg.root());
    if (quick) {
        c.params.grid.tile_width = 160, c.params.grid.tile_height = 100;
        c.params.path.frames = 3;
        c.params.tiles = layout_tiles(c.params);
    }
    c.title = "Tiled wall: " + c.params.name + " (in-process ranks, every method)";
    c.subdir = "wall/monitors_2x2";
    ContentRequest none;
    Content content;
    render::Scene scene = load_wall_scene(none, c.params);
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (const Obb& b : object_boxes(scene, 0))
        for (const Vec3& q : b.corners()) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    content.lo = lo, content.hi = hi;
    content.label = scene.name;
    content.scene = std::make_shared<const render::Scene>(std::move(scene));
    content.gl = view::new_gl_context();
    c.content = content;
    return {c};
}

}  // namespace compdisp::wall
