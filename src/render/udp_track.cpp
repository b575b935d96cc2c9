#include "render/udp_track.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::render {

static_assert(std::endian::native == std::endian::little, "the head packet codec assumes a little-endian host");

namespace {

template <class T>
void put(std::vector<std::uint8_t>& out, std::size_t at, T v) {
    std::memcpy(out.data() + at, &v, sizeof v);
}
template <class T>
T get(const std::uint8_t* data, std::size_t at) {
    T v;
    std::memcpy(&v, data + at, sizeof v);
    return v;
}

double steady_seconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

constexpr std::uint16_t kFlagOrientation = 1;
constexpr const char* kUrlRule = "udp://HOST:PORT (HOST an IPv4 address or localhost, PORT 1..65535)";

sockaddr_in to_sockaddr(const UdpEndpoint& e) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(e.port);
    inet_pton(AF_INET, e.host.c_str(), &a.sin_addr);
    return a;
}

}  // namespace

std::vector<std::uint8_t> encode_head_packet(const HeadPacket& p) {
    std::vector<std::uint8_t> out(p.orientation ? kHeadPacketSizeWithOrientation : kHeadPacketSize, 0);
    put(out, 0, kHeadPacketMagic);
    put(out, 4, kHeadPacketVersion);
    put(out, 6, static_cast<std::uint16_t>(p.orientation ? kFlagOrientation : 0));
    put(out, 8, p.sequence);
    put(out, 12, std::uint32_t{0});
    put(out, 16, p.timestamp_us);
    for (int i = 0; i < 3; ++i) put(out, 24 + 8 * std::size_t(i), p.eye[i]);
    if (p.orientation)
        for (std::size_t i = 0; i < 4; ++i) put(out, 48 + 8 * i, (*p.orientation)[i]);
    return out;
}

std::string packet_error_name(PacketError e) {
    switch (e) {
        case PacketError::none: return "none";
        case PacketError::size: return "wrong size";
        case PacketError::magic: return "bad magic";
        case PacketError::version: return "unsupported version";
        case PacketError::flags: return "unknown flags or size not matching them";
        case PacketError::non_finite: return "non-finite values";
        case PacketError::orientation_not_unit: return "orientation not a unit quaternion";
    }
    return "unknown";
}

std::optional<HeadPacket> decode_head_packet(const std::uint8_t* data, std::size_t size, PacketError* error) {
    auto refuse = [&](PacketError e) {
        if (error) *error = e;
        return std::optional<HeadPacket>();
    };
    if (error) *error = PacketError::none;
    if (size != kHeadPacketSize && size != kHeadPacketSizeWithOrientation) return refuse(PacketError::size);
    if (get<std::uint32_t>(data, 0) != kHeadPacketMagic) return refuse(PacketError::magic);
    if (get<std::uint16_t>(data, 4) != kHeadPacketVersion) return refuse(PacketError::version);
    const auto flags = get<std::uint16_t>(data, 6);
    const bool oriented = flags & kFlagOrientation;
    if ((flags & ~kFlagOrientation) != 0 || oriented != (size == kHeadPacketSizeWithOrientation))
        return refuse(PacketError::flags);
    HeadPacket p;
    p.sequence = get<std::uint32_t>(data, 8);
    p.timestamp_us = get<std::int64_t>(data, 16);
    for (int i = 0; i < 3; ++i) p.eye[i] = get<double>(data, 24 + 8 * std::size_t(i));
    if (!p.eye.allFinite()) return refuse(PacketError::non_finite);
    if (oriented) {
        std::array<double, 4> q{};
        double norm2 = 0;
        for (std::size_t i = 0; i < 4; ++i) {
            q[i] = get<double>(data, 48 + 8 * i);
            if (!std::isfinite(q[i])) return refuse(PacketError::non_finite);
            norm2 += q[i] * q[i];
        }
        if (std::abs(std::sqrt(norm2) - 1.0) > 1e-3) return refuse(PacketError::orientation_not_unit);
        p.orientation = q;
    }
    return p;
}

std::string UdpEndpoint::url() const { return fmt::format("udp://{}:{}", host, port); }

bool is_udp_url(const std::string& text) { return text.rfind("udp://", 0) == 0; }

UdpEndpoint parse_udp_url(const std::string& url, const std::string& field) {
    if (!is_udp_url(url)) throw_user_error("", field, kUrlRule, url, "not a UDP address");
    const std::string rest = url.substr(6);
    const auto colon = rest.rfind(':');
    if (colon == std::string::npos) throw_user_error("", field, kUrlRule, url, "the UDP address has no port");
    UdpEndpoint e;
    e.host = rest.substr(0, colon);
    if (e.host == "localhost") e.host = "127.0.0.1";
    in_addr probe{};
    if (e.host.empty() || inet_pton(AF_INET, e.host.c_str(), &probe) != 1)
        throw_user_error("", field, kUrlRule, url, "the UDP host is not an IPv4 address");
    const std::string port = rest.substr(colon + 1);
    char* end = nullptr;
    errno = 0;
    const long value = port.empty() ? -1 : std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || errno != 0 || value < 1 || value > 65535)
        throw_user_error("", field, kUrlRule, url, "bad UDP port");
    e.port = static_cast<std::uint16_t>(value);
    return e;
}

