// The C3D writer (io/c3d_writer.h) and reader together: the three processor types ×
// two storages round-trip a known table, continuations (LABELS2), and malformed files
// give one-line errors naming the byte offset or parameter. Ground truth: the table
// written (values chosen to be exact in float32 / on the integer grid), and hand-made
// bytes for the DEC float conversion.

#include "io/c3d_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "io/c3d_format.h"
#include "io/c3d_reader.h"

namespace shct {
namespace {

using c3d::Processor;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// 2 markers, 2 analog channels, k = 4 analog samples per point frame, 6 point frames at
// 250 Hz (table at 1000 Hz). Values are multiples of 1/16 mm (exact in float32 and on
// a 1/16 mm integer grid (1200.25 mm = 19204 counts)) and of the 16-bit ADC step 5/65536
// V.
Trial Table() {
  const size_t k = 4, frames = 6, rows = k * frames;
  Trial t;
  t.sample_rate_hz = 1000.0;
  std::vector<double> time(rows), ax(rows), ay(rows), az(rows), bx(rows), by(rows),
      bz(rows), v1(rows), v2(rows);
  const double q = 5.0 / 65536.0;
  for (size_t r = 0; r < rows; ++r) {
    time[r] = r / 1000.0;
    const double f = static_cast<double>(r / k);  // point value held over the frame
    ax[r] = 100.0 + f / 16.0;
    ay[r] = -250.5 - 3.0 * f / 16.0;
    az[r] = 1200.25;
    bx[r] = -7.0 + f;
    by[r] = 3.0;
    bz[r] = 0.5 * f;
    v1[r] = q * static_cast<double>(30000 + 7 * r);
    v2[r] = q * static_cast<double>(65535 - r);
  }
  // Marker B invalid at point frame 2 (rows 8–11).
  for (size_t r = 8; r < 12; ++r) bx[r] = by[r] = bz[r] = kNaN;
  t.names = {"t", "A_x", "A_y", "A_z", "B_x", "B_y", "B_z", "acc_1", "Voltage.2"};
  t.columns = {time, ax, ay, az, bx, by, bz, v1, v2};
  return t;
}

class C3dRoundTrip : public ::testing::TestWithParam<std::tuple<Processor, bool>> {};

TEST_P(C3dRoundTrip, EveryProcessorAndStorage) {
  const auto [proc, float_storage] = GetParam();
  const Trial in = Table();
  C3dWriteOptions o;
  o.processor = proc;
  o.float_storage = float_storage;
  o.analog_per_frame = 4;
  o.point_scale_mm = 1.0 / 16.0;  // integer storage: the values' own grid
  StatusOr<std::string> bytes = EncodeTrialC3d(in, o);
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  // The processor type is byte 4 of the parameter section (block 2): 83 + type.
  EXPECT_EQ(static_cast<uint8_t>((*bytes)[512 + 3]), 83 + static_cast<int>(proc));

  Warnings w;
  StatusOr<std::unique_ptr<C3dTrialStream>> s =
      C3dTrialStream::OpenBytes(*bytes, "rt.c3d", {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ((*s)->info().processor, proc);
  EXPECT_EQ((*s)->info().float_storage, float_storage);
  EXPECT_DOUBLE_EQ((*s)->info().point_rate_hz, 250.0);
  EXPECT_EQ((*s)->info().point_frames, 6u);
  StatusOr<Trial> out = ParseTrialC3d(*bytes, "rt.c3d", {}, &w);
  ASSERT_TRUE(out.ok()) << out.status().message();
  ASSERT_EQ(out->frames(), 24u);
  EXPECT_DOUBLE_EQ(out->sample_rate_hz, 1000.0);
  // Analog: every sample exact (ADC grid; float32 holds 16-bit codes exactly).
  for (size_t r = 0; r < 24; ++r) {
    EXPECT_EQ(out->Column("acc_1")[r], in.Column("acc_1")[r]) << r;
    EXPECT_EQ(out->Column("Voltage.2")[r], in.Column("Voltage.2")[r]) << r;
    EXPECT_NEAR(out->Column("t")[r], r / 1000.0, 1e-15);
  }
  // Markers: exact at point rows, linear in between, gaps kept.
  for (size_t f = 0; f < 6; ++f) {
    EXPECT_EQ(out->Column("A_x")[4 * f], 100.0 + f / 16.0);
    EXPECT_EQ(out->Column("A_z")[4 * f], 1200.25);
  }
  EXPECT_DOUBLE_EQ(out->Column("A_x")[4 * 3 + 1], 100.0 + (3.0 + 0.25) / 16.0);
  EXPECT_DOUBLE_EQ(out->Column("A_y")[4 * 1 + 2], -250.5 - 3.0 * 1.5 / 16.0);
  EXPECT_TRUE(std::isnan(out->Column("B_x")[8]));
  EXPECT_TRUE(std::isnan(out->Column("B_x")[5]));  // interpolating towards the gap
  EXPECT_TRUE(std::isnan(out->Column("B_z")[11]));
  EXPECT_EQ(out->Column("B_x")[12], -7.0 + 3.0);
  EXPECT_TRUE(std::isnan(out->Column("A_x")[21]));  // after the last point frame
}

INSTANTIATE_TEST_SUITE_P(AllProcessors,
                         C3dRoundTrip,
                         ::testing::Combine(::testing::Values(Processor::kIntel,
                                                              Processor::kDec,
                                                              Processor::kMips),
                                            ::testing::Bool()));

// Streamed in chunks of every size from 1 to 9 rows (most cutting a point frame's k = 4
// rows in two), each row is the table's own: analog exact, markers exact at point rows
// and (1 − s/4)·p_f + (s/4)·p_{f+1} between (hand-derived from Table(): A_x at frame f
// is 100 + f/16, so 100 + (f + s/4)/16), gaps kept. Guards the frame-by-frame marker
// loop, which must resume mid-frame where a chunk ends.
TEST(C3dReader, ChunksOfAnySizeResumeMidFrame) {
  const Trial in = Table();
  C3dWriteOptions o;
  o.analog_per_frame = 4;
  StatusOr<std::string> bytes = EncodeTrialC3d(in, o);
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  for (size_t chunk_rows = 1; chunk_rows <= 9; ++chunk_rows) {
    StatusOr<std::unique_ptr<C3dTrialStream>> s =
        C3dTrialStream::OpenBytes(*bytes, "chunks.c3d", {});
    ASSERT_TRUE(s.ok()) << s.status().message();
    Trial chunk;
    size_t row = 0;
    for (;;) {
      StatusOr<size_t> n = (*s)->Next(chunk_rows, &chunk);
      ASSERT_TRUE(n.ok()) << n.status().message();
      if (*n == 0) break;
      for (size_t i = 0; i < *n; ++i, ++row) {
        SCOPED_TRACE("chunk " + std::to_string(chunk_rows) + " row " +
                     std::to_string(row));
        const size_t f = row / 4, sub = row % 4;
        EXPECT_EQ(chunk.Column("acc_1")[i], in.Column("acc_1")[row]);
        EXPECT_EQ(chunk.Column("Voltage.2")[i], in.Column("Voltage.2")[row]);
        const double a_x = chunk.Column("A_x")[i];
        if (sub == 0) {
          EXPECT_EQ(a_x, 100.0 + f / 16.0);
        } else if (f + 1 < 6) {
          EXPECT_DOUBLE_EQ(a_x, 100.0 + (f + sub / 4.0) / 16.0);
        } else {
          EXPECT_TRUE(std::isnan(a_x));  // after the last point frame
        }
        // B is invalid at frame 2: rows 5–11 touch it (interpolating from or to it).
        EXPECT_EQ(std::isnan(chunk.Column("B_x")[i]),
                  (row >= 5 && row <= 11) || row > 20);
      }
    }
    EXPECT_EQ(row, 24u);
  }
}

// A chunk whose columns must grow (a small chunk, then a larger one) holds only the new
// rows: the old ones are dropped, not kept in front. Truth: Table()'s rows 3–23.
TEST(C3dReader, GrowingChunkHoldsOnlyTheNewRows) {
  const Trial in = Table();
  C3dWriteOptions o;
  o.analog_per_frame = 4;
  StatusOr<std::string> bytes = EncodeTrialC3d(in, o);
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  StatusOr<std::unique_ptr<C3dTrialStream>> s =
      C3dTrialStream::OpenBytes(*bytes, "grow.c3d", {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  Trial chunk;
  ASSERT_EQ(*(*s)->Next(3, &chunk), 3u);
  StatusOr<size_t> n = (*s)->Next(100, &chunk);
  ASSERT_TRUE(n.ok()) << n.status().message();
  ASSERT_EQ(*n, 21u);
  ASSERT_EQ(chunk.frames(), 21u);
  for (size_t i = 0; i < 21; ++i) {
    EXPECT_EQ(chunk.Column("Voltage.2")[i], in.Column("Voltage.2")[3 + i]) << i;
    EXPECT_NEAR(chunk.Column("t")[i], (3 + i) / 1000.0, 1e-15) << i;
  }
  EXPECT_EQ(chunk.Column("A_z")[1], 1200.25);  // row 4: point frame 1
}

TEST(C3dFormat, DecFloatsByHand) {
  // VAX F_floating 1.0: exponent 129 (bias 128, fraction 0.1₂), sign 0 → word 1 =
  // 0x4080, word 2 = 0, each little-endian: bytes 80 40 00 00.
  const uint8_t one[4] = {0x80, 0x40, 0x00, 0x00};
  EXPECT_EQ(c3d::GetFloat(one, Processor::kDec), 1.0f);
  // −0.75 = −0.11₂ × 2⁰: exponent 128, fraction bits 1000…: word 1 = 0xC040.
  const uint8_t m075[4] = {0x40, 0xC0, 0x00, 0x00};
  EXPECT_EQ(c3d::GetFloat(m075, Processor::kDec), -0.75f);
  const uint8_t zero[4] = {0, 0, 0, 0};
  EXPECT_EQ(c3d::GetFloat(zero, Processor::kDec), 0.0f);
  uint8_t b[4];
  ASSERT_TRUE(c3d::PutFloat(1.0f, Processor::kDec, b));
  EXPECT_EQ(std::memcmp(b, one, 4), 0);
  // MIPS: big-endian IEEE 1.0 = 3F 80 00 00.
  const uint8_t mips_one[4] = {0x3F, 0x80, 0x00, 0x00};
  EXPECT_EQ(c3d::GetFloat(mips_one, Processor::kMips), 1.0f);
  EXPECT_FALSE(c3d::PutFloat(3e38f, Processor::kDec, b));  // beyond DEC's 1.7e38
}

TEST(C3dWriter, ManyPointsUseLabelsContinuations) {
  Trial t;
  t.sample_rate_hz = 100.0;
  t.names = {"t"};
  t.columns = {{0.0, 0.01, 0.02}};
  for (int m = 0; m < 300; ++m) {
    for (const char* c : {"_x", "_y", "_z"}) {
      t.names.push_back("M" + std::to_string(m) + c);
      t.columns.push_back({1.0 * m, 2.0 * m, 3.0 * m});
    }
  }
  StatusOr<std::string> bytes = EncodeTrialC3d(t, {});
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  StatusOr<std::unique_ptr<C3dTrialStream>> s =
      C3dTrialStream::OpenBytes(*bytes, "m.c3d", {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_NE((*s)->info().Find("POINT", "LABELS2"), nullptr);
  EXPECT_EQ((*s)->info().Find("POINT", "LABELS")->strings.size(), 255u);
  ASSERT_EQ((*s)->info().point_labels.size(), 300u);
  EXPECT_EQ((*s)->info().point_labels[299], "M299");
  StatusOr<Trial> out = ParseTrialC3d(*bytes, "m.c3d", {}, nullptr);
  ASSERT_TRUE(out.ok()) << out.status().message();
  EXPECT_EQ(out->Column("M299_z")[2], 3.0 * 299);
}

TEST(C3dWriter, RefusesWhatItCannotStore) {
  Trial t = Table();
  C3dWriteOptions o;
  o.analog_per_frame = 5;  // 24 rows are not whole frames of 5
  EXPECT_THAT(EncodeTrialC3d(t, o, "x.c3d").status().message(),
              HasSubstr("x.c3d: not written as C3D: 24 frames are not a whole number"));
  o.analog_per_frame = 4;
  o.float_storage = false;
  t.MutableColumn("acc_1")[3] = 6.0;  // beyond 65536 × 5/65536 V
  EXPECT_THAT(
      EncodeTrialC3d(t, o, "x.c3d").status().message(),
      HasSubstr("column 'acc_1' frame 3: 6 V is outside the 16-bit range [0, 5) V"));
}

// Malformed files: one line, the file and the byte offset or the parameter.
class C3dMalformed : public ::testing::Test {
 protected:
  std::string Good() {
    C3dWriteOptions o;
    o.analog_per_frame = 4;
    StatusOr<std::string> b = EncodeTrialC3d(Table(), o);
    EXPECT_TRUE(b.ok());
    return *b;
  }
  std::string Error(const std::string& bytes) {
    StatusOr<Trial> t = ParseTrialC3d(bytes, "bad.c3d", {}, nullptr);
    EXPECT_FALSE(t.ok());
    const std::string m = t.ok() ? "" : t.status().message();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  }
};

TEST_F(C3dMalformed, HeaderAndSections) {
  EXPECT_EQ(Error("short"),
            "bad.c3d: byte 0: expected a C3D header of 512 bytes, the file has 5");
  std::string b = Good();
  b[1] = 0;
  EXPECT_EQ(Error(b), "bad.c3d: byte 1: expected the C3D key 0x50, found 0x00");
  b = Good();
  b[512 + 3] = 90;
  EXPECT_EQ(Error(b),
            "bad.c3d: byte 515: expected a processor type 84 (Intel), 85 (DEC) or 86 "
            "(MIPS), found 90");
  b = Good();
  b[16] = 1;  // data start block 1: the header itself (0 would fall back to
  b[17] = 0;  // POINT:DATA_START)
  EXPECT_THAT(Error(b),
              HasSubstr("bad.c3d: byte 16: expected the first block of the data"));
  b = Good();
  // Float storage: (4 × 2 points + 2 channels × 4 samples) × 4 bytes = 64 per frame;
  // cut the data section 10 bytes into its first frame.
  b.resize(b.size() - 6 * 64 + 10);
  EXPECT_THAT(Error(b),
              HasSubstr("expected at least 2 frames in the data section, found 0"));
}

TEST_F(C3dMalformed, Parameters) {
  std::string b = Good();
  // The first record (group POINT) at byte 516: a type byte of a parameter record
  // further on; corrupt the first parameter's type (after the 4 group records).
  // Find "USED" of POINT and set its type to 3.
  const size_t used = b.find("USED", 516);
  ASSERT_NE(used, std::string::npos);
  b[used + 4 + 2] = 3;
  EXPECT_THAT(Error(b),
              HasSubstr("parameter USED: expected a type -1, 1, 2 or 4, found 3"));
  EXPECT_THAT(Error(b), HasSubstr("bad.c3d: byte " + std::to_string(used + 4 + 2)));
  b = Good();
  const size_t rate = b.find("RATE", 516);  // POINT:RATE
  ASSERT_NE(rate, std::string::npos);
  float zero = 0.0f;
  std::memcpy(&b[rate + 4 + 2 + 2], &zero, 4);
  EXPECT_EQ(
      Error(b),
      "bad.c3d: parameter POINT:RATE: expected a positive frame rate (Hz), found 0");
  b = Good();
  const size_t arate = b.find("RATE", rate + 4);  // ANALOG:RATE
  ASSERT_NE(arate, std::string::npos);
  float wrong = 999.0f;
  std::memcpy(&b[arate + 4 + 2 + 2], &wrong, 4);
  EXPECT_EQ(Error(b),
            "bad.c3d: parameter ANALOG:RATE: 999 Hz is not 4 samples per frame × 250 Hz");
}

TEST_F(C3dMalformed, AnalogUnitOfASensorChannel) {
  std::string b = Good();
  // ANALOG:UNITS "V" → "N" for both channels: acc_1 is a sensor channel.
  const size_t units = b.find("UNITS", b.find("ANALOG") + 1);
  size_t pos = b.find("UNITS", units + 5);  // ANALOG:UNITS (after POINT:UNITS)
  ASSERT_NE(pos, std::string::npos);
  const size_t data = pos + 5 + 2 + 2 + 2;  // name, offset, type, ndims, dims (2)
  b[data] = 'N';
  EXPECT_EQ(Error(b),
            "bad.c3d: parameter ANALOG:UNITS element 1: channel 'acc_1' read as acc_1 is "
            "in 'N', expected V, mV or uV (a sensor channel)");
}

}  // namespace
}  // namespace shct

namespace shct {
namespace {

TEST(C3dFormat, LockedParametersAreRead) {
  C3dWriteOptions o;
  o.analog_per_frame = 4;
  StatusOr<std::string> b = EncodeTrialC3d(Table(), o);
  ASSERT_TRUE(b.ok());
  std::string bytes = *b;
  // POINT:RATE's record starts 2 bytes before its name: a negative name length marks
  // it locked (C3D user guide); the reader must take it all the same.
  const size_t rate = bytes.find("RATE", 516);
  ASSERT_NE(rate, std::string::npos);
  ASSERT_EQ(bytes[rate - 2], 4);
  bytes[rate - 2] = static_cast<char>(-4);
  StatusOr<std::unique_ptr<C3dTrialStream>> s =
      C3dTrialStream::OpenBytes(bytes, "l.c3d", {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  const c3d::Parameter* p = (*s)->info().Find("POINT", "RATE");
  ASSERT_NE(p, nullptr);
  EXPECT_TRUE(p->locked);
  EXPECT_DOUBLE_EQ((*s)->info().point_rate_hz, 250.0);
}

}  // namespace
}  // namespace shct
