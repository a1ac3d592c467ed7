// Outputs of the commands (issue 9, "nothing lost, nothing half-written"): a full disk
// is an error that leaves no file, save-cluster's JSON and .mat are committed together,
// SIGINT/SIGTERM/SIGHUP remove the temporary, a SIGKILLed run's temporary is cleaned by
// the next run, and --out is checked (folder, writable, not an input) before the work.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/apps/cli_util.h"

namespace shct {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing_util::CommandResult;
using testing_util::FileExists;
using testing_util::FreshDir;
using testing_util::ListDir;
using testing_util::ReadFile;
using testing_util::RunShct;

// `shct <args>` in a child whose files are capped at `bytes` (RLIMIT_FSIZE) with
// SIGXFSZ ignored, so a write beyond fails with EFBIG: a full disk without root mounts.
// (The cap holds for the child's stdout/stderr files too; its messages are short.)
CommandResult RunShctWithFileSizeLimit(const std::string& args, rlim_t bytes) {
  static int counter = 0;
  const std::string base = ::testing::TempDir() + "/shct_fsize_" +
                           std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const std::string cmd = std::string(SHCT_BINARY) + " " + args + " </dev/null >" + base +
                          ".out 2>" + base + ".err";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);  // kept across exec
    const rlimit limit{bytes, bytes};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(base + ".out");
  r.err = ReadFile(base + ".err");
  fs::remove(base + ".out");
  fs::remove(base + ".err");
  return r;
}

int Lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

// Names in `dir` that are temporaries, new (".K.csv.shct-tmp.<pid>.<n>") or old
// ("K.csv.tmp.<pid>.<n>").
std::vector<std::string> Temporaries(const std::string& dir) {
  std::vector<std::string> t;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.find(".shct-tmp.") != std::string::npos || n.find(".tmp.") != std::string::npos)
      t.push_back(n);
  }
  return t;
}

