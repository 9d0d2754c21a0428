// Device byte codecs: round trips and malformed input.
#include <catch2/catch.hpp>
#include <cmath>

#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/hal/codec/wheel_can.hpp"
#include "tslam/hal/codec/xsens_mt.hpp"

using namespace tslam::hal;
using namespace tslam::hal::codec;

TEST_CASE("wheel PDO round trip keeps node, position and velocity", "[codec]") {
  for (std::int32_t pos : {0, 1, -1, 123456789, INT32_MIN, INT32_MAX}) {
    const WheelPdo in{7, pos, -4242};
    const CanFrame frame = encodeWheelPdo(in);
    CHECK(frame.id == 0x187);
    CHECK(frame.dlc == 8);
    const auto out = decodeWheelPdo(frame);
    REQUIRE(out.ok());
    CHECK(out->node_id == 7);
    CHECK(out->position_ticks == pos);
    CHECK(out->velocity_ticks_s == -4242);
  }
  const CanFrame f = encodeWheelPdo({1, 0x01020304, -2});
  CHECK(f.data[0] == 0x04);
  CHECK(f.data[3] == 0x01);
  CHECK(f.data[4] == 0xFE);
  CHECK(f.data[7] == 0xFF);
}

TEST_CASE("wheel PDO decoder rejects foreign ids and short frames", "[codec]") {
  CanFrame frame = encodeWheelPdo({3, 10, 0});
  frame.dlc = 6;
  const auto short_frame = decodeWheelPdo(frame);
  CHECK_FALSE(short_frame.ok());
  CHECK_THAT(short_frame.error(), Catch::Contains("DLC 6"));
  frame.dlc = 8;
  frame.id = 0x281;  // TPDO2
  CHECK_THAT(decodeWheelPdo(frame).error(), Catch::Contains("0x281"));
  frame.id = 0x180;  // node 0 does not exist
  CHECK_FALSE(decodeWheelPdo(frame).ok());
  CHECK_THROWS_AS(encodeWheelPdo({0, 0, 0}), std::invalid_argument);
}

TEST_CASE("tick unwrapper follows the 32-bit counter through its wrap", "[codec]") {
  TickUnwrapper u;
  CHECK(u.update(INT32_MAX - 5) == INT32_MAX - 5);
  CHECK(u.update(INT32_MIN + 4) == static_cast<std::int64_t>(INT32_MAX) + 5);
  CHECK(u.update(INT32_MIN) == static_cast<std::int64_t>(INT32_MAX) + 1);
}

namespace {
xsens::MtData2Sample sampleWith(float k) {
  xsens::MtData2Sample s;
  s.packet_counter = 513;
  s.sample_time_fine = 0xDEADBEEF;
  s.acceleration_m_s2 = Eigen::Vector3f(0.1f * k, -9.81f, 1e-7f);
  s.rate_of_turn_rad_s = Eigen::Vector3f(-0.5f, 0.25f * k, 3.0f);
  return s;
}
}  // namespace

TEST_CASE("Xsens MTData2 round trip through the byte stream", "[codec]") {
  const auto bytes = xsens::encodeMessage(xsens::encodeMtData2(sampleWith(1)));
  CHECK(bytes[0] == 0xFA);
  CHECK(bytes[1] == 0xFF);
  CHECK(bytes[2] == 0x36);
  CHECK(bytes[3] == bytes.size() - 5);
  xsens::XbusFramer framer;
  framer.feed(bytes);
  const auto message = framer.next();
  REQUIRE(message);
  const auto s = xsens::decodeMtData2(*message);
  REQUIRE(s.ok());
  CHECK(*s->packet_counter == 513);
  CHECK(*s->sample_time_fine == 0xDEADBEEF);
  CHECK(*s->acceleration_m_s2 == sampleWith(1).acceleration_m_s2);
  CHECK(*s->rate_of_turn_rad_s == sampleWith(1).rate_of_turn_rad_s);
  CHECK_FALSE(framer.next());
}

TEST_CASE("Xbus framer resynchronises after garbage and corrupt messages", "[codec]") {
  std::vector<std::uint8_t> stream{0x00, 0xFA, 0x12, 0xFA, 0xFF};  // garbage, including false preambles
  auto good1 = xsens::encodeMessage(xsens::encodeMtData2(sampleWith(1)));
  auto corrupt = xsens::encodeMessage(xsens::encodeMtData2(sampleWith(2)));
  corrupt[10] ^= 0x40;  // checksum no longer matches
  auto good2 = xsens::encodeMessage(xsens::encodeMtData2(sampleWith(3)));
  stream.insert(stream.end(), good1.begin(), good1.end());
  stream.insert(stream.end(), corrupt.begin(), corrupt.end());
  stream.insert(stream.end(), good2.begin(), good2.end());
  xsens::XbusFramer framer;
  // Byte by byte: partial messages must wait, not be discarded.
  std::vector<xsens::MtData2Sample> got;
  for (std::uint8_t b : stream) {
    framer.feed(std::span<const std::uint8_t>(&b, 1));
    while (auto m = framer.next()) got.push_back(*xsens::decodeMtData2(*m));
  }
  REQUIRE(got.size() == 2);
  CHECK(*got[0].rate_of_turn_rad_s == sampleWith(1).rate_of_turn_rad_s);
  CHECK(*got[1].rate_of_turn_rad_s == sampleWith(3).rate_of_turn_rad_s);
  CHECK(framer.checksumErrors() >= 1);
  CHECK(framer.skippedBytes() >= corrupt.size());
}

