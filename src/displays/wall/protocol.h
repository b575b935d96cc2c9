// The wall's protocol: versioned binary messages with a checksum, the object
// format (mesh, material, texture, transform), and the small transport
// interface the server and the clients talk through (in one process with
// threads as ranks, or over MPI: mpi_transport.h).
//
// A message: "CDWL", version (u16), type (u8), 0 (u8), frame (u32), payload
// length (u64), FNV-1a 64 of the payload (u64), then the payload; little
// endian. decode_message refuses a wrong magic or version, a truncated
// message and a checksum mismatch with a ProtocolError naming which.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "render/scene.h"

namespace compdisp::wall {

using Bytes = std::vector<std::uint8_t>;

constexpr std::uint16_t kProtocolVersion = 1;
constexpr std::size_t kHeaderBytes = 4 + 2 + 1 + 1 + 4 + 8 + 8;

enum class MsgType : std::uint8_t {
    setup = 1,       // server -> client: the tile, the method, the cache budget, the light
    object = 2,      // server -> client: one object, kept in the client's cache
    transforms = 3,  // server -> client: new transforms of held animated objects (deltas)
    primitives = 4,  // server -> client: one object's world-space triangles, drawn this frame only
    frame = 5,       // server -> client: the camera, the changes of the visible set; render
    ready = 6,       // client -> server: rendered, ready to swap; the ids it evicted
    swap = 7,        // server -> clients: the frame is released (the swap barrier)
    result = 8,      // client -> server: its swap time, its stats and its tile image (for simulation)
    error = 9,       // client -> server: a message it refused, or a failure
    bye = 10,        // server -> client: the session is over
    finish = 11,     // server -> client (MPI): the process ends
};
const char* to_string(MsgType t);

class ProtocolError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

std::uint64_t fnv1a64(const std::uint8_t* data, std::size_t size);

class Writer {
public:
    template <class T>
    void put(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
        bytes.insert(bytes.end(), p, p + sizeof(T));
    }
    template <class T>
    void put_array(const T* v, std::size_t n) {
        const auto* p = reinterpret_cast<const std::uint8_t*>(v);
        bytes.insert(bytes.end(), p, p + n * sizeof(T));
    }
    void put_string(const std::string& s);
    void put_mat4(const render::Mat4& m);
    Bytes bytes;
};

class Reader {
public:
    Reader(const std::uint8_t* data, std::size_t size) : p_(data), end_(data + size) {}
    template <class T>
    T get() {
        T v;
        need(sizeof(T));
        std::memcpy(&v, p_, sizeof(T));
        p_ += sizeof(T);
        return v;
    }
    template <class T>
    void get_array(T* v, std::size_t n) {
        need(n * sizeof(T));
        if (n == 0) return;  // `v` of an empty vector may be null, and memcpy's arguments must not be
        std::memcpy(v, p_, n * sizeof(T));
        p_ += n * sizeof(T);
    }
    std::string get_string();
    render::Mat4 get_mat4();
    std::size_t left() const { return std::size_t(end_ - p_); }

private:
    void need(std::size_t n) const;
    const std::uint8_t* p_;
    const std::uint8_t* end_;
};

Bytes encode_message(MsgType type, std::uint32_t frame, const Bytes& payload);
struct Message {
    MsgType type = MsgType::bye;
    std::uint32_t frame = 0;
    Bytes payload;
};
// Throws ProtocolError: bad magic, another version, truncated, checksum mismatch.
Message decode_message(const Bytes& bytes);

// An object as it travels: self-contained (its mesh, material and texture).
struct WireObject {
    std::uint32_t id = 0;
    render::Mesh mesh;
    render::Vec3 base_color{1, 1, 1};
    std::optional<render::Texture> texture;
    render::Mat4 transform = render::Mat4::Identity();
};
void write_object(Writer& w, const WireObject& o);
WireObject read_object(Reader& r);
// Object `id` of `scene` with its transform at time t.
WireObject wire_object(const render::Scene& scene, std::uint32_t id, double t);
// The same object as world-space triangles (three vertices each, no index
// sharing, identity transform): what a primitive stream sends.
WireObject wire_primitives(const render::Scene& scene, std::uint32_t id, double t);

// Byte messages between ranks. Rank 0 is the server, ranks 1..N the tiles.
struct Envelope {
    int from = -1;
    Bytes bytes;
};
class Transport {
public:
    virtual ~Transport() = default;
    virtual int rank() const = 0;
    virtual int size() const = 0;
    // Throws TransportError when `to` does not take it within the timeout.
    virtual void send(int to, const Bytes& bytes, double timeout_s) = 0;
    // The next message from any rank, or nothing after timeout_s.
    virtual std::optional<Envelope> receive(double timeout_s) = 0;
};
class TransportError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Threads as ranks: one mailbox per rank. A tamper hook sees every message
// (from, to, bytes) before delivery (tests corrupt or truncate with it).
class InProcessHub {
public:
    explicit InProcessHub(int ranks);
    std::unique_ptr<Transport> endpoint(int rank);
    using Tamper = std::function<void(int from, int to, Bytes& bytes)>;
    void set_tamper(Tamper t) { tamper_ = std::move(t); }

private:
    friend class InProcessTransport;
    struct Box {
        std::mutex m;
        std::condition_variable cv;
        std::deque<Envelope> q;
    };
    std::vector<std::unique_ptr<Box>> boxes_;
    Tamper tamper_;
};

}  // namespace compdisp::wall
