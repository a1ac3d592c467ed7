// The faults of a simulated campaign (sim/campaign.h, sim/faults.h): which trials each
// one selects, the checks of Campaign::Create against the helmet and the trials, and
// the (fault, trial) records of the truth files.
#include <string>
#include <vector>

#include "core/format.h"
#include "sim/campaign.h"

namespace shct::sim {

Status Campaign::CheckFaults() const {
  for (const ChannelFault& f : options_.faults) {
    const std::string spec = "simulator options: fault \"" + f.Text() + "\": ";
    for (const std::string& channel : f.channels) {
      bool known = false;
      for (const AccelerometerTruth& a : helmet_.accelerometers)
        known = known || a.channel == channel;
      for (const GyroscopeTruth& g : helmet_.gyroscopes)
        known = known || g.channel == channel;
      if (!known)
        return Status::Error(
            spec + "the helmet has no channel " + channel + " (acc_1 … acc_" +
            std::to_string(helmet_.accelerometers.size()) + ", gyro_1 … gyro_" +
            std::to_string(helmet_.gyroscopes.size()) + ")");
    }
    size_t selected = 0;
    for (int s = 0; s < options_.sessions; ++s) {
      for (const PlannedTrial& p : Plan(s)) {
        const std::string path = SessionFolder(s) + p.entry.file;
        if (!p.plan.sensors || !FaultSelectsTrial(f, TrialKindName(p.entry.kind), path))
          continue;
        ++selected;
        for (const std::string& channel : f.channels)
          if (!p.plan.gyros && channel.rfind("gyro_", 0) == 0)
            return Status::Error(spec + path + " has no column " + channel +
                                 " (an accelerometer-only trial)");
        const double last_s = static_cast<double>(p.plan.frames - 1) / p.plan.rate_hz;
        if (FaultStartFrame(f.start_s, p.plan.rate_hz) >= p.plan.frames)
          return Status::Error(spec + "t = " + internal::FormatNumber(f.start_s) +
                               " s is outside " + path + " (t = 0 … " +
                               internal::FormatNumber(last_s) + " s)");
      }
    }
    if (selected == 0)
      return Status::Error(
          spec + "\"" + f.trials +
          "\" selects no trial with sensor columns (expected a trial kind "
          "such as dp_verify, rest, impact, or a trial path without its "
          "extension such as impact_3 or session_2/dp_verify)");
  }
  return Status::Ok();
}

std::vector<ChannelFault> Campaign::FaultsOf(const PlannedTrial& planned) const {
  std::vector<ChannelFault> out;
  if (!planned.plan.sensors) return out;
  const std::string path = SessionFolder(planned.session) + planned.entry.file;
  for (const ChannelFault& f : options_.faults)
    if (FaultSelectsTrial(f, TrialKindName(planned.entry.kind), path)) out.push_back(f);
  return out;
}

nlohmann::ordered_json Campaign::FaultRecords() const {
  nlohmann::ordered_json records = nlohmann::ordered_json::array();
  for (int s = 0; s < options_.sessions; ++s) {
    for (const PlannedTrial& p : Plan(s)) {
      const std::string path = SessionFolder(s) + p.entry.file;
      for (const ChannelFault& f : FaultsOf(p))
        records.push_back(
            FaultRecordJson(f, path, TrialKindName(p.entry.kind), p.plan.rate_hz));
    }
  }
  return records;
}

}  // namespace shct::sim
