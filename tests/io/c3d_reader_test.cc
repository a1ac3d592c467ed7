// Tests of the C3D reader (io/c3d_reader.h) on the three real files of tests/data/c3d
// (Vicon, Qualisys, NDI Optotrak; ezc3d's test files, MIT). Expected values are those
// of tests/data/c3d/README.md and of tests/data/c3d/decode_c3d.py, an
// independent decoder of the same bytes (Python struct), never this reader's output.

#include "io/c3d_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "io/trial_reader.h"
#include "io/trial_source.h"

namespace shct {
namespace {

using ::testing::HasSubstr;

std::string DataFile(const std::string& name) {
  return std::string(SHCT_SOURCE_DIR) + "/tests/data/c3d/" + name;
}

// The files store 32-bit floats; a value decoded in double from the same float is
// exact, so the tolerance only covers the printing of decode_c3d.py (17 digits) and,
// for interpolated rows, one double rounding.
constexpr double kExact = 1e-9;

TEST(C3dRealFiles, ViconCountsRatesLabelsUnits) {
  StatusOr<std::unique_ptr<C3dTrialStream>> s =
      C3dTrialStream::Open(DataFile("Vicon.c3d"), {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  const C3dInfo& i = (*s)->info();
  EXPECT_EQ(i.processor, c3d::Processor::kIntel);
  EXPECT_TRUE(i.float_storage);
  EXPECT_NEAR(i.point_scale, -0.01, 1e-8);  // a float: −0.0099999998
  EXPECT_EQ(i.points, 51u);
  EXPECT_EQ(i.point_frames, 580u);
  EXPECT_EQ(i.first_frame, 1u);
  EXPECT_DOUBLE_EQ(i.point_rate_hz, 100.0);
  EXPECT_EQ(i.analog_channels, 38u);
  EXPECT_EQ(i.analog_per_frame, 20u);
  EXPECT_DOUBLE_EQ(i.analog_rate_hz, 2000.0);
  EXPECT_EQ(i.point_labels.front(), "boite:gauche_ext");
  EXPECT_EQ(i.point_labels.back(), "Daphnee:LATH");
  EXPECT_EQ(i.analog_labels.front(), "Voltage.1");
  EXPECT_EQ(i.analog_labels.back(), "Sensor 9.IM EMG9");
  for (const std::string& u : i.analog_units) EXPECT_EQ(u, "V");
  EXPECT_EQ(i.point_units.front(), "mm");
  EXPECT_THAT(i.manufacturer, HasSubstr("Vicon"));
  // One table at the analog rate: 580 × 20 rows, t + 51 × 3 + 38 columns.
  EXPECT_EQ((*s)->EstimatedFrames(), 11600u);
  EXPECT_EQ((*s)->names().size(), 1u + 153u + 38u);
  EXPECT_DOUBLE_EQ((*s)->sample_rate_hz(), 2000.0);
}

TEST(C3dRealFiles, ViconValuesGapsAndInterpolation) {
  Warnings warnings;
  StatusOr<Trial> t = ReadTrial(DataFile("Vicon.c3d"), {}, &warnings);
  ASSERT_TRUE(t.ok()) << t.status().message();
  ASSERT_EQ(t->frames(), 11600u);
  EXPECT_DOUBLE_EQ(t->sample_rate_hz, 2000.0);
  const std::vector<double>& time = t->Column("t");
  EXPECT_EQ(time.front(), 0.0);
  EXPECT_NEAR(time[207], 207.0 / 2000.0, 1e-15);
  // Point frame 0 and 10 (row 200) exactly, decode_c3d.py.
  EXPECT_NEAR(t->Column("boite:gauche_ext_x")[0], 44.16278839111328, kExact);
  EXPECT_NEAR(t->Column("boite:gauche_ext_y")[0], -276.8619384765625, kExact);
  EXPECT_NEAR(t->Column("boite:gauche_ext_z")[0], 675.6968383789062, kExact);
  EXPECT_NEAR(t->Column("boite:gauche_ext_x")[200], 44.22705078125, kExact);
  // Row 205 = frame 10 + 5/20 of the way to frame 11 (44.24006652832031).
  EXPECT_NEAR(t->Column("boite:gauche_ext_x")[205],
              0.75 * 44.22705078125 + 0.25 * 44.24006652832031, kExact);
  // The point is invalid (residual −1) in frames 206–211: gaps from the last row of
  // frame 205 (interpolated towards a gap) to row 211·20, the last gap frame.
  const std::vector<double>& gx = t->Column("boite:gauche_ext_x");
  EXPECT_FALSE(std::isnan(gx[205 * 20]));
  EXPECT_TRUE(std::isnan(gx[205 * 20 + 1]));
  EXPECT_TRUE(std::isnan(gx[206 * 20]));
  EXPECT_TRUE(std::isnan(gx[211 * 20 + 19]));
  EXPECT_FALSE(std::isnan(gx[212 * 20]));
  // After the last point frame there is no next frame: gaps.
  EXPECT_TRUE(std::isnan(gx[579 * 20 + 1]));
  EXPECT_NEAR(t->Column("boite:gauche_int_x")[579 * 20], 87.54118347167969, kExact);
  // Analog samples, never resampled: channel 1 at frame 0 sample 0, channel 3 at frame
  // 10 sample 7 (row 207); scale 1, offset 0, V.
  EXPECT_NEAR(t->Column("Voltage.1")[0], -0.022051572799682617, kExact);
  EXPECT_NEAR(t->Column("Voltage.3")[207], -0.01483377069234848, kExact);
  // 305 invalid point frames over 51 points, decode_c3d.py: each is a gap.
}

TEST(C3dRealFiles, ViconGapFractions) {
  StatusOr<C3dDescription> d = DescribeC3d(DataFile("Vicon.c3d"));
  ASSERT_TRUE(d.ok()) << d.status().message();
  ASSERT_EQ(d->points.size(), 51u);
  double invalid = 0.0;
  for (const C3dPointSummary& p : d->points) invalid += p.gap_fraction * 580.0;
  EXPECT_NEAR(invalid, 305.0, 1e-9);  // decode_c3d.py: 305 of 29,580
  EXPECT_NEAR(d->points[0].gap_fraction, 6.0 / 580.0, 1e-12);
  EXPECT_NEAR(d->points[2].gap_fraction, 10.0 / 580.0, 1e-12);
  const std::string text = FormatC3dDescription(*d);
  EXPECT_THAT(text, HasSubstr("boite:gauche_ext"));
  EXPECT_THAT(text, HasSubstr("2000 Hz"));
  EXPECT_THAT(text, HasSubstr("Voltage.1"));
}

TEST(C3dRealFiles, QualisysForcePlatesCarriedWithTheirUnits) {
  StatusOr<std::unique_ptr<C3dTrialStream>> s =
      C3dTrialStream::Open(DataFile("Qualisys.c3d"), {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  const C3dInfo& i = (*s)->info();
  EXPECT_EQ(i.points, 55u);
  EXPECT_DOUBLE_EQ(i.point_rate_hz, 200.0);
  EXPECT_EQ(i.point_frames, 340u);
  // The header's first frame is 1-based: 705 (the README's 704 is ezc3d's 0-based
  // count of the frames cropped before it).
  EXPECT_EQ(i.first_frame, 705u);
  EXPECT_EQ(i.analog_channels, 69u);
  EXPECT_EQ(i.analog_per_frame, 10u);
  EXPECT_EQ(i.analog_labels[0], "FP1_FX");
  EXPECT_EQ(i.analog_labels[57], "Amti Gen 5 OR6-5-1000 3581_1");
  EXPECT_EQ(i.analog_units[57], "N");
  EXPECT_EQ(i.analog_units[60], "Nmm");
  EXPECT_FALSE(i.analog_is_voltage[57]);
  EXPECT_TRUE(i.analog_is_voltage[0]);

  StatusOr<Trial> t = ReadTrial(DataFile("Qualisys.c3d"), {}, nullptr);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->frames(), 3400u);
  EXPECT_EQ(t->Column("t").front(), 0.0);  // t = 0 at the file's first frame
  EXPECT_NEAR(t->Column("L_IAS_x")[0], -220.12261962890625, kExact);
  EXPECT_NEAR(t->Column("L_IAS_z")[100], 832.8156127929688, kExact);
  EXPECT_NEAR(t->Column("FP1_FX")[0], -0.30968189239501953, kExact);
  // A force channel: raw −0.27689 at frame 3 sample 4, ANALOG:SCALE −1 → +0.27689 N,
  // carried unchanged (not converted, not refused: it is not a sensor channel).
  EXPECT_NEAR(t->Column("Amti Gen 5 OR6-5-1000 3581_1")[34], 0.2768898010253906, kExact);
}

TEST(C3dRealFiles, QualisysForceChannelRefusedAsASensor) {
  TrialReadOptions o;
  o.column_labels = {{"acc_1", "Amti Gen 5 OR6-5-1000 3581_1"}};
  o.required_columns = {"acc_1"};
  StatusOr<Trial> t = ReadTrial(DataFile("Qualisys.c3d"), o, nullptr);
  ASSERT_FALSE(t.ok());
  EXPECT_THAT(t.status().message(),
              HasSubstr("Qualisys.c3d: parameter ANALOG:UNITS element 58"));
  EXPECT_THAT(t.status().message(), HasSubstr("read as acc_1 is in 'N'"));
  // A voltage channel maps fine.
  o.column_labels = {{"acc_1", "FP1_FX"}};
  t = ReadTrial(DataFile("Qualisys.c3d"), o, nullptr);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_NEAR(t->Column("acc_1")[0], -0.30968189239501953, kExact);
  EXPECT_FALSE(t->Has("FP1_FX"));
}

TEST(C3dRealFiles, OptotrakPointsOnlyTruncatedDataInvalidPoints) {
  Warnings warnings;
  StatusOr<Trial> t = ReadTrial(DataFile("Optotrak.c3d"), {}, &warnings);
  ASSERT_TRUE(t.ok()) << t.status().message();
  // No analog channel: the table is at the point rate, 29 frames (the header declares
  // 1149, the data section of this 28,640-byte file holds 29: warned).
  EXPECT_EQ(t->frames(), 29u);
  EXPECT_DOUBLE_EQ(t->sample_rate_hz, 30.0);
  EXPECT_EQ(t->names.size(), 1u + 54u * 3u);
  EXPECT_NEAR(t->Column("Marker_1_x")[0], 326.3137512207031, kExact);
  EXPECT_NEAR(t->Column("Marker_1_z")[10], -410.09283447265625, kExact);
  EXPECT_NEAR(t->Column("Marker_2_y")[28], 319.3924560546875, kExact);
  for (double v : t->Column("Marker_52_x")) EXPECT_TRUE(std::isnan(v));
  for (double v : t->Column("Marker_53_y")) EXPECT_TRUE(std::isnan(v));
  size_t gaps54 = 0;
  for (double v : t->Column("Marker_54_z")) gaps54 += std::isnan(v) ? 1 : 0;
  EXPECT_EQ(gaps54, 1u);
  bool truncated = false;
  for (const Warning& w : warnings)
    truncated = truncated || w.message.find("declares 1149 frames") != std::string::npos;
  EXPECT_TRUE(truncated);
  StatusOr<C3dDescription> d = DescribeC3d(DataFile("Optotrak.c3d"));
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->info.analog_channels, 0u);
  EXPECT_DOUBLE_EQ(d->points[51].gap_fraction, 1.0);
  EXPECT_NEAR(d->points[53].gap_fraction, 1.0 / 29.0, 1e-12);
  EXPECT_EQ(d->info.point_units[0], "mm");  // POINT:UNITS is per point here (4 × 54)
}

TEST(C3dRealFiles, FormatFromContentNotExtension) {
  // A copy of a C3D file under a .csv name is still read as C3D (signature first).
  const std::string copy = ::testing::TempDir() + "shct_c3d_named.csv";
  {
    std::FILE* in = std::fopen(DataFile("Optotrak.c3d").c_str(), "rb");
    std::FILE* out = std::fopen(copy.c_str(), "wb");
    ASSERT_TRUE(in && out);
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, in)) > 0) std::fwrite(buf, 1, n, out);
    std::fclose(in);
    std::fclose(out);
  }
  StatusOr<TrialFormat> f = DetectTrialFormat(copy);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(*f, TrialFormat::kC3d);
  StatusOr<Trial> t = ReadTrial(copy, {}, nullptr);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->frames(), 29u);
}