class Outputs : public ::testing::Test {
 protected:
  // One short campaign and its DP + gyro clusters, shared by the tests of this file.
  static void SetUpTestSuite() {
    dir_ = new std::string(FreshDir("outputs_campaign"));
    auto r = RunShct("simulate --quiet --seed=5 --duration_scale=0.2 --out=" + *dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    clusters_ = new std::string(FreshDir("outputs_clusters"));
    r = RunShct("calibrate-dp --quiet --session=" + *dir_ +
                "/session.yaml --out=" + *clusters_ + "/A_dp.json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = RunShct("calibrate-gyro --quiet --session=" + *dir_ +
                "/session.yaml --out=" + *clusters_ + "/G.json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    fs::remove_all(*clusters_);
    delete dir_;
    delete clusters_;
  }
  static std::string SaveCluster(const std::string& out) {
    return "save-cluster --quiet --accel=" + *clusters_ +
           "/A_dp.json --gyro=" + *clusters_ + "/G.json --out=" + out +
           "/helmet.json --mat=" + out + "/helmet.mat";
  }
  static std::string Kinematics(const std::string& trial, const std::string& out) {
    return "kinematics --quiet --calibration=" + *dir_ + "/truth.json --rest=" + *dir_ +
           "/rest.csv --trial=" + trial + " --out=" + out;
  }
  static std::string* dir_;
  static std::string* clusters_;
};
std::string* Outputs::dir_ = nullptr;
std::string* Outputs::clusters_ = nullptr;

// ---- A full disk.

// Before issue 9 the .mat was renamed into place however short (matio's write and
// close results unchecked): 4 KiB left a 4096-byte helmet.mat.
TEST_F(Outputs, SaveClusterOnAFullDiskWritesNothing) {
  for (rlim_t limit : {rlim_t{2048}, rlim_t{4096}}) {
    const std::string out = FreshDir("outputs_full_cluster");
    const auto r = RunShctWithFileSizeLimit(SaveCluster(out), limit);
    EXPECT_NE(r.exit_code, 0) << limit;
    EXPECT_THAT(r.err, StartsWith("shct save-cluster: " + out +
                                  "/helmet.mat: writing the "
                                  ".mat file failed ("))
        << limit;
    EXPECT_THAT(r.err, HasSubstr("not written"));
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(ListDir(out), "") << "limit " << limit << ": files left behind";
  }
}

// The .mat fits under the limit, the JSON does not: neither is created, and files
// already there keep their content (before: a complete new .mat and no JSON).
TEST_F(Outputs, SaveClusterCommitsJsonAndMatTogetherOrNotAtAll) {
  const std::string ok = FreshDir("outputs_cluster_sizes");
  ASSERT_EQ(RunShct(SaveCluster(ok)).exit_code, 0);
  const auto mat_bytes = fs::file_size(ok + "/helmet.mat");
  const auto json_bytes = fs::file_size(ok + "/helmet.json");
  ASSERT_LT(2 * mat_bytes, json_bytes);  // ~4.4 kB vs ~19 kB: room for a limit between
  const rlim_t limit = static_cast<rlim_t>((mat_bytes + json_bytes) / 2);

  const std::string out = FreshDir("outputs_cluster_together");
  auto r = RunShctWithFileSizeLimit(SaveCluster(out), limit);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct save-cluster: " + out + "/helmet.json: write failed (" +
                       std::strerror(EFBIG) + "); not written\n");
  EXPECT_EQ(ListDir(out), "");

  std::ofstream(out + "/helmet.json") << "previous json";
  std::ofstream(out + "/helmet.mat") << "previous mat";
  r = RunShctWithFileSizeLimit(SaveCluster(out), limit);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(ListDir(out), "helmet.json\nhelmet.mat\n");
  EXPECT_TRUE(ReadFile(out + "/helmet.json") == "previous json");  // no binary dumps
  EXPECT_TRUE(ReadFile(out + "/helmet.mat") == "previous mat");

  r = RunShct(SaveCluster(out));  // no limit: both replaced, as the reference run
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(out + "/helmet.mat").size(), mat_bytes);
  EXPECT_EQ(ReadFile(out + "/helmet.json").size(), json_bytes);
  EXPECT_EQ(ListDir(out), "helmet.json\nhelmet.mat\n");
}

TEST_F(Outputs, CsvAndJsonOutputsOnAFullDiskSayWhyAndLeaveNothing) {
  const std::string out = FreshDir("outputs_full_csv");
  // K.csv of dp_verify is ~270 kB; 64 KiB stops it early.
  auto r = RunShctWithFileSizeLimit(Kinematics(*dir_ + "/dp_verify.csv", out + "/K.csv"),
                                    64 * 1024);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct kinematics: " + out + "/K.csv: write failed (" +
                       std::strerror(EFBIG) + "); not written\n");
  // A_dp.json is ~16 kB.
  r = RunShctWithFileSizeLimit("calibrate-dp --quiet --session=" + *dir_ +
                                   "/session.yaml --out=" + out + "/A_dp.json",
                               4096);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct calibrate-dp: " + out + "/A_dp.json: write failed (" +
                       std::strerror(EFBIG) + "); not written\n");
  EXPECT_EQ(ListDir(out), "");
}

// ---- Signals.

// `shct kinematics` reading its trial from a FIFO, so the test controls how long it
// runs: the writer child sends dp_verify.csv's header and rows and then holds the FIFO
// open, and the command waits for more with its output's temporary open.
class FifoKinematics {
 public:
  FifoKinematics(const std::string& campaign, const std::string& dir) : dir_(dir) {
    const std::string fifo = dir + "/T.csv";
    EXPECT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
    const std::string data = ReadFile(campaign + "/dp_verify.csv");
    writer_ = ::fork();
    if (writer_ == 0) {
      ::signal(SIGPIPE, SIG_IGN);
      const int fd = ::open(fifo.c_str(), O_WRONLY);
      for (size_t done = 0; fd >= 0 && done < data.size();) {
        const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
        if (n <= 0) break;
        done += static_cast<size_t>(n);
      }
      for (;;) ::pause();
    }
    shct_ = ::fork();
    if (shct_ == 0) {
      for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::signal(sig, SIG_DFL);
      const int null = ::open("/dev/null", O_RDWR);
      ::dup2(null, 0), ::dup2(null, 1), ::dup2(null, 2);
      const std::string cal = "--calibration=" + campaign + "/truth.json";
      const std::string rest = "--rest=" + campaign + "/rest.csv";
      const std::string trial = "--trial=" + fifo;
      const std::string out = "--out=" + dir + "/K.csv";
      ::execl(SHCT_BINARY, SHCT_BINARY, "kinematics", "--quiet", cal.c_str(),
              rest.c_str(), trial.c_str(), out.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~FifoKinematics() {
    if (shct_ > 0) Kill(SIGKILL);
    ::kill(writer_, SIGKILL);
    ::waitpid(writer_, nullptr, 0);
  }
  // Waits (up to 60 s) for the output's temporary to exist.
  bool WaitForTemporary() {
    const auto start = std::chrono::steady_clock::now();
    while (Temporaries(dir_).empty()) {
      if (std::chrono::steady_clock::now() - start > std::chrono::seconds(60))
        return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }
  // Sends `sig`, returns the wait status.
  int Kill(int sig) {
    ::kill(shct_, sig);
    int status = 0;
    ::waitpid(shct_, &status, 0);
    shct_ = -1;
    return status;
  }

 private:
  std::string dir_;
  pid_t writer_ = -1, shct_ = -1;
};

// Before: the process died leaving K.csv.tmp.<pid>.0 behind.
TEST_F(Outputs, CatchableSignalsRemoveTheTemporaryAndStillKill) {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    const std::string dir = FreshDir("outputs_signal");
    FifoKinematics run(*dir_, dir);
    ASSERT_TRUE(run.WaitForTemporary()) << strsignal(sig);
    const int status = run.Kill(sig);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig)
        << strsignal(sig) << ": status " << status;
    EXPECT_EQ(ListDir(dir), "T.csv\n") << strsignal(sig) << ": files left behind";
  }
}

// Mid-write of a large file: `simulate` writing dp_static.csv (~64 MB at
// --duration_scale=2), interrupted once its temporary holds 1 MB (so well before its
// end); the process dies of SIGINT, no temporary remains and dp_static.csv does not
// exist.
TEST(OutputSignals, InterruptedSimulateLeavesNoTemporaryOfTheFileItWasWriting) {
  const std::string dir = FreshDir("outputs_sigint_simulate");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::signal(SIGINT, SIG_DFL);
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 0), ::dup2(null, 1), ::dup2(null, 2);
    const std::string out = "--out=" + dir;
    ::execl(SHCT_BINARY, SHCT_BINARY, "simulate", "--quiet", "--duration_scale=2",
            out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::string target;
  int status = 0;
  while (target.empty()) {
    if (::waitpid(pid, &status, WNOHANG) == pid) break;  // finished before: no test
    for (const std::string& t : Temporaries(dir)) {
      std::error_code ec;
      if (t.find("dp_static.csv") != std::string::npos &&
          fs::file_size(dir + "/" + t, ec) >= (1u << 20))
        target = t;
    }
    if (target.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_FALSE(target.empty())
      << "simulate ended before dp_static.csv's temporary held 1 MB";
  ::kill(pid, SIGINT);
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << "status " << status;
  EXPECT_TRUE(Temporaries(dir).empty()) << ListDir(dir);
  EXPECT_FALSE(FileExists(dir + "/dp_static.csv"));
  fs::remove_all(dir);
}

// SIGKILL cannot be caught: the temporary stays, and the next run writing the same
// target removes it (its process is gone).
TEST_F(Outputs, NextRunRemovesTheTemporaryOfAKilledOne) {
  const std::string dir = FreshDir("outputs_sigkill");
  {
    FifoKinematics run(*dir_, dir);
    ASSERT_TRUE(run.WaitForTemporary());
    const int status = run.Kill(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  }
  const std::vector<std::string> left = Temporaries(dir);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_THAT(left[0], StartsWith(".K.csv.shct-tmp."));
  const auto r = RunShct(Kinematics(*dir_ + "/dp_verify.csv", dir + "/K.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ListDir(dir), "K.csv\nT.csv\n");
}

// ---- --out checked before the work.

// The folder is checked first: a bad --rest (read before the output is opened) is not
// what is reported. Before: "rest.csv: cannot open".
TEST_F(Outputs, OutputFolderIsCheckedBeforeAnythingIsRead) {
  const std::string base = FreshDir("outputs_no_folder");
  const std::string missing = base + "/no/such";
  auto r = RunShct("kinematics --calibration=" + *dir_ + "/truth.json --rest=" + base +
                   "/none.csv --trial=" + *dir_ + "/dp_verify.csv --out=" + missing +
                   "/K.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct kinematics: --out=" + missing + "/K.csv: folder " + missing +
                       " does not exist\n");
  // Not even the manifest is read: calibrate-dp on a manifest whose trials are missing
  // (which the manifest reader reports) reports the folder.
  const std::string session = base + "/session.yaml";
  fs::copy(*dir_ + "/session.yaml", session);
  for (const char* f : {"helmet.yaml", "mp_x.yaml", "mp_y.yaml", "dp.yaml"})
    fs::copy(*dir_ + "/" + f, base + "/" + f);
  r = RunShct("calibrate-dp --session=" + session + " --out=" + missing + "/A.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct calibrate-dp: --out=" + missing + "/A.json: folder " + missing +
                       " does not exist\n");

  const std::string s = " --session=" + *dir_ + "/session.yaml";
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"calibrate-so", "calibrate-so" + s},
      {"calibrate-mp", "calibrate-mp" + s + " --positions=" + *dir_ + "/truth.json"},
      {"calibrate-gyro", "calibrate-gyro" + s},
      {"refine", "refine" + s},
      {"report", "report" + s + " --calibration=" + *dir_ + "/truth.json"},
      {"dp-reference",
       "dp-reference --rig=" + *dir_ + "/dp.yaml --trial=" + *dir_ + "/dp_verify.csv"},
      {"verify", "verify --measured=" + *dir_ + "/dp_verify_truth.csv --reference=" +
                     *dir_ + "/dp_verify_truth.csv"},
      {"save-cluster", "save-cluster --accel=" + *clusters_ +
                           "/A_dp.json --gyro=" + *clusters_ + "/G.json"},
  };
  for (const auto& [name, args] : commands) {
    r = RunShct(args + " --out=" + missing + "/x.out");
    EXPECT_NE(r.exit_code, 0) << name;
    EXPECT_EQ(r.err, "shct " + name + ": --out=" + missing + "/x.out: folder " + missing +
                         " does not exist\n");
    // An existing folder as the output file.
    r = RunShct(args + " --out=" + base);
    EXPECT_NE(r.exit_code, 0) << name;
    EXPECT_EQ(r.err,
              "shct " + name + ": --out=" + base + ": is a folder, expected a file\n");
  }
  // Not a regular file (a FIFO here; /dev/null alike): the rename would replace it.
  const std::string fifo = base + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  r = RunShct(Kinematics(*dir_ + "/dp_verify.csv", fifo));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct kinematics: --out=" + fifo +
                       ": is not a regular file (a device, FIFO or socket), expected a "
                       "file\n");
  struct stat st {};
  EXPECT_TRUE(::stat(fifo.c_str(), &st) == 0 && S_ISFIFO(st.st_mode));
  fs::remove(fifo);
  // save-cluster's --mat likewise, and then no JSON is written either.
  r = RunShct("save-cluster --accel=" + *clusters_ + "/A_dp.json --gyro=" + *clusters_ +
              "/G.json --out=" + base + "/helmet.json --mat=" + missing + "/helmet.mat");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct save-cluster: --mat=" + missing + "/helmet.mat: folder " +
                       missing + " does not exist\n");
  EXPECT_FALSE(FileExists(base + "/helmet.json"));
}

// simulate and demo write folders: a file in the way is refused, and nothing simulated.
TEST(OutputFolders, SimulateAndDemoRefuseAFileAsTheirFolder) {
  const std::string base = FreshDir("outputs_folder_is_file");
  const std::string file = base + "/taken";
  std::ofstream(file) << "mine";
  auto r = RunShct("simulate --quiet --out=" + file);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct simulate: --out=" + file + ": is a file, expected a folder\n");
  r = RunShct("demo --quiet --out=" + file + "/sub");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct demo: --out=" + file + "/sub: cannot be created: " + file +
                       " is not a folder\n");
  EXPECT_EQ(r.out, "");  // not even "1. simulating"
  EXPECT_EQ(ReadFile(file), "mine");
  EXPECT_EQ(ListDir(base), "taken\n");
}

// ---- --out that is an input.

TEST_F(Outputs, KinematicsRefusesToOverwriteItsTrial) {
  const std::string dir = FreshDir("outputs_out_is_trial");
  fs::copy(*dir_ + "/dp_verify.csv", dir + "/T.csv");
  const std::string before = ReadFile(dir + "/T.csv");
  auto r = RunShct(Kinematics(dir + "/T.csv", dir + "/T.csv"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct kinematics: --out=" + dir +
                       "/T.csv: is also the input --trial=" + dir +
                       "/T.csv; refusing to overwrite an input\n");
  // The same file under other names: a relative path with "..", a symbolic link.
  fs::create_directory(dir + "/sub");
  fs::create_symlink(dir + "/T.csv", dir + "/link.csv");
  for (const std::string& out : {dir + "/sub/../T.csv", dir + "/link.csv"}) {
    r = RunShct(Kinematics(dir + "/T.csv", out));
    EXPECT_NE(r.exit_code, 0) << out;
    EXPECT_THAT(r.err, HasSubstr("is also the input --trial=")) << out;
  }
  r = RunShct(Kinematics(*dir_ + "/dp_verify.csv", dir + "/link.csv") + " --rest=" + dir +
              "/link.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("is also the input --rest="));
  EXPECT_EQ(ReadFile(dir + "/T.csv"), before);
  EXPECT_EQ(ListDir(dir), "T.csv\nlink.csv\nsub\n");
}

// The files a manifest names are inputs too. Before: calibrate-dp replaced the trial
// with its calibration JSON.
TEST_F(Outputs, SessionCommandsRefuseToOverwriteTheFilesTheManifestNames) {
  const std::string dir = FreshDir("outputs_out_is_session_file");
  for (const auto& e : fs::directory_iterator(*dir_)) fs::copy(e.path(), dir);
  const std::string trial = dir + "/dp_verify.csv";
  const std::string before = ReadFile(trial);
  auto r = RunShct("calibrate-dp --session=" + dir + "/session.yaml --out=" + trial);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err,
              StartsWith("shct calibrate-dp: --out=" + trial + ": is also the input " +
                         trial + " (dp_verify trial of " + dir + "/session.yaml:"));
  EXPECT_THAT(r.err, HasSubstr("; refusing to overwrite an input\n"));
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(ReadFile(trial), before);

  const std::string s = " --session=" + dir + "/session.yaml";
  struct Case {
    std::string args, out, what;
  };
  const std::vector<Case> cases = {
      {"calibrate-so" + s, dir + "/wand_s3.csv", "so_wand trial"},
      {"calibrate-gyro" + s, dir + "/session.yaml", "--session="},
      {"calibrate-mp" + s + " --positions=" + dir + "/truth.json", dir + "/truth.json",
       "--positions="},
      {"refine" + s, dir + "/helmet.yaml", "(helmet of "},
      {"refine" + s, dir + "/mp_x.yaml", "(rig of "},
      {"report" + s + " --calibration=" + dir + "/truth.json", dir + "/truth.json",
       "--calibration="},
      {"report" + s + " --calibration=" + dir + "/truth.json", dir + "/rest.csv",
       "rest trial"},
      {"dp-reference --rig=" + dir + "/dp.yaml --trial=" + dir + "/dp_verify.csv",
       dir + "/dp.yaml", "--rig="},
      {"verify --measured=" + dir + "/dp_verify_truth.csv --reference=" + dir +
           "/dp_verify_truth.csv",
       dir + "/dp_verify_truth.csv", "--measured="},
      {"save-cluster --accel=" + *clusters_ + "/A_dp.json --gyro=" + dir + "/truth.json",
       dir + "/truth.json", "--gyro="},
  };
  for (const Case& c : cases) {
    const std::string content = ReadFile(c.out);
    r = RunShct(c.args + " --out=" + c.out);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_THAT(r.err, HasSubstr("--out=" + c.out + ": is also the input ")) << c.args;
    EXPECT_THAT(r.err, HasSubstr(c.what)) << c.args;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_EQ(ReadFile(c.out), content) << c.out;
  }
  // save-cluster: --mat must be neither an input nor --out.
  const std::string cl = "save-cluster --accel=" + *clusters_ +
                         "/A_dp.json --gyro=" + *clusters_ + "/G.json";
  r = RunShct(cl + " --out=" + dir + "/h.json --mat=" + *clusters_ + "/G.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err,
              HasSubstr("--mat=" + *clusters_ + "/G.json: is also the input --gyro="));
  r = RunShct(cl + " --out=" + dir + "/h.json --mat=" + dir + "/h.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "shct save-cluster: --mat=" + dir + "/h.json: is also --out=" + dir +
                       "/h.json; the JSON and the .mat need two files\n");
  EXPECT_FALSE(FileExists(dir + "/h.json"));
}

}  // namespace
}  // namespace shct
