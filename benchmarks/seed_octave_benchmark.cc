// `shct kinematics` against the seed's own way (issue 19 "Speed"): the Octave port of
// seed script VI, the pseudo-inverse route (benchmarks/seed_kinematics.m), reading the
// trial as a .mat file, the seed's native format, on the same trial in the same run.
//
//   seed_octave_benchmark [--frames=600000] [--runs=3] [--shct=PATH] [--octave=octave]
//                         [--script=PATH/seed_kinematics.m] [--one_thread=1] [--mat=1]
//                         [--keep]
//
// Writes one synthetic trial (t + 20 acc + 3 gyro at 1 kHz, the voltages of the
// simulator's true calibration for a known rigid motion + white noise, 6-decimal volts as
// in kinematics_benchmark.cc) and its rest trial, each as CSV (SPEC §5.1) and as a .mat
// (v5, uncompressed: Octave's fastest load; one column vector per channel, as
// io/trial_mat.h reads), the calibration as JSON and as `save-cluster --mat` writes it,
// into a temporary folder removed at exit (kept, and named, with --keep). Then, `runs`
// times, interleaved:
//   shct pinv      `shct kinematics` (default: pinv) on the CSV trial
//   shct pinv .mat the same on the .mat trial and rest, the files Octave reads
//                  (--mat=0: not run, for a shct from before this line); its output
//                  must be the CSV run's, byte for byte (the same volts)
//   shct ml        the same with --method=ml
//   shct 1 thread  the default with --threads=1 (--one_thread=0: not run, for a shct
//                  from before the flag)
//   octave         `octave --eval ... run(seed_kinematics.m)`: load, eq. 25–28, save
// each a child process: wall time (start-up included) and its peak RSS (wait4). Octave's
// own "octave_seconds" (load to save, without its start-up) is printed too. Printed: the
// minimum of each over the runs, the ratio octave / shct pinv, the machine's load, and
// the largest difference between the two outputs (the port computes the same
// kinematics: agreement to the 1e-4…1e-7 of the fixed-decimal CSV).
// Octave is not a dependency of SHCT: install it for this measurement only
// (apt-get install octave); without it the benchmark times shct alone.
#include <glog/logging.h>
#include <matio.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"
#include "models/geometry.h"
#include "records/calibration_json.h"
#include "records/calibration_mat.h"
#include "sim/campaign.h"

