#include "displays/wall/session.h"

#include <csignal>
#include <cstdlib>
#include <algorithm>
#include <chrono>
#include <exception>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::wall {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
std::int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

// How long a client waits for its server before it gives up (the server may be loading a large scene).
constexpr double kClientPatience_s = 600;

void put_vec3(Writer& w, const Vec3& v) {
    for (int c = 0; c < 3; ++c) w.put(v[c]);
}
Vec3 get_vec3(Reader& r) {
    Vec3 v;
    for (int c = 0; c < 3; ++c) v[c] = r.get<double>();
    return v;
}

std::string rank_name(const WallJob& job, int rank) {
    return fmt::format("rank {} ({})", rank, job.tiles[std::size_t(rank - 1)].name());
}

// The server's state of one session.
struct Server {
    Transport& net;
    const WallJob& job;
    const render::Scene& scene;
    const std::vector<FrameView>& frames;
    const ServerOptions& opt;
    Server(Transport& n, const WallJob& j, const render::Scene& sc, const std::vector<FrameView>& f, const ServerOptions& o)
        : net(n), job(j), scene(sc), frames(f), opt(o) {}
    int clients = 0;
    std::vector<std::uint32_t> static_ids, animated_ids;
    ObjectBvh bvh;                                     // over the static objects (ids via static_ids)
    std::vector<Bytes> wire;                           // serialized object messages, once per static object
    std::vector<std::vector<std::uint8_t>> held;       // [client][object]: the client holds it
    std::vector<std::unordered_map<std::uint32_t, Mat4>> sent_transform;  // [client]: animated objects' last transform sent
    std::vector<std::vector<std::uint32_t>> previous;  // [client]: last frame's visible set

    void send(int rank, MsgType type, std::uint32_t frame, const Bytes& payload, ServerFrameStats* s) {
        const Bytes m = encode_message(type, frame, payload);
        net.send(rank, m, opt.timeout_s);
        if (s) {
            s->bytes_to[std::size_t(rank - 1)] += m.size();
            s->bytes += m.size();
        }
    }

    VisibleSets cull(int f) {
        const FrameView& v = frames[std::size_t(f)];
        const FrustumTree tree = build_frustum_tree(job, v.world_to_wall);
        VisibleSets sets;
        if (opt.hierarchical_cull) {
            sets = cull_hierarchical(bvh, tree);
        } else {
            sets = cull_brute_force(bvh.boxes, tree.frusta);
        }
        for (auto& s : sets)
            for (auto& id : s) id = static_ids[id];
        // Animated objects move: their boxes at this frame's time, each against every tile.
        if (!animated_ids.empty()) {
            render::Scene moving;
            moving.meshes = scene.meshes;
            for (std::uint32_t id : animated_ids) moving.objects.push_back(scene.objects[id]);
            const VisibleSets a = cull_brute_force(object_boxes(moving, v.t), tree.frusta);
            for (std::size_t t = 0; t < sets.size(); ++t) {
                for (std::uint32_t k : a[t]) sets[t].push_back(animated_ids[k]);
                std::sort(sets[t].begin(), sets[t].end());
            }
        }
        // (Without animated objects the sets are sorted already: static_ids is increasing.)
        return sets;
    }

    Bytes object_message(std::uint32_t id, double t, std::uint32_t frame, bool primitives) {
        Writer w;
        if (primitives) {
            write_object(w, wire_primitives(scene, id, t));
            return w.bytes;
        }
        const bool animated = !scene.objects[id].animation.empty();
        if (!animated && !wire[id].empty()) return wire[id];
        write_object(w, wire_object(scene, id, t));
        if (!animated) wire[id] = w.bytes;
        (void)frame;
        return w.bytes;
    }

