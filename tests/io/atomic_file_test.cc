// AtomicOutputFile (io/atomic_file.h): temporaries named after their target, every
// write checked (a full disk is an error naming the file and errno, leaving nothing),
// stale temporaries of dead processes cleaned, live ones left alone, and commit groups
// all or nothing.

#include "io/atomic_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace shct {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string FreshDir(const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/shct_atomic_" + name + "_" + std::to_string(::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  return names;
}

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Touch(const std::string& path, const std::string& text = "stale") {
  std::ofstream(path, std::ios::binary) << text;
}

// A pid that no longer exists: a child that has exited and been reaped (the kernel
// hands pids out in increasing order, so it is not reused within this test).
pid_t DeadPid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

TEST(AtomicOutputFileTest, TemporaryIsHiddenBesideTheTargetAndRenamedOnCommit) {
  const std::string dir = FreshDir("commit");
  AtomicOutputFile out;
  ASSERT_TRUE(out.Open(dir + "/K.csv").ok());
  const std::string prefix = ".K.csv.shct-tmp." + std::to_string(::getpid()) + ".";
  EXPECT_EQ(out.temp_path().rfind(dir + "/" + prefix, 0), 0u) << out.temp_path();
  out.stream() << "t,x\n0,1\n";
  ASSERT_EQ(Entries(dir).size(), 1u);
  EXPECT_FALSE(fs::exists(dir + "/K.csv"));
  ASSERT_TRUE(out.Commit().ok());
  EXPECT_THAT(Entries(dir), ::testing::ElementsAre("K.csv"));
  EXPECT_EQ(Read(dir + "/K.csv"), "t,x\n0,1\n");
}

TEST(AtomicOutputFileTest, AbandonAndDestructorLeaveNothing) {
  const std::string dir = FreshDir("abandon");
  {
    AtomicOutputFile out;
    ASSERT_TRUE(out.Open(dir + "/a.json").ok());
    out.stream() << "{}";
  }
  AtomicOutputFile out;
  ASSERT_TRUE(out.Open(dir + "/b.json").ok());
  out.Abandon();
  EXPECT_TRUE(Entries(dir).empty());
}

TEST(AtomicOutputFileTest, RefusesAFolderOrAFifoAsTarget) {
  const std::string dir = FreshDir("folder");
  AtomicOutputFile out;
  const Status s = out.Open(dir);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("is a folder"));
  EXPECT_TRUE(Entries(dir).empty());
  // Nor a FIFO (or /dev/null): the rename would replace it with a regular file.
  ASSERT_EQ(::mkfifo((dir + "/fifo").c_str(), 0600), 0);
  const Status f = out.Open(dir + "/fifo");
  ASSERT_FALSE(f.ok());
  EXPECT_THAT(f.message(), HasSubstr("is not a regular file"));
  EXPECT_THAT(Entries(dir), ::testing::ElementsAre("fifo"));
}

// Stale temporaries of the same target whose process is gone are removed, in the new
// and in the pre-issue-9 naming; a live process's temporary, and other targets', stay.
TEST(AtomicOutputFileTest, OpenRemovesStaleTemporariesOfItsTargetOnly) {
  const std::string dir = FreshDir("stale");
  const std::string dead = std::to_string(DeadPid());
  const std::string alive = std::to_string(::getppid());  // the test's parent
  ASSERT_EQ(::kill(::getppid(), 0), 0);
  Touch(dir + "/.K.csv.shct-tmp." + dead + ".0");
  Touch(dir + "/.K.csv.shct-tmp." + dead + ".7");
  Touch(dir + "/K.csv.tmp." + dead + ".3");  // the old naming
  Touch(dir + "/.K.csv.shct-tmp." + alive + ".0");
  Touch(dir + "/.other.csv.shct-tmp." + dead + ".0");
  Touch(dir + "/.K.csv.shct-tmp.notapid.0");
  AtomicOutputFile out;
  ASSERT_TRUE(out.Open(dir + "/K.csv").ok());
  out.stream() << "new";
  ASSERT_TRUE(out.Commit().ok());
  EXPECT_THAT(Entries(dir),
              ::testing::ElementsAre(".K.csv.shct-tmp." + alive + ".0",
                                     ".K.csv.shct-tmp.notapid.0",
                                     ".other.csv.shct-tmp." + dead + ".0", "K.csv"));
}

// A full disk, made honestly without root mounts: in a child, RLIMIT_FSIZE caps every
// file at 4 KiB and SIGXFSZ is ignored, so write(2) fails with EFBIG. The child reports
// the message through a pipe.
struct ChildResult {
  bool exited = false;
  std::string message;
};

