// libFuzzer target: the case-file parser (problems/case_file.hpp) on arbitrary bytes.
//
// Contract checked on every input: parse_case_json either returns a CaseFile or throws
// CaseFileError whose message is one line starting with the source name; any other exception,
// a crash or a sanitizer report is a finding. A parsed case with a controller is also pushed
// through the closed loop and Psi_total, which may only fail with keel's documented errors.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "base/error.hpp"
#include "problems/case_file.hpp"
#include "solvers/registry.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_case_file: %s: %s\n", what, detail.c_str());
  std::abort();
}

void run_pipeline(const keel::CaseFile& f) {
  if (!f.controller || f.plant.order() + f.controller->order() > 24) return;
  try {
    const keel::ClosedLoop loop = keel::form_closed_loop(f.plant, *f.controller);
    const double psi = keel::psi_total(loop, f.fragility);
    if (!(psi >= 0.0)) finding("psi_total", "returned " + std::to_string(psi));
  } catch (const keel::InvalidArgument&) {
  } catch (const keel::NumericalError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const keel::CaseFileOptions options = [] {
    keel::CaseFileOptions o;
    o.known_solvers = keel::solver_names();
    return o;
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    run_pipeline(keel::parse_case_json(text, "fuzz.json", options));
  } catch (const keel::CaseFileError& e) {
    const std::string m = e.what();
    if (m.rfind("fuzz.json: ", 0) != 0) finding("message does not start with the source", m);
    if (m.find('\n') != std::string::npos) finding("message is not one line", m);
  } catch (const std::exception& e) {
    finding("exception other than CaseFileError", e.what());
  }
  return 0;
}
