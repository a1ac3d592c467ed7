#pragma once
// Kinematics files (SPEC §5.5): CSV with the columns, in this order,
//   t, wdot_x, wdot_y, wdot_z, a_x, a_y, a_z, w_x, w_y, w_z
// — t (s), ω̇ (rad/s²), (a₀ − g) (mm/s²), ω (rad/s), all in {H}. Written by
// `kinematics` and `dp-reference`, read by `verify` and `report`.
//
// One extra column (SPEC §5 allows extra columns), appended after those ten by
// `kinematics` only (the writer's saturated_column; `dp-reference` output is unchanged):
//   saturated — the number of the helmet's sensor channels (acc_* and gyro_* used) at
//               an ADC rail in that frame (health/channel_health.h; the readers' rail
//               test), 0 = none: the frames whose kinematics rest on clipped samples.
// The reader accepts files with or without it (ReadKinematicsCsv's `saturated`).
// Nine more, after it, with `kinematics --sigma` (the writer's sigma_columns):
//   sigma_wdot_x, sigma_wdot_y, sigma_wdot_z, sigma_a_x, sigma_a_y, sigma_a_z,
//   sigma_w_x, sigma_w_y, sigma_w_z — the per-frame 1-σ of each output, in its unit:
//               the marginal √(noise² + calibration²) (kinematics/kinematics_ml.h); the
//               calibration part is common to all frames of a trial (it does not
//               average over frames). All nine or none; the reader returns them
//               (ReadKinematicsCsv's `sigma`) when present, values finite and >= 0.
// Twenty-seven more, after those, with `kinematics --sigma` since issue 18 (the
// writer's sigma_split_columns): the two parts of that σ apart, so that a consumer
// (`impact --kinematics`) can draw the common part once per trial:
//   sigma_cal_wdot_x … sigma_cal_w_z (9)     the calibration part, each output's unit:
//               the calibration's parameters and the rest offsets' error — the SAME
//               error in every frame of the trial (fully correlated between frames);
//   sigma_noise_wdot_x … sigma_noise_w_z (9) the noise part: independent frame to
//               frame; sigma_*² = sigma_cal_*² + sigma_noise_*² (to the decimals);
//   corr_cal_wdot_xy, corr_cal_wdot_xz, corr_cal_wdot_yz, corr_cal_a_xy, …,
//   corr_cal_w_yz (9)  the correlation coefficients (in [−1, 1]) of the calibration
//               part between the axes of each output in that frame (0 where an axis'
//               sigma_cal is 0); between outputs (ω̇ with a, …) it is not given.
// All twenty-seven or none (ReadKinematicsCsv's `split`); a file with the nine sigma_*
// only is a file written before the split (its σ does not say what is common).
// One more, the last, written by `kinematics` (issue 19; the writer's
// consistency_column):
//   consistency_chi2 — the frame's consistency χ² (dimensionless,
//               kinematics/consistency.h): the whitened residual of the accelerometer
//               fit at the frame's estimate, χ² with N − 12 (pinv) or N − 6 (ml)
//               degrees of freedom for N accelerometers, the dof written in the
//               file's first comment line; 3 decimals.
// Readers ignore it (an extra column); files with or without it read the same.
// The first comment line of a `kinematics` output is reserved (Open's
// reserved_comment_bytes: '#' and spaces of a fixed width) and overwritten in place
// before the rename (SetReservedComment) with the consistency verdict,
// "kinematics: consistency: ..." (kinematics/consistency.h ConsistencyVerdict::Summary);
// ParseKinematicsConsistency below reads it back (for `report`), in this one place.
// Leading comment lines ("# ...", SPEC §5.1, which the parser already skips): with
// --sigma, `kinematics` writes there each warning about its σ (no covariance, assumed
// noise: kinematics/kinematics_ml.h SigmaWarnings), one per line, so that `impact`
// can repeat them (ReadKinematicsCsvComments); a file without warnings has none.
//
// Reading goes through the trial CSV parser (io/trial_csv.h): the same comments, line
// endings, error locations ("file:line:col: what was expected"). Checked: the ten
// columns present (in any order; extra columns are ignored, SPEC §5 "extend, never
// break"), every value finite, t strictly increasing, at least 2 frames. Uniform
// sampling is checked as for trials (io/trial_reader.h) when max_time_jitter is finite
// (`verify` and `report` pass --max_time_jitter); the default, infinity, does not
// require it.
//
// Writing is atomic (temporary file, renamed by Commit). Numbers are written in
// shortest round-trip form (reading back gives the same doubles) or, for long streamed
// outputs, in fixed decimals (KinematicsNumberFormat::kFixed: t to 0.1 µs, ω̇ to 1e-4
// rad/s², a₀ − g to 1e-3 mm/s², ω to 1e-7 rad/s, far below any helmet's noise),
// several times faster to write and about half the size.
//
// Example usage (streaming writer):
//   KinematicsCsvWriter writer;
//   SHCT_RETURN_IF_ERROR(writer.Open("K.csv"));
//   for (...) writer.Append(sample);
//   SHCT_RETURN_IF_ERROR(writer.Commit());   // nothing at K.csv unless this succeeds

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "core/progress.h"
#include "core/status.h"
#include "io/atomic_file.h"

