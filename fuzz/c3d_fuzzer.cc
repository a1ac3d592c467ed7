// libFuzzer target for the C3D reader (io/c3d_reader.h): any bytes must give either a
// table that satisfies the contract or a one-line error naming the input, never a
// crash, a hang, a sanitizer report, an escaping exception or an unbounded allocation.
//
// An odd first byte starts from a valid file made by the project's writer (processor
// and storage from the second byte) and overwrites it with the rest of the input at
// the offsets it names (pairs: 16-bit offset, byte), so that the fuzzer reaches the
// parameter section and the data as well as the header. The table is read both whole
// and streamed in small chunks (size from the input), which must agree.

#include <glog/logging.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "io/c3d_reader.h"
#include "io/c3d_writer.h"

namespace {

shct::Trial Seed() {
  shct::Trial t;
  t.sample_rate_hz = 400.0;
  const size_t rows = 16;
  t.names = {"t", "H1_x", "H1_y", "H1_z", "W_x", "W_y", "W_z", "acc_1", "Voltage.2"};
  t.columns.assign(t.names.size(), std::vector<double>(rows));
  for (size_t r = 0; r < rows; ++r) {
    t.columns[0][r] = r / 400.0;
    for (size_t c = 1; c < 7; ++c) t.columns[c][r] = 100.0 * c + r;
    t.columns[7][r] = 2.5 + 0.01 * r;
    t.columns[8][r] = 1.0 - 0.01 * r;
  }
  t.columns[4][4] = std::numeric_limits<double>::quiet_NaN();
  return t;
}

void Check(const shct::StatusOr<shct::Trial>& trial, const shct::Warnings& warnings) {
  if (!trial.ok()) {
    const std::string& m = trial.status().message();
    CHECK_EQ(m.rfind("fuzz.c3d:", 0), 0u) << m;
    CHECK_EQ(m.find_first_of("\n\r"), std::string::npos) << m;
    return;
  }
  const shct::Trial& t = *trial;
  CHECK_EQ(t.names.size(), t.columns.size());
  CHECK_GE(t.frames(), 2u);
  for (const auto& c : t.columns) CHECK_EQ(c.size(), t.frames());
  const std::vector<double>& time = t.Column("t");
  CHECK_EQ(time[0], 0.0);
  for (size_t i = 1; i < time.size(); ++i) CHECK_LT(time[i - 1], time[i]);
  CHECK_GT(t.sample_rate_hz, 0.0);
  for (size_t k = 0; k < t.names.size(); ++k) {
    const bool may_gap = shct::ColumnMayHaveGaps(shct::ClassifyColumn(t.names[k]));
    for (double v : t.columns[k]) CHECK(std::isfinite(v) || (may_gap && std::isnan(v)));
  }
  for (const shct::Warning& w : warnings) {
    CHECK_EQ(w.message.rfind("fuzz.c3d: ", 0), 0u) << w.message;
    CHECK_EQ(w.message.find_first_of("\n\r"), std::string::npos) << w.message;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes;
  size_t chunk = 7;
  if (size >= 2 && (data[0] & 1)) {
    shct::C3dWriteOptions o;
    o.processor = static_cast<shct::c3d::Processor>(1 + (data[1] >> 1) % 3);
    o.float_storage = (data[1] & 1) != 0;
    o.analog_per_frame = 4;
    static const shct::Trial seed = Seed();
    shct::StatusOr<std::string> encoded = shct::EncodeTrialC3d(seed, o);
    CHECK(encoded.ok()) << encoded.status().message();
    bytes = *encoded;
    for (size_t i = 2; i + 2 < size; i += 3) {
      const size_t offset =
          (static_cast<size_t>(data[i]) << 8 | data[i + 1]) % bytes.size();
      bytes[offset] = static_cast<char>(data[i + 2]);
    }
    chunk = 1 + data[1] % 13;
  } else {
    bytes.assign(reinterpret_cast<const char*>(data), size);
  }
  shct::Warnings warnings;
  shct::StatusOr<shct::Trial> whole =
      shct::ParseTrialC3d(bytes, "fuzz.c3d", {}, &warnings);
  Check(whole, warnings);
  // Streamed in small chunks: the same table.
  shct::StatusOr<std::unique_ptr<shct::C3dTrialStream>> s =
      shct::C3dTrialStream::OpenBytes(bytes, "fuzz.c3d", {});
  if (!s.ok()) {
    CHECK(!whole.ok());
    return 0;
  }
  shct::Trial part;
  size_t rows = 0;
  for (;;) {
    shct::StatusOr<size_t> n = (*s)->Next(chunk, &part);
    if (!n.ok()) {
      CHECK(!whole.ok());
      return 0;
    }
    if (*n == 0) break;
    if (whole.ok()) {
      for (size_t c = 0; c < part.columns.size(); ++c)
        for (size_t r = 0; r < *n; ++r) {
          const double a = part.columns[c][r], b = whole->columns[c][rows + r];
          CHECK(a == b || (std::isnan(a) && std::isnan(b)))
              << part.names[c] << " " << rows + r;
        }
    }
    rows += *n;
  }
  if (whole.ok()) CHECK_EQ(rows, whole->frames());
  return 0;
}
