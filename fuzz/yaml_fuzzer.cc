// libFuzzer target for the YAML description readers (SPEC §5.2 helmet, §5.3 rig): any
// bytes must give either a description or a one-line error, never a crash, a hang or
// an escaping exception (SPEC §5).

#include <glog/logging.h>

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "records/helmet_yaml.h"
#include "records/rig_yaml.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const shct::StatusOr<shct::HelmetDescription> helmet =
      shct::ParseHelmetYaml(text, "fuzz.yaml");
  // Errors are one line naming the input.
  if (!helmet.ok()) {
    CHECK_EQ(helmet.status().message().rfind("fuzz.yaml", 0), 0u);
    CHECK_EQ(helmet.status().message().find('\n'), std::string::npos);
  }
  const shct::StatusOr<shct::RigDescription> rig = shct::ParseRigYaml(text, "fuzz.yaml");
  if (!rig.ok()) {
    CHECK_EQ(rig.status().message().rfind("fuzz.yaml", 0), 0u);
    CHECK_EQ(rig.status().message().find('\n'), std::string::npos);
  }
  return 0;
}
