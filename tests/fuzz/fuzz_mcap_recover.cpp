// libFuzzer: `log recover` on arbitrary bytes. It may only refuse with
// LogError, and what it writes must read back as a complete log holding the
// messages it reports.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/recover.hpp"

namespace lg = tslam::hal::log;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto in = tslam::fuzz::writeScratch("damaged.mcap", data, size);
  const auto out = tslam::fuzz::scratchPath("recovered.mcap");
  lg::RecoveryReport report;
  try {
    report = lg::recoverLog(in, out);
  } catch (const lg::LogError&) {
    return 0;
  }
  const lg::McapReader recovered(out);  // throws (a finding) if recover wrote a broken log
  if (recovered.statistics().message_count != report.messages) __builtin_trap();
  return 0;
}
