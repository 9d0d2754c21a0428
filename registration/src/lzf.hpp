#pragma once
// LZF, the compression of PCL's PCD `DATA binary_compressed`, written from
// the format's description. The data is a sequence of items, each led by a
// control byte:
//   000LLLLL                      L+1 literal bytes follow
//   LLLooooo oooooooo             copy L+2 bytes (L 1..6) from o+1 bytes back
//   111ooooo LLLLLLLL oooooooo    copy L+9 bytes (L 0..255) from o+1 bytes back
// A copy may overlap what it writes (a run of one repeated byte).
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace tslam::registration::detail {

// Malformed LZF data; the message says what is wrong and at which byte of
// the compressed data.
class LzfError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The most output one byte of LZF data can give (a 3-byte copy of 264
// bytes): a declared size above 88 times the compressed size is a lie,
// refused before anything is allocated for it.
constexpr std::size_t kLzfMaxExpansion = 88;

// Valid LZF of `input`: greedy matches found through a hash of the next
// three bytes (not liblzf's exact output, which no reader needs).
std::string lzfCompress(std::string_view input);
// The `output_size` bytes `input` decompresses to; LzfError when it is
// truncated, copies from before the start of the output, or gives more or
// fewer bytes than `output_size`. The caller bounds `output_size`.
std::string lzfDecompress(std::string_view input, std::size_t output_size);

}  // namespace tslam::registration::detail
