#pragma once
// Checks of a command's outputs, made before any work (SPEC §6): a run that would fail
// to write its result, or overwrite one of its own inputs, is refused at once, not after
// minutes of computing. Messages name the flag and say what is wrong, one line each:
//   --out=/no/such/dir/K.csv: folder /no/such/dir does not exist
//   --out=runs/K.csv: folder runs is not writable
//   --out=runs: is a folder, expected a file
//   --out=T.csv: is also the input --trial=T.csv; refusing to overwrite an input
// The commands prefix them with "shct <command>: ".

#include <string>
#include <vector>

#include "core/status.h"

namespace shct {

// An output file: its folder exists, is a folder and is writable (access W_OK|X_OK, so
// a root user always passes that part), and `path` is not an existing folder, device,
// FIFO or socket (outputs are renamed into place: /dev/null itself would be replaced).
Status CheckOutputFile(const std::string& flag, const std::string& path);

// An output folder (created with its parents if missing): `path` is a writable folder,
// or does not exist and the nearest existing ancestor is a writable folder.
Status CheckOutputFolder(const std::string& flag, const std::string& path);

// Whether two paths name one file: the same (st_dev, st_ino) when both exist (so a
// symbolic or hard link to the file is the file), else the same absolute path after
// normalisation (std::filesystem::weakly_canonical: "." and "..", symbolic links of the
// existing part resolved).
bool SameFile(const std::string& a, const std::string& b);

// One input of a command, for the message: `what` is e.g. "--trial=T.csv" or
// "dp_verify.csv (trial dp_verify of S.yaml:14)".
struct NamedInput {
  std::string what;
  std::string path;
};

// Refuses an output that is one of the inputs (SameFile).
Status CheckOutputIsNotAnInput(const std::string& flag,
                               const std::string& path,
                               const std::vector<NamedInput>& inputs);

}  // namespace shct
