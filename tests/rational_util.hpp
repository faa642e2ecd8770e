// Exact rational arithmetic shared by the tests that recompute keel's results in exact
// arithmetic (boost::multiprecision): the independent references of the bit-exact checks.
#pragma once

#include <boost/multiprecision/cpp_int.hpp>

namespace keel::test {

/// 2^e exactly, for any integer e.
inline boost::multiprecision::cpp_rational pow2(int e) {
  const boost::multiprecision::cpp_int one = 1;
  return e >= 0
             ? boost::multiprecision::cpp_rational(one << e)
             : boost::multiprecision::cpp_rational(boost::multiprecision::cpp_int(1), one << (-e));
}

}  // namespace keel::test
