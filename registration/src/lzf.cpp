#include "lzf.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

namespace tslam::registration::detail {

namespace {

constexpr std::size_t kMaxLiteralRun = 32;   // 5 bits of L + 1
constexpr std::size_t kMaxDistance = 8192;   // 13 bits of o + 1
constexpr std::size_t kMinMatch = 3;         // a shorter copy costs as much as its literals
constexpr std::size_t kMaxMatch = 7 + 255 + 2;
constexpr std::size_t kShortCopyMax = 6 + 2;  // the longest copy without the length byte
constexpr int kHashBits = 14;
constexpr std::size_t kNoPosition = static_cast<std::size_t>(-1);

std::uint32_t hashOf3(const unsigned char* p) {
  const std::uint32_t v = static_cast<std::uint32_t>(p[0]) << 16 | static_cast<std::uint32_t>(p[1]) << 8 | p[2];
  return (v * 2654435761u) >> (32 - kHashBits);  // Knuth's multiplicative hash
}

void appendLiterals(std::string& out, std::string_view input, std::size_t from, std::size_t to) {
  while (from < to) {
    const std::size_t run = std::min(kMaxLiteralRun, to - from);
    out.push_back(static_cast<char>(run - 1));
    out.append(input.substr(from, run));
    from += run;
  }
}

void appendCopy(std::string& out, std::size_t distance, std::size_t length) {
  const std::size_t offset = distance - 1;
  const auto offset_high = static_cast<unsigned>(offset >> 8);
  if (length <= kShortCopyMax) {
    out.push_back(static_cast<char>((length - 2) << 5 | offset_high));
  } else {
    out.push_back(static_cast<char>(7u << 5 | offset_high));
    out.push_back(static_cast<char>(length - 2 - 7));
  }
  out.push_back(static_cast<char>(offset & 0xffu));
}

// Reads items from the compressed data into a buffer of the declared size.
class Decoder {
 public:
  Decoder(std::string_view input, std::size_t output_size) : in_(input), out_(output_size, '\0') {}

  std::string run() {
    while (ip_ < in_.size()) {
      const std::size_t item_at = ip_;
      const unsigned control = byte();
      if (control < kMaxLiteralRun)
        literals(item_at, control + 1);
      else
        copy(item_at, control);
    }
    if (op_ != out_.size())
      throw LzfError("decompresses to " + std::to_string(op_) + " bytes, " + std::to_string(out_.size()) +
                     " declared");
    return std::move(out_);
  }

 private:
  unsigned byte() { return static_cast<unsigned char>(in_[ip_++]); }

  void need(std::size_t item_at, std::size_t bytes) const {
    if (bytes > in_.size() - ip_)
      throw LzfError("truncated: the item at byte " + std::to_string(item_at) + " needs " + std::to_string(bytes) +
                     " more bytes, " + std::to_string(in_.size() - ip_) + " left");
  }

  void room(std::size_t item_at, std::size_t bytes) const {
    if (bytes > out_.size() - op_)
      throw LzfError("the item at byte " + std::to_string(item_at) + " writes past the " +
                     std::to_string(out_.size()) + " bytes declared");
  }

  void literals(std::size_t item_at, std::size_t run) {
    need(item_at, run);
    room(item_at, run);
    std::memcpy(out_.data() + op_, in_.data() + ip_, run);
    ip_ += run;
    op_ += run;
  }

  void copy(std::size_t item_at, unsigned control) {
    std::size_t length = control >> 5;
    need(item_at, length == 7 ? 2 : 1);
    if (length == 7) length += byte();
    length += 2;
    const std::size_t distance = ((control & 0x1fu) << 8 | byte()) + 1;
    if (distance > op_)
      throw LzfError("the copy at byte " + std::to_string(item_at) + " reaches " + std::to_string(distance) +
                     " bytes back, before the start of the output (" + std::to_string(op_) + " bytes written)");
    room(item_at, length);
    // Byte by byte: the source may overlap what this copy writes.
    for (std::size_t k = 0; k < length; ++k, ++op_) out_[op_] = out_[op_ - distance];
  }

  std::string_view in_;
  std::string out_;
  std::size_t ip_ = 0, op_ = 0;
};

}  // namespace

std::string lzfCompress(std::string_view input) {
  const auto* in = reinterpret_cast<const unsigned char*>(input.data());
  const std::size_t n = input.size();
  std::string out;
  out.reserve(n + n / kMaxLiteralRun + 1);
  std::vector<std::size_t> last_at(std::size_t{1} << kHashBits, kNoPosition);
  std::size_t pending = 0;  // first byte not yet written out
  std::size_t i = 0;
  while (i + kMinMatch <= n) {
    const std::uint32_t h = hashOf3(in + i);
    const std::size_t candidate = last_at[h];
    last_at[h] = i;
    if (candidate == kNoPosition || i - candidate > kMaxDistance || std::memcmp(in + candidate, in + i, kMinMatch)) {
      ++i;
      continue;
    }
    const std::size_t limit = std::min(kMaxMatch, n - i);
    std::size_t length = kMinMatch;
    while (length < limit && in[candidate + length] == in[i + length]) ++length;
    appendLiterals(out, input, pending, i);
    appendCopy(out, i - candidate, length);
    // Positions inside the match stay reachable for later matches.
    for (std::size_t k = i + 1; k < i + length && k + kMinMatch <= n; ++k) last_at[hashOf3(in + k)] = k;
    i += length;
    pending = i;
  }
  appendLiterals(out, input, pending, n);
  return out;
}

std::string lzfDecompress(std::string_view input, std::size_t output_size) {
  return Decoder(input, output_size).run();
}

}  // namespace tslam::registration::detail