    void send_frame(int f, const VisibleSets& vis, ServerFrameStats& s) {
        const FrameView& v = frames[std::size_t(f)];
        const auto frame = std::uint32_t(f);
        for (int c = 0; c < clients; ++c) {
            const int rank = c + 1;
            const std::vector<std::uint32_t>& now = vis[std::size_t(c)];
            std::vector<std::uint32_t> to_send, deltas;
            if (job.method == Method::replicate) {
                if (f == 0)
                    for (std::uint32_t id = 0; id < scene.objects.size(); ++id) to_send.push_back(id);
                else
                    deltas = animated_ids;
            } else if (job.method == Method::primitive_stream) {
                to_send = now;
            } else {
                for (std::uint32_t id : now) {
                    if (!held[std::size_t(c)][id]) to_send.push_back(id);
                    else if (!scene.objects[id].animation.empty()) deltas.push_back(id);
                }
            }
            const bool primitives = job.method == Method::primitive_stream;
            for (std::uint32_t id : to_send) {
                const auto t0 = Clock::now();
                const Bytes payload = object_message(id, v.t, frame, primitives);
                s.serialize_ms += ms_since(t0);
                const auto t1 = Clock::now();
                send(rank, primitives ? MsgType::primitives : MsgType::object, frame, payload, &s);
                s.send_ms += ms_since(t1);
                if (!primitives) {
                    held[std::size_t(c)][id] = 1;
                    if (!scene.objects[id].animation.empty()) sent_transform[std::size_t(c)][id] = scene.objects[id].transform_at(v.t);
                }
            }
            s.objects_sent[std::size_t(c)] = to_send.size();
            // Transform deltas: only the animated objects the client holds whose transform changed.
            Writer d;
            std::uint32_t changed = 0;
            Writer body;
            for (std::uint32_t id : deltas) {
                const Mat4 m = scene.objects[id].transform_at(v.t);
                auto it = sent_transform[std::size_t(c)].find(id);
                if (it != sent_transform[std::size_t(c)].end() && it->second == m) continue;
                sent_transform[std::size_t(c)][id] = m;
                body.put(id);
                body.put_mat4(m);
                ++changed;
            }
            const auto t1 = Clock::now();
            if (changed > 0) {
                d.put(changed);
                d.bytes.insert(d.bytes.end(), body.bytes.begin(), body.bytes.end());
                send(rank, MsgType::transforms, frame, d.bytes, &s);
            }
            // The frame: time, camera, and the visible set as changes against the last frame.
            Writer w;
            w.put(v.t);
            w.put_mat4(v.world_to_wall);
            std::vector<std::uint32_t> entering, leaving;
            if (job.method == Method::garuda || job.method == Method::garuda_no_cache) {
                const auto& before = previous[std::size_t(c)];
                std::set_difference(now.begin(), now.end(), before.begin(), before.end(), std::back_inserter(entering));
                std::set_difference(before.begin(), before.end(), now.begin(), now.end(), std::back_inserter(leaving));
                previous[std::size_t(c)] = now;
            }
            w.put(std::uint32_t(entering.size()));
            w.put_array(entering.data(), entering.size());
            w.put(std::uint32_t(leaving.size()));
            w.put_array(leaving.data(), leaving.size());
            send(rank, MsgType::frame, frame, w.bytes, &s);
            s.send_ms += ms_since(t1);
        }
    }

