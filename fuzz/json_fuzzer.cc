// libFuzzer target for the JSON readers (SPEC §5.4 calibration, §5.6 verification):
// any bytes must give either a value or a one-line error, never a crash or an
// escaping exception (SPEC §5).

#include <glog/logging.h>

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "records/calibration_json.h"
#include "records/verification_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const shct::StatusOr<shct::Calibration> calibration =
      shct::ParseCalibrationJson(text, "fuzz.json");
  if (!calibration.ok()) {
    CHECK_EQ(calibration.status().message().rfind("fuzz.json", 0), 0u);
  }
  const shct::StatusOr<shct::VerificationResult> result =
      shct::ParseVerificationJson(text, "fuzz.json");
  if (!result.ok()) CHECK_EQ(result.status().message().rfind("fuzz.json", 0), 0u);
  return 0;
}
