// The refinement's provenance and text report (refine/refine_report.h, refine/refine.h).
#include "refine/refine_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <tuple>

#include "refine/refine.h"
#include "rig/rig_regression.h"

namespace shct {

nlohmann::ordered_json TimingJson(const RefineResult::Timing& t) {
  return {{"collect", t.collect},       {"init", t.init},
          {"build", t.build},           {"solve", t.solve},
          {"covariance", t.covariance}, {"total", t.total}};
}

void AddRefineProvenance(const RefineData& data,
                         const RefineOptions& options,
                         const std::optional<Calibration>& init,
                         const RefineStart& start,
                         const RefineFit& fit,
                         const ceres::Solver::Summary& summary,
                         RefineResult* result,
                         Provenance* provenance) {
  const size_t na = data.accelerometers.size(), ng = data.gyroscopes.size();
  // File frames used (bins × frames per bin).
  for (const RefineTrial& t : data.trials)
    provenance->AddTrial(*t.entry, t.frames.size() * static_cast<size_t>(t.bin_frames));
  for (size_t i = 0; i < na; ++i)
    provenance->AddResidualRms(data.accelerometers[i], fit.AccRms(i));
  for (size_t j = 0; j < ng; ++j)
    provenance->AddResidualRms(
        data.gyroscopes[j],
        std::sqrt(fit.gyro_ss[j] / std::max<size_t>(1, fit.gyro_count[j])));
  nlohmann::ordered_json& x = provenance->extra();
  x["sessions"] = data.sessions;
  nlohmann::ordered_json sigma = nlohmann::ordered_json::object();
  for (size_t i = 0; i < na; ++i) sigma[data.accelerometers[i]] = data.acc_sigma_v[i];
  for (size_t j = 0; j < ng; ++j) sigma[data.gyroscopes[j]] = data.gyro_sigma_v[j];
  x["noise_sigma_v"] = sigma;
  x["noise_sigma_method"] =
      "per file frame: std within 5 sigma0 of the rest trials' voltages about each "
      "trial's median, sigma0 = 1.4826 * median absolute deviation; residuals are "
      "whitened by the same statistic of the rest voltages binned like the data";
  x["loss"] = {{"type", RobustLossName(options.loss)},
               {"scale_sigma", options.loss_scale_sigma}};
  nlohmann::ordered_json per_trial = nlohmann::ordered_json::array();
  for (const ResidualStats& st : result->residuals)
    per_trial.push_back({{"file", st.file},
                         {"session", data.sessions[st.session]},
                         {"channel", st.channel},
                         {"residuals", st.residuals},
                         {"rms_v", st.rms_v},
                         {"rms_sigma", st.rms_sigma},
                         {"downweighted", st.downweighted}});
  x["residuals_per_trial"] = per_trial;
  x["solver"] = {{"linear_solver", "SPARSE_NORMAL_CHOLESKY"},
                 {"num_threads", kRefineSolverThreads},
                 {"iterations", result->iterations},
                 {"initial_cost", result->initial_cost},
                 {"final_cost", result->final_cost},
                 {"residuals", result->residual_count},
                 {"termination", summary.message},
                 {"seconds", result->solve_seconds}};
  x["initialisation"] =
      init ? (start.init_has_gyros || ng == 0
                  ? std::string("given calibration")
                  : "given calibration; gyros: linear gyro calibration (" +
                        start.gyro_init_session + ")")
           : "linear DP (first session) + gyro (" +
                 (ng > 0 ? start.gyro_init_session : std::string("no gyros")) +
                 "), offsets from the rest trials";
  x["covariance"] =
      result->covariance_computed
          ? "per channel from the normal matrix's structure (Schur complement onto the "
            "rig parameters when refined), loss applied"
          : "not computed";
  x["unobservable"] = result->unobservable;
  x["filter"] = {{"order", options.lowpass.order},
                 {"cutoff_hz", options.lowpass.cutoff_hz},
                 {"edge_trim_s", options.edge_trim_s}};
  x["gyro_rig_voltages"] =
      options.flat_gyro_rate
          ? "unfiltered, against the flat encoder rate (5-point difference after the "
            "rate low-pass, rate_filter)"
      : options.match_gyro_transfer
          ? "passed through the encoder rate's transfer function (the encoder "
            "low-pass, then Simpson [1,4,1]/6)"
          : "unfiltered";
  if (options.flat_gyro_rate)
    x["rate_filter"] = {{"order", options.rate_lowpass.order},
                        {"cutoff_hz", options.rate_lowpass.cutoff_hz},
                        {"difference", "5-point"}};
  nlohmann::ordered_json bins = nlohmann::ordered_json::object();
  std::map<std::string, int> kind_bins;
  std::vector<std::string> kind_order;
  for (const RefineTrial& t : data.trials) {
    bins[t.file] = t.bin_frames;
    const std::string kind = TrialKindName(t.kind);
    if (!kind_bins.count(kind)) kind_order.push_back(kind);
    kind_bins[kind] = t.bin_frames;
  }
  for (const std::string& k : kind_order) {
    if (!result->binning.empty()) result->binning += ", ";
    result->binning += k + " " + std::to_string(kind_bins[k]);
  }
  x["binning"] = {
      {"bin_frames_option", options.bin_frames},
      {"rule", options.bin_frames > 0
                   ? "fixed by the option"
                   : "automatic: largest m with rate / m >= 20 * cut-off of the "
                     "trial's kinematics filter (1 if unfiltered)"},
      {"frames_per_residual", bins}};
}

nlohmann::ordered_json RigParametersProvenance(const RefineOptions& options,
                                               const std::vector<RigParameters>& rigs,
                                               int passes,
                                               bool converged) {
  nlohmann::ordered_json sel = nlohmann::ordered_json::array();
  if (options.rig.encoder_zeros) sel.push_back("encoder_zeros");
  if (options.rig.mount_rotation) sel.push_back("mount_rotation");
  if (options.rig.mount_origin) sel.push_back("mount_origin");
  if (options.rig.dp_slider) sel.push_back("dp_slider");
  nlohmann::ordered_json rj = nlohmann::ordered_json::array();
  for (const RigParameters& rig : rigs) {
    const RigDescription refined = ApplyRigParameters(rig, rig.p);
    nlohmann::ordered_json params = nlohmann::ordered_json::object();
    nlohmann::ordered_json held = nlohmann::ordered_json::array();
    for (int k = 0; k < kMaxRigParameters; ++k) {
      if (!rig.selected[k]) continue;
      const double nominal = RigSlotNominal(rig, k);
      nlohmann::ordered_json e = {{"nominal", nominal},
                                  {"refined", nominal + rig.p[k]},
                                  {"correction", rig.p[k]}};
      if (rig.Free(k) && rig.has_covariance)
        e["std"] = std::sqrt(std::max(0.0, rig.covariance(k, k)));
      else
        e["std"] = nullptr;
      if (rig.held[k]) held.push_back(RigSlotName(k));
      params[RigSlotName(k)] = e;
    }
    nlohmann::ordered_json one = {
        {"rig", rig.name}, {"path", rig.path}, {"parameters", params}};
    if (options.rig.mount_rotation) {
      nlohmann::ordered_json m = nlohmann::ordered_json::array();
      for (int a = 0; a < 3; ++a)
        m.push_back({refined.mount.rotation(a, 0), refined.mount.rotation(a, 1),
                     refined.mount.rotation(a, 2)});
      one["mount_rotation"] = m;
    }
    one["held"] = held;
    rj.push_back(one);
  }
  return {{"selected", sel}, {"passes", passes}, {"converged", converged}, {"rigs", rj}};
}

std::string FormatRefineReport(const RefineResult& r) {
  std::ostringstream s;
  s << "refine: " << r.solver_report << "\n";
  s << "  " << r.residual_count << " residuals, " << r.iterations << " iterations, "
    << Number(r.solve_seconds) << " s; cost " << Number(r.initial_cost) << " -> "
    << Number(r.final_cost) << "\n";
  const RefineResult::Timing& tm = r.timing;
  s << "  time (s): collect " << Number(tm.collect) << ", init " << Number(tm.init)
    << ", build " << Number(tm.build) << ", solve " << Number(tm.solve) << ", covariance "
    << Number(tm.covariance) << ", total " << Number(tm.total) << "\n";
  s << "  file frames per residual: " << r.binning << "\n";
  s << "  noise σ per sample from the rest trials (mV):";
  const Calibration& c = r.calibration;
  for (size_t i = 0; i < r.acc_sigma_v.size(); ++i)
    s << " " << c.accelerometers[i].channel << " " << Number(1e3 * r.acc_sigma_v[i]);
  for (size_t j = 0; j < r.gyro_sigma_v.size(); ++j)
    s << " " << c.gyroscopes[j].channel << " " << Number(1e3 * r.gyro_sigma_v[j]);
  s << "\n  residuals per trial (rms over channels, σ units; down-weighted):\n";
  std::map<std::pair<int, std::string>, std::tuple<double, size_t, size_t>> per_trial;
  std::vector<std::pair<int, std::string>> order;
  for (const ResidualStats& st : r.residuals) {
    auto key = std::make_pair(st.session, st.file);
    if (!per_trial.count(key)) order.push_back(key);
    auto& [ss, n, dw] = per_trial[key];
    ss += st.rms_sigma * st.rms_sigma;
    ++n;
    dw += st.downweighted;
  }
  for (const auto& key : order) {
    const auto& [ss, n, dw] = per_trial[key];
    char line[256];
    std::snprintf(line, sizeof line, "    session %d %-20s %.3f σ  %zu down-weighted\n",
                  key.first + 1, key.second.c_str(), std::sqrt(ss / n), dw);
    s << line;
  }
  if (!r.rigs.empty()) {
    s << "  rig parameters (" << r.rig_passes << " passes"
      << (r.rig_converged ? "" : ", NOT converged") << "): correction ± σ\n";
    for (const RigParameters& rig : r.rigs) {
      s << "    " << rig.name << ":";
      for (int k = 0; k < kMaxRigParameters; ++k) {
        if (!rig.selected[k]) continue;
        s << " " << RigSlotName(k) << " " << Number(rig.p[k]);
        if (rig.Free(k) && rig.has_covariance)
          s << " ± " << Number(std::sqrt(std::max(0.0, rig.covariance(k, k))));
        else if (rig.held[k])
          s << " (held)";
      }
      s << "\n";
    }
  }
  for (const std::string& u : r.unobservable) s << "  UNOBSERVABLE " << u << "\n";
  if (!r.covariance_computed) s << "  no covariance\n";
  return s.str();
}

std::string TrialsWithRows(const RefineResult& r, const std::string& channel) {
  const std::vector<std::string> sessions =
      r.calibration.provenance.value("sessions", std::vector<std::string>());
  std::string out;
  for (size_t k = 0; k < sessions.size(); ++k) {
    std::string files;
    for (const ResidualStats& st : r.residuals)
      if (st.channel == channel && st.session == static_cast<int>(k))
        files += (files.empty() ? "" : ", ") + st.file;
    out +=
        (out.empty() ? "" : "; ") + sessions[k] + ": " + (files.empty() ? "none" : files);
  }
  return out;
}

}  // namespace shct