    // Waits for one message of `type` for frame f from every client; calls on_message(rank, reader).
    // Returns the fault, if any.
    std::optional<std::string> gather(MsgType type, int f, const std::function<void(int, Reader&)>& on_message,
                                      double& waited_ms) {
        const auto t0 = Clock::now();
        std::vector<bool> pending(std::size_t(clients), true);
        int left = clients;
        const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(opt.timeout_s));
        while (left > 0) {
            const double remaining = std::chrono::duration<double>(deadline - Clock::now()).count();
            std::optional<Envelope> e = remaining > 0 ? net.receive(remaining) : std::nullopt;
            if (!e) {
                int r = 1;
                while (!pending[std::size_t(r - 1)]) ++r;
                waited_ms = ms_since(t0);
                return fmt::format("{} did not {} frame {} within {} s", rank_name(job, r),
                                   type == MsgType::ready ? "report ready for" : "return the swap of", f, opt.timeout_s);
            }
            if (e->from < 1 || e->from > clients) continue;
            Message m;
            try {
                m = decode_message(e->bytes);
            } catch (const ProtocolError& err) {
                return fmt::format("{}: frame {}: the server refused its message: {}", rank_name(job, e->from), f, err.what());
            }
            if (m.type == MsgType::error) {
                Reader r(m.payload.data(), m.payload.size());
                return fmt::format("{}: frame {}: {}", rank_name(job, e->from), m.frame, r.get_string());
            }
            if (m.type != type || int(m.frame) != f || !pending[std::size_t(e->from - 1)]) continue;
            Reader r(m.payload.data(), m.payload.size());
            on_message(e->from, r);
            pending[std::size_t(e->from - 1)] = false;
            --left;
        }
        waited_ms = ms_since(t0);
        return std::nullopt;
    }

    SessionResult run() {
        SessionResult result;
        clients = int(job.tiles.size());
        if (net.size() - 1 < clients)
            throw_user_error(job.source, "/tiles",
                             fmt::format("at most {} tiles for {} ranks (one is the server)", net.size() - 1, net.size()),
                             fmt::format("{} tiles", clients), "more tiles than ranks");
        const std::size_t n = scene.objects.size();
        for (std::uint32_t id = 0; id < n; ++id) (scene.objects[id].animation.empty() ? static_ids : animated_ids).push_back(id);
        {
            render::Scene still;
            still.meshes = scene.meshes;
            for (std::uint32_t id : static_ids) still.objects.push_back(scene.objects[id]);
            bvh = build_bvh(object_boxes(still, 0));
        }
        wire.assign(n, {});
        held.assign(std::size_t(clients), std::vector<std::uint8_t>(n, 0));
        sent_transform.assign(std::size_t(clients), {});
        previous.assign(std::size_t(clients), {});
        // Ranks beyond the tiles have nothing to show.
        for (int r = clients + 1; r < net.size(); ++r) send(r, MsgType::bye, 0, {}, nullptr);
        for (int c = 0; c < clients; ++c) {
            const Tile& t = job.tiles[std::size_t(c)];
            Writer w;
            w.put(std::uint32_t(c));
            w.put(std::int32_t(t.width));
            w.put(std::int32_t(t.height));
            put_vec3(w, t.content.pa), put_vec3(w, t.content.pb), put_vec3(w, t.content.pc);
            put_vec3(w, job.eye);
            w.put(job.near_z), w.put(job.far_z);
            w.put(std::uint8_t(job.method));
            w.put(std::uint64_t(job.method == Method::garuda_no_cache ? 0
                                : job.method == Method::garuda       ? job.network.cache_bytes
                                                                     : ~std::uint64_t(0)));
            put_vec3(w, scene.light.direction);
            w.put(scene.light.ambient), w.put(scene.light.intensity);
            put_vec3(w, scene.background);
            send(c + 1, MsgType::setup, 0, w.bytes, nullptr);
        }
        VisibleSets next;
        double next_cull_ms = 0;
        {
            const auto t0 = Clock::now();
            next = cull(0);
            next_cull_ms = ms_since(t0);
        }
        for (int f = 0; f < int(frames.size()); ++f) {
            FrameRecord rec;
            rec.index = f;
            ServerFrameStats& s = rec.server;
            s.bytes_to.assign(std::size_t(clients), 0);
            s.objects_sent.assign(std::size_t(clients), 0);
            s.cull_ms = next_cull_ms;
            const VisibleSets vis = std::move(next);
            for (const auto& v : vis) result.visible_pairs += v.size();
            send_frame(f, vis, s);
            // Pipelining: the next frame is culled while the clients render this one.
            if (f + 1 < int(frames.size())) {
                const auto t0 = Clock::now();
                next = cull(f + 1);
                next_cull_ms = ms_since(t0);
            }
            rec.clients.resize(std::size_t(clients));
            rec.tiles.resize(std::size_t(clients));
            auto fault = gather(MsgType::ready, f, [&](int rank, Reader& r) {
                const auto evicted = r.get<std::uint32_t>();
                for (std::uint32_t k = 0; k < evicted; ++k) {
                    const auto id = r.get<std::uint32_t>();
                    if (id < n) {
                        held[std::size_t(rank - 1)][id] = 0;
                        sent_transform[std::size_t(rank - 1)].erase(id);
                    }
                }
            }, s.wait_ready_ms);
            if (!fault) {
                s.release_ns = now_ns();
                for (int c = 0; c < clients; ++c) send(c + 1, MsgType::swap, std::uint32_t(f), {}, nullptr);
                fault = gather(MsgType::result, f, [&](int rank, Reader& r) {
                    ClientFrameStats& cs = rec.clients[std::size_t(rank - 1)];
                    r.get_array(&cs, 1);
                    const auto w = r.get<std::int32_t>(), h = r.get<std::int32_t>();
                    if (w > 0 && h > 0) {
                        Image img(w, h, 3);
                        r.get_array(img.data(), img.value_count());
                        result.result_bytes += img.value_count() * 4;
                        rec.tiles[std::size_t(rank - 1)] = std::move(img);
                    }
                }, s.wait_result_ms);
            }
            if (fault) {
                result.fault = *fault;
                break;
            }
            std::int64_t lo = rec.clients.front().swap_ns, hi = lo;
            for (const auto& c : rec.clients) lo = std::min(lo, c.swap_ns), hi = std::max(hi, c.swap_ns);
            rec.swap_skew_ms = double(hi - lo) * 1e-6;
            result.frames.push_back(std::move(rec));
        }
        // After a fault the lost rank will not take its bye: a short wait for each.
        const double bye_timeout = result.fault ? std::min(1.0, opt.timeout_s) : opt.timeout_s;
        for (int c = 0; c < clients; ++c) {
            try {
                net.send(c + 1, encode_message(MsgType::bye, 0, {}), bye_timeout);
            } catch (const TransportError&) {
                // A dead client cannot take its bye; the fault already says so.
            }
        }
        return result;
    }
};

