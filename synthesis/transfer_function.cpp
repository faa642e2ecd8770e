#include "synthesis/transfer_function.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"

namespace keel {

namespace {

void require_same_sample_time(const TransferFunction& a, const TransferFunction& b,
                              const char* who) {
  if (a.sample_time() != b.sample_time()) {
    throw InvalidArgument(std::string(who) + ": sample times differ (" +
                          std::to_string(a.sample_time()) + " vs " +
                          std::to_string(b.sample_time()) + ")");
  }
}

}  // namespace

TransferFunction::TransferFunction(Polynomial num, Polynomial den, double sample_time)
    : num_(std::move(num)), den_(std::move(den)), sample_time_(sample_time) {
  if (den_.is_zero()) {
    throw InvalidArgument("TransferFunction: den is the zero polynomial");
  }
  if (!std::isfinite(sample_time_) || sample_time_ < 0.0) {
    throw InvalidArgument("TransferFunction: sample_time is " + std::to_string(sample_time_) +
                          ", expected 0 (continuous) or a positive period in seconds");
  }
}

std::complex<double> TransferFunction::evaluate(std::complex<double> s) const {
  return num_(s) / den_(s);
}

TransferFunction TransferFunction::normalized() const {
  const double a0 = den_.leading();
  return TransferFunction(num_ * (1.0 / a0), den_ * (1.0 / a0), sample_time_);
}

TransferFunction series(const TransferFunction& a, const TransferFunction& b) {
  require_same_sample_time(a, b, "series");
  return TransferFunction(a.num() * b.num(), a.den() * b.den(), a.sample_time());
}

TransferFunction parallel(const TransferFunction& a, const TransferFunction& b) {
  require_same_sample_time(a, b, "parallel");
  return TransferFunction(a.num() * b.den() + b.num() * a.den(), a.den() * b.den(),
                          a.sample_time());
}

TransferFunction feedback(const TransferFunction& G, const TransferFunction& H, int sign) {
  require_same_sample_time(G, H, "feedback");
  if (sign != 1 && sign != -1) {
    throw InvalidArgument("feedback: sign is " + std::to_string(sign) + ", expected +1 or -1");
  }
  // G / (1 - sign G H) = nG dH / (dG dH - sign nG nH)
  return TransferFunction(G.num() * H.den(),
                          G.den() * H.den() - G.num() * H.num() * static_cast<double>(sign),
                          G.sample_time());
}

}  // namespace keel
