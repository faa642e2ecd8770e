// Case files of the source tree for the tests (problems/cases/).
#pragma once

#include <string>

#include "problems/case_file.hpp"
#include "test_paths.hpp"

namespace keel::test {

/// The case file problems/cases/NAME (NAME with its extension), parsed.
inline CaseFile example_case(const std::string& name) {
  return parse_case_file(std::string(KEEL_SOURCE_DIR) + "/problems/cases/" + name);
}

}  // namespace keel::test
