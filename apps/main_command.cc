#include <cstdio>

#include "apps/commands.h"

namespace shct::apps {
int Main(int, char**) {
  std::fprintf(stderr, "shct: not yet\n");
  return 1;
}
}  // namespace shct::apps