TEST_CASE("MTData2 decoder reports truncated and mis-sized packets", "[codec]") {
  xsens::XbusMessage m = xsens::encodeMtData2(sampleWith(1));
  m.data.resize(m.data.size() - 3);
  CHECK_THAT(xsens::decodeMtData2(m).error(), Catch::Contains("truncated"));
  xsens::XbusMessage wrong{0x36, {0x80, 0x20, 8, 0, 0, 0, 0, 0, 0, 0, 0}};
  CHECK_THAT(xsens::decodeMtData2(wrong).error(), Catch::Contains("size 8"));
  CHECK_FALSE(xsens::decodeMtData2({0x10, {}}).ok());
  xsens::XbusMessage unknown{0x36, {0x70, 0x10, 1, 42}};  // an XDI this decoder does not use
  CHECK(xsens::decodeMtData2(unknown).ok());
}

TEST_CASE("VLP-16 packet layout and round trip", "[codec]") {
  vlp16::PacketFields f;
  for (std::size_t b = 0; b < vlp16::kBlocksPerPacket; ++b)
    f.azimuth_cdeg[b] = static_cast<std::uint16_t>(35900 + 40 * b) % 36000;
  for (std::size_t s = 0; s < vlp16::kSequencesPerPacket; ++s)
    for (std::size_t l = 0; l < vlp16::kLasers; ++l)
      f.returns[s][l] = {static_cast<std::uint16_t>(1000 + 17 * s + l), static_cast<std::uint8_t>(s + l)};
  f.timestamp_us = 3599999999u;
  const auto bytes = vlp16::encodePacket(f);
  REQUIRE(bytes.size() == 1206);
  CHECK(bytes[0] == 0xFF);
  CHECK(bytes[1] == 0xEE);
  CHECK(bytes[100] == 0xFF);
  CHECK((bytes[2] | bytes[3] << 8) == 35900);
  CHECK((bytes[4] | bytes[5] << 8) == 1000);  // first return's distance
  CHECK(bytes[1204] == 0x37);
  CHECK(bytes[1205] == 0x22);
  const auto back = vlp16::decodePacket(bytes);
  REQUIRE(back.ok());
  CHECK(back->azimuth_cdeg == f.azimuth_cdeg);
  CHECK(back->timestamp_us == f.timestamp_us);
  for (std::size_t s = 0; s < vlp16::kSequencesPerPacket; ++s)
    for (std::size_t l = 0; l < vlp16::kLasers; ++l)
      CHECK(back->returns[s][l].distance_2mm == f.returns[s][l].distance_2mm);
  // The second sequence of a block sits half way to the next block, across the wrap.
  CHECK(vlp16::firingAzimuthDeg(*back, 1, 0) == Approx(359.20));
  CHECK(vlp16::firingAzimuthDeg(*back, 3, 0) == Approx(359.60));
  CHECK(vlp16::firingAzimuthDeg(*back, 23, 0) == Approx(std::fmod(359.0 + 11 * 0.4 + 0.2, 360.0)));
}

TEST_CASE("VLP-16 decoder rejects malformed packets with a reason", "[codec]") {
  vlp16::PacketFields f;
  auto bytes = vlp16::encodePacket(f);
  CHECK_THAT(vlp16::decodePacket(std::span(bytes).first(1205)).error(), Catch::Contains("1205"));
  auto bad_flag = bytes;
  bad_flag[300] = 0x00;
  CHECK_THAT(vlp16::decodePacket(bad_flag).error(), Catch::Contains("block 3"));
  auto bad_azimuth = bytes;
  bad_azimuth[2] = 0xFF;
  bad_azimuth[3] = 0xFF;
  CHECK_THAT(vlp16::decodePacket(bad_azimuth).error(), Catch::Contains("azimuth"));
  auto bad_product = bytes;
  bad_product[1205] = 0x28;
  CHECK_FALSE(vlp16::decodePacket(bad_product).ok());
  vlp16::ScanAssembler assembler;
  CHECK_FALSE(assembler.add(LidarPacket{Time{}, bad_flag}));
  CHECK(assembler.decodeErrors() == 1);
}

TEST_CASE("VLP-16 point geometry follows the manual's axes", "[codec]") {
  const LidarPoint ahead = vlp16::toPoint(5000, 10, 14, 0.0);  // laser 14: -1 deg
  CHECK(ahead.y == Approx(10.0 * std::cos(-1.0 * M_PI / 180)).epsilon(1e-6));
  CHECK(ahead.x == Approx(0.0).margin(1e-6));
  CHECK(ahead.z < 0);
  CHECK(ahead.ring == 7);
  const LidarPoint right = vlp16::toPoint(5000, 10, 15, 90.0);  // laser 15: +15 deg, azimuth 90: +x
  CHECK(right.x == Approx(10.0 * std::cos(15.0 * M_PI / 180)).epsilon(1e-6));
  CHECK(right.ring == 15);
}
