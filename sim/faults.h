#pragma once
// Channel faults injected by the simulator (issue 19): what goes wrong with a sensor, a
// cable or an ADC channel during a trial, so that a consistency detector can be scored
// against a truth that names the channel, the fault and the time.
//
// Where each fault sits in the chain of sim/trial_simulation.h (sensor model → white
// noise → ADC: clipping and quantisation → the written column):
//   gain=K      the sensor's gain ×K about its true offset O (an amplifier or a
//               sensitivity gone wrong):  V ← O + K (V − O), noise included (it passes
//               the same amplifier); K finite (0 = a dead channel at its offset; < 0
//               an inverted one).
//   step=DV     an offset step of DV volts:  V ← V + DV.
//   drift=R     a slow offset drift of R V/s:  V ← V + R (t − t₀).
//   noise=K     extra white noise of K × the channel's own noise σ (NoiseOptions::
//               acc_noise_v or gyro_noise_v), from its own random stream: the channel's
//               noise is then σ √(1 + K²); K > 0.
//   swap        two channels' cables swapped at the ADC input: column A holds channel
//               B's signal (its sensor faults included) and B holds A's, from t₀.
//   stuck       the ADC channel holds its code: from the first frame at or after t₀,
//               every frame repeats that frame's digitised value (after clipping and
//               quantisation, so the written column is exactly constant).
// Each acts on the frames with t_k ≥ t₀ (the first frame at or after t₀: k ≥
// ceil(t₀·rate − 1e-9)); before them the trial is untouched. Order within a trial:
// the sensor faults (gain, step, drift, noise) in the order given, then the swaps in
// the order given, then the ADC, then stuck. So a sensor fault names the sensor (its
// signal carries it through a swap into the other column), stuck names the column (the
// ADC channel). Nothing else of the trial changes: with
// the same seed, every other column and every frame before t₀ is bit-identical to the
// clean simulation (the extra noise has its own stream), and the clean trial's noise
// is the same draw. Rails still apply: a faulted voltage beyond the ADC range is
// clipped like any other.
//
// The text form (`shct simulate --fault=SPEC`, repeatable; several SPECs may also be
// joined by ';' in one flag):
//   SPEC     = [TRIALS ":"] CHANNELS ":" FAULT ["@" T0]
//   TRIALS   = a trial kind (dp_verify, rest, impact, multipos, …: every trial of that
//              kind, in every session) or one trial's path relative to the campaign
//              folder without its extension (impact_3, session_2/dp_verify);
//              default dp_verify (the verification trials)
//   CHANNELS = acc_K or gyro_K; two, comma-separated, for swap (one or more for the
//              others: each gets the fault)
//   FAULT    = gain=K | step=DV | drift=R | noise=K | stuck | swap   (units above)
//   T0       = start time in s from the trial's first frame (t = 0); default 0 (the
//              whole trial); must lie within the trial ([0, (frames − 1)/rate])
// Examples: acc_7:gain=1.05   acc_3,acc_4:swap   acc_7:stuck@5.0
//           rest:acc_2:step=0.01   impact:gyro_1:noise=10@0.02   acc_5:drift=1e-3@2
// Refused (one line naming the SPEC and what was expected): an unknown fault, a bad
// or missing number, a value on stuck/swap, a swap without exactly two distinct
// channels, a negative or non-finite T0 (ParseFault); a channel the helmet does not
// have or a selected trial lacks, a TRIALS that selects no trial with sensor columns,
// a T0 beyond a selected trial's last frame (CheckFaults, at Campaign::Create).
//
// The truth (FaultRecordJson): truth.json's provenance "faults" lists every fault as
// applied, one record per (fault, trial); impacts_truth.json's entries carry the
// records of their own trial under "faults". Both are absent when no fault is given
// (the default campaign's files are unchanged).
//
// Example usage (C++; the same as the flags):
//   CampaignOptions options;
//   options.faults = {*ParseFault("acc_7:stuck@1.5"),
//   *ParseFault("rest:acc_2:step=0.01")};
//   // or by hand:
//   ChannelFault f;  f.kind = FaultKind::kGain;  f.channels = {"acc_7"};  f.value = 1.05;
//   options.faults.push_back(f);
//   StatusOr<Campaign> campaign = Campaign::Create(options);   // checks them
//   SimulatedTrial dp = campaign->Simulate(campaign->FindTrial(0, "dp_verify.csv"));

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/status.h"

