// The finite-word-length table of a discrete loop (docs/fwl.md, "The table: keel fwl"): every
// standard realization of the controller under every structure of synthesis/implicit_form.hpp
// (the shift-operator state space, the delta-operator state space, and for a SISO controller the
// DFIIt and a rho-DFIIt of its transfer function), each with its measures (Psi_total of the
// structure's coefficients, the FWL stability measure, the closed-loop L2 sensitivity and the
// roundoff noise gain where they are defined), its fixed-point checks at one word length W
// (studies/form_responses.hpp: smallest stable W, MAE chirp / random / step, the exact
// certificate of the W-bit loop) and, for the shift state space, the certified signal formats
// of synthesis/wcpg.hpp. A number that is not there says why, where it would be.
#pragma once

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/uh60.hpp"
#include "studies/implementation_responses.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/fwl_measures.hpp"
#include "synthesis/implicit_form.hpp"
#include "synthesis/state_space.hpp"

namespace keel {
struct CaseFile;  // problems/case_file.hpp
}  // namespace keel

namespace keel::studies {

struct FwlTableOptions {
  /// W of the fixed-point checks and of the certified formats (bits, sign included), 2..32.
  int word_length = 16;
  /// Step of the delta operator (s); 0 = the power of two nearest the sample time (so that the
  /// multiplications by it are shifts). Also the Delta_i of the rho-DFIIt's integrator poles.
  double delta = 0.0;
  /// Bound Y of the controller input for the certified signal formats (|y| <= Y); 0 = 2 max(
  /// amplitude, |step|) of `responses`, the e_max the fixed-point checks use when the loop does
  /// not overshoot (studies/form_responses.hpp).
  double input_bound = 0.0;
  /// Excitations of the MAE checks.
  ImplementationResponseOptions responses;
  FragilityOptions fragility;  ///< Psi_total and the FWL stability measure of every structure
  L2SensitivityOptions l2;     ///< M_L2 of the shift state space
  RoundoffNoiseOptions noise;  ///< roundoff noise gain of the shift state space
};

/// A number of the table, or why there is none (`reason` non-empty exactly when value is NaN).
struct FwlValue {
  double value = std::numeric_limits<double>::quiet_NaN();
  std::string reason;
  bool defined() const { return reason.empty(); }
};

/// Certified fixed-point signal formats of the shift state space at W (certified_signal_formats
/// of the W-bit quantized realization for |y| <= input_bound).
struct FwlCertifiedFormats {
  bool established = false;
  std::string reason;  ///< why not (WCPG Undefined or NotEstablished, no format fits, ...)
  std::vector<int> state_msb, output_msb;  ///< m_i: values in [-2^m_i, 2^m_i), when established
  std::string wcpg_basis;                  ///< the enclosure's basis, when established
  long wcpg_terms = 0;
};

/// One structure of one realization.
struct FwlTableRow {
  /// The realization's name (a standard form), or "transfer function" for the DFIIt rows.
  std::string form;
  /// "shift state space", "delta state space", "DFIIt" or "rho-DFIIt".
  std::string structure;
  std::string parameters;  ///< the structure's parameters (Delta, gamma), empty for shift / DFIIt
  /// Non-empty when the structure could not be built or its loop not formed (the rest is unset).
  std::string error;
  std::optional<ImplicitForm> implementation;  ///< the structure (Z and its blocks), when built
  Eigen::Index coefficients = 0;               ///< entries of Z (l + n + m) x (l + n + p)
  FwlValue psi_total;                          ///< form_psi_total
  FwlValue fwl_mu;                             ///< form_fwl_stability_measure: mu ...
  FwlValue fwl_bits;                           ///< ... and its implied word length
  FwlValue l2_sensitivity;  ///< l2_sensitivity of the loop (shift state space only)
  FwlValue noise_gain;      ///< roundoff_noise(...).gain (shift state space only)
  FwlValue min_stable_word_length;
  FwlValue mae_chirp, mae_random, mae_step;  ///< at W (check_form_implementation)
  bool certified_stable = false;             ///< the W-bit loop, exactly (certify_closed_loop)
  std::string certificate;
  long saturations = 0;
  FwlCertifiedFormats formats;  ///< shift state space only (reason set on the other rows)
};

struct FwlTableResult {
  std::string case_name;
  double sample_time = 0.0;  ///< s
  double delta = 0.0;        ///< s, the delta operator's step
  double input_bound = 0.0;  ///< Y of the certified formats
  int word_length = 16;
  Eigen::Index controller_inputs = 0, controller_outputs = 0, controller_order = 0;
  /// Every form x {shift, delta}, then (SISO) the DFIIt and the rho-DFIIt.
  std::vector<FwlTableRow> rows;
  /// Why rows are missing (e.g. no DFIIt rows for a MIMO controller), and the default choices.
  std::vector<std::string> notes;
};

/// The rho-DFIIt parameters of the table for a discrete SISO transfer function with
/// n = deg(den) poles p_i (sorted by decreasing real part): gamma_i = 1 - 2^-k_i with k_i =
/// round(-log2(1 - Re p_i)) clamped to 0..30 (gamma_i = 0 for Re p_i <= ~0.29, nearer 1 the
/// nearer the pole), and gamma_i = 1 where 1 - Re p_i < 2^-30 (an integrator: the delta
/// operator); Delta_i = 1 - gamma_i = 2^-k_i (rho_i^-1 = Delta_i / (z - gamma_i) has unit gain at
/// z = 1), and `delta_at_one` where gamma_i = 1. Every gamma_i and Delta_i is a power-of-two
/// expression, so the structure's own parameters are exact in binary. InvalidArgument for a
/// continuous or improper transfer function or delta_at_one <= 0.
void fwl_table_rho_parameters(const TransferFunction& tf, double delta_at_one,
                              Eigen::VectorXd& gamma, Eigen::VectorXd& delta);

/// The table of the loop of `plant_d` (discrete, strictly proper) with every realization in
/// `forms` (discrete, one sample time, the plant's sizes; the DFIIt rows use the transfer
/// function of forms.front() when it is SISO). InvalidArgument naming the field for bad options
/// (word_length outside 2..32, a negative or non-finite delta or input_bound), no forms, a
/// continuous plant or form, mismatched sample times or sizes.
FwlTableResult fwl_table(const std::string& case_name, const StateSpace& plant_d,
                         const std::vector<NamedRealization>& forms,
                         const FwlTableOptions& options = {});

/// The UH-60 loop at h seconds (plant by ZOH, the standard forms by Tustin, as fwl_pareto), with
/// the step run lengthened to step_run_length and the chirp kept below 80% of Nyquist.
FwlTableResult uh60_fwl_table(models::Uh60Variant variant, double h, FwlTableOptions options = {});

/// A case file's loop at h seconds (case_models_at; the forms are case_named_realizations of
/// the controller, the given one first). InvalidArgument for a case without a controller or h <= 0.
FwlTableResult case_fwl_table(const CaseFile& c, double h, FwlTableOptions options = {});

/// JSON: {"case", "sample_time", "delta", "input_bound", "word_length", "controller": {"inputs",
/// "outputs", "order"}, "notes", "rows": [{"form", "structure", "parameters", "error",
/// "coefficients", "psi_total", "fwl_mu", "fwl_bits", "l2_sensitivity", "noise_gain",
/// "min_stable_word_length", "mae_chirp", "mae_random", "mae_step" (each a number, or null with
/// "<key>_reason"), "certified_stable", "certificate", "saturations", "formats": {"established",
/// "reason", "state_msb", "output_msb", "wcpg_basis", "wcpg_terms"}}]}.
nlohmann::json fwl_table_json(const FwlTableResult& result);
/// Markdown: the measures table, the fixed-point table, the certified formats and the notes.
std::string fwl_table_markdown(const FwlTableResult& result);
/// Report files: fwl.md, fwl.json, fwl.csv (one line per row, empty fields where undefined).
std::map<std::string, std::string> fwl_table_files(const FwlTableResult& result);

}  // namespace keel::studies