namespace shct {
namespace {

// Columns t, acc_*, gyro_* of a synthetic trial (moving when `moving`, else upright).
struct Columns {
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;
};

Columns SyntheticTrial(const Calibration& c, size_t frames, bool moving, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise_acc(0.0, 0.4e-3), noise_gyro(0.0, 0.3e-3);
  Columns out;
  out.names.push_back("t");
  for (const auto& a : c.accelerometers) out.names.push_back(a.channel);
  for (const auto& g : c.gyroscopes) out.names.push_back(g.channel);
  out.values.assign(out.names.size(), std::vector<double>(frames));
  // Volts rounded to 6 decimals (what the CSV holds), so that both files agree.
  const auto round6 = [](double v) { return std::round(v * 1e6) / 1e6; };
  for (size_t k = 0; k < frames; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    Eigen::Vector3d w = Eigen::Vector3d::Zero(), wd = Eigen::Vector3d::Zero(),
                    a(0, 0, 9810.0);
    if (moving) {
      const double s = std::sin(2 * M_PI * 0.9 * t), co = std::cos(2 * M_PI * 1.7 * t);
      w = Eigen::Vector3d(2.0 * s, 1.5 * co, 0.3 * s * co);
      wd = Eigen::Vector3d(11.3 * co, -16.0 * s, 4.0 * s);
      a += Eigen::Vector3d(3000.0 * s, -2000.0 * co, 1500.0 * s * co);
    }
    const Eigen::Matrix3d W = Skew(wd) + Skew(w) * Skew(w);
    size_t col = 0;
    out.values[col++][k] = std::round(t * 1e3) / 1e3;
    for (const auto& x : c.accelerometers) {
      out.values[col++][k] = round6(x.sensitivity * x.axis.dot(a + W * x.position_mm) +
                                    x.offset + noise_acc(rng));
    }
    for (const auto& x : c.gyroscopes) {
      out.values[col++][k] =
          round6(x.sensitivity * x.axis.dot(w) + x.offset + noise_gyro(rng));
    }
  }
  return out;
}

void WriteCsv(const std::string& path, const Columns& c) {
  FILE* f = std::fopen(path.c_str(), "wb");
  CHECK(f != nullptr) << path;
  std::string buf;
  for (size_t i = 0; i < c.names.size(); ++i) buf += (i ? "," : "") + c.names[i];
  buf += '\n';
  char num[64];
  const size_t frames = c.values[0].size();
  for (size_t k = 0; k < frames; ++k) {
    for (size_t i = 0; i < c.names.size(); ++i) {
      if (i > 0) buf += ',';
      const std::to_chars_result r = std::to_chars(num, num + sizeof num, c.values[i][k],
                                                   std::chars_format::fixed, i ? 6 : 3);
      buf.append(num, r.ptr);
    }
    buf += '\n';
    if (buf.size() > (1 << 20)) {
      std::fwrite(buf.data(), 1, buf.size(), f);
      buf.clear();
    }
  }
  std::fwrite(buf.data(), 1, buf.size(), f);
  CHECK_EQ(std::fclose(f), 0);
}

void WriteMat(const std::string& path, const Columns& c) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  CHECK(mat != nullptr) << path;
  for (size_t i = 0; i < c.names.size(); ++i) {
    size_t dims[2] = {c.values[i].size(), 1};
    matvar_t* v =
        Mat_VarCreate(c.names[i].c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                      const_cast<double*>(c.values[i].data()), MAT_F_DONT_COPY_DATA);
    CHECK(v != nullptr);
    CHECK_EQ(Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(v);
  }
  CHECK_EQ(Mat_Close(mat), 0);
}

struct Run {
  double seconds = 0.0, maxrss_mb = 0.0;
  std::string out;  // the child's stdout
};

// `argv` as a child process (stdout captured into a file), its wall time and peak RSS.
Run Spawn(const std::vector<std::string>& argv, const std::string& stdout_path) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const auto start = std::chrono::steady_clock::now();
  std::fflush(stdout);
  const pid_t pid = fork();
  CHECK_GE(pid, 0);
  if (pid == 0) {
    FILE* f = std::freopen(stdout_path.c_str(), "w", stdout);
    if (f == nullptr) _exit(126);
    execvp(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  rusage u{};
  CHECK_EQ(wait4(pid, &status, 0, &u), pid);
  Run r;
  r.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.maxrss_mb = static_cast<double>(u.ru_maxrss) / 1024.0;
  CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << argv[0] << " failed (status " << status << ")";
  std::ifstream in(stdout_path);
  r.out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return r;
}

std::string Load() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

// Largest |shct − octave| of each quantity over the frames (the Octave output's
// wdot, a, w: frames × 3).
void Compare(const std::string& shct_csv, const std::string& octave_mat) {
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(shct_csv);
  CHECK(k.ok()) << k.status().message();
  mat_t* mat = Mat_Open(octave_mat.c_str(), MAT_ACC_RDONLY);
  CHECK(mat != nullptr) << octave_mat;
  for (const char* name : {"wdot", "a", "w"}) {
    matvar_t* v = Mat_VarRead(mat, name);
    CHECK(v != nullptr && v->class_type == MAT_C_DOUBLE && v->dims[0] == k->size() &&
          v->dims[1] == 3)
        << octave_mat << ": " << name;
    const double* d = static_cast<const double*>(v->data);
    double worst = 0.0, scale = 0.0;
    for (size_t f = 0; f < k->size(); ++f) {
      const KinematicsSample& s = (*k)[f];
      const Eigen::Vector3d x = name[0] == 'a' ? s.a : name[1] == 'd' ? s.wdot : s.w;
      for (int i = 0; i < 3; ++i) {
        worst = std::max(worst, std::abs(x[i] - d[f + i * k->size()]));
        scale = std::max(scale, std::abs(x[i]));
      }
    }
    std::printf("  %-5s max |shct - octave| = %.3g (max |value| %.3g)\n", name, worst,
                scale);
    Mat_VarFree(v);
  }
  Mat_Close(mat);
}

std::string Flag(int argc, char** argv, const std::string& name, std::string value) {
  const std::string prefix = "--" + name + "=";
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], prefix.c_str(), prefix.size()) == 0)
      value = argv[i] + prefix.size();
  return value;
}

