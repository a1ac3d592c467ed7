// The name mapping of SPEC §5.1 (core/helmet.h channel_labels / marker_labels; the
// manifest's `channels:` and `markers:`; TrialReadOptions::column_labels): parsed,
// written back, refused when wrong, and applied by every reader (here CSV: a file with
// Vicon-like labels read under the project's names).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include "io/trial_reader.h"
#include "records/helmet_yaml.h"
#include "records/session_yaml.h"

namespace shct {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using Pairs = std::vector<std::pair<std::string, std::string>>;

constexpr char kHelmet[] =
    "accelerometers: [acc_1, acc_2]\n"
    "gyroscopes: [gyro_1]\n"
    "markers: {H1: \"helmet:H1\", H2: \"helmet:H2\", H3: \"helmet:H3\"}\n"
    "channels: {acc_1: \"Voltage.1\", gyro_1: \"Voltage.3\"}\n";

TEST(NameMapping, HelmetMapsMarkersAndChannels) {
  StatusOr<HelmetDescription> h = ParseHelmetYaml(kHelmet, "h.yaml");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_THAT(h->markers, ElementsAre("H1", "H2", "H3"));
  EXPECT_EQ(h->marker_labels,
            (Pairs{{"H1", "helmet:H1"}, {"H2", "helmet:H2"}, {"H3", "helmet:H3"}}));
  EXPECT_EQ(h->channel_labels, (Pairs{{"acc_1", "Voltage.1"}, {"gyro_1", "Voltage.3"}}));
  // Written and read back unchanged.
  const std::string path =
      ::testing::TempDir() + "/shct_map_" + std::to_string(::getpid()) + ".yaml";
  ASSERT_TRUE(WriteHelmetYaml(path, *h).ok());
  StatusOr<HelmetDescription> back = ReadHelmetYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->marker_labels, h->marker_labels);
  EXPECT_EQ(back->channel_labels, h->channel_labels);
  std::remove(path.c_str());
}

TEST(NameMapping, HelmetRefusesBadMappings) {
  StatusOr<HelmetDescription> h = ParseHelmetYaml(
      "accelerometers: [acc_1]\nchannels: {acc_9: \"Voltage.1\"}\n", "h.yaml");
  ASSERT_FALSE(h.ok());
  EXPECT_THAT(h.status().message(), HasSubstr("h.yaml:2:"));
  EXPECT_THAT(h.status().message(),
              HasSubstr("channel 'acc_9' is not one of the helmet's accelerometers"));
  h = ParseHelmetYaml(
      "accelerometers: [acc_1, acc_2]\nchannels: {acc_1: \"V.1\", acc_2: \"V.1\"}\n",
      "h.yaml");
  ASSERT_FALSE(h.ok());
  EXPECT_THAT(h.status().message(),
              HasSubstr("label 'V.1' is mapped to both acc_1 and acc_2"));
}

TEST(NameMapping, ManifestKeysMustBeChannels) {
  const std::string dir =
      ::testing::TempDir() + "/shct_mapm_" + std::to_string(::getpid());
  std::system(("mkdir -p " + dir).c_str());
  std::ofstream(dir + "/h.yaml") << "accelerometers: [acc_1]\n";
  std::ofstream(dir + "/r.csv") << "t,acc_1\n0,1\n1,2\n";
  std::ofstream(dir + "/s.yaml") << "session: x\nhelmet: h.yaml\n"
                                    "channels: {acc_1: \"Voltage.1\", enc_1: \"Enc\"}\n"
                                    "markers: {CROSS_O: \"rig:CROSS_O\"}\n"
                                    "trials:\n  - {kind: rest, file: r.csv}\n";
  StatusOr<SessionManifest> s = ReadSessionYaml(dir + "/s.yaml");
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->channel_labels, (Pairs{{"acc_1", "Voltage.1"}, {"enc_1", "Enc"}}));
  EXPECT_EQ(s->marker_labels, (Pairs{{"CROSS_O", "rig:CROSS_O"}}));
  std::ofstream(dir + "/s.yaml") << "session: x\nhelmet: h.yaml\n"
                                    "channels: {speed: \"Voltage.1\"}\n"
                                    "trials:\n  - {kind: rest, file: r.csv}\n";
  s = ReadSessionYaml(dir + "/s.yaml");
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("s.yaml:3:"));
  EXPECT_THAT(s.status().message(), HasSubstr("got 'speed'"));
  std::system(("rm -rf " + dir).c_str());
}

TEST(NameMapping, CsvColumnsReadUnderOurNames) {
  const std::string path =
      ::testing::TempDir() + "/shct_mapc_" + std::to_string(::getpid()) + ".csv";
  std::ofstream(path) << "t,Voltage.1,helmet:H1_x,helmet:H1_y,helmet:H1_z\n"
                         "0,5,1,2,3\n0.01,2.5,4,5,6\n";
  TrialReadOptions o;
  o.column_labels = {{"acc_1", "Voltage.1"},
                     {"H1_x", "helmet:H1_x"},
                     {"H1_y", "helmet:H1_y"},
                     {"H1_z", "helmet:H1_z"}};
  o.required_columns = {"acc_1", "H1_x", "H1_y", "H1_z"};
  Warnings w;
  StatusOr<Trial> t = ReadTrial(path, o, &w);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_THAT(t->names, ElementsAre("t", "acc_1", "H1_x", "H1_y", "H1_z"));
  // acc_1 is classified as an accelerometer: its 5 V sample is reported saturated.
  ASSERT_EQ(w.size(), 1u);
  EXPECT_THAT(w[0].message, HasSubstr("acc_1 saturated at 5 V"));
  std::remove(path.c_str());
}

}  // namespace
}  // namespace shct