UdpHeadReceiver::UdpHeadReceiver(const UdpEndpoint& endpoint, const std::string& field) : host_(endpoint.host) {
    socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (socket_ < 0) throw_user_error("", field, kUrlRule, endpoint.url(), std::string("socket: ") + std::strerror(errno));
    // A larger receive buffer so that a burst (a fast replay) is not dropped by the kernel.
    const int buffer = 1 << 20;
    setsockopt(socket_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
    const sockaddr_in addr = to_sockaddr(endpoint);
    if (::bind(socket_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
        const std::string why = std::strerror(errno);
        ::close(socket_);
        throw_user_error("", field, "a free local UDP address " + std::string(kUrlRule), endpoint.url(),
                         "cannot listen for head-tracking packets: " + why);
    }
    sockaddr_in bound{};
    socklen_t len = sizeof bound;
    getsockname(socket_, reinterpret_cast<sockaddr*>(&bound), &len);
    port_ = ntohs(bound.sin_port);
    thread_ = std::thread([this] { loop(); });
}

UdpHeadReceiver::~UdpHeadReceiver() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (socket_ >= 0) ::close(socket_);
}

std::string UdpHeadReceiver::url() const { return fmt::format("udp://{}:{}", host_, port_); }

void UdpHeadReceiver::loop() {
    std::uint8_t buffer[2048];
    while (!stop_) {
        pollfd pfd{socket_, POLLIN, 0};
        if (::poll(&pfd, 1, 5) <= 0) continue;  // 5 ms: the latency of noticing stop_
        for (;;) {
            const ssize_t n = ::recv(socket_, buffer, sizeof buffer, 0);
            if (n < 0) break;  // EAGAIN: drained
            const double arrival = steady_seconds();
            PacketError error = PacketError::none;
            const auto packet = decode_head_packet(buffer, std::size_t(n), &error);
            std::lock_guard lock(mutex_);
            ++counts_.datagrams;
            last_arrival_ = arrival;
            if (!packet) {
                ++counts_.malformed;
                ++counts_.by_error[std::size_t(error)];
                continue;
            }
            const double t = double(packet->timestamp_us) * 1e-6;
            if (!samples_.empty() && !(t > samples_.back().t)) {
                ++counts_.out_of_order;
                continue;
            }
            if (!packets_.empty()) {
                // A jump of more than a million is a restarted sender, not a million lost packets.
                const std::uint32_t gap = packet->sequence - packets_.back().sequence - 1u;
                if (gap < 1000000u) counts_.lost += gap;
            }
            HeadSample sample(t, packet->eye);
            if (const auto& q = packet->orientation) sample.orientation = Eigen::Quaterniond((*q)[0], (*q)[1], (*q)[2], (*q)[3]);
            samples_.push_back(sample);
            packets_.push_back(*packet);
            ++counts_.accepted;
            const double offset = arrival - t;
            if (!min_offset_ || offset < *min_offset_) min_offset_ = offset;
        }
    }
}

HeadTrack UdpHeadReceiver::track() const {
    std::lock_guard lock(mutex_);
    return HeadTrack(samples_);
}

std::vector<HeadPacket> UdpHeadReceiver::packets() const {
    std::lock_guard lock(mutex_);
    return packets_;
}

ReceiverCounts UdpHeadReceiver::counts() const {
    std::lock_guard lock(mutex_);
    return counts_;
}

std::vector<std::string> UdpHeadReceiver::warnings() const {
    const ReceiverCounts c = counts();
    std::vector<std::string> w;
    for (std::size_t e = 1; e < c.by_error.size(); ++e)
        if (c.by_error[e])
            w.push_back(fmt::format("{}: {} malformed packet{} ({}) dropped", url(), c.by_error[e],
                                    c.by_error[e] == 1 ? "" : "s", packet_error_name(PacketError(e))));
    if (c.out_of_order)
        w.push_back(fmt::format("{}: {} packet{} out of order or repeated (timestamp not after the newest) dropped",
                                url(), c.out_of_order, c.out_of_order == 1 ? "" : "s"));
    if (c.lost) w.push_back(fmt::format("{}: {} sequence number{} missing (lost packets)", url(), c.lost, c.lost == 1 ? "" : "s"));
    return w;
}

std::size_t UdpHeadReceiver::wait_for(std::size_t samples, double timeout_s, double idle_s) const {
    const double start = steady_seconds();
    for (;;) {
        std::size_t have = 0;
        double last = 0;
        {
            std::lock_guard lock(mutex_);
            have = samples_.size();
            last = last_arrival_;
        }
        const double now = steady_seconds();
        if (have >= samples || now - start >= timeout_s || (have > 0 && now - last >= idle_s)) return have;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
}

double UdpHeadReceiver::idle_seconds() const {
    std::lock_guard lock(mutex_);
    return samples_.empty() && counts_.datagrams == 0 ? 0.0 : steady_seconds() - last_arrival_;
}

std::optional<double> UdpHeadReceiver::stream_now() const {
    std::lock_guard lock(mutex_);
    if (!min_offset_) return std::nullopt;
    return steady_seconds() - *min_offset_;
}

UdpHeadSender::UdpHeadSender(const UdpEndpoint& endpoint, const std::string& field) : url_(endpoint.url()) {
    socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (socket_ < 0) throw_user_error("", field, kUrlRule, url_, std::string("socket: ") + std::strerror(errno));
    const sockaddr_in addr = to_sockaddr(endpoint);
    // Connected, so that send() needs no address and an unreachable port shows up as an error.
    if (::connect(socket_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
        const std::string why = std::strerror(errno);
        ::close(socket_);
        throw_user_error("", field, kUrlRule, url_, "cannot send to this address: " + why);
    }
}

UdpHeadSender::~UdpHeadSender() {
    if (socket_ >= 0) ::close(socket_);
}

void UdpHeadSender::send(const HeadPacket& p) {
    const auto bytes = encode_head_packet(p);
    send_raw(bytes.data(), bytes.size());
}

void UdpHeadSender::send_raw(const std::uint8_t* data, std::size_t size) {
    // ECONNREFUSED only reports that nobody listened to an earlier packet: a
    // tracker keeps streaming whether or not a receiver is up.
    if (::send(socket_, data, size, 0) < 0 && errno != ECONNREFUSED)
        throw_user_error("", "--port", kUrlRule, url_, std::string("cannot send a head packet: ") + std::strerror(errno));
}

std::size_t replay_track(UdpHeadSender& sender, const HeadTrack& track, double speed, int loops,
                         std::uint32_t first_sequence) {
    CD_ASSERT(speed > 0 && loops >= 1 && !track.empty(), "replay_track arguments");
    const auto& s = track.samples();
    // A repeated loop continues one mean sample interval after the last sample.
    const double period = s.size() > 1 ? (track.end() - track.start()) * (1.0 + 1.0 / double(s.size() - 1)) : 0.1;
    const auto start = std::chrono::steady_clock::now();
    std::size_t sent = 0;
    for (int loop = 0; loop < loops; ++loop)
        for (std::size_t i = 0; i < s.size(); ++i) {
            const double t = s[i].t + loop * period;
            std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                      std::chrono::duration<double>((t - track.start()) / speed)));
            HeadPacket p;
            p.sequence = first_sequence + std::uint32_t(sent);
            p.timestamp_us = std::llround(t * 1e6);
            p.eye = s[i].eye;
            if (const auto& q = s[i].orientation) p.orientation = std::array<double, 4>{q->w(), q->x(), q->y(), q->z()};
            sender.send(p);
            ++sent;
        }
    return sent;
}

HeadTrack record_head_stream(const std::string& url, const StreamRecording& rec, const std::string& field,
                             std::vector<std::string>* warnings) {
    UdpHeadReceiver receiver(parse_udp_url(url, field), field);
    if (receiver.wait_for(1, rec.timeout_s) == 0)
        throw_user_error("", field, "a head-tracking stream (docs/formats.md) sending to " + receiver.url(),
                         fmt::format("{} datagrams, none valid", receiver.counts().datagrams),
                         fmt::format("no head-tracking packet arrived within {} s", rec.timeout_s));
    const std::size_t want = rec.samples > 0 ? std::size_t(rec.samples) : std::numeric_limits<std::size_t>::max();
    for (;;) {
        if (receiver.wait_for(want, 0.02) >= want) break;
        if (rec.duration_s > 0) {
            const HeadTrack t = receiver.track();
            if (t.end() - t.start() >= rec.duration_s) break;
        }
        if (receiver.idle_seconds() >= rec.idle_s) break;
    }
    if (warnings)
        for (auto& w : receiver.warnings()) warnings->push_back(w);
    HeadTrack t = receiver.track();
    if (rec.samples > 0 && t.samples().size() > std::size_t(rec.samples)) {
        std::vector<HeadSample> s(t.samples().begin(), t.samples().begin() + rec.samples);
        t = HeadTrack(std::move(s));
    }
    if (rec.duration_s > 0) {
        std::vector<HeadSample> s;
        for (const auto& x : t.samples())
            if (x.t <= t.start() + rec.duration_s + 1e-9) s.push_back(x);
        t = HeadTrack(std::move(s));
    }
    return t;
}

}  // namespace compdisp::render