template <typename F>
ChildResult InChildWithFileSizeLimit(rlim_t bytes, F body) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{bytes, bytes};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    const std::string m = body();
    if (::write(fds[1], m.data(), m.size()) < 0) ::_exit(2);
    ::_exit(0);
  }
  ::close(fds[1]);
  ChildResult r;
  char buf[1024];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) r.message.append(buf, n);
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.exited = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  return r;
}

TEST(AtomicOutputFileTest, FullDiskIsAnErrorNamingTheFileAndLeavesNothing) {
  const std::string dir = FreshDir("full");
  Touch(dir + "/K.csv", "previous content");
  const ChildResult r = InChildWithFileSizeLimit(4096, [&] {
    AtomicOutputFile out;
    const Status open = out.Open(dir + "/K.csv");
    if (!open.ok()) return "open: " + open.message();
    const std::string row(100, 'x');
    for (int i = 0; i < 1000; ++i) out.stream() << row << "\n";  // 101 kB > 4 KiB
    const Status s = out.Commit();
    return s.ok() ? std::string("committed") : s.message();
  });
  ASSERT_TRUE(r.exited);
  EXPECT_EQ(r.message,
            dir + "/K.csv: write failed (" + std::strerror(EFBIG) + "); not written");
  EXPECT_THAT(Entries(dir), ::testing::ElementsAre("K.csv"));
  EXPECT_EQ(Read(dir + "/K.csv"), "previous content");
}

TEST(AtomicOutputFileTest, WriteFileAtomicallyChecksTheWholeFileToo) {
  const std::string dir = FreshDir("full_whole");
  const ChildResult r = InChildWithFileSizeLimit(4096, [&] {
    const Status s = WriteFileAtomically(dir + "/a.json", std::string(10000, ' '));
    return s.ok() ? std::string("written") : s.message();
  });
  ASSERT_TRUE(r.exited);
  EXPECT_EQ(r.message,
            dir + "/a.json: write failed (" + std::strerror(EFBIG) + "); not written");
  EXPECT_TRUE(Entries(dir).empty());
}

// CommitTogether: one file failing leaves every target as it was (none created, none
// changed), the other's complete temporary included.
TEST(AtomicOutputFileTest, CommitTogetherIsAllOrNothing) {
  const std::string dir = FreshDir("group");
  Touch(dir + "/small.mat", "old mat");
  const ChildResult r = InChildWithFileSizeLimit(4096, [&] {
    AtomicOutputFile small, big;
    if (!small.Open(dir + "/small.mat").ok() || !big.Open(dir + "/big.json").ok())
      return std::string("open failed");
    small.stream() << "new mat";              // fits
    big.stream() << std::string(10000, '{');  // does not
    const Status s = CommitTogether({&small, &big});
    return s.ok() ? std::string("committed") : s.message();
  });
  ASSERT_TRUE(r.exited);
  EXPECT_THAT(r.message, HasSubstr(dir + "/big.json: write failed ("));
  EXPECT_THAT(Entries(dir), ::testing::ElementsAre("small.mat"));
  EXPECT_EQ(Read(dir + "/small.mat"), "old mat");

  // Without the limit both are replaced.
  AtomicOutputFile small, big;
  ASSERT_TRUE(small.Open(dir + "/small.mat").ok());
  ASSERT_TRUE(big.Open(dir + "/big.json").ok());
  small.stream() << "new mat";
  big.stream() << "{}";
  ASSERT_TRUE(CommitTogether({&small, &big}).ok());
  EXPECT_THAT(Entries(dir), ::testing::ElementsAre("big.json", "small.mat"));
  EXPECT_EQ(Read(dir + "/small.mat"), "new mat");
  EXPECT_EQ(Read(dir + "/big.json"), "{}");
}

// A rename that fails after another succeeded (the second target is a non-empty
// folder, created after Open) is undone: the first target gets its old content back.
TEST(AtomicOutputFileTest, CommitTogetherUndoesTheRenamesDoneWhenOneFails) {
  const std::string dir = FreshDir("group_undo");
  Touch(dir + "/first.json", "old first");
  AtomicOutputFile first, second, third;
  ASSERT_TRUE(first.Open(dir + "/first.json").ok());
  ASSERT_TRUE(second.Open(dir + "/second.json").ok());
  ASSERT_TRUE(third.Open(dir + "/third.json").ok());
  first.stream() << "new first";
  second.stream() << "new second";
  third.stream() << "new third";
  fs::create_directories(dir + "/third.json/inside");
  const Status s = CommitTogether({&first, &second, &third});
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr(dir + "/third.json: cannot rename"));
  EXPECT_THAT(Entries(dir), ::testing::ElementsAre("first.json", "third.json"));
  EXPECT_EQ(Read(dir + "/first.json"), "old first");
}

}  // namespace
}  // namespace shct
