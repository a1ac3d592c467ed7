// Benchmarks of the trial CSV reader (SPEC §5.1, io/trial_csv.h) on a file shaped like
// a real helmet trial: t, acc_1..acc_20, gyro_1..gyro_3, enc_1, enc_2 at 10 kHz, volts
// printed with 6 decimals, encoder degrees with 4 (≈ 230 bytes per frame, so 1 GB is
// ~4.5 M frames, about 7.5 minutes at 10 kHz). Files are generated at run time in the
// temporary folder (fixed seed) and removed at exit.
//
//   BM_FromCharsFloor    the floor: std::from_chars over every field of the same buffer
//                        in memory, nothing stored, nothing checked.
//   BM_ParseTrialCsv     the reader on the same buffer in memory (the fair ratio).
//   BM_ReadTrialCsv      the reader from the file (page cache).
//   BM_TrialCsvStream    the stream, chunks of 65536 frames.
//   BM_*PeakMemory       peak heap bytes while reading files of 100k and 1M frames,
//                        counted by replacing operator new/delete in this program:
//                        the stream's stays flat, the whole-file reader's grows.
// bytes_per_second counts the file's bytes.

#include <benchmark/benchmark.h>
#include <malloc.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "io/trial_csv.h"

// ---------------------------------------------------------------------------------
// Heap accounting: live bytes and their peak.
namespace {
std::atomic<size_t> g_live_bytes{0};
std::atomic<size_t> g_peak_bytes{0};

void* CountedAlloc(size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  const size_t live =
      g_live_bytes.fetch_add(malloc_usable_size(p)) + malloc_usable_size(p);
  size_t peak = g_peak_bytes.load();
  while (live > peak && !g_peak_bytes.compare_exchange_weak(peak, live)) {
  }
  return p;
}
void CountedFree(void* p) {
  if (p == nullptr) return;
  g_live_bytes.fetch_sub(malloc_usable_size(p));
  std::free(p);
}
}  // namespace

void* operator new(size_t n) { return CountedAlloc(n); }
void* operator new[](size_t n) { return CountedAlloc(n); }
void operator delete(void* p) noexcept { CountedFree(p); }
void operator delete[](void* p) noexcept { CountedFree(p); }
void operator delete(void* p, size_t) noexcept { CountedFree(p); }
void operator delete[](void* p, size_t) noexcept { CountedFree(p); }

namespace shct {
namespace {

constexpr int kAcc = 20, kGyro = 3, kEnc = 2;

// A trial file of `frames` frames; made once per length, removed at exit.
class TrialFiles {
 public:
  ~TrialFiles() {
    for (const auto& [frames, path] : paths_) std::remove(path.c_str());
  }
  const std::string& Path(size_t frames) {
    auto it = paths_.find(frames);
    if (it != paths_.end()) return it->second;
    const std::string path = "/tmp/shct_trial_reader_benchmark_" +
                             std::to_string(frames) + "_" + std::to_string(::getpid()) +
                             ".csv";
    Write(path, frames);
    return paths_[frames] = path;
  }
  const std::string& Text(size_t frames) {
    auto it = texts_.find(frames);
    if (it != texts_.end()) return it->second;
    std::ifstream in(Path(frames), std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)),
                     std::istreambuf_iterator<char>());
    return texts_[frames] = std::move(text);
  }

 private:
  static void Write(const std::string& path, size_t frames) {
    std::mt19937_64 rng(2026);
    std::uniform_real_distribution<double> volts(0.5, 4.5), degrees(-90, 90);
    std::string out = "# synthetic trial for the reader benchmark\nt";
    for (int i = 1; i <= kAcc; ++i) out += ",acc_" + std::to_string(i);
    for (int i = 1; i <= kGyro; ++i) out += ",gyro_" + std::to_string(i);
    for (int i = 1; i <= kEnc; ++i) out += ",enc_" + std::to_string(i);
    out += '\n';
    std::FILE* f = std::fopen(path.c_str(), "wb");
    char buf[32];
    const auto put = [&](double v, int decimals) {
      out.append(buf, std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed,
                                    decimals)
                          .ptr);
    };
    for (size_t k = 0; k < frames; ++k) {
      put(static_cast<double>(k) * 1e-4, 6);
      for (int i = 0; i < kAcc + kGyro; ++i) {
        out += ',';
        put(volts(rng), 6);
      }
      for (int i = 0; i < kEnc; ++i) {
        out += ',';
        put(degrees(rng), 4);
      }
      out += '\n';
      if (out.size() > (1 << 20)) {
        std::fwrite(out.data(), 1, out.size(), f);
        out.clear();
      }
    }
    std::fwrite(out.data(), 1, out.size(), f);
    std::fclose(f);
  }
  std::map<size_t, std::string> paths_, texts_;
};

TrialFiles& Files() {
  static TrialFiles* files = new TrialFiles();  // removed by atexit below
  static bool registered = [] {
    std::atexit([] { delete files; });
    return true;
  }();
  (void)registered;
  return *files;
}

size_t FileBytes(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<size_t>(st.st_size) : 0;
}

constexpr size_t kFrames = 100000;

