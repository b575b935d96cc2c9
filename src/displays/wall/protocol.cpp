#include "displays/wall/protocol.h"

#include <chrono>

#include <fmt/format.h>

namespace compdisp::wall {

const char* to_string(MsgType t) {
    switch (t) {
        case MsgType::setup: return "setup";
        case MsgType::object: return "object";
        case MsgType::transforms: return "transforms";
        case MsgType::primitives: return "primitives";
        case MsgType::frame: return "frame";
        case MsgType::ready: return "ready";
        case MsgType::swap: return "swap";
        case MsgType::result: return "result";
        case MsgType::error: return "error";
        case MsgType::bye: return "bye";
        case MsgType::finish: return "finish";
    }
    return "unknown";
}

std::uint64_t fnv1a64(const std::uint8_t* data, std::size_t size) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (std::size_t i = 0; i < size; ++i) h = (h ^ data[i]) * 0x100000001b3ull;
    return h;
}

void Writer::put_string(const std::string& s) {
    put(std::uint32_t(s.size()));
    put_array(s.data(), s.size());
}

void Writer::put_mat4(const render::Mat4& m) { put_array(m.data(), 16); }

void Reader::need(std::size_t n) const {
    if (std::size_t(end_ - p_) < n)
        throw ProtocolError(fmt::format("payload too short: {} bytes wanted, {} left", n, std::size_t(end_ - p_)));
}

std::string Reader::get_string() {
    const auto n = get<std::uint32_t>();
    std::string s(n, '\0');
    get_array(s.data(), n);
    return s;
}

render::Mat4 Reader::get_mat4() {
    render::Mat4 m;
    get_array(m.data(), 16);
    return m;
}

Bytes encode_message(MsgType type, std::uint32_t frame, const Bytes& payload) {
    Writer w;
    w.put_array("CDWL", 4);
    w.put(kProtocolVersion);
    w.put(std::uint8_t(type));
    w.put(std::uint8_t(0));
    w.put(frame);
    w.put(std::uint64_t(payload.size()));
    w.put(fnv1a64(payload.data(), payload.size()));
    w.bytes.insert(w.bytes.end(), payload.begin(), payload.end());
    return std::move(w.bytes);
}

Message decode_message(const Bytes& bytes) {
    if (bytes.size() < kHeaderBytes)
        throw ProtocolError(fmt::format("truncated message: {} bytes, shorter than the {}-byte header", bytes.size(),
                                        kHeaderBytes));
    if (std::memcmp(bytes.data(), "CDWL", 4) != 0) throw ProtocolError("not a wall message (bad magic)");
    Reader r(bytes.data() + 4, bytes.size() - 4);
    const auto version = r.get<std::uint16_t>();
    if (version != kProtocolVersion)
        throw ProtocolError(fmt::format("protocol version {} (this build speaks {})", version, kProtocolVersion));
    Message m;
    m.type = MsgType(r.get<std::uint8_t>());
    (void)r.get<std::uint8_t>();
    m.frame = r.get<std::uint32_t>();
    const auto length = r.get<std::uint64_t>();
    const auto checksum = r.get<std::uint64_t>();
    if (bytes.size() - kHeaderBytes != length)
        throw ProtocolError(fmt::format("truncated {} message: the header says {} payload bytes, {} arrived",
                                        to_string(m.type), length, bytes.size() - kHeaderBytes));
    const std::uint64_t sum = fnv1a64(bytes.data() + kHeaderBytes, length);
    if (sum != checksum)
        throw ProtocolError(fmt::format("{} message failed its checksum (FNV-1a 64 {:016x}, the header says {:016x})",
                                        to_string(m.type), sum, checksum));
    m.payload.assign(bytes.begin() + std::ptrdiff_t(kHeaderBytes), bytes.end());
    return m;
}

void write_object(Writer& w, const WireObject& o) {
    w.put(o.id);
    const auto& m = o.mesh;
    w.put(std::uint32_t(m.positions.size()));
    w.put(std::uint32_t(m.indices.size()));
    w.put(std::uint8_t(m.uvs.size() == m.positions.size()));
    std::vector<float> f;
    f.reserve(m.positions.size() * 8);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
        for (int c = 0; c < 3; ++c) f.push_back(float(m.positions[i][c]));
        for (int c = 0; c < 3; ++c) f.push_back(float(m.normals[i][c]));
        if (m.uvs.size() == m.positions.size())
            for (int c = 0; c < 2; ++c) f.push_back(float(m.uvs[i][c]));
    }
    w.put_array(f.data(), f.size());
    w.put_array(m.indices.data(), m.indices.size());
    for (int c = 0; c < 3; ++c) w.put(float(o.base_color[c]));
    w.put(std::uint8_t(o.texture.has_value()));
    if (o.texture) {
        w.put(std::uint32_t(o.texture->width));
        w.put(std::uint32_t(o.texture->height));
        w.put_array(o.texture->srgb8.data(), o.texture->srgb8.size());
    }
    w.put_mat4(o.transform);
}

