// Conversions between SISO transfer functions and state-space models.
#pragma once

#include "synthesis/state_space.hpp"
#include "synthesis/transfer_function.hpp"

namespace keel {

/// Controllable companion form ("transfer-function form", direct form II) of a proper SISO
/// H = (b0 s^n + b1 s^(n-1) + ... + bn) / (s^n + a1 s^(n-1) + ... + an) (den made monic):
///   A = [-a1 -a2 ... -an; 1 0 ... 0; ...; 0 ... 1 0], B = e1, C = [b1 - b0 a1, ..., bn - b0 an],
///   D = b0.  (Top-row companion, as MATLAB's tf2ss.) Throws InvalidArgument if improper.
StateSpace controllable_companion(const TransferFunction& tf);

/// Observable companion form, the adjoint (dual) of controllable_companion:
/// (A^T, C^T, B^T, D). Same transfer function.
StateSpace observable_companion(const TransferFunction& tf);

/// SISO state space to transfer function by poles, zeros and gain: poles = eig(A), zeros = the
/// finite generalized eigenvalues of the Rosenbrock pencil [A B; C D] - s [I 0; 0 0] (LAPACK
/// dggev), their count fixed by the relative degree read from the Markov parameters, and the
/// gain from the first non-zero Markov parameter (D, C B, C A B, ...). No Leverrier/Faddeev.
/// The result is not reduced: cancelling pole/zero pairs of non-minimal systems stay.
TransferFunction to_transfer_function(const StateSpace& siso);

/// Finite transmission zeros of a SISO system (see to_transfer_function).
Eigen::VectorXcd transmission_zeros(const StateSpace& siso);

}  // namespace keel
