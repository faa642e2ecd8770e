// SLICOT (the Fortran 77 control library behind Octave's control package, MATLAB and Slycot) as a
// reference for keel's solvers: C++ wrappers of SB02OD (CARE/DARE), SB03MD (Lyapunov), SB04MD
// (Sylvester) and AB13DD (H-infinity norm). Eigen matrices in and out; the Fortran prototypes stay
// in benchmarks/slicot.cpp. Without SLICOT in the build (KEEL_WITH_SLICOT off) every wrapper
// throws SlicotNotBuilt.
#pragma once

#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace keel::bench {

/// Thrown by every wrapper when this build has no SLICOT.
class SlicotNotBuilt : public std::runtime_error {
 public:
  SlicotNotBuilt()
      : std::runtime_error(
            "SLICOT was not built in (install libslicot-dev, scripts/install-deps.sh, and "
            "configure with -DKEEL_WITH_SLICOT=ON)") {}
};

/// True when this build links SLICOT.
bool slicot_built_in();

/// Stabilizing solution X of the CARE A^T X + X A - (X B + S) R^-1 (B^T X + S^T) + Q = 0 by SB02OD
/// (DICO = 'C', B and R given, deflating subspaces of the extended pencil, SORT = 'S'), the same
/// equation as keel::solve_care. S empty means 0. keel::NumericalError with SLICOT's INFO code and
/// its meaning when INFO != 0.
Eigen::MatrixXd slicot_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                            const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                            const Eigen::MatrixXd& S = Eigen::MatrixXd());

/// Stabilizing solution X of the DARE
/// A^T X A - X - (A^T X B + S)(R + B^T X B)^-1 (B^T X A + S^T) + Q = 0 by SB02OD (DICO = 'D'), the
/// same equation as keel::solve_dare. Errors as slicot_care.
Eigen::MatrixXd slicot_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                            const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                            const Eigen::MatrixXd& S = Eigen::MatrixXd());

/// X of A X + X A^T + Q = 0 (Q symmetric) by SB03MD (DICO = 'C', TRANA = 'T', Bartels-Stewart on
/// the real Schur form), as keel::solve_lyapunov. NumericalError when INFO != 0 (including
/// INFO = N + 1: A and -A^T have close eigenvalues and SLICOT perturbed them) or SCALE != 1.
Eigen::MatrixXd slicot_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q);

/// X of A X + X B = C by SB04MD (Hessenberg-Schur method), as keel::solve_sylvester.
/// NumericalError when INFO != 0.
Eigen::MatrixXd slicot_sylvester(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                 const Eigen::MatrixXd& C);

/// L-infinity (for a stable system: H-infinity) norm of G(s) = C (sI - A)^-1 B + D by AB13DD
/// (Bruinsma-Steinbuch; JOBE = 'I', EQUIL = 'N'), continuous (sample_time 0) or discrete
/// (z = exp(j w h)); `tolerance` is AB13DD's TOL. `frequency` in rad/s (+inf when the peak is at
/// infinite frequency). NumericalError when INFO != 0.
struct SlicotNorm {
  double norm = 0.0;
  double frequency = 0.0;
};
SlicotNorm slicot_linf_norm(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                            const Eigen::MatrixXd& C, const Eigen::MatrixXd& D,
                            double sample_time = 0.0, double tolerance = 1e-10);

}  // namespace keel::bench
