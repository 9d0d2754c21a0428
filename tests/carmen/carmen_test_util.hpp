#pragma once
// Helpers of the CARMEN tests: bzip2-compressing text as a log file would be.
#include <bzlib.h>

#include <stdexcept>
#include <string>

namespace tslam::test {

// block_size_100k: 1..9, bzip2's block size (a block decodes only whole).
inline std::string bzip2Compress(const std::string& text, int block_size_100k = 9) {
  std::string out(text.size() + text.size() / 100 + 1024, '\0');
  auto size = static_cast<unsigned>(out.size());
  const int rc = BZ2_bzBuffToBuffCompress(out.data(), &size, const_cast<char*>(text.data()),
                                          static_cast<unsigned>(text.size()), block_size_100k, 0, 0);
  if (rc != BZ_OK) throw std::runtime_error("bzip2 compression failed: " + std::to_string(rc));
  out.resize(size);
  return out;
}

}  // namespace tslam::test
