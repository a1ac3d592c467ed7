// `shct` entry point: picks the subcommand, parses and checks its flags, runs it.

#include <gflags/gflags.h>
#include <glog/logging.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "apps/command.h"
#include "apps/commands.h"
#include "apps/flags.h"
#include "core/parse.h"
#include "core/version.h"

namespace shct::apps {
namespace {

void PrintToolHelp(std::ostream& os) {
  os << "shct " << SHCT_VERSION
     << " — Software Helmet Calibration and Testing\n\n"
        "usage: shct <command> [--flag=value ...]\n"
        "       shct <command> --help     flags of one command, with units and "
        "defaults\n\ncommands:\n";
  for (const Command& c : Commands()) {
    os << "  " << c.name << std::string(16 - std::min<size_t>(15, strlen(c.name)), ' ')
       << c.summary << "\n";
  }
  os << "\nUnits everywhere: mm, s, rad (encoders in degrees in trial files), V.\n";
}

void PrintCommandHelp(const Command& c, std::ostream& os) {
  os << "usage: " << c.usage << "\n\n";
  if (c.shows_progress) os << kProgressHelp << "\n\n";
  os << "flags:\n";
  for (const std::string& name : c.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(name.c_str(), &info)) continue;
    std::string def = info.default_value;
    if (info.type == "string") def = "\"" + def + "\"";
    os << "  --" << info.name << " (" << info.description << ")\n"
       << "      type: " << info.type << "  default: " << def << "\n";
  }
}

const Command* FindCommand(const std::string& name) {
  for (const Command& c : Commands())
    if (name == c.name) return &c;
  return nullptr;
}

}  // namespace

int Fail(const std::string& command, const std::string& message) {
  std::cerr << "shct " << command << ": " << message << std::endl;
  return EXIT_FAILURE;
}

bool ShowProgress() { return !FLAGS_quiet && ::isatty(STDERR_FILENO) == 1; }

void PrintWarnings(const std::string& command, const Warnings& warnings) {
  if (FLAGS_quiet) return;
  for (const Warning& w : warnings)
    std::cerr << "shct " << command << ": warning: " << w.message << "\n";
}

