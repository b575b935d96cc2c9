// The UDP head-tracking stream on loopback: the packet codec, URL parsing,
// a sender thread to a receiver, malformed packets, prediction in stream time.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include "core/error.h"
#include "render/udp_track.h"

using namespace compdisp;
using namespace compdisp::render;

namespace {
HeadTrack linear_track(int n, double dt, const Vec3& start, const Vec3& velocity) {
    std::vector<HeadSample> s;
    for (int i = 0; i < n; ++i) {
        s.emplace_back(1.5 + i * dt, start + velocity * (i * dt));
        // Some samples turn the head (a tracker may report the pose only now and then).
        if (i % 4 == 0) s.back().orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * i, Vec3(0.6, 0.8, 0)));
    }
    return HeadTrack(std::move(s));
}
}  // namespace

TEST(HeadPacket, RoundTripsEveryFieldAndHasTheDocumentedLayout) {
    HeadPacket p;
    p.sequence = 0xfffffffeu;
    p.timestamp_us = 1234567890123LL;
    p.eye = {0.125, -0.5, 1.75};
    auto bytes = encode_head_packet(p);
    ASSERT_EQ(bytes.size(), kHeadPacketSize);
    EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 4), "CDHT");  // the magic in byte order
    EXPECT_EQ(bytes[4], 1);
    EXPECT_EQ(bytes[5], 0);                                            // version 1, little-endian
    EXPECT_EQ(bytes[6], 0);                                            // no orientation
    double x = 0;
    std::memcpy(&x, bytes.data() + 24, 8);
    EXPECT_EQ(x, 0.125);
    auto q = decode_head_packet(bytes.data(), bytes.size());
    ASSERT_TRUE(q);
    EXPECT_EQ(q->sequence, p.sequence);
    EXPECT_EQ(q->timestamp_us, p.timestamp_us);
    EXPECT_EQ(q->eye, p.eye);
    EXPECT_FALSE(q->orientation);

    p.orientation = std::array<double, 4>{std::sqrt(0.5), 0, std::sqrt(0.5), 0};
    bytes = encode_head_packet(p);
    ASSERT_EQ(bytes.size(), kHeadPacketSizeWithOrientation);
    EXPECT_EQ(bytes[6], 1);
    q = decode_head_packet(bytes.data(), bytes.size());
    ASSERT_TRUE(q && q->orientation);
    EXPECT_EQ(*q->orientation, *p.orientation);
}

TEST(HeadPacket, RefusesMalformedPacketsWithTheReason) {
    HeadPacket p;
    p.eye = {0, 0, 1};
    const auto good = encode_head_packet(p);
    auto refused = [](std::vector<std::uint8_t> b) {
        PacketError e = PacketError::none;
        EXPECT_FALSE(decode_head_packet(b.data(), b.size(), &e));
        return e;
    };
    EXPECT_EQ(refused({good.begin(), good.begin() + 40}), PacketError::size);
    auto b = good;
    b[0] ^= 0xff;
    EXPECT_EQ(refused(b), PacketError::magic);
    b = good;
    b[4] = 2;
    EXPECT_EQ(refused(b), PacketError::version);
    b = good;
    b[6] = 1;  // says orientation follows, but the packet is 48 bytes
    EXPECT_EQ(refused(b), PacketError::flags);
    b = good;
    b[7] = 0x80;
    EXPECT_EQ(refused(b), PacketError::flags);
    b = good;
    const double nan = std::nan("");
    std::memcpy(b.data() + 32, &nan, 8);
    EXPECT_EQ(refused(b), PacketError::non_finite);
    p.orientation = std::array<double, 4>{1, 1, 0, 0};  // not unit length
    EXPECT_EQ(refused(encode_head_packet(p)), PacketError::orientation_not_unit);
}

