// Fixed-point checks of one implicit-form implementation (synthesis/implicit_form.hpp: the shift
// state space, the delta operator, the DFIIt, ...) of a discrete controller in the loop with a
// discrete plant: the smallest stable coefficient word length, an exact stability certificate
// of the quantized loop, and the open- and closed-loop errors of the bit-exact simulator
// (synthesis/implicit_fixed_point.hpp) with the excitations and error measures of
// studies/implementation_responses.hpp, so that a shift-form and a delta-form implementation
// give comparable numbers.
#pragma once

#include <limits>
#include <string>

#include "studies/implementation_responses.hpp"
#include "synthesis/implicit_form.hpp"
#include "synthesis/state_space.hpp"

namespace keel::studies {

/// Fixed-point checks of one implicit-form implementation of a discrete controller in the loop
/// with a DISCRETE plant (same sample time).
struct FormImplementationCheck {
  /// Smallest W in [min_w, max_w] such that the loop of the plant with the coefficient-quantized
  /// form (form.with_z(ImplicitFixedPoint::quantized_z()) at W: one coefficient_format per block
  /// of Z) is stable (spectral radius of form_closed_loop < 1, computed eigenvalues), and so is
  /// every longer W up to max_w: fixed_point_word_length's min_stable (a longer word is not
  /// always stable when a shorter one is); -1 if max_w itself is unstable.
  int min_stable_word_length = -1;
  /// certify_closed_loop (exact, synthesis/exact_stability.hpp) of the loop quantized at W =
  /// word_length says stable.
  bool certified_stable = false;
  /// The certificate's verdict: method, exact verdict, degree, the rigorous margin and whether
  /// floating point alone decides.
  std::string certificate_note;
  /// At W = word_length, as implementation_responses defines them: mean absolute error of the
  /// controller output (ImplicitFixedPoint::step_real against the form's equivalent state space
  /// in double precision) for the linear chirp (the same on every input) and the seeded uniform
  /// random input, both of `options.amplitude`; and of the plant outputs of the loop with the
  /// fixed-point controller against the ideal (double-precision) loop for a reference step of
  /// `options.step` on every plant output (controller input e = y - r, the plant stepped at its
  /// samples for options.step_duration s). NaN when a response is not finite.
  double mae_chirp = std::numeric_limits<double>::quiet_NaN();
  double mae_random = std::numeric_limits<double>::quiet_NaN();
  double mae_step = std::numeric_limits<double>::quiet_NaN();
  /// Saturation events of the simulator (every t, x and u row) summed over the three runs.
  long saturations = 0;
};

/// The checks above for `form` at W = `word_length` (2..32), the word-length search over
/// min_w..max_w (2 <= min_w <= max_w <= 32). Signal formats: implicit_formats(form, W, e_max)
/// with one e_max for the three runs, 2 max(amplitude, peak |e| of the ideal step loop): the
/// largest controller input of the runs with a margin of 2. The error of the ideal loop starts at
/// -step (the plant starts at rest), so e_max is implementation_responses' 2 max(amplitude,
/// |step|) unless the ideal output overshoots past twice the step or undershoots below zero, and
/// safe then too (the fixed-point loop's error stays near the ideal one while it tracks it).
/// Only a discrete plant is supported (implementation_responses also takes a continuous one):
/// InvalidArgument naming the argument for a continuous plant_d, a sample-time mismatch, plant
/// D != 0, sizes that do not match (form inputs = plant outputs, form outputs = plant inputs), an
/// invalid form, or word lengths out of range.
FormImplementationCheck check_form_implementation(const StateSpace& plant_d,
                                                  const ImplicitForm& form, int word_length,
                                                  const ImplementationResponseOptions& options,
                                                  int min_w = 2, int max_w = 32);

}  // namespace keel::studies
