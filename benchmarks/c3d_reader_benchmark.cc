// Reading a C3D trial against reading the same values from CSV (issue 10: at least 5×
// faster). One synthetic SO-like trial, generated at run time (fixed seed) in the
// temporary folder and removed at exit: 12 markers at 200 Hz and 23 analog channels
// (20 accelerometers, 3 gyros) at 1000 Hz, 60 s — a 60,000-row table of 60 columns.
// The CSV file holds exactly the table the C3D reader returns (read back, then written
// with WriteTrialCsv), so both benchmarks produce the same values.
//
//   BM_ReadTrialC3d    ReadTrialC3d (float storage), whole file into a Trial.
//   BM_ReadTrialC3dInt the same in 16-bit integer storage.
//   BM_C3dStream       C3dTrialStream in chunks of 4096 rows (bounded memory), the
//                      chunk reused as kinematics does: no fresh memory per value.
//   BM_ReadTrialCsv    ReadTrialCsv of the same table.
//   BM_CsvStream       TrialCsvStream, chunks of 4096 rows reused (as BM_C3dStream).
// bytes_per_second counts each file's own bytes; items_per_second the values (rows ×
// columns), the fair comparison of the two formats. The whole-file benchmarks make a
// fresh Trial every iteration, as one real read does, so they include the first touch
// of its 29 MB of columns (~7,000 new 4 KiB pages; the C3D reader asks for huge pages
// where the kernel allows, see FreshColumns in io/c3d_reader.cc). For one run each way,
// as the issue asks: --benchmark_min_time=0 (a single iteration per benchmark).

#include <benchmark/benchmark.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "io/c3d_reader.h"
#include "io/c3d_writer.h"
#include "io/trial_csv.h"

namespace shct {
namespace {

constexpr size_t kK = 5, kPointFrames = 12000, kRows = kK * kPointFrames;
constexpr int kMarkers = 12, kChannels = 23;

size_t FileBytes(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<size_t>(st.st_size) : 0;
}

struct Files {
  std::string c3d, c3d_int, csv;
  Files() {
    const std::string base = "/tmp/shct_c3d_bench_" + std::to_string(::getpid());
    c3d = base + ".c3d";
    c3d_int = base + "_int.c3d";
    csv = base + ".csv";
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, 1.0);
    Trial t;
    t.sample_rate_hz = 1000.0;
    t.names.push_back("t");
    t.columns.emplace_back(kRows);
    for (size_t r = 0; r < kRows; ++r) t.columns[0][r] = r / 1000.0;
    for (int m = 0; m < kMarkers; ++m) {
      for (int c = 0; c < 3; ++c) {
        t.names.push_back("helmet:M" + std::to_string(m) + "_" + "xyz"[c]);
        std::vector<double> v(kRows);
        for (size_t r = 0; r < kRows; ++r)
          v[r] = 800.0 * std::sin(0.3 * r / 1000.0 + m + c) + 0.4 * noise(rng);
        t.columns.push_back(std::move(v));
      }
    }
    const double q = 5.0 / 65536.0;
    for (int a = 0; a < kChannels; ++a) {
      t.names.push_back("Voltage." + std::to_string(a + 1));
      std::vector<double> v(kRows);
      for (size_t r = 0; r < kRows; ++r)
        v[r] = q *
               std::round(
                   (2.5 + 0.02 * std::sin(2.0 * r / 1000.0 + a) + 4e-4 * noise(rng)) / q);
      t.columns.push_back(std::move(v));
    }
    C3dWriteOptions o;
    o.analog_per_frame = kK;
    if (!WriteTrialC3d(c3d, t, o).ok()) std::abort();
    o.float_storage = false;
    if (!WriteTrialC3d(c3d_int, t, o).ok()) std::abort();
    StatusOr<Trial> table = ReadTrialC3d(c3d, {}, nullptr);
    if (!table.ok() || !WriteTrialCsv(csv, *table).ok()) std::abort();
  }
  ~Files() {
    std::remove(c3d.c_str());
    std::remove(c3d_int.c_str());
    std::remove(csv.c_str());
  }
};

Files& TheFiles() {
  static Files files;
  return files;
}

constexpr double kValues = static_cast<double>(kRows) * (1 + 3 * kMarkers + kChannels);

void Count(benchmark::State& state, const std::string& path) {
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * FileBytes(path)));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kValues));
  state.counters["MB"] = FileBytes(path) / 1e6;
}

void BM_ReadTrialC3d(benchmark::State& state) {
  const std::string& path = TheFiles().c3d;
  for (auto _ : state) {
    StatusOr<Trial> t = ReadTrialC3d(path, {}, nullptr);
    if (!t.ok() || t->frames() != kRows) state.SkipWithError("read failed");
    benchmark::DoNotOptimize(t);
  }
  Count(state, path);
}
BENCHMARK(BM_ReadTrialC3d)->Unit(benchmark::kMillisecond);

void BM_ReadTrialC3dInt(benchmark::State& state) {
  const std::string& path = TheFiles().c3d_int;
  for (auto _ : state) {
    StatusOr<Trial> t = ReadTrialC3d(path, {}, nullptr);
    if (!t.ok() || t->frames() != kRows) state.SkipWithError("read failed");
    benchmark::DoNotOptimize(t);
  }
  Count(state, path);
}
BENCHMARK(BM_ReadTrialC3dInt)->Unit(benchmark::kMillisecond);

void BM_C3dStream(benchmark::State& state) {
  const std::string& path = TheFiles().c3d;
  Trial chunk;
  for (auto _ : state) {
    StatusOr<std::unique_ptr<C3dTrialStream>> s = C3dTrialStream::Open(path, {});
    if (!s.ok()) state.SkipWithError("open failed");
    size_t rows = 0;
    for (;;) {
      StatusOr<size_t> n = (*s)->Next(4096, &chunk);
      if (!n.ok() || *n == 0) break;
      rows += *n;
    }
    if (rows != kRows) state.SkipWithError("short read");
  }
  Count(state, path);
}
BENCHMARK(BM_C3dStream)->Unit(benchmark::kMillisecond);

void BM_ReadTrialCsv(benchmark::State& state) {
  const std::string& path = TheFiles().csv;
  for (auto _ : state) {
    StatusOr<Trial> t = ReadTrialCsv(path, {}, nullptr);
    if (!t.ok() || t->frames() != kRows) state.SkipWithError("read failed");
    benchmark::DoNotOptimize(t);
  }
  Count(state, path);
}
BENCHMARK(BM_ReadTrialCsv)->Unit(benchmark::kMillisecond);

void BM_CsvStream(benchmark::State& state) {
  const std::string& path = TheFiles().csv;
  Trial chunk;
  for (auto _ : state) {
    StatusOr<std::unique_ptr<TrialCsvStream>> s = TrialCsvStream::Open(path, {});
    if (!s.ok()) state.SkipWithError("open failed");
    size_t rows = 0;
    for (;;) {
      StatusOr<size_t> n = (*s)->Next(4096, &chunk);
      if (!n.ok() || *n == 0) break;
      rows += *n;
    }
    if (rows != kRows) state.SkipWithError("short read");
  }
  Count(state, path);
}
BENCHMARK(BM_CsvStream)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace shct

BENCHMARK_MAIN();
