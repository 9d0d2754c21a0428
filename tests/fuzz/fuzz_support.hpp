#pragma once
// Shared by the fuzz targets that need a file (the MCAP reader maps one):
// the input written to a per-process file in /dev/shm (a tmpfs: no disk I/O).
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace tslam::fuzz {

inline std::filesystem::path scratchPath(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp";
  return dir / ("tslam-fuzz-" + std::to_string(::getpid()) + "-" + name);
}

inline std::filesystem::path writeScratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const auto path = scratchPath(name);
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                               static_cast<std::streamsize>(size));
  return path;
}

}  // namespace tslam::fuzz