namespace shct {

enum class KinematicsNumberFormat { kRoundTrip, kFixed };

// The SPEC §5.5 header, in order.
extern const std::array<const char*, 10> kKinematicsColumns;

// The split columns as read, one sample per frame each (t the frame's t): the σ of
// the calibration part and of the noise part in wdot, a, w; and the calibration
// part's correlations, with wdot = (xy, xz, yz) of ω̇, a = those of a₀ − g, w those
// of ω.
struct KinematicsSigmaSplit {
  KinematicsSeries calibration, noise, correlation;
  bool empty() const { return calibration.empty(); }
};

// With `progress`, the frames written are counted in the caller's open phase (every
// 4096 frames and at the end).
Status WriteKinematicsCsv(const std::string& path,
                          const KinematicsSeries& series,
                          ProgressMeter* progress = nullptr);
// `max_time_jitter` as TrialReadOptions (default: any sampling, t strictly increasing);
// `saturated` (may be null) receives the `saturated` column per frame when the file has
// it (else it is left empty); each value must be a count (an integer >= 0).
// `sigma` (may be null) receives, when the file has the nine σ columns, one sample per
// frame whose wdot, a, w hold those σ (t the frame's t); left empty when it has none;
// an error when it has only some of them. `split` (may be null): the 27 split columns
// when the file has them all (left empty when it has none; an error when it has only
// some, a σ < 0 or a correlation outside [−1, 1]). `consistency_chi2` (may be null):
// the consistency_chi2 column per frame when the file has it (finite, >= 0), else
// left empty.
StatusOr<KinematicsSeries> ReadKinematicsCsv(
    const std::string& path,
    double max_time_jitter = std::numeric_limits<double>::infinity(),
    std::vector<int>* saturated = nullptr,
    KinematicsSeries* sigma = nullptr,
    KinematicsSigmaSplit* split = nullptr,
    std::vector<double>* consistency_chi2 = nullptr);

// The name of the optional extra column (header).
extern const char* const kSaturatedColumn;
// The consistency column's name (header): "consistency_chi2".
extern const char* const kConsistencyColumn;
// The nine optional σ columns (header), in the order of kKinematicsColumns[1..9].
extern const std::array<const char*, 9> kKinematicsSigmaColumns;
// The twenty-seven optional split columns (header): sigma_cal_* (9, the order of
// kKinematicsColumns[1..9]), sigma_noise_* (9), corr_cal_* (9: ω̇ xy, xz, yz, a xy,
// xz, yz, ω xy, xz, yz).
extern const std::array<const char*, 27> kKinematicsSigmaSplitColumns;

// The text of the file's leading comment lines (before the header; "# " or "#"
// stripped), in order. Errors: the file cannot be opened.
StatusOr<std::vector<std::string>> ReadKinematicsCsvComments(const std::string& path);

// The consistency verdict of a `kinematics` output, read back from its first comment
// line (the text ConsistencyVerdict::Summary wrote, kinematics/consistency.h):
//   "kinematics: consistency: [rest: FINDING; the trial: ]STATE[; re-estimated without
//    CHANNELS (as --exclude_channels=LIST)][; without them: AFTER]"
// with STATE "consistent (mean χ² M for D dof (METHOD), ...)", "not checked (...)"
// or "inconsistent (...) over t A–B s: FINDING", FINDING "not isolated" or "CHANNELS
// KIND ... (explains E % of the excess)". A file without that line (written before
// issue 19, or by `dp-reference`) is kAbsent.
struct KinematicsConsistency {
  enum class State { kAbsent, kNotChecked, kConsistent, kInconsistent };
  State state = State::kAbsent;
  std::string text;          // the verdict as written, after "kinematics: consistency: "
  std::string rest_finding;  // the rest trial's ("acc_3, acc_4 swapped in ..."), or ""
  int dof = 0;               // 0 when not stated
  std::string method;        // "pinv" / "ml", "" when not stated
  double mean_chi2 = 0.0;
  // kInconsistent: the span (s), the finding ("acc_3, acc_4 swap (explains 99 % of the
  // excess)" or "not isolated"), its kind ("gain", "offset", "stuck", "dead", "swap",
  // "noise"; "" when not isolated) and channels.
  double t_start = 0.0, t_end = 0.0;
  std::string finding, kind;
  std::vector<std::string> channels;
  // The exclusion policy's (--on_inconsistent=exclude): the channels left out of the
  // kinematics written, and what the check found without them; empty when none.
  std::vector<std::string> excluded;
  std::string after_exclusion;
};
// From the text of a file's first comment line ("# " stripped, as
// ReadKinematicsCsvComments returns it; trailing spaces ignored). A line that does not
// start with "kinematics: consistency: " is kAbsent; parts that cannot be read are left
// at their defaults (`text` always holds the line).
KinematicsConsistency ParseKinematicsConsistency(const std::string& first_comment);
// The file's verdict (its first comment line). Errors: the file cannot be opened.
StatusOr<KinematicsConsistency> ReadKinematicsConsistency(const std::string& path);
// "consistent", "inconsistent", "not checked", "absent".
const char* KinematicsConsistencyStateName(KinematicsConsistency::State s);

// Component i of a sample in the column order of kKinematicsColumns[1..9] (ω̇ x, y, z,
// a₀ − g x, y, z, ω x, y, z): of a value or, for the `sigma` series, of its σ.
inline double KinematicsComponent(const KinematicsSample& s, int i) {
  return i < 3 ? s.wdot[i] : i < 6 ? s.a[i - 3] : s.w[i - 6];
}

// Rows formatted away from the writer — on another thread, a chunk of a streamed
// trial at a time — and handed to it in order (KinematicsCsvWriter::Append(rows)): the
// same bytes and the same checks as the writer's row-by-row Append. Reset with the
// writer's Open arguments; the text's capacity is kept from one chunk to the next.
class KinematicsCsvRows {
 public:
  void Reset(KinematicsNumberFormat format,
             bool saturated_column,
             bool sigma_columns,
             bool sigma_split_columns = false,
             bool consistency_column = false);
  // As KinematicsCsvWriter::Append (the same arguments, the same row).
  void Append(const KinematicsSample& s,
              int saturated = 0,
              const double* sigma = nullptr,
              const double* split = nullptr,
              double chi2 = 0.0);
  size_t rows() const { return rows_; }