struct CacheEntry {
    WireObject object;
    std::size_t bytes = 0;
    int last_used = -1;
};

struct Client {
    Transport& net;
    const TileRenderFn& render;
    const ClientOptions& opt;

    void fail(std::uint32_t frame, const std::string& what) {
        Writer w;
        w.put_string(what);
        try {
            net.send(0, encode_message(MsgType::error, frame, w.bytes), 5);
        } catch (const std::exception&) {
        }
    }

    std::optional<Message> next(std::uint32_t frame) {
        std::optional<Envelope> e = net.receive(kClientPatience_s);
        if (!e) {
            fail(frame, "the server sent nothing for " + std::to_string(int(kClientPatience_s)) + " s");
            return std::nullopt;
        }
        try {
            Message m = decode_message(e->bytes);
            // The server gave up after a fault (MPI): leave without MPI_Finalize, which would wait for the lost rank.
            if (m.type == MsgType::finish && m.payload.size() == 1 && m.payload[0] == 1) std::_Exit(0);
            return m;
        } catch (const ProtocolError& err) {
            fail(frame, std::string("refused a message from the server: ") + err.what() + "; nothing of it was rendered");
            return std::nullopt;
        }
    }

    bool run() {
        const int rank = net.rank();
        std::optional<Message> m = next(0);
        if (!m || m->type == MsgType::finish) return false;
        if (m->type == MsgType::bye) return true;
        if (m->type != MsgType::setup) {
            fail(0, std::string("expected the setup, got a ") + to_string(m->type) + " message");
            return false;
        }
        Reader sr(m->payload.data(), m->payload.size());
        (void)sr.get<std::uint32_t>();
        const int w = sr.get<std::int32_t>(), h = sr.get<std::int32_t>();
        Screen content;
        content.pa = get_vec3(sr), content.pb = get_vec3(sr), content.pc = get_vec3(sr);
        const Vec3 eye = get_vec3(sr);
        const double near_z = sr.get<double>(), far_z = sr.get<double>();
        const Method method = Method(sr.get<std::uint8_t>());
        const std::uint64_t budget = sr.get<std::uint64_t>();
        render::Light light;
        light.direction = get_vec3(sr);
        light.ambient = sr.get<double>(), light.intensity = sr.get<double>();
        const Vec3 background = get_vec3(sr);

        std::unordered_map<std::uint32_t, CacheEntry> cache;
        std::uint64_t cache_bytes = 0;
        std::unordered_set<std::uint32_t> visible;
        for (;;) {
            ClientFrameStats st;
            std::vector<std::uint32_t> arrived;
            std::vector<WireObject> immediate;
            std::optional<Clock::time_point> first;
            Mat4 world_to_wall = Mat4::Identity();
            std::uint32_t frame = 0;
            for (;;) {
                std::optional<Message> msg = next(frame);
                if (!msg) return false;
                if (!first) first = Clock::now();
                if (msg->type == MsgType::bye) return true;
                if (msg->type == MsgType::finish) return false;
                frame = msg->frame;
                const auto t0 = Clock::now();
                Reader r(msg->payload.data(), msg->payload.size());
                try {
                    if (msg->type == MsgType::object) {
                        WireObject o = read_object(r);
                        const std::uint32_t id = o.id;
                        if (auto it = cache.find(id); it != cache.end()) cache_bytes -= it->second.bytes;
                        cache[id] = {std::move(o), msg->payload.size(), int(frame)};
                        cache_bytes += msg->payload.size();
                        arrived.push_back(id);
                    } else if (msg->type == MsgType::primitives) {
                        immediate.push_back(read_object(r));
                    } else if (msg->type == MsgType::transforms) {
                        const auto count = r.get<std::uint32_t>();
                        for (std::uint32_t k = 0; k < count; ++k) {
                            const auto id = r.get<std::uint32_t>();
                            const Mat4 mat = r.get_mat4();
                            if (auto it = cache.find(id); it != cache.end()) it->second.object.transform = mat;
                        }
                    } else if (msg->type == MsgType::frame) {
                        (void)r.get<double>();
                        world_to_wall = r.get_mat4();
                        const auto ne = r.get<std::uint32_t>();
                        for (std::uint32_t k = 0; k < ne; ++k) visible.insert(r.get<std::uint32_t>());
                        const auto nl = r.get<std::uint32_t>();
                        for (std::uint32_t k = 0; k < nl; ++k) visible.erase(r.get<std::uint32_t>());
                        st.decode_ms += ms_since(t0);
                        break;
                    }
                } catch (const ProtocolError& err) {
                    fail(frame, std::string("refused a ") + to_string(msg->type) + " message: " + err.what() +
                                    "; nothing of it was rendered");
                    return false;
                }
                st.decode_ms += ms_since(t0);
            }
            st.receive_ms = ms_since(*first);
            if (int(frame) == opt.stall_at_frame) return true;  // a silent client (tests)
            if (int(frame) == opt.kill_at_frame) std::raise(SIGKILL);  // a dead client (tests)

            // What to draw: the visible set from the cache, everything held (replication), or the stream.
            std::vector<const WireObject*> draw;
            if (method == Method::primitive_stream) {
                for (const auto& o : immediate) draw.push_back(&o);
            } else if (method == Method::replicate) {
                for (auto& [id, e] : cache) draw.push_back(&e.object), e.last_used = int(frame);
            } else {
                for (std::uint32_t id : visible) {
                    auto it = cache.find(id);
                    if (it == cache.end()) {
                        fail(frame, fmt::format("object {} is visible but neither held nor sent (rank {})", id, rank));
                        return false;
                    }
                    it->second.last_used = int(frame);
                    draw.push_back(&it->second.object);
                }
                st.misses = arrived.size();
                st.hits = draw.size() >= arrived.size() ? draw.size() - arrived.size() : 0;
            }
            st.drawn = draw.size();
            std::sort(draw.begin(), draw.end(), [](const WireObject* a, const WireObject* b) { return a->id < b->id; });
            Image image;
            if (render) {
                render::Scene s;
                s.light = light;
                s.background = background;
                for (const WireObject* o : draw) {
                    s.meshes.push_back(o->mesh);
                    render::Material mat;
                    mat.base_color = o->base_color;
                    if (o->texture) {
                        mat.texture = int(s.textures.size());
                        s.textures.push_back(*o->texture);
                    }
                    s.materials.push_back(mat);
                    render::Object obj;
                    obj.mesh = int(s.meshes.size()) - 1;
                    obj.material = int(s.materials.size()) - 1;
                    obj.transform = o->transform;
                    s.objects.push_back(obj);
                }
                const auto t0 = Clock::now();
                try {
                    image = render(s, tile_view_projection(content, eye, near_z, far_z, world_to_wall), w, h);
                } catch (const std::exception& err) {
                    fail(frame, std::string("rendering failed: ") + err.what());
                    return false;
                }
                st.render_ms = ms_since(t0);
            }
            // LRU: evict the least recently used objects above the budget; the server hears of each.
            std::vector<std::uint32_t> evicted;
            if (cache_bytes > budget) {
                std::vector<std::pair<int, std::uint32_t>> order;
                for (const auto& [id, e] : cache) order.push_back({e.last_used, id});
                std::sort(order.begin(), order.end());
                for (const auto& [used, id] : order) {
                    if (cache_bytes <= budget) break;
                    cache_bytes -= cache[id].bytes;
                    cache.erase(id);
                    evicted.push_back(id);
                }
            }
            st.evictions = evicted.size();
            st.cache_bytes = cache_bytes;
            st.objects_held = cache.size();
            Writer ready;
            ready.put(std::uint32_t(evicted.size()));
            ready.put_array(evicted.data(), evicted.size());
            const auto t_ready = Clock::now();
            try {
                net.send(0, encode_message(MsgType::ready, frame, ready.bytes), kClientPatience_s);
            } catch (const TransportError&) {
                return false;
            }
            // The swap barrier: swap when the server releases the frame.
            for (;;) {
                std::optional<Message> msg = next(frame);
                if (!msg) return false;
                if (msg->type == MsgType::bye) return true;
                if (msg->type == MsgType::finish) return false;
                if (msg->type == MsgType::swap && msg->frame == frame) break;
            }
            st.swap_ns = now_ns();
            st.wait_swap_ms = ms_since(t_ready);
            Writer res;
            res.put(st);
            const bool with_image = opt.send_image && !image.empty();
            res.put(std::int32_t(with_image ? image.width() : 0));
            res.put(std::int32_t(with_image ? image.height() : 0));
            if (with_image) res.put_array(image.data(), image.value_count());
            try {
                net.send(0, encode_message(MsgType::result, frame, res.bytes), kClientPatience_s);
            } catch (const TransportError&) {
                return false;
            }
        }
    }
};

