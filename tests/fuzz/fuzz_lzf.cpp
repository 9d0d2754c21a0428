// libFuzzer: the LZF codec of PCD `DATA binary_compressed` on arbitrary
// bytes. The first two bytes (little-endian) are the declared output size,
// the rest the compressed data: the decoder may only refuse with LzfError
// and otherwise gives exactly the declared size. The same bytes compressed
// must decompress back to themselves.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "lzf.hpp"

namespace detail = tslam::registration::detail;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::size_t declared = data[0] | static_cast<std::size_t>(data[1]) << 8;
  const std::string_view rest(reinterpret_cast<const char*>(data + 2), size - 2);
  try {
    if (detail::lzfDecompress(rest, declared).size() != declared) __builtin_trap();
  } catch (const detail::LzfError&) {
  }
  if (detail::lzfDecompress(detail::lzfCompress(rest), rest.size()) != rest) __builtin_trap();
  return 0;
}