 private:
  friend class KinematicsCsvWriter;
  static constexpr size_t kNoProblem = static_cast<size_t>(-1);
  std::string text_;  // the rows are text_[0, used_)
  size_t used_ = 0;
  size_t rows_ = 0;
  double first_t_ = 0.0, last_t_ = 0.0;
  // The first unreadable row (the first row's t order is the writer's to check) and
  // what is wrong with it, after "frame N".
  size_t problem_row_ = kNoProblem;
  std::string problem_;
  KinematicsNumberFormat format_ = KinematicsNumberFormat::kRoundTrip;
  bool saturated_column_ = false;
  bool sigma_columns_ = false;
  bool sigma_split_columns_ = false;
  bool consistency_column_ = false;
};

// Streaming, atomic: rows go to a temporary file, Commit() renames it onto the path.
// Destroying the writer without a successful Commit leaves nothing behind.
class KinematicsCsvWriter {
 public:
  KinematicsCsvWriter() = default;
  KinematicsCsvWriter(const KinematicsCsvWriter&) = delete;
  KinematicsCsvWriter& operator=(const KinematicsCsvWriter&) = delete;

  // Creates the temporary file and writes the header; with saturated_column, the
  // header and every row end with the `saturated` column (header), then with
  // sigma_columns the nine σ columns, then with sigma_split_columns (only with
  // sigma_columns) the 27 split columns, then with consistency_column the
  // consistency_chi2 column (header). `comments` go before the header, one "# "
  // line each (a line break inside one is written as a space). With
  // reserved_comment_bytes (≥ 3; 0 = none) the file starts with a comment line of
  // exactly that many bytes ('#', spaces, '\n'), before `comments`, which
  // SetReservedComment fills at Commit.
  Status Open(const std::string& path,
              KinematicsNumberFormat format = KinematicsNumberFormat::kRoundTrip,
              bool saturated_column = false,
              bool sigma_columns = false,
              bool sigma_split_columns = false,
              const std::vector<std::string>& comments = {},
              bool consistency_column = false,
              size_t reserved_comment_bytes = 0);
  // One row; `saturated` (channels at a rail in the frame) is written only when the
  // column was opened; `sigma` (9 values, the σ columns' order) must be given when the
  // σ columns were opened, `split` (27 values, kKinematicsSigmaSplitColumns' order)
  // when the split columns were, `chi2` (finite, ≥ 0) is written when the consistency
  // column was opened. A non-finite value (or a negative σ, a correlation
  // outside [−1, 1]) or a t not after the previous one makes Commit fail (the file
  // would not be readable), naming the first such sample.
  void Append(const KinematicsSample& s,
              int saturated = 0,
              const double* sigma = nullptr,
              const double* split = nullptr,
              double chi2 = 0.0);
  // The text of the reserved first line ("# " + text, cut or padded with spaces to
  // the reserved width), written in place into the finished temporary by Commit,
  // before the rename. CHECK: Open reserved a line.
  void SetReservedComment(const std::string& text);
  // Rows formatted apart (KinematicsCsvRows, Reset with this writer's format and
  // columns, CHECKed), after those appended so far: the same file, and the same
  // problem named at Commit, as their samples appended one by one.
  void Append(const KinematicsCsvRows& rows);
  // Writes what is buffered and renames; fails (and writes nothing) after a bad sample.
  Status Commit();
  size_t rows() const { return rows_; }

 private:
  void Flush();
  AtomicOutputFile out_;
  std::string path_;
  std::string buffer_;
  std::string problem_;  // the first bad sample, empty if none
  size_t rows_ = 0;
  double last_t_ = 0.0;
  KinematicsNumberFormat format_ = KinematicsNumberFormat::kRoundTrip;
  bool saturated_column_ = false;
  bool sigma_columns_ = false;
  bool sigma_split_columns_ = false;
  bool consistency_column_ = false;
  size_t reserved_bytes_ = 0;
  std::string reserved_text_;
  bool open_ = false;
};

}  // namespace shct
