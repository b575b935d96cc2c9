// The UDP head-packet decoder: any datagram either decodes or names its error;
// a decoded packet encodes back to one that decodes to the same sample.
#include <cstdio>
#include <cstdlib>

#include "render/udp_track.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace compdisp::render;
    PacketError error = PacketError::none;
    const auto packet = decode_head_packet(data, size, &error);
    if (!packet) {
        (void)packet_error_name(error);
        return 0;
    }
    const auto bytes = encode_head_packet(*packet);
    const auto again = decode_head_packet(bytes.data(), bytes.size());
    if (!again || again->sequence != packet->sequence || again->timestamp_us != packet->timestamp_us ||
        again->eye != packet->eye || again->orientation != packet->orientation) {
        std::fprintf(stderr, "fuzz_head_packet: encode(decode(x)) does not decode to the same packet\n");
        std::abort();
    }
    return 0;
}