// Render jobs from the client threads, run on the thread whose GL context is current.
class RenderQueue {
public:
    Image submit(const render::Scene& s, const Mat4& vp, int w, int h) {
        Job job{&s, vp, w, h, Image(), false, nullptr};
        std::unique_lock<std::mutex> lock(m_);
        if (closed_) throw TransportError("the renderer has stopped");
        q_.push_back(&job);
        cv_.notify_all();
        cv_.wait(lock, [&] { return job.done; });
        if (job.error) std::rethrow_exception(job.error);
        return std::move(job.out);
    }
    void serve(const TileRenderFn& fn) {
        for (;;) {
            std::unique_lock<std::mutex> lock(m_);
            cv_.wait(lock, [&] { return !q_.empty() || closed_; });
            if (q_.empty()) return;
            Job* job = q_.front();
            q_.pop_front();
            lock.unlock();
            try {
                job->out = fn(*job->scene, job->vp, job->w, job->h);
            } catch (...) {
                job->error = std::current_exception();
            }
            lock.lock();
            job->done = true;
            cv_.notify_all();
        }
    }
    void close() {
        std::lock_guard<std::mutex> lock(m_);
        closed_ = true;
        cv_.notify_all();
    }

private:
    struct Job {
        const render::Scene* scene;
        Mat4 vp;
        int w, h;
        Image out;
        bool done = false;
        std::exception_ptr error;
    };
    std::mutex m_;
    std::condition_variable cv_;
    std::deque<Job*> q_;
    bool closed_ = false;
};

}  // namespace

