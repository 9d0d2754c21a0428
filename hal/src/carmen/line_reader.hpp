#pragma once
// Line-by-line reading of a log file, plain or bzip2-compressed (decompressed
// as a stream: the whole text is never held in memory).
#include <filesystem>
#include <memory>
#include <string>

namespace tslam::hal::carmen::detail {

class LineReader {
 public:
  virtual ~LineReader() = default;
  // The next line without its '\n'; false at the end of the file.
  virtual bool nextLine(std::string& line) = 0;
  // Set when the file ended inside a compressed stream: what was lost.
  virtual std::string truncation() const { return {}; }
};

// Opens `path`, choosing bzip2 when the file starts with the "BZh" magic.
// Throws CarmenLogError when the file cannot be opened.
std::unique_ptr<LineReader> openLineReader(const std::filesystem::path& path);

}  // namespace tslam::hal::carmen::detail