TEST(C3dRealFiles, MappedMarkersAndRequiredColumns) {
  TrialReadOptions o;
  o.column_labels = {{"H1_x", "boite:gauche_ext_x"},
                     {"H1_y", "boite:gauche_ext_y"},
                     {"H1_z", "boite:gauche_ext_z"},
                     {"acc_1", "Voltage.1"}};
  o.required_columns = {"H1_x", "H1_y", "H1_z", "acc_1"};
  o.wanted_columns = o.required_columns;
  o.warn_ignored_columns = false;
  StatusOr<Trial> t = ReadTrial(DataFile("Vicon.c3d"), o, nullptr);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->names.size(), 5u);
  EXPECT_TRUE(t->HasMarker("H1"));
  EXPECT_NEAR(t->Marker("H1", 0).x(), 44.16278839111328, kExact);
  EXPECT_NEAR(t->Column("acc_1")[0], -0.022051572799682617, kExact);
  // Missing → the usual error naming the project's name.
  o.required_columns.push_back("acc_2");
  t = ReadTrial(DataFile("Vicon.c3d"), o, nullptr);
  ASSERT_FALSE(t.ok());
  EXPECT_THAT(t.status().message(), HasSubstr("missing required column(s) acc_2"));
}

}  // namespace
}  // namespace shct
