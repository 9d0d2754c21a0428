#include "tslam/hal/devices/slcan.hpp"

#include <array>
#include <charconv>

#include "tslam/hal/device.hpp"

namespace tslam::hal::devices::slcan {

namespace {

constexpr std::size_t kMaxLine = 64;  // longest valid line: T + 8 + 1 + 16 + 4 = 30

const char* const kHex = "0123456789ABCDEF";

void appendHex(std::string& out, std::uint32_t value, int digits) {
  for (int d = digits - 1; d >= 0; --d) out.push_back(kHex[(value >> (4 * d)) & 0xF]);
}

std::optional<std::uint32_t> parseHex(std::string_view text) {
  std::uint32_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, 16);
  if (ec != std::errc{} || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return value;
}

}  // namespace

std::string encodeFrame(const SlcanFrame& f) {
  std::string out;
  out.push_back(f.remote_request ? (f.extended_id ? 'R' : 'r') : (f.extended_id ? 'T' : 't'));
  appendHex(out, f.frame.id, f.extended_id ? 8 : 3);
  out.push_back(kHex[f.frame.dlc & 0xF]);
  if (!f.remote_request)
    for (std::size_t i = 0; i < f.frame.dlc && i < 8; ++i) appendHex(out, f.frame.data[i], 2);
  out.push_back('\r');
  return out;
}

codec::Decoded<SlcanFrame> decodeFrame(std::string_view line) {
  using R = codec::Decoded<SlcanFrame>;
  if (line.empty()) return R::failure("slcan: empty line");
  const char kind = line[0];
  if (kind != 't' && kind != 'T' && kind != 'r' && kind != 'R')
    return R::failure("slcan: '" + std::string(line.substr(0, 1)) + "' is not a frame (t, T, r, R)");
  SlcanFrame f;
  f.extended_id = kind == 'T' || kind == 'R';
  f.remote_request = kind == 'r' || kind == 'R';
  const std::size_t id_digits = f.extended_id ? 8 : 3;
  if (line.size() < 1 + id_digits + 1) return R::failure("slcan: '" + std::string(line) + "' too short");
  const auto id = parseHex(line.substr(1, id_digits));
  if (!id || *id > (f.extended_id ? 0x1FFFFFFFu : 0x7FFu))
    return R::failure("slcan: bad identifier in '" + std::string(line) + "'");
  const auto dlc = parseHex(line.substr(1 + id_digits, 1));
  if (!dlc || *dlc > 8) return R::failure("slcan: bad DLC in '" + std::string(line) + "'");
  f.frame.id = *id;
  f.frame.dlc = static_cast<std::uint8_t>(*dlc);
  std::size_t at = 2 + id_digits;
  const std::size_t data_chars = f.remote_request ? 0 : 2 * f.frame.dlc;
  // What may follow: nothing, or the adapter's 4-digit timestamp.
  const std::size_t rest = line.size() - at;
  if (rest != data_chars && rest != data_chars + 4)
    return R::failure("slcan: '" + std::string(line) + "' has " + std::to_string(rest) +
                      " characters after the DLC, expected " + std::to_string(data_chars));
  for (std::size_t i = 0; i < data_chars / 2; ++i, at += 2) {
    const auto byte = parseHex(line.substr(at, 2));
    if (!byte) return R::failure("slcan: bad data byte in '" + std::string(line) + "'");
    f.frame.data[i] = static_cast<std::uint8_t>(*byte);
  }
  if (rest == data_chars + 4 && !parseHex(line.substr(at, 4)))
    return R::failure("slcan: bad timestamp in '" + std::string(line) + "'");
  return R::success(f);
}

std::optional<std::string> bitrateCommand(int bitrate) {
  static constexpr std::array<int, 9> kRates{10000, 20000, 50000, 100000, 125000, 250000, 500000, 800000, 1000000};
  for (std::size_t i = 0; i < kRates.size(); ++i)
    // Appended rather than "S" + ... + "\r": GCC 12 at -O3 reports a false
    // -Wrestrict on that chain (GCC bug 105329), which -Werror turns fatal.
    if (kRates[i] == bitrate) return std::string("S").append(std::to_string(i)).append("\r");
  return std::nullopt;
}

void LineSplitter::feed(std::span<const std::uint8_t> bytes) {
  for (const std::uint8_t b : bytes) {
    if (b == '\r' || b == '\a') {
      const bool overlong = buffer_.size() > kMaxLine;
      if (overlong) ++overlong_;
      if (!overlong) pending_ += buffer_;
      pending_.push_back(static_cast<char>(b));
      buffer_.clear();
    } else if (b != '\n') {
      if (buffer_.size() <= kMaxLine) buffer_.push_back(static_cast<char>(b));
    }
  }
}

std::optional<LineSplitter::Item> LineSplitter::next() {
  const std::size_t end = pending_.find_first_of("\r\a");
  if (end == std::string::npos) return std::nullopt;
  Item item;
  const std::string line = pending_.substr(0, end);
  const bool bell = pending_[end] == '\a';
  pending_.erase(0, end + 1);
  if (bell) {
    item.kind = Item::Kind::error;
  } else if (line.empty() || line == "z" || line == "Z") {
    item.kind = Item::Kind::ack;  // 'z'/'Z': some adapters acknowledge a transmission so
  } else {
    item.line = line;
  }
  return item;
}

SlcanBus::SlcanBus(SlcanConfig config) : config_(std::move(config)) {
  if (!bitrateCommand(config_.bitrate))
    throw DeviceError("slcan " + config_.port + ": CAN bit rate " + std::to_string(config_.bitrate) +
                      " is not one of 10k, 20k, 50k, 100k, 125k, 250k, 500k, 800k, 1M");
}

void SlcanBus::open() {
  port_.open(config_.port, config_.baud);
  malformed_ += splitter_.overlongLines();  // keep the count across reconnects
  splitter_ = LineSplitter{};
  command("C\r", false);  // the channel may still be open from a previous run
  command(*bitrateCommand(config_.bitrate), true);
  command("O\r", true);
}

void SlcanBus::command(const std::string& text, bool must_ack) {
  std::string reason;
  if (!port_.write(text, reason)) throw DeviceError("slcan " + config_.port + ": " + reason);
  const std::string shown = text.substr(0, text.size() - 1);
  const Time deadline = SensorClock::now() + config_.command_timeout;
  while (SensorClock::now() < deadline) {
    const SerialRead got = port_.read(deadline - SensorClock::now());
    if (got.status == SerialRead::Status::disconnected) throw DeviceError("slcan " + config_.port + ": " + got.reason);
    splitter_.feed(got.bytes);
    while (auto item = splitter_.next()) {
      if (item->kind == LineSplitter::Item::Kind::ack) return;
      if (item->kind == LineSplitter::Item::Kind::error && must_ack)
        throw DeviceError("slcan " + config_.port + ": the adapter refused '" + shown + "'");
      if (item->kind == LineSplitter::Item::Kind::error) return;
      // a frame line before the acknowledgement: traffic from an already open channel; dropped
    }
  }
  if (must_ack) throw DeviceError("slcan " + config_.port + ": no answer to '" + shown + "' (is it an slcan adapter?)");
}

CanRead SlcanBus::read(Duration timeout) {
  const Time deadline = SensorClock::now() + timeout;
  for (;;) {
    while (auto item = splitter_.next()) {
      if (item->kind != LineSplitter::Item::Kind::line) continue;
      const auto decoded = decodeFrame(item->line);
      if (!decoded) {
        ++malformed_;
        last_error_ = decoded.error();
        continue;
      }
      CanRead out;
      out.status = CanRead::Status::frame;
      out.frame = decoded->frame;
      out.extended_id = decoded->extended_id;
      out.remote_request = decoded->remote_request;
      out.stamp = SensorClock::now();
      return out;
    }
    const Time now = SensorClock::now();
    if (now >= deadline) return {};
    SerialRead got = port_.read(deadline - now);
    if (got.status == SerialRead::Status::disconnected) {
      CanRead out;
      out.status = CanRead::Status::disconnected;
      out.reason = got.reason;
      port_.close();
      return out;
    }
    splitter_.feed(got.bytes);
  }
}

void SlcanBus::close() {
  if (!port_.isOpen()) return;
  std::string ignored;
  port_.write(std::string("C\r"), ignored);
  port_.close();
}

}  // namespace tslam::hal::devices::slcan
