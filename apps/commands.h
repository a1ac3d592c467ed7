#pragma once
// The `shct` command (SPEC §6): one executable, one subcommand per pipeline step.
// main() only calls Main(); each subcommand lives in apps/<name>_command.cc.

namespace shct::apps {

int Main(int argc, char** argv);

}  // namespace shct::apps
