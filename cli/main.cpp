// The keel executable: the command line of cli/app.hpp.
#include "cli/app.hpp"

int main(int argc, char** argv) {
  return keel::cli::run(argc, argv);
}