TEST(UdpUrl, ParsesAndRejectsWithTheFieldAndRange) {
    const UdpEndpoint e = parse_udp_url("udp://127.0.0.1:5005");
    EXPECT_EQ(e.host, "127.0.0.1");
    EXPECT_EQ(e.port, 5005);
    EXPECT_EQ(parse_udp_url("udp://localhost:1").host, "127.0.0.1");
    for (const char* bad : {"udp://127.0.0.1:0", "udp://127.0.0.1:65536", "udp://127.0.0.1:", "udp://127.0.0.1",
                            "udp://127.0.0.1:50x", "udp://my.host:5005", "udp://:5005", "tcp://127.0.0.1:5005",
                            "udp://127.0.0.1:-3"}) {
        try {
            parse_udp_url(bad, "viewer/track");
            ADD_FAILURE() << bad << " was accepted";
        } catch (const UserError& err) {
            EXPECT_EQ(err.where().field, "viewer/track") << bad;
            EXPECT_NE(err.where().allowed.find("1..65535"), std::string::npos) << bad;
            EXPECT_EQ(err.where().found, bad);
        }
    }
}

TEST(UdpStream, LoopbackRoundTripFromASenderThread) {
    // Port 0 asks the kernel for a free one.
    UdpHeadReceiver rx(UdpEndpoint{"127.0.0.1", 0});
    ASSERT_GT(rx.port(), 0);
    const HeadTrack sent = linear_track(40, 1.0 / 120, {0.1, 0.2, 0.9}, {0.3, -0.1, 0.05});
    std::thread sender([&] {
        UdpHeadSender tx(UdpEndpoint{"127.0.0.1", rx.port()});
        replay_track(tx, sent, 8.0);  // 8x real time: 41 ms
    });
    EXPECT_EQ(rx.wait_for(40, 10.0), 40u);
    sender.join();
    const HeadTrack got = rx.track();
    ASSERT_EQ(got.samples().size(), 40u);
    for (std::size_t i = 0; i < 40; ++i) {
        EXPECT_NEAR(got.samples()[i].t, sent.samples()[i].t, 0.5e-6);  // microsecond timestamps
        EXPECT_EQ(got.samples()[i].eye, sent.samples()[i].eye);        // doubles travel exactly
        // Every 4th sample carries the tracker's orientation, exactly.
        ASSERT_EQ(bool(got.samples()[i].orientation), i % 4 == 0) << i;
        if (i % 4 == 0) {
            EXPECT_EQ(got.samples()[i].orientation->coeffs(), sent.samples()[i].orientation->coeffs()) << i;
        }
    }
    const ReceiverCounts c = rx.counts();
    EXPECT_EQ(c.accepted, 40u);
    EXPECT_EQ(c.malformed, 0u);
    EXPECT_EQ(c.lost, 0u);
    EXPECT_TRUE(rx.warnings().empty());
    const auto packets = rx.packets();
    for (std::size_t i = 0; i < packets.size(); ++i) EXPECT_EQ(packets[i].sequence, std::uint32_t(i));
}