bool Have(const std::string& program) {
  return std::system(("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  using namespace shct;
  const std::string self = argv[0];
  const std::string here = self.substr(0, self.rfind('/') + 1);
  const size_t frames = std::stoul(Flag(argc, argv, "frames", "600000"));
  const int runs = std::stoi(Flag(argc, argv, "runs", "3"));
  const std::string shct = Flag(argc, argv, "shct", here + "shct");
  const std::string octave = Flag(argc, argv, "octave", "octave");
  const bool one_thread = Flag(argc, argv, "one_thread", "1") != "0";
  std::string source = __FILE__;
  const std::string script =
      Flag(argc, argv, "script",
           source.substr(0, source.rfind('/') + 1) + "seed_kinematics.m");
  const std::string dir = "/tmp/shct_seed_octave_" + std::to_string(::getpid());
  CHECK_EQ(std::system(("mkdir -p " + dir).c_str()), 0);

  const Calibration c = sim::TrueCalibration(sim::CampaignOptions());
  CHECK(WriteCalibrationJson(dir + "/helmet.json", c).ok());
  CHECK(WriteCalibrationMat(dir + "/helmet.mat", c).ok());
  {
    const Columns rest = SyntheticTrial(c, 5000, false, 7);
    WriteCsv(dir + "/rest.csv", rest);
    WriteMat(dir + "/rest.mat", rest);
    const Columns trial = SyntheticTrial(c, frames, true, frames);
    WriteCsv(dir + "/trial.csv", trial);
    WriteMat(dir + "/trial.mat", trial);
  }
  const bool with_octave = Have(octave);
  const std::vector<std::string> kin = {shct,
                                        "kinematics",
                                        "--calibration=" + dir + "/helmet.json",
                                        "--rest=" + dir + "/rest.csv",
                                        "--trial=" + dir + "/trial.csv",
                                        "--quiet"};
  const auto with = [&](std::vector<std::string> v, const std::string& extra,
                        const std::string& out) {
    if (!extra.empty()) v.push_back(extra);
    v.push_back("--out=" + dir + "/" + out);
    return v;
  };
  const std::vector<std::string> octave_argv = {
      octave,
      "--no-gui",
      "--no-window-system",
      "-q",
      "--eval",
      "cal_file='" + dir + "/helmet.mat'; rest_file='" + dir +
          "/rest.mat'; trial_file='" + dir + "/trial.mat'; out_file='" + dir +
          "/K_octave.mat'; run('" + script + "');"};
  const double inf = std::numeric_limits<double>::infinity();
  double best_pinv = inf, best_ml = inf, best_one = inf, best_oct = inf, best_inner = inf;
  double rss_pinv = 0, rss_ml = 0, rss_one = 0, rss_oct = 0;
  double best_mat = inf, rss_mat = 0;
  const bool mat_input = Flag(argc, argv, "mat", "1") != "0";
  std::vector<std::string> kin_mat = kin;
  kin_mat[3] = "--rest=" + dir + "/rest.mat";
  kin_mat[4] = "--trial=" + dir + "/trial.mat";
  std::printf("frames %zu, runs %d, load before: %s\n", frames, runs, Load().c_str());
  for (int r = 0; r < runs; ++r) {
    const Run p = Spawn(with(kin, "", "K.csv"), dir + "/stdout");
    best_pinv = std::min(best_pinv, p.seconds);
    rss_pinv = std::max(rss_pinv, p.maxrss_mb);
    if (mat_input) {
      const Run pm = Spawn(with(kin_mat, "", "K_mat.csv"), dir + "/stdout");
      best_mat = std::min(best_mat, pm.seconds);
      rss_mat = std::max(rss_mat, pm.maxrss_mb);
      std::printf("run %d: pinv on the .mat %.3f s\n", r + 1, pm.seconds);
    }
    if (with_octave) {
      const Run o = Spawn(octave_argv, dir + "/stdout");
      best_oct = std::min(best_oct, o.seconds);
      rss_oct = std::max(rss_oct, o.maxrss_mb);
      const size_t at = o.out.find("octave_seconds ");
      if (at != std::string::npos)
        best_inner = std::min(best_inner, std::stod(o.out.substr(at + 15)));
    }
    const Run m = Spawn(with(kin, "--method=ml", "K_ml.csv"), dir + "/stdout");
    best_ml = std::min(best_ml, m.seconds);
    rss_ml = std::max(rss_ml, m.maxrss_mb);
    Run one;
    if (one_thread) {
      one = Spawn(with(kin, "--threads=1", "K_one.csv"), dir + "/stdout");
      best_one = std::min(best_one, one.seconds);
      rss_one = std::max(rss_one, one.maxrss_mb);
    }
    std::printf(
        "run %d: pinv %.3f s, ml %.3f s, 1 thread %.3f s%s (load %s)\n", r + 1, p.seconds,
        m.seconds, one.seconds,
        with_octave ? (", octave " + std::to_string(best_oct) + " s").c_str() : "",
        Load().c_str());
  }
  std::printf("minimum over %d runs (wall, process start-up included; peak RSS):\n",
              runs);
  std::printf("  shct kinematics (pinv)       %8.3f s  %6.1f MB\n", best_pinv, rss_pinv);
  if (mat_input) {
    std::printf(
        "  shct kinematics (pinv) .mat  %8.3f s  %6.1f MB  (output %s)\n", best_mat,
        rss_mat,
        std::system(("cmp -s " + dir + "/K.csv " + dir + "/K_mat.csv").c_str()) == 0
            ? "the CSV run's bytes"
            : "DIFFERS from the CSV run's");
  }
  std::printf("  shct kinematics --method=ml  %8.3f s  %6.1f MB\n", best_ml, rss_ml);
  std::printf("  shct kinematics --threads=1  %8.3f s  %6.1f MB\n", best_one, rss_one);
  if (with_octave) {
    std::printf("  octave seed_kinematics.m     %8.3f s  %6.1f MB  (load..save %.3f s)\n",
                best_oct, rss_oct, best_inner);
    std::printf("ratio octave / shct pinv: %.2f (load..save only: %.2f)\n",
                best_oct / best_pinv, best_inner / best_pinv);
    if (mat_input) {
      std::printf("ratio octave / shct pinv on the .mat: %.2f (load..save only: %.2f)\n",
                  best_oct / best_mat, best_inner / best_mat);
    }
    Compare(dir + "/K.csv", dir + "/K_octave.mat");
  } else {
    std::printf("%s not found: no Octave baseline (apt-get install octave)\n",
                octave.c_str());
  }
  std::printf("load after: %s\n", Load().c_str());
  bool keep = false;
  for (int i = 1; i < argc; ++i) keep = keep || std::strcmp(argv[i], "--keep") == 0;
  if (keep) {
    std::printf("files kept in %s\n", dir.c_str());
  } else {
    std::system(("rm -rf " + dir).c_str());
  }
  return 0;
}
