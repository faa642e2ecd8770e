#include "synthesis/sparse_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/error.hpp"
#include "synthesis/nyquist.hpp"
#include "synthesis/sparse_lu.hpp"

namespace keel {

namespace {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using SparseMatrixC = Eigen::SparseMatrix<cd, Eigen::ColMajor, int>;
using Triplets = std::vector<Eigen::Triplet<double, int>>;

void add_block(Triplets& t, const SparseMatrixD& M, Index r0, Index c0, double scale = 1.0) {
  for (int j = 0; j < M.outerSize(); ++j) {
    for (SparseMatrixD::InnerIterator it(M, j); it; ++it) {
      t.emplace_back(static_cast<int>(r0 + it.row()), static_cast<int>(c0 + it.col()),
                     scale * it.value());
    }
  }
}

void check_frequency(double w, const char* who) {
  if (!std::isfinite(w) || w < 0.0) {
    throw InvalidArgument(std::string(who) + ": frequency " + std::to_string(w) +
                          " rad/s, expected a finite value >= 0");
  }
}

}  // namespace

SparseClosedLoop form_sparse_closed_loop(const SparseStateSpace& plant,
                                         const StateSpace& controller) {
  // The requirements of form_closed_loop (D_p = 0, matching sizes and sample times), checked
  // by it on a plant with the same D and sample time and no states.
  (void)form_closed_loop(StateSpace(MatrixXd(0, 0), MatrixXd(0, plant.inputs()),
                                    MatrixXd(plant.outputs(), 0), plant.D(), plant.sample_time()),
                         controller);
  const Index np = plant.order(), nc = controller.order();
  SparseClosedLoop cl{plant, controller, controller_matrix(controller), SparseMatrixD()};
  cl.plant_order = np;
  cl.controller_order = nc;
  cl.sample_time = plant.sample_time();
  const SparseMatrixD Dc = controller.D().sparseView(), Cc = controller.C().sparseView(),
                      Bc = controller.B().sparseView(), Ac = controller.A().sparseView();
  const SparseMatrixD BDC = SparseMatrixD(plant.B() * Dc) * plant.C();
  const SparseMatrixD BCc = plant.B() * Cc;
  const SparseMatrixD BcC = Bc * plant.C();
  Triplets t;
  t.reserve(static_cast<std::size_t>(plant.A().nonZeros() + BDC.nonZeros() + BCc.nonZeros() +
                                     BcC.nonZeros() + Ac.nonZeros()));
  add_block(t, plant.A(), 0, 0);
  add_block(t, BDC, 0, 0);
  add_block(t, BCc, 0, np);
  add_block(t, BcC, np, 0);
  add_block(t, Ac, np, np);
  cl.A_cl.resize(np + nc, np + nc);
  cl.A_cl.setFromTriplets(t.begin(), t.end());
  cl.A_cl.prune(0.0, 0.0);
  cl.A_cl.makeCompressed();
  return cl;
}

ClosedLoop to_dense(const SparseClosedLoop& loop) {
  return form_closed_loop(loop.plant.to_dense(), loop.controller);
}

struct SparseLoopResponse::Impl {
  explicit Impl(const SparseClosedLoop& loop)
      : s11(SparseMatrixD(loop.A_cl.topLeftCorner(loop.plant_order, loop.plant_order))),
        A_cl(loop.A_cl),
        Bp(MatrixXd(loop.plant.B()).cast<cd>()),
        Cp(loop.plant.C().cast<cd>()),
        Ac(loop.controller.A()),
        Bc(loop.controller.B()),
        Cc(loop.controller.C()),
        Dc(loop.controller.D()),
        np(loop.plant_order),
        nc(loop.controller_order) {}
  ShiftedSparseLu s11;  // sI - A_p - B_p D_c C_p
  SparseMatrixD A_cl;   // for the bordered fallback
  std::unique_ptr<ShiftedSparseLu> bordered;
  MatrixXcd Bp;
  Eigen::SparseMatrix<cd, Eigen::ColMajor, int> Cp;
  MatrixXd Ac, Bc, Cc, Dc;
  Index np, nc;
  MatrixXcd W;  // C_p S11^-1 B_p at the last factored point
};

SparseLoopResponse::SparseLoopResponse(const SparseClosedLoop& loop)
    : impl_(std::make_shared<Impl>(loop)), h_(loop.sample_time) {}

cd SparseLoopResponse::point(double w) const {
  return h_ > 0.0 ? std::exp(cd(0.0, w * h_)) : cd(0.0, w);
}

bool SparseLoopResponse::factor_s11(cd s) {
  Impl& d = *impl_;
  if (!d.s11.factor(s)) return false;
  d.W = d.Cp * d.s11.solve(d.Bp);
  return d.W.allFinite();
}

MatrixXcd SparseLoopResponse::bordered(cd s) {
  Impl& d = *impl_;
  if (!d.bordered) d.bordered = std::make_unique<ShiftedSparseLu>(d.A_cl);
  if (!d.bordered->factor(s)) {
    throw NumericalError("SparseLoopResponse: sI - A_cl is singular at s = (" +
                         std::to_string(s.real()) + ", " + std::to_string(s.imag()) + ")");
  }
  ++bordered_solves_;
  const Index m = d.Bp.cols(), p = d.Cp.rows(), n = d.np + d.nc;
  MatrixXcd M1 = MatrixXcd::Zero(n, m + d.nc);
  M1.topLeftCorner(d.np, m) = d.Bp;
  M1.bottomRightCorner(d.nc, d.nc).setIdentity();
  const MatrixXcd Z = d.bordered->solve(M1);
  MatrixXcd G(p + d.nc, m + d.nc);
  G.topRows(p) = d.Cp * Z.topRows(d.np);
  G.bottomRows(d.nc) = Z.bottomRows(d.nc);
  return G;
}

MatrixXcd SparseLoopResponse::operator()(double w) {
  check_frequency(w, "SparseLoopResponse");
  const cd s = point(w);
  if (!factor_s11(s)) return bordered(s);
  const Impl& d = *impl_;
  const Index m = d.W.cols(), p = d.W.rows(), nc = d.nc;
  MatrixXcd G(p + nc, m + nc);
  if (nc == 0) {
    G = d.W;
    return G;
  }
  MatrixXcd Sc = -(d.Ac.cast<cd>() + d.Bc.cast<cd>() * d.W * d.Cc.cast<cd>());
  Sc.diagonal().array() += s;
  const Eigen::FullPivLU<MatrixXcd> lu(Sc);
  if (!lu.isInvertible()) return bordered(s);
  const MatrixXcd Sinv = lu.inverse();
  const MatrixXcd WC = d.W * d.Cc.cast<cd>();          // p x nc
  const MatrixXcd SBW = Sinv * d.Bc.cast<cd>() * d.W;  // nc x m
  G.topLeftCorner(p, m) = d.W + WC * SBW;
  G.topRightCorner(p, nc) = WC * Sinv;
  G.bottomLeftCorner(nc, m) = SBW;
  G.bottomRightCorner(nc, nc) = Sinv;
  // A real system has a real G at real s (w = 0, and w = pi/h for discrete loops).
  if (s.imag() == 0.0 || (h_ > 0.0 && std::abs(s.imag()) <= 1e-15)) G = G.real().cast<cd>();
  return G;
}

MatrixXcd SparseLoopResponse::plant(double w) {
  check_frequency(w, "SparseLoopResponse::plant");
  const cd s = point(w);
  if (!factor_s11(s)) {
    throw NumericalError(
        "SparseLoopResponse::plant: pole on the boundary at w = " + std::to_string(w) + " rad/s");
  }
  const Impl& d = *impl_;
  if (d.Dc.isZero(0.0)) return d.W;
  MatrixXcd I_WD = d.W * d.Dc.cast<cd>();  // p x p
  I_WD.diagonal().array() += 1.0;
  const Eigen::FullPivLU<MatrixXcd> lu(I_WD);
  if (!lu.isInvertible()) {
    throw NumericalError(
        "SparseLoopResponse::plant: pole on the boundary at w = " + std::to_string(w) + " rad/s");
  }
  return lu.solve(d.W);
}

MatrixXcd SparseLoopResponse::loop_transfer(double w) {
  const MatrixXcd P = plant(w);
  const Impl& d = *impl_;
  MatrixXcd K = d.Dc.cast<cd>();
  if (d.nc > 0) {
    MatrixXcd E = -d.Ac.cast<cd>();
    E.diagonal().array() += point(w);
    const Eigen::FullPivLU<MatrixXcd> lu(E);
    if (!lu.isInvertible()) {
      throw NumericalError(
          "SparseLoopResponse::loop_transfer: controller pole on the boundary "
          "at w = " +
          std::to_string(w) + " rad/s");
    }
    K += d.Cc.cast<cd>() * lu.solve(d.Bc.cast<cd>());
  }
  return -(K * P);
}

namespace {

// The grid of boundary_frequency_grid from the eigenvalues found, with their modulus range
// extended to [smallest_modulus, modulus_bound] (two real negative stand-ins, damping 1, that only
// widen the log range).
std::vector<double> sparse_grid(const SparseSpectrum& sp, double h, int grid_points) {
  Eigen::VectorXcd ev(sp.eigenvalues.size() + 2);
  ev.head(sp.eigenvalues.size()) = sp.eigenvalues;
  const double lo = sp.smallest_modulus > 0.0 ? sp.smallest_modulus : 1.0;
  const double hi = std::max(sp.modulus_bound, lo);
  if (h > 0.0) {
    ev[ev.size() - 2] = std::exp(-lo * h);
    ev[ev.size() - 1] = std::exp(-std::min(hi, 700.0 / h) * h);
  } else {
    ev[ev.size() - 2] = -lo;
    ev[ev.size() - 1] = -hi;
  }
  return boundary_frequency_grid(ev, h, grid_points);
}

struct SparseGrid {
  bool clear = false;
  std::vector<double> grid;
  std::vector<MatrixXcd> G;
};

SparseGrid sample_loop(const SparseClosedLoop& loop, SparseLoopResponse& response,
                       const StabilityRadiusOptions& options, const SparseSpectrumOptions& so,
                       const SparseSpectrum* given = nullptr) {
  SparseGrid g;
  const SparseSpectrum sp =
      given ? *given : sparse_boundary_spectrum(loop.A_cl, loop.sample_time, so);
  if (!sp.clear) return g;
  g.clear = true;
  g.grid = sparse_grid(sp, loop.sample_time, std::max(options.grid_points, 10));
  g.G.resize(g.grid.size());
  for (std::size_t i = 0; i < g.grid.size(); ++i) g.G[i] = response(g.grid[i]);
  return g;
}

// The dense triple (A_cl, M1, M2) of the loop for the peak certificate, when its level-set pencil
// is within options.certificate_max_pencil (and the certificate is on).
std::optional<BoundaryTriple> certificate_triple(const SparseClosedLoop& loop,
                                                 const StabilityRadiusOptions& options) {
  const Index n = loop.A_cl.rows();
  const Index dim = 4 * n + 2 * (loop.X.rows() + loop.X.cols());
  if (!options.certify || dim > options.certificate_max_pencil) return std::nullopt;
  const ClosedLoop d = to_dense(loop);
  return BoundaryTriple{d.A_cl(), d.M1, d.M2, d.sample_time};
}

}  // namespace

RealStabilityRadius real_stability_radius(const SparseClosedLoop& loop,
                                          const StabilityRadiusOptions& options,
                                          const SparseSpectrumOptions& spectrum) {
  SparseLoopResponse response(loop);
  const SparseGrid g = sample_loop(loop, response, options, spectrum);
  if (!g.clear) return {};
  const std::optional<BoundaryTriple> system = certificate_triple(loop, options);
  return real_stability_radius_on_grid(
      g.grid, g.G, [&](double w) { return response(w); }, options, system ? &*system : nullptr);
}

ComplexStabilityRadius complex_stability_radius(const SparseClosedLoop& loop,
                                                const StabilityRadiusOptions& options,
                                                const SparseSpectrumOptions& spectrum) {
  SparseLoopResponse response(loop);
  const SparseGrid g = sample_loop(loop, response, options, spectrum);
  if (!g.clear) return {};
  const std::optional<BoundaryTriple> system = certificate_triple(loop, options);
  return complex_stability_radius_on_grid(
      g.grid, g.G, [&](double w) { return response(w); }, options, system ? &*system : nullptr);
}

StabilityRadiiOfTransform sparse_radii_of_transform(const SparseClosedLoop& loop,
                                                    const StabilityRadiusOptions& options,
                                                    const SparseSpectrumOptions& spectrum,
                                                    const SparseSpectrum* spectrum_result) {
  auto response = std::make_shared<SparseLoopResponse>(loop);
  SparseGrid g = sample_loop(loop, *response, options, spectrum, spectrum_result);
  auto mutex = std::make_shared<std::mutex>();
  std::function<MatrixXcd(double)> at = [response, mutex](double w) {
    const std::lock_guard<std::mutex> lock(*mutex);
    return (*response)(w);
  };
  return StabilityRadiiOfTransform(loop.controller_order, g.clear, std::move(g.grid),
                                   std::move(g.G), std::move(at), options,
                                   g.clear ? certificate_triple(loop, options) : std::nullopt);
}

RadiusUpperBound real_radius_upper_bound(const SparseClosedLoop& loop,
                                         const SparseSpectrum& spectrum) {
  const Index nc = loop.controller_order;
  const Index m = loop.X.rows() - nc, p = loop.X.cols() - nc;
  if (nc == 0 || !spectrum.clear) return real_radius_upper_bound_from({}, m, p, nc, spectrum.clear);
  SparseLoopResponse response(loop);
  std::vector<ControllerBlockAt> blocks;
  const double h = loop.sample_time;
  const std::vector<std::pair<double, double>> points =
      h > 0.0 ? std::vector<std::pair<double, double>>{{1.0, 0.0}, {-1.0, std::acos(-1.0) / h}}
              : std::vector<std::pair<double, double>>{{0.0, 0.0}};
  for (const auto& point : points) {
    try {
      // At a real s0 the response is real up to rounding.
      blocks.push_back(
          {point.first, MatrixXd(response(point.second).bottomRightCorner(nc, nc).real())});
    } catch (const NumericalError&) {
      blocks.push_back({point.first, std::nullopt});  // s0 I - A_cl singular
    }
  }
  return real_radius_upper_bound_from(blocks, m, p, nc, true);
}

namespace {

template <class LoopAt>
NyquistSweep sweep(const std::vector<double>& frequencies, LoopAt&& loop_at, const char* who) {
  NyquistSweep out;
  out.frequencies = frequencies;
  out.det.reserve(frequencies.size());
  out.loop.reserve(frequencies.size());
  out.min_abs_det = std::numeric_limits<double>::infinity();
  for (double w : frequencies) {
    check_frequency(w, who);
    MatrixXcd L = loop_at(w);
    MatrixXcd M = L;
    M.diagonal().array() += 1.0;
    const cd det = M.rows() == 1 ? M(0, 0) : M.partialPivLu().determinant();
    if (std::abs(det) < out.min_abs_det)
      out.min_abs_det = std::abs(det), out.min_abs_det_frequency = w;
    out.det.push_back(det);
    out.loop.push_back(std::move(L));
  }
  return out;
}

}  // namespace

NyquistSweep nyquist_sweep(const SparseClosedLoop& loop, const std::vector<double>& frequencies) {
  SparseLoopResponse response(loop);
  return sweep(
      frequencies, [&](double w) { return response.loop_transfer(w); }, "nyquist_sweep");
}

NyquistSweep nyquist_sweep(const StateSpace& plant, const StateSpace& controller,
                           const std::vector<double>& frequencies) {
  (void)form_closed_loop(plant, controller);  // validates sizes, D_p = 0, sample times
  const double h = plant.sample_time();
  return sweep(
      frequencies,
      [&](double w) {
        return keel::loop_transfer(plant, controller,
                                   h > 0.0 ? std::exp(cd(0.0, w * h)) : cd(0.0, w));
      },
      "nyquist_sweep");
}

}  // namespace keel