namespace shct::sim {

enum class FaultKind { kGain, kStep, kDrift, kNoise, kSwap, kStuck };

// "gain", "step", "drift", "noise", "swap", "stuck" (the text form's names).
const char* FaultKindName(FaultKind kind);

struct ChannelFault {
  // Which trials: a trial kind name or a trial path without extension (above).
  std::string trials = "dp_verify";
  std::vector<std::string> channels;  // swap: exactly two
  FaultKind kind = FaultKind::kGain;
  // gain: K (factor); step: ΔV (V); drift: V/s; noise: K (× the channel's σ); swap,
  // stuck: unused (0).
  double value = 0.0;
  double start_s = 0.0;  // t₀, s from the trial's first frame
  // The text form (as given to ParseFault, or Text() of the fields): messages, truth.
  std::string Text() const;

  // The field checks of ParseFault (a fault built by hand): value finite (noise > 0),
  // start_s finite ≥ 0, channel count, distinct swap channels, trials non-empty.
  Status Check() const;
};

// One SPEC (above). Errors: "fault \"SPEC\": what was expected".
StatusOr<ChannelFault> ParseFault(const std::string& spec);
// SPECs joined by ';' (empty items skipped); empty text: none.
StatusOr<std::vector<ChannelFault>> ParseFaults(const std::string& text);

// Whether `fault` applies to the trial of kind `trial_kind` (TrialKindName) at
// `trial_path` (relative to the campaign folder, with its extension): its TRIALS is
// that kind, or that path without the extension.
bool FaultSelectsTrial(const ChannelFault& fault,
                       const std::string& trial_kind,
                       const std::string& trial_path);

// A sensor column of a trial as the faults see it (sim/trial_simulation.cc).
struct FaultColumn {
  std::string channel;
  std::vector<double>* volts = nullptr;
  double offset_v = 0.0;  // the channel's true offset of the session (gain's centre)
  double noise_v = 0.0;   // its white-noise σ (noise's unit)
};

// The first frame a fault starting at start_s acts on, at rate_hz.
size_t FaultStartFrame(double start_s, double rate_hz);

// Before the ADC: gain, step, drift, noise (from Rng(noise_seed)), then swaps. Every
// fault's channels must be among `columns` (CHECK: CheckFaults refuses it first).
void ApplyFaultsBeforeAdc(const std::vector<ChannelFault>& faults,
                          const std::vector<FaultColumn>& columns,
                          double rate_hz,
                          uint64_t noise_seed);
// After the ADC: stuck.
void ApplyFaultsAfterAdc(const std::vector<ChannelFault>& faults,
                         const std::vector<FaultColumn>& columns,
                         double rate_hz);

// One fault applied to one trial, as truth.json and impacts_truth.json record it:
//   {"trial": "session_2/dp_verify.csv", "kind": "dp_verify", "fault": "gain",
//    "channels": ["acc_7"], "value": 1.05, "unit": "", "start_s": 0.0,
//    "start_frame": 0, "spec": "dp_verify:acc_7:gain=1.05"}
// unit: "" (gain, noise: factors), "V" (step), "V/s" (drift), absent for swap and
// stuck (no value then either).
nlohmann::ordered_json FaultRecordJson(const ChannelFault& fault,
                                       const std::string& trial_path,
                                       const std::string& trial_kind,
                                       double rate_hz);

}  // namespace shct::sim