StatusOr<int> ThreadsFlag() {
  if (FLAGS_threads < 0)
    return Status::Error("--threads=" + std::to_string(FLAGS_threads) +
                         ": expected 0 (one per core) or more");
  if (FLAGS_threads > 0) return FLAGS_threads;
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

StatusOr<Eigen::Vector3d> ParseDirectionFlag(const std::string& flag,
                                             const std::string& value) {
  const std::string meaning = "of a non-zero direction";
  StatusOr<Eigen::Vector3d> v = internal::ParseXyzFlag(flag, value, meaning);
  if (v.ok() && v->norm() == 0.0)
    return Status::Error("--" + flag + "=" + value + ": expected three numbers x,y,z " +
                         meaning);
  if (!v.ok()) return v.status();
  return Eigen::Vector3d(v->normalized());
}

std::unique_ptr<ProgressMeter> MakeProgressMeter() {
  if (!ShowProgress()) return nullptr;
  auto meter = std::make_unique<ProgressMeter>(&std::cerr);
  // Work shorter than this leaves no line; SHCT_PROGRESS_DELAY (seconds, ≥ 0) overrides
  // it, as GIT_PROGRESS_DELAY does for git (the tests set 0).
  double delay_s = kProgressDelaySeconds;
  if (const char* env = std::getenv("SHCT_PROGRESS_DELAY")) {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    if (end != env && *end == '\0' && v >= 0.0) {  // inf: never draw
      delay_s = v;
    } else {
      std::cerr << "shct: SHCT_PROGRESS_DELAY=\"" << env
                << "\": expected seconds >= 0; using " << kProgressDelaySeconds << " s"
                << std::endl;
    }
  }
  meter->set_delay_seconds(delay_s);
  return meter;
}

const char kProgressHelp[] =
    "Progress (done / total, rate, ETA) is drawn on stderr only when it is a terminal, "
    "for work lasting over 1 s (SHCT_PROGRESS_DELAY=seconds changes that); nothing in "
    "pipes, files or with --quiet.";

// For each name in `names`: every "--name=V" / "-name=V" / "--name V" of args[1..]
// is removed and one "--name=V1;V2;..." put in place of the first (the texts live in
// *storage). Other arguments keep their order.
namespace {
void MergeRepeatedFlags(const std::vector<std::string>& names,
                        std::vector<char*>* args,
                        std::vector<std::string>* storage) {
  storage->reserve(names.size());
  for (const std::string& name : names) {
    std::vector<char*> out;
    std::string joined;
    size_t first = 0, count = 0;
    for (size_t i = 0; i < args->size(); ++i) {
      const std::string arg = (*args)[i];
      std::string value;
      bool match = false;
      if (i > 0)
        for (const std::string& prefix : {"--" + name, "-" + name}) {
          if (arg.rfind(prefix + "=", 0) == 0) {
            value = arg.substr(prefix.size() + 1);
            match = true;
          } else if (arg == prefix && i + 1 < args->size()) {
            value = (*args)[++i];
            match = true;
          }
          if (match) break;
        }
      if (!match) {
        out.push_back((*args)[i]);
        continue;
      }
      if (count++ == 0) {
        first = out.size();
        out.push_back(nullptr);
      }
      joined += (joined.empty() || value.empty() ? "" : ";") + value;
    }
    if (count == 0) continue;
    storage->push_back("--" + name + "=" + joined);
    out[first] = storage->back().data();
    *args = std::move(out);
  }
}
}  // namespace

int Main(int argc, char** argv) {
  if (argc < 2 || !strcmp(argv[1], "help") || !strcmp(argv[1], "--help") ||
      !strcmp(argv[1], "-h")) {
    if (argc >= 3 && FindCommand(argv[2])) {
      PrintCommandHelp(*FindCommand(argv[2]), std::cout);
      return EXIT_SUCCESS;
    }
    PrintToolHelp(argc < 2 ? std::cerr : std::cout);
    return argc < 2 ? EXIT_FAILURE : EXIT_SUCCESS;
  }
  if (!strcmp(argv[1], "--version") || !strcmp(argv[1], "version")) {
    std::cout << "shct " << SHCT_VERSION << "\n";
    return EXIT_SUCCESS;
  }
  const Command* command = FindCommand(argv[1]);
  if (!command) {
    std::cerr << "shct: unknown command '" << argv[1] << "' (see 'shct help')\n";
    return EXIT_FAILURE;
  }

  // argv without the subcommand, as gflags expects.
  std::vector<char*> args;
  args.push_back(argv[0]);
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  int n = static_cast<int>(args.size());
  char** a = args.data();
  for (int i = 1; i < n; ++i) {
    if (!strcmp(a[i], "--help") || !strcmp(a[i], "-help") || !strcmp(a[i], "-h")) {
      PrintCommandHelp(*command, std::cout);
      return EXIT_SUCCESS;
    }
  }
  // Repeatable flags (gflags keeps only the last of a repeated flag): every
  // occurrence's value, joined by ';' into one, in the order given.
  std::vector<std::string> merged_storage;
  MergeRepeatedFlags({"fault"}, &args, &merged_storage);
  n = static_cast<int>(args.size());
  a = args.data();
  gflags::SetUsageMessage(command->usage);
  gflags::SetVersionString(SHCT_VERSION);
  // Unknown flags make gflags print "ERROR: unknown command line flag 'x'" and exit 1.
  gflags::ParseCommandLineNonHelpFlags(&n, &a, /*remove_flags=*/true);
  if (n > 1) {
    return Fail(command->name, std::string("unexpected argument '") + a[1] +
                                   "' (flags are --name=value; see --help)");
  }
  std::vector<gflags::CommandLineFlagInfo> all;
  gflags::GetAllFlags(&all);
  for (const auto& info : all) {
    if (info.is_default) continue;
    if (info.filename.find("apps/flags.cc") == std::string::npos) continue;  // glog's
    if (std::find(command->flags.begin(), command->flags.end(), info.name) ==
        command->flags.end()) {
      return Fail(command->name,
                  "--" + info.name + " is not a flag of this command (see --help)");
    }
  }

  // Shared by every command that reads trials; refused before any work.
  if (std::find(command->flags.begin(), command->flags.end(), "max_time_jitter") !=
          command->flags.end() &&
      !(FLAGS_max_time_jitter >= 0.0)) {
    std::string given;
    gflags::GetCommandLineOption("max_time_jitter", &given);
    return Fail(command->name, "--max_time_jitter=" + given +
                                   ": expected a fraction of the sampling interval >= 0");
  }

  FLAGS_logtostderr = true;
  if (FLAGS_quiet) FLAGS_minloglevel = google::GLOG_WARNING;
  google::InitGoogleLogging("shct");
  const int rc = command->run();
  google::ShutdownGoogleLogging();
  return rc;
}

}  // namespace shct::apps
