#pragma once
// Deterministic parallel loops: work is cut into chunks whose boundaries
// depend only on the problem size, never on the thread count, and each
// chunk's result has its own slot, so any reduction over the slots in chunk
// order gives the same bits for 1 or N threads.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace tslam::registration::detail {

constexpr std::size_t kChunkSize = 256;

inline std::size_t chunkCount(std::size_t n) { return (n + kChunkSize - 1) / kChunkSize; }

// Calls fn(chunk, begin, end) for every chunk of [0, n), on up to `threads`
// threads (the calling thread included).
template <typename Fn>
void forEachChunk(std::size_t n, int threads, Fn&& fn) {
  const std::size_t chunks = chunkCount(n);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t c = next++; c < chunks; c = next++) fn(c, c * kChunkSize, std::min(n, (c + 1) * kChunkSize));
  };
  const std::size_t extra =
      std::min<std::size_t>(chunks, static_cast<std::size_t>(std::max(threads, 1))) - (chunks > 0);
  std::vector<std::thread> pool;
  pool.reserve(extra);
  for (std::size_t t = 0; t < extra; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

}  // namespace tslam::registration::detail