void BM_FromCharsFloor(benchmark::State& state) {
  const std::string& text = Files().Text(kFrames);
  // Skip the comment and the header, as the reader does (not timed).
  size_t start = text.find('\n');
  start = text.find('\n', start + 1) + 1;
  size_t fields = 0;
  for (auto _ : state) {
    const char* p = text.data() + start;
    const char* const end = text.data() + text.size();
    double sum = 0.0;
    fields = 0;
    while (p < end) {
      double v;
      const std::from_chars_result r = std::from_chars(p, end, v);
      sum += v;
      ++fields;
      p = r.ptr + 1;  // the ',' or '\n' after the field
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["fields"] = static_cast<double>(fields);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * text.size()));
}
BENCHMARK(BM_FromCharsFloor)->Unit(benchmark::kMillisecond);

// The floor from the file: fread in 1 MiB blocks (as the reader does), from_chars over
// every field; a block's unfinished last line is carried to the next.
void BM_FromCharsFloorFile(benchmark::State& state) {
  const std::string& path = Files().Path(kFrames);
  std::vector<char> buf(size_t{1} << 20);
  for (auto _ : state) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    double sum = 0.0;
    size_t keep = 0, lines = 0;
    for (;;) {
      const size_t got = std::fread(buf.data() + keep, 1, buf.size() - keep, f);
      if (got == 0) break;
      const char* p = buf.data();
      const char* const end = buf.data() + keep + got;
      const char* const last_nl = static_cast<const char*>(memrchr(p, '\n', end - p));
      while (p < last_nl) {
        if (lines < 2) {  // the comment and the header
          p = static_cast<const char*>(std::memchr(p, '\n', last_nl + 1 - p)) + 1;
          ++lines;
          continue;
        }
        double v;
        p = std::from_chars(p, last_nl, v).ptr + 1;
        sum += v;
      }
      keep = end - (last_nl + 1);
      std::memmove(buf.data(), last_nl + 1, keep);
    }
    std::fclose(f);
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * FileBytes(path)));
}
BENCHMARK(BM_FromCharsFloorFile)->Unit(benchmark::kMillisecond);

void BM_ParseTrialCsv(benchmark::State& state) {
  const std::string& text = Files().Text(kFrames);
  for (auto _ : state) {
    StatusOr<Trial> trial = ParseTrialCsv(text, "benchmark.csv", {}, nullptr);
    if (!trial.ok()) state.SkipWithError(trial.status().message().c_str());
    benchmark::DoNotOptimize(trial);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * text.size()));
}
BENCHMARK(BM_ParseTrialCsv)->Unit(benchmark::kMillisecond);

void BM_ReadTrialCsv(benchmark::State& state) {
  const std::string& path = Files().Path(kFrames);
  const size_t bytes = FileBytes(path);
  for (auto _ : state) {
    StatusOr<Trial> trial = ReadTrialCsv(path, {}, nullptr);
    if (!trial.ok()) state.SkipWithError(trial.status().message().c_str());
    benchmark::DoNotOptimize(trial);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes));
}
BENCHMARK(BM_ReadTrialCsv)->Unit(benchmark::kMillisecond);

// Reads the whole file through the stream; returns the frames read.
size_t Stream(const std::string& path, benchmark::State& state) {
  StatusOr<std::unique_ptr<TrialCsvStream>> stream = TrialCsvStream::Open(path, {});
  if (!stream.ok()) {
    state.SkipWithError(stream.status().message().c_str());
    return 0;
  }
  Trial chunk;
  size_t frames = 0;
  for (;;) {
    StatusOr<size_t> n = (*stream)->Next(65536, &chunk);
    if (!n.ok()) {
      state.SkipWithError(n.status().message().c_str());
      return frames;
    }
    if (*n == 0) break;
    benchmark::DoNotOptimize(chunk.columns[1][*n - 1]);
    frames += *n;
  }
  return frames;
}

void BM_TrialCsvStream(benchmark::State& state) {
  const std::string& path = Files().Path(kFrames);
  const size_t bytes = FileBytes(path);
  for (auto _ : state) benchmark::DoNotOptimize(Stream(path, state));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes));
}
BENCHMARK(BM_TrialCsvStream)->Unit(benchmark::kMillisecond);

void BM_TrialCsvStreamPeakMemory(benchmark::State& state) {
  const size_t frames = static_cast<size_t>(state.range(0));
  const std::string& path = Files().Path(frames);
  size_t peak = 0;
  for (auto _ : state) {
    const size_t base = g_live_bytes.load();
    g_peak_bytes.store(base);
    benchmark::DoNotOptimize(Stream(path, state));
    peak = g_peak_bytes.load() - base;
  }
  state.counters["peak_heap_MB"] = static_cast<double>(peak) / 1e6;
  state.counters["file_MB"] = static_cast<double>(FileBytes(path)) / 1e6;
}
BENCHMARK(BM_TrialCsvStreamPeakMemory)
    ->Arg(100000)
    ->Arg(1000000)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

void BM_ReadTrialCsvPeakMemory(benchmark::State& state) {
  const size_t frames = static_cast<size_t>(state.range(0));
  const std::string& path = Files().Path(frames);
  size_t peak = 0;
  for (auto _ : state) {
    const size_t base = g_live_bytes.load();
    g_peak_bytes.store(base);
    {
      StatusOr<Trial> trial = ReadTrialCsv(path, {}, nullptr);
      if (!trial.ok()) state.SkipWithError(trial.status().message().c_str());
    }
    peak = g_peak_bytes.load() - base;
  }
  state.counters["peak_heap_MB"] = static_cast<double>(peak) / 1e6;
  state.counters["file_MB"] = static_cast<double>(FileBytes(path)) / 1e6;
}
BENCHMARK(BM_ReadTrialCsvPeakMemory)
    ->Arg(100000)
    ->Arg(1000000)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace shct

BENCHMARK_MAIN();