TEST(UdpStream, MalformedAndStalePacketsAreCountedAndDropped) {
    UdpHeadReceiver rx(UdpEndpoint{"127.0.0.1", 0});
    UdpHeadSender tx(UdpEndpoint{"127.0.0.1", rx.port()});
    HeadPacket p;
    p.timestamp_us = 1000;
    p.eye = {0, 0, 1};
    tx.send(p);
    const std::uint8_t garbage[] = {1, 2, 3, 4, 5};
    tx.send_raw(garbage, sizeof garbage);
    auto bad_magic = encode_head_packet(p);
    bad_magic[1] = 'X';
    tx.send_raw(bad_magic.data(), bad_magic.size());
    HeadPacket stale = p;  // same timestamp as the first: a repeat
    stale.sequence = 1;
    tx.send(stale);
    HeadPacket next = p;
    next.sequence = 3;  // sequence 2 never arrives
    next.timestamp_us = 2000;
    next.eye = {0.01, 0, 1};
    tx.send(next);
    for (int i = 0; i < 500 && rx.counts().datagrams < 5; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const ReceiverCounts c = rx.counts();
    EXPECT_EQ(c.datagrams, 5u);
    EXPECT_EQ(c.accepted, 2u);
    EXPECT_EQ(c.malformed, 2u);
    EXPECT_EQ(c.by_error[std::size_t(PacketError::size)], 1u);
    EXPECT_EQ(c.by_error[std::size_t(PacketError::magic)], 1u);
    EXPECT_EQ(c.out_of_order, 1u);
    EXPECT_EQ(c.lost, 2u);  // 1 and 2 are missing between accepted 0 and 3
    const auto w = rx.warnings();
    ASSERT_EQ(w.size(), 4u);
    EXPECT_NE(w[0].find("1 malformed packet (wrong size) dropped"), std::string::npos) << w[0];
    EXPECT_NE(w[1].find("bad magic"), std::string::npos) << w[1];
    EXPECT_NE(w[2].find("out of order"), std::string::npos) << w[2];
    EXPECT_EQ(rx.track().samples().size(), 2u);
    EXPECT_DOUBLE_EQ(rx.track().samples()[1].t, 0.002);
}

// Prediction runs on the stream's own timestamps, not on arrival times: a
// sender with a clock far from ours, moving at constant velocity, is predicted
// exactly, and stream_now() follows the sender's clock.
TEST(UdpStream, PredictionUsesStreamTimestamps) {
    UdpHeadReceiver rx(UdpEndpoint{"127.0.0.1", 0});
    const Vec3 v(0.2, 0.0, -0.1);
    const HeadTrack sent = linear_track(24, 0.01, {0, 0.1, 0.8}, v);  // starts at stream time 1.5 s
    {
        UdpHeadSender tx(UdpEndpoint{"127.0.0.1", rx.port()});
        replay_track(tx, sent, 1.0);  // real time: 0.23 s
    }
    ASSERT_EQ(rx.wait_for(24, 10.0), 24u);
    const HeadTrack got = rx.track();
    const double last = got.end();
    EXPECT_NEAR(last, 1.5 + 0.23, 1e-6);
    const Vec3 predicted = got.predict(last, 0.040);
    EXPECT_LT((predicted - (sent.samples().back().eye + v * 0.040)).norm(), 1e-6);
    // The stream clock is the sender's: just after the last packet it reads about `last`.
    const auto now = rx.stream_now();
    ASSERT_TRUE(now);
    EXPECT_GE(*now, last - 1e-3);
    EXPECT_LT(*now, last + 0.5);
}

TEST(UdpStream, RecordingStopsAtTheSampleCountAndTimesOutWithAUserError) {
    std::uint16_t port = 0;
    {
        UdpHeadReceiver probe(UdpEndpoint{"127.0.0.1", 0});
        port = probe.port();
    }
    const std::string url = "udp://127.0.0.1:" + std::to_string(port);
    const HeadTrack sent = linear_track(30, 0.005, {0, 0, 1}, {0.1, 0, 0});
    std::thread sender([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));  // after the receiver is up
        UdpHeadSender tx(UdpEndpoint{"127.0.0.1", port});
        replay_track(tx, sent, 1.0);
    });
    const HeadTrack got = record_head_stream(url, {.samples = 10, .timeout_s = 10});
    sender.join();
    ASSERT_EQ(got.samples().size(), 10u);
    EXPECT_NEAR(got.start(), 1.5, 1e-6);
    try {
        record_head_stream(url, {.samples = 10, .timeout_s = 0.05}, "--track");
        FAIL() << "no sender, yet a track";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "--track");
        EXPECT_NE(std::string(e.what()).find("no head-tracking packet arrived within 0.05 s"), std::string::npos) << e.what();
    }
}

TEST(UdpStream, APortInUseIsAUserError) {
    UdpHeadReceiver first(UdpEndpoint{"127.0.0.1", 0});
    try {
        UdpHeadReceiver second(UdpEndpoint{"127.0.0.1", first.port()}, "--track");
        FAIL() << "two receivers bound one port";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "--track");
        EXPECT_NE(std::string(e.what()).find("cannot listen"), std::string::npos) << e.what();
    }
}
