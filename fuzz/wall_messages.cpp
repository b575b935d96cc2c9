// The wall's messages as a tile receives them (src/displays/wall/protocol.h).
// The first byte picks what the rest is: a whole message (decode_message:
// magic, version, length, checksum), or an object payload past the checksum
// (read_object: vertex and index counts against the payload, indices within
// the vertices, the texture's size), as a sender with a bug but a correct
// checksum would deliver it. A ProtocolError is the reader refusing; any
// other exception, or an object that breaks its invariants, is a crash.
#include <cstdlib>

#include "displays/wall/protocol.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace compdisp::wall;
    if (size < 1) return 0;
    try {
        if (data[0] % 2 == 0) {
            const Message m = decode_message(Bytes(data + 1, data + size));
            if (m.type == MsgType::object) {
                Reader r(m.payload.data(), m.payload.size());
                (void)read_object(r);
            }
        } else {
            Reader r(data + 1, size - 1);
            const WireObject o = read_object(r);
            const std::size_t nv = o.mesh.positions.size();
            if (o.mesh.normals.size() != nv || o.mesh.uvs.size() != nv) std::abort();
            for (std::uint32_t k : o.mesh.indices)
                if (k >= nv) std::abort();
            if (o.texture && (o.texture->width <= 0 || o.texture->height <= 0 ||
                              o.texture->srgb8.size() != std::size_t(o.texture->width) * std::size_t(o.texture->height) * 4))
                std::abort();
        }
    } catch (const ProtocolError&) {
    }
    return 0;
}
