#include "apps/commands.h"

int main(int argc, char** argv) { return shct::apps::Main(argc, argv); }