WireObject read_object(Reader& r) {
    WireObject o;
    o.id = r.get<std::uint32_t>();
    const auto nv = r.get<std::uint32_t>(), ni = r.get<std::uint32_t>();
    const bool uvs = r.get<std::uint8_t>() != 0;
    const std::size_t per = uvs ? 8 : 6;
    if (std::size_t(nv) * per * 4 + std::size_t(ni) * 4 > r.left())
        throw ProtocolError(fmt::format("object {}: {} vertices and {} indices do not fit the payload", o.id, nv, ni));
    std::vector<float> f(std::size_t(nv) * per);
    r.get_array(f.data(), f.size());
    o.mesh.positions.resize(nv), o.mesh.normals.resize(nv);
    o.mesh.uvs.assign(nv, render::Vec2(0, 0));
    for (std::size_t i = 0; i < nv; ++i) {
        const float* v = &f[i * per];
        o.mesh.positions[i] = {v[0], v[1], v[2]};
        o.mesh.normals[i] = {v[3], v[4], v[5]};
        if (uvs) o.mesh.uvs[i] = {v[6], v[7]};
    }
    o.mesh.indices.resize(ni);
    r.get_array(o.mesh.indices.data(), ni);
    for (std::uint32_t k : o.mesh.indices)
        if (k >= nv) throw ProtocolError(fmt::format("object {}: index {} past its {} vertices", o.id, k, nv));
    for (int c = 0; c < 3; ++c) o.base_color[c] = r.get<float>();
    if (r.get<std::uint8_t>()) {
        render::Texture t;
        // Read as unsigned and checked before the cast: 2^31 and more would be
        // negative ints, and their 64-bit product could wrap to a small size.
        const std::uint32_t w = r.get<std::uint32_t>(), h = r.get<std::uint32_t>();
        if (w == 0 || h == 0 || w > 65536 || h > 65536 || std::size_t(w) * std::size_t(h) * 4 > r.left())
            throw ProtocolError(fmt::format("object {}: a {}x{} texture does not fit the payload", o.id, w, h));
        t.width = int(w);
        t.height = int(h);
        t.srgb8.resize(std::size_t(t.width) * std::size_t(t.height) * 4);
        r.get_array(t.srgb8.data(), t.srgb8.size());
        o.texture = std::move(t);
    }
    o.transform = r.get_mat4();
    return o;
}

WireObject wire_object(const render::Scene& scene, std::uint32_t id, double t) {
    const render::Object& obj = scene.objects[id];
    WireObject o;
    o.id = id;
    o.mesh = scene.meshes[std::size_t(obj.mesh)];
    const render::Material& mat = scene.materials[std::size_t(obj.material)];
    o.base_color = mat.base_color;
    if (mat.texture >= 0) o.texture = scene.textures[std::size_t(mat.texture)];
    o.transform = obj.transform_at(t);
    return o;
}

WireObject wire_primitives(const render::Scene& scene, std::uint32_t id, double t) {
    WireObject o = wire_object(scene, id, t);
    const render::Mesh& src = scene.meshes[std::size_t(scene.objects[id].mesh)];
    const render::Mat4 m = o.transform;
    const render::Mat3 nm = m.block<3, 3>(0, 0).inverse().transpose();
    render::Mesh soup;
    for (std::uint32_t k : src.indices) {
        soup.positions.push_back((m * src.positions[k].homogeneous()).hnormalized());
        soup.normals.push_back((nm * src.normals[k]).normalized());
        soup.uvs.push_back(k < src.uvs.size() ? src.uvs[k] : render::Vec2(0, 0));
        soup.indices.push_back(std::uint32_t(soup.indices.size()));
    }
    o.mesh = std::move(soup);
    o.transform = render::Mat4::Identity();
    return o;
}

class InProcessTransport final : public Transport {
public:
    InProcessTransport(InProcessHub& hub, int rank) : hub_(hub), rank_(rank) {}
    int rank() const override { return rank_; }
    int size() const override { return int(hub_.boxes_.size()); }
    void send(int to, const Bytes& bytes, double) override {
        Envelope e{rank_, bytes};
        if (hub_.tamper_) hub_.tamper_(rank_, to, e.bytes);
        auto& box = *hub_.boxes_.at(std::size_t(to));
        {
            std::lock_guard<std::mutex> lock(box.m);
            box.q.push_back(std::move(e));
        }
        box.cv.notify_one();
    }
    std::optional<Envelope> receive(double timeout_s) override {
        auto& box = *hub_.boxes_[std::size_t(rank_)];
        std::unique_lock<std::mutex> lock(box.m);
        if (!box.cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return !box.q.empty(); }))
            return std::nullopt;
        Envelope e = std::move(box.q.front());
        box.q.pop_front();
        return e;
    }

private:
    InProcessHub& hub_;
    int rank_;
};

InProcessHub::InProcessHub(int ranks) {
    for (int i = 0; i < ranks; ++i) boxes_.push_back(std::make_unique<Box>());
}

std::unique_ptr<Transport> InProcessHub::endpoint(int rank) { return std::make_unique<InProcessTransport>(*this, rank); }

}  // namespace compdisp::wall