SessionResult run_server(Transport& net, const WallJob& job, const render::Scene& scene,
                         const std::vector<FrameView>& frames, const ServerOptions& opt) {
    Server s(net, job, scene, frames, opt);
    return s.run();
}

bool run_client(Transport& net, const TileRenderFn& render, const ClientOptions& opt) {
    Client c{net, render, opt};
    try {
        return c.run();
    } catch (const std::exception& e) {
        c.fail(0, std::string("failed: ") + e.what());
        return false;
    }
}

SessionResult run_in_process(const WallJob& job, const render::Scene& scene, const std::vector<FrameView>& frames,
                             const TileRenderFn& render, const InProcessOptions& opt) {
    const int clients = int(job.tiles.size());
    const int ranks = job.network.ranks > 0 ? job.network.ranks : clients + 1;
    InProcessHub hub(ranks);
    if (opt.tamper) hub.set_tamper(opt.tamper);
    RenderQueue queue;
    SessionResult result;
    std::exception_ptr server_error;
    std::vector<std::unique_ptr<Transport>> ends;
    for (int r = 0; r < ranks; ++r) ends.push_back(hub.endpoint(r));
    std::thread server([&] {
        try {
            result = run_server(*ends[0], job, scene, frames, opt.server);
        } catch (...) {
            server_error = std::current_exception();
            for (int r = 1; r < ranks; ++r) ends[0]->send(r, encode_message(MsgType::bye, 0, {}), 1);
        }
        queue.close();
    });
    const TileRenderFn submit = [&](const render::Scene& s, const Mat4& vp, int w, int h) { return queue.submit(s, vp, w, h); };
    std::vector<std::thread> threads;
    for (int r = 1; r < ranks; ++r) {
        const ClientOptions co = std::size_t(r - 1) < opt.clients.size() ? opt.clients[std::size_t(r - 1)] : ClientOptions{};
        threads.emplace_back([&, r, co] { run_client(*ends[std::size_t(r)], render ? submit : TileRenderFn{}, co); });
    }
    queue.serve(render ? render : TileRenderFn([](const render::Scene&, const Mat4&, int, int) { return Image(); }));
    server.join();
    for (auto& t : threads) t.join();
    if (server_error) std::rethrow_exception(server_error);
    return result;
}

}  // namespace compdisp::wall
