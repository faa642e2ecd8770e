// Runs a fuzz target's LLVMFuzzerTestOneInput once on each file named on the command line (or
// on every non-hidden file of a named directory), without libFuzzer: the corpus and regression
// replay used by ctest in every build, with any compiler.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  std::set<std::filesystem::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path p(argv[i]);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::directory_iterator(p)) {
        // Hidden files (.gitkeep: git keeps no empty folder) are not inputs.
        if (e.is_regular_file() && e.path().filename().string()[0] != '.') files.insert(e.path());
      }
    } else if (std::filesystem::is_regular_file(p)) {
      files.insert(p);
    } else {
      std::fprintf(stderr, "replay: %s: no such file or directory\n", argv[i]);
      return 2;
    }
  }
  for (const std::filesystem::path& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("replay: %zu inputs, no findings\n", files.size());
  return files.empty() ? 1 : 0;
}
