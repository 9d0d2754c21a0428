// Field-log write throughput for a full sensor suite at real rates:
// VLP-16 raw packets (754/s, 1206 bytes), IMU 200 Hz, wheel encoders 100 Hz,
// radiation 1 Hz, optionally an RGB-D camera (640x480, 5 Hz). One iteration
// records 60 s of survey through the Recorder as fast as it goes and reports
//   MB/s, messages/s       throughput of the writer (all threads)
//   cpu_per_survey_s       process CPU seconds per second of survey: the
//                          share of one core the recorder costs at real rates
//   MB_per_hour            log size per hour of survey
// Run: build/.../tests/log/bench_log [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "tslam/hal/log/recorder.hpp"

using namespace tslam::hal;
using namespace tslam::hal::log;

namespace {

constexpr double kSurveySeconds = 60.0;

double processCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto secs = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return secs(usage.ru_utime) + secs(usage.ru_stime);
}

// A VLP-16 data packet as the sensor sends it in a 4 m wide tunnel: 12
// blocks of flag, azimuth and 32 (distance in 2 mm, reflectivity) returns,
// then a microsecond timestamp and the factory bytes. Ranges carry
// centimetre noise, so compression sees what it would see in the field.
LidarPacket vlp16Packet(std::uint32_t index, std::mt19937& rng) {
  std::normal_distribution<double> noise_m(0.0, 0.015);
  LidarPacket p;
  p.bytes.reserve(1206);
  const auto put16 = [&](std::uint16_t v) {
    p.bytes.push_back(static_cast<std::uint8_t>(v & 0xFF));
    p.bytes.push_back(static_cast<std::uint8_t>(v >> 8));
  };
  for (int block = 0; block < 12; ++block) {
    const double azimuth_deg = std::fmod((index * 12 + block) * 0.4, 360.0);
    put16(0xEEFF);
    put16(static_cast<std::uint16_t>(azimuth_deg * 100));
    for (int laser = 0; laser < 32; ++laser) {
      const double a = azimuth_deg * M_PI / 180.0;
      const double range_m = std::min(100.0, 2.0 / std::max(0.05, std::abs(std::sin(a)))) + noise_m(rng);
      put16(static_cast<std::uint16_t>(std::max(0.0, range_m) / 0.002));
      p.bytes.push_back(static_cast<std::uint8_t>(20 + laser + static_cast<int>(rng() % 8)));
    }
  }
  const std::uint32_t usec = index * 1327;
  for (int k = 0; k < 4; ++k) p.bytes.push_back(static_cast<std::uint8_t>(usec >> (8 * k)));
  p.bytes.push_back(0x37);  // strongest return
  p.bytes.push_back(0x22);  // VLP-16
  return p;
}

RgbdFrame cameraFrame(std::uint32_t index, std::mt19937& rng) {
  RgbdFrame f;
  f.intrinsics = {640, 480, 615.0, 615.0, 320.0, 240.0, 0.001};
  f.rgb.resize(640 * 480 * 3);
  f.depth.resize(640 * 480);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const auto i = static_cast<std::size_t>(y * 640 + x);
      const auto shade = static_cast<std::uint8_t>((x + y + index) / 8 + rng() % 12);
      f.rgb[3 * i] = shade;
      f.rgb[3 * i + 1] = static_cast<std::uint8_t>(shade / 2);
      f.rgb[3 * i + 2] = static_cast<std::uint8_t>(200 - shade / 4);
      f.depth[i] = static_cast<std::uint16_t>(2000 + 3 * std::abs(x - 320) + rng() % 10);
    }
  return f;
}

// Every message of the survey in stamp order.
std::vector<SensorMessage> surveyMinute(bool with_camera) {
  std::mt19937 rng(42);
  std::vector<SensorMessage> out;
  const auto ns = [](double s) { return timeFromSeconds(s); };
  for (std::uint32_t i = 0; i < kSurveySeconds * 754; ++i) {
    LidarPacket p = vlp16Packet(i, rng);
    p.stamp = ns(i / 754.0);
    out.push_back(std::move(p));
  }
  std::normal_distribution<double> n(0.0, 0.01);
  for (int i = 0; i < kSurveySeconds * 200; ++i)
    out.push_back(ImuSample{ns(i / 200.0), {n(rng), n(rng), 0.02 + n(rng)}, {0.1 + n(rng), n(rng), 9.81 + n(rng)}});
  for (int i = 0; i < kSurveySeconds * 100; ++i)
    out.push_back(EncoderTicks{ns(i / 100.0), 2, {i * 41LL + static_cast<int>(rng() % 3), i * 40LL, 0, 0}});
  for (int i = 0; i < kSurveySeconds; ++i)
    out.push_back(RadiationReading{ns(i + 1.0), 100u + static_cast<unsigned>(rng() % 20), 1.0, 0.12 + n(rng)});
  if (with_camera)
    for (std::uint32_t i = 0; i < kSurveySeconds * 5; ++i) {
      RgbdFrame f = cameraFrame(i, rng);
      f.stamp = ns(i / 5.0);
      out.push_back(std::move(f));
    }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return stampOf(a) < stampOf(b); });
  return out;
}

void BM_RecordSurvey(benchmark::State& state) {
  const auto compression = static_cast<Compression>(state.range(0));
  const bool with_camera = state.range(1) != 0;
  const std::vector<SensorMessage> survey = surveyMinute(with_camera);
  const auto path =
      std::filesystem::temp_directory_path() / ("tslam_bench_log_" + std::to_string(::getpid()) + ".mcap");
  RecorderConfig config;
  config.compression = compression;
  config.min_free_space_mb = 0;
  config.queue_max_messages = survey.size();  // measure the writer, not drops
  config.queue_max_bytes = std::uint64_t{8} << 30;
  double cpu = 0, bytes = 0, payload = 0;
  std::uint64_t dropped = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<SensorMessage> copy = survey;
    state.ResumeTiming();
    const double cpu_start = processCpuSeconds();
    Recorder recorder(path, config);
    for (SensorMessage& m : copy) recorder.record(std::move(m));
    recorder.close();
    cpu += processCpuSeconds() - cpu_start;
    const RecorderStats stats = recorder.stats();
    bytes += static_cast<double>(stats.bytes);
    dropped += stats.dropped;
  }
  for (const SensorMessage& m : survey) payload += static_cast<double>(encodeMessage(m).size());
  std::filesystem::remove(path);
  const double n = static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * survey.size()));
  state.SetBytesProcessed(static_cast<std::int64_t>(n * payload));
  state.counters["cpu_per_survey_s"] = cpu / n / kSurveySeconds;
  state.counters["MB_per_hour"] = bytes / n / kSurveySeconds * 3600.0 / 1e6;
  state.counters["payload_MB_per_hour"] = payload / kSurveySeconds * 3600.0 / 1e6;
  state.counters["ratio"] = bytes / n / payload;
  state.counters["dropped"] = static_cast<double>(dropped);
  state.SetLabel(std::string(compressionName(compression)[0] ? compressionName(compression) : "none") +
                 (with_camera ? " +camera 640x480@5Hz" : " lidar-packets+imu+encoders+radiation"));
}

}  // namespace

BENCHMARK(BM_RecordSurvey)
    ->ArgsProduct({{static_cast<int>(Compression::zstd), static_cast<int>(Compression::lz4),
                    static_cast<int>(Compression::none)},
                   {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);

BENCHMARK_MAIN();
