// libFuzzer target: the closed-loop / fragility pipeline on small fuzzed loops.
//
// Input layout: 5 header bytes (plant order 1-4, inputs 1-2, outputs 1-2, controller order 0-3,
// bit 0 of the fifth byte: discrete with h = 0.1 s), then the entries of A, B, C, D of the plant
// and of the controller, column by column, each from two bytes as a signed 16-bit integer / 4096
// (so exact zeros, repeated entries and defective structures are easy to reach); missing bytes
// are zeros. Checked on every input, besides crashes and sanitizer reports:
//   - only keel::InvalidArgument / keel::NumericalError may be thrown;
//   - Psi_total >= 0; an unstable loop has r_R = r_C = 0; 0 <= r_C <= r_R (complex perturbations
//     include the real ones) up to 1e-6 relative;
//   - the bounds over all realizations hold for the given one: psi_lower_bound <= Psi_total and
//     r_R <= real_radius_upper_bound (up to 1e-8 / 1e-6 relative);
//   - the exact stability test (rational Jury / Routh) never contradicts its rigorous
//     floating-point enclosure: when the enclosure decides, the verdicts agree;
//   - for a stable loop with a dynamic controller, the realization search's Psi(T) at T = I
//     equals psi_total of the loop, and its objective is never NaN.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "synthesis/eigen.hpp"

#include "base/error.hpp"
#include "problems/realization_search.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/exact_stability.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization_bounds.hpp"
#include "synthesis/stability_radius.hpp"

namespace {

[[noreturn]] void finding(const char* what, double a, double b = 0.0) {
  std::fprintf(stderr, "fuzz_fragility: %s (%.17g, %.17g)\n", what, a, b);
  std::abort();
}

struct Reader {
  const std::uint8_t* data;
  std::size_t size, pos = 0;
  int byte() { return pos < size ? data[pos++] : 0; }
  double entry() {
    const int lo = byte(), hi = byte();
    return static_cast<std::int16_t>(static_cast<std::uint16_t>(lo | (hi << 8))) / 4096.0;
  }
  Eigen::MatrixXd matrix(Eigen::Index rows, Eigen::Index cols) {
    Eigen::MatrixXd M(rows, cols);
    for (Eigen::Index j = 0; j < cols; ++j)
      for (Eigen::Index i = 0; i < rows; ++i) M(i, j) = entry();
    return M;
  }
};

bool stable(const Eigen::VectorXcd& ev, double h) {
  for (const auto& z : ev) {
    if (h > 0.0 ? !(std::abs(z) < 1.0) : !(z.real() < 0.0)) return false;
  }
  return true;
}

void run(Reader& in) {
  const int np = 1 + in.byte() % 4, m = 1 + in.byte() % 2, p = 1 + in.byte() % 2;
  const int nc = in.byte() % 4;
  const double h = (in.byte() & 1) ? 0.1 : 0.0;
  const keel::StateSpace plant(in.matrix(np, np), in.matrix(np, m), in.matrix(p, np),
                               in.matrix(p, m), h);
  const keel::StateSpace controller(in.matrix(nc, nc), in.matrix(nc, p), in.matrix(m, nc),
                                    in.matrix(m, p), h);
  const keel::ClosedLoop loop = keel::form_closed_loop(plant, controller);
  const Eigen::VectorXcd ev = loop.A_cl().eigenvalues();
  const bool is_stable = stable(ev, h);

  double psi = std::nan("");
  try {
    psi = keel::psi_total(loop);
    if (!(psi >= 0.0)) finding("psi_total is negative or NaN", psi);
  } catch (const keel::NumericalError&) {
  }
  // A coarse frequency grid: the scan, pruning and refinement code paths are the same, and the
  // fuzzer runs several times more inputs per second.
  keel::StabilityRadiusOptions ro;
  ro.grid_points = 60;
  const double rr = keel::real_stability_radius(loop, ro).radius;
  const double rc = keel::complex_stability_radius(loop).radius;
  if (!(rr >= 0.0) || !(rc >= 0.0)) finding("negative or NaN radius", rr, rc);
  if (!is_stable && (rr != 0.0 || rc != 0.0))
    finding("unstable loop with a positive radius", rr, rc);
  if (rc > rr * (1.0 + 1e-6) + 1e-300) finding("r_C above r_R", rc, rr);
  if (std::isfinite(psi)) {
    const keel::PsiLowerBound pb = keel::psi_lower_bound(loop);
    if (pb.valid && !(pb.value <= psi * (1.0 + 1e-8)))
      finding("Psi bound above Psi", pb.value, psi);
  }
  const keel::RadiusUpperBound rb = keel::real_radius_upper_bound(loop);
  if (rb.valid && !(rr <= rb.value * (1.0 + 1e-6))) finding("r_R above its bound", rr, rb.value);

  keel::StabilityCertificate cert;
  try {
    cert = keel::certify_closed_loop(loop);
  } catch (const keel::NumericalError& e) {
    std::fprintf(stderr, "fuzz_fragility: certify_closed_loop: %s\n", e.what());
    std::abort();
  }
  if (cert.floating_point_decides && cert.stable != (cert.margin_lower_bound > 0.0)) {
    finding("exact verdict contradicts the rigorous enclosure", cert.stable,
            cert.margin_lower_bound);
  }

  if (!is_stable || nc == 0 || !std::isfinite(psi)) return;
  keel::RealizationSearchOptions so;
  so.radius = ro;
  const keel::RealizationSearch search(plant, controller, so);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(nc, nc);
  const double psi_T = search.psi(I);
  if (!(std::abs(psi_T - psi) <= 1e-8 * psi))
    finding("Psi(T = I) differs from psi_total", psi_T, psi);
  for (const keel::StartingPoint& s : search.starting_points()) {
    if (std::isnan(search.objective(s.x))) finding("objective NaN at a start", 0.0);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader in{data, size};
  try {
    run(in);
  } catch (const keel::InvalidArgument&) {
  } catch (const keel::NumericalError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_fragility: unexpected exception: %s\n", e.what());
    std::abort();
  }
  return 0;
}
