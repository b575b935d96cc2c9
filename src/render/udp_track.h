// A tracked-head stream over UDP (loopback in the lab and in tests): one
// datagram per tracker sample in the little-endian packet format of
// docs/formats.md ("Head-tracking packets"), a receiver that decodes them on
// its own thread into a HeadTrack in the stream's time base (malformed packets
// are dropped and counted), and a sender that replays a track file.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "render/head_track.h"

namespace compdisp::render {

// Packet layout, all little-endian:
//   0  u32 magic 0x54484443 ("CDHT" in byte order)
//   4  u16 version (1)
//   6  u16 flags (bit 0: orientation follows; other bits must be 0)
//   8  u32 sequence number (increments by 1 per sample, wraps)
//  12  u32 reserved (0)
//  16  i64 timestamp, microseconds, the sender's clock
//  24  f64 eye x, y, z (metres, display coordinates)
//  48  f64 orientation quaternion w, x, y, z (only with flag bit 0; unit length)
// 48 bytes without orientation, 80 with.
inline constexpr std::uint32_t kHeadPacketMagic = 0x54484443u;
inline constexpr std::uint16_t kHeadPacketVersion = 1;
inline constexpr std::size_t kHeadPacketSize = 48, kHeadPacketSizeWithOrientation = 80;

struct HeadPacket {
    std::uint32_t sequence = 0;
    std::int64_t timestamp_us = 0;
    Vec3 eye{0, 0, 0};
    std::optional<std::array<double, 4>> orientation;  // w, x, y, z
};

std::vector<std::uint8_t> encode_head_packet(const HeadPacket& p);

enum class PacketError { none, size, magic, version, flags, non_finite, orientation_not_unit };
std::string packet_error_name(PacketError e);
// Decodes one datagram; `error` says why it was refused (the result is then empty).
std::optional<HeadPacket> decode_head_packet(const std::uint8_t* data, std::size_t size, PacketError* error = nullptr);

// "udp://HOST:PORT" with an IPv4 address or "localhost" and a port in 1..65535.
// A bad URL is a UserError on `field` (the CLI flag or JSON path it came from).
struct UdpEndpoint {
    std::string host;       // dotted IPv4
    std::uint16_t port = 0;
    std::string url() const;
};
UdpEndpoint parse_udp_url(const std::string& url, const std::string& field = "--track");
bool is_udp_url(const std::string& text);

struct ReceiverCounts {
    std::uint64_t datagrams = 0;     // everything that arrived
    std::uint64_t accepted = 0;      // decoded and appended to the track
    std::uint64_t malformed = 0;     // refused by decode_head_packet
    std::uint64_t out_of_order = 0;  // a timestamp not after the newest accepted one (late or duplicate)
    std::uint64_t lost = 0;          // sequence numbers skipped between accepted packets
    std::array<std::uint64_t, 7> by_error{};  // malformed, per PacketError
};

// Receives head packets on a UDP port from its own thread (a non-blocking
// socket polled every few milliseconds). Thread-safe to read while it runs.
class UdpHeadReceiver {
public:
    // Binds HOST:PORT (port 0 picks a free one, see port()); throws UserError on
    // `field` when the address cannot be bound.
    explicit UdpHeadReceiver(const UdpEndpoint& endpoint, const std::string& field = "--track");
    ~UdpHeadReceiver();
    UdpHeadReceiver(const UdpHeadReceiver&) = delete;
    UdpHeadReceiver& operator=(const UdpHeadReceiver&) = delete;

    std::uint16_t port() const { return port_; }
    std::string url() const;

    // The accepted samples so far (stream time: timestamp_us / 1e6 s).
    HeadTrack track() const;
    std::vector<HeadPacket> packets() const;
    ReceiverCounts counts() const;
    // Warnings for refused packets, one line per kind with its count, e.g.
    // "udp://127.0.0.1:5005: 3 malformed packets (bad magic) dropped".
    std::vector<std::string> warnings() const;

    // Blocks until `samples` packets were accepted, or `timeout_s` passed since
    // the call, or `idle_s` passed without a packet once the first arrived.
    // Returns the number accepted.
    std::size_t wait_for(std::size_t samples, double timeout_s, double idle_s = 1e9) const;

    // Seconds since the last datagram arrived (0 before the first).
    double idle_seconds() const;

    // The stream clock now: the local clock minus the smallest (arrival − timestamp)
    // seen, i.e. the sender's clock assuming the fastest packet had no delay.
    // Predict with track().predict(stream_now(), latency). Empty before the first packet.
    std::optional<double> stream_now() const;

private:
    void loop();
    int socket_ = -1;
    std::uint16_t port_ = 0;
    std::string host_;
    std::atomic<bool> stop_{false};
    mutable std::mutex mutex_;
    std::vector<HeadSample> samples_;
    std::vector<HeadPacket> packets_;
    ReceiverCounts counts_;
    std::optional<double> min_offset_;  // arrival (local s) − timestamp (stream s)
    double last_arrival_ = 0;
    std::thread thread_;
};

// Sends head packets to HOST:PORT.
class UdpHeadSender {
public:
    explicit UdpHeadSender(const UdpEndpoint& endpoint, const std::string& field = "--port");
    ~UdpHeadSender();
    UdpHeadSender(const UdpHeadSender&) = delete;
    UdpHeadSender& operator=(const UdpHeadSender&) = delete;
    void send(const HeadPacket& p);
    void send_raw(const std::uint8_t* data, std::size_t size);  // any bytes (tests of malformed packets)

private:
    int socket_ = -1;
    std::string url_;
};

// Replays a track: sample i is sent at start + (t_i − t_0) / speed (steady
// clock) with timestamp t_i (µs) and sequence first_sequence + i; `loops`
// repeats it (times continue, so the stream stays increasing). Returns packets sent.
std::size_t replay_track(UdpHeadSender& sender, const HeadTrack& track, double speed = 1.0, int loops = 1,
                         std::uint32_t first_sequence = 0);

// Records a stream into a HeadTrack for a run that renders frames along it:
// listens on `url` until `samples` packets were accepted (0: no limit) or the
// stream spans `duration_s` of its own time (0: no limit), or it goes quiet for
// `idle_s` after the first packet. No packet within `timeout_s` is a UserError
// on `field`. The receiver's warnings (malformed packets) go to `warnings`.
struct StreamRecording {
    int samples = 0;
    double duration_s = 0;
    double timeout_s = 10;
    double idle_s = 2;
};
HeadTrack record_head_stream(const std::string& url, const StreamRecording& rec, const std::string& field = "--track",
                             std::vector<std::string>* warnings = nullptr);

}  // namespace compdisp::render
