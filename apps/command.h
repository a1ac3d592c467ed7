#pragma once
// The subcommand table of `shct` and the flag plumbing shared by every subcommand.
//
// Every gflags flag of the tool is defined once, in apps/flags.cc (gflags forbids two
// definitions of one name, and `--out` means the same thing everywhere). Each command
// lists the flags it accepts; `shct <cmd> --help` shows exactly those, and a flag that
// belongs to another command is refused with a one-line error.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "core/progress.h"
#include "core/status.h"

namespace shct::apps {

struct Command {
  const char* name;
  const char* summary;             // one line for `shct help`
  const char* usage;               // synopsis and a paragraph for `shct <cmd> --help`
  std::vector<std::string> flags;  // names of the flags it accepts
  int (*run)();                    // after flags are parsed and checked
  // Draws progress on a terminal (MakeProgressMeter); --help then says when.
  bool shows_progress = false;
};

const std::vector<Command>& Commands();

// Prints "shct <cmd>: <message>" on stderr and returns EXIT_FAILURE, for the commands'
// one-line failures.
int Fail(const std::string& command, const std::string& message);

// Whether progress is shown: stderr is a terminal (isatty) and --quiet is off. Pipes,
// files and --quiet get no progress. The one decision every command uses.
bool ShowProgress();
// A meter drawing on stderr if ShowProgress(), else null; the library functions take
// it as a nullable ProgressMeter* (core/progress.h). Reset it before printing an error,
// so the message starts on its own line.
// Phases shorter than kProgressDelaySeconds draw nothing (env SHCT_PROGRESS_DELAY).
std::unique_ptr<ProgressMeter> MakeProgressMeter();
constexpr double kProgressDelaySeconds = 1.0;

// The sentence every command's --help ends with.
extern const char kProgressHelp[];

// "shct <cmd>: warning: <message>" on stderr for each warning, unless --quiet.
void PrintWarnings(const std::string& command, const Warnings& warnings);

// --threads: 0 = one per core (std::thread::hardware_concurrency, at least 1), else the
// count given; a negative value is "--threads=-1: expected 0 (one per core) or more".
StatusOr<int> ThreadsFlag();

// A direction flag --<flag>=x,y,z (core/parse.h ParseXyzFlag): non-zero, returned
// normalised; else "--<flag>=<value>: expected three numbers x,y,z of a non-zero
// direction".
StatusOr<Eigen::Vector3d> ParseDirectionFlag(const std::string& flag,
                                             const std::string& value);

}  // namespace shct::apps

// Options structs have `Status Check() const`; refuse bad flag values with its message.
#define SHCT_CHECK_OPTIONS(name, options)                                          \
  do {                                                                             \
    const ::shct::Status shct_check_ = (options).Check();                          \
    if (!shct_check_.ok()) return ::shct::apps::Fail(name, shct_check_.message()); \
  } while (0)
