// keel's Python module, part 2: fragility (Psi_total and its gradient in T, eigenvalue
// sensitivities, the stability radii, the FWL margin, the bounds over all realizations), case
// files and the studies on them, the realization search, Python-defined problems on the solver
// backends, and the benchmark runner.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "base/error.hpp"
#include "base/interrupt.hpp"
#include "benchmarks/bench_reference.hpp"
#include "benchmarks/bench_report.hpp"
#include "benchmarks/bench_riccati.hpp"
#include "benchmarks/bench_scaling.hpp"
#include "benchmarks/bench_suite.hpp"
#include "benchmarks/embedded_data.hpp"
#include "problems/case_file.hpp"
#include "problems/lqr_tuning.hpp"
#include "problems/realization_search.hpp"
#include "python/bindings.hpp"
#include "python/interruptible.hpp"
#include "solvers/registry.hpp"
#include "studies/case_run.hpp"
#include "studies/finite_precision.hpp"
#include "studies/realize.hpp"
#include "studies/report.hpp"
#include "studies/stability_analysis.hpp"
#include "studies/tune.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization_bounds.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel::python {

using json = nlohmann::json;

namespace {

// FragilityOptions from keyword arguments spelled as in case files.
FragilityOptions fragility_options(const std::string& perturbation,
                                   const std::string& sensitivity_of,
                                   const std::string& parameter_weighting,
                                   const std::string& eigenvalue_weighting,
                                   const py::handle& user_weights) {
  auto pick = [](const std::string& field, const std::string& v,
                 const std::vector<std::string>& names) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == v) return i;
    }
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InvalidArgument(field + ": unknown value \"" + v + "\" (expected one of: " + list + ")");
  };
  FragilityOptions o;
  o.perturbation = pick("perturbation", perturbation, {"additive", "multiplicative"}) == 0
                       ? Perturbation::Additive
                       : Perturbation::Multiplicative;
  o.sensitivity_of =
      pick("sensitivity_of", sensitivity_of, {"eigenvalue", "stability_distance"}) == 0
          ? SensitivityOf::Eigenvalue
          : SensitivityOf::StabilityDistance;
  o.parameter_weighting =
      pick("parameter_weighting", parameter_weighting, {"all", "skip_trivial"}) == 0
          ? ParameterWeighting::All
          : ParameterWeighting::SkipTrivial;
  const std::size_t w =
      pick("eigenvalue_weighting", eigenvalue_weighting, {"unit", "stability_margin", "user"});
  o.eigenvalue_weighting = w == 0   ? EigenvalueWeighting::Unit
                           : w == 1 ? EigenvalueWeighting::StabilityMargin
                                    : EigenvalueWeighting::User;
  if (o.eigenvalue_weighting == EigenvalueWeighting::User) {
    if (user_weights.is_none()) {
      throw InvalidArgument("user_weights: required with eigenvalue_weighting=\"user\"");
    }
    o.user_weights = to_vector(user_weights, "user_weights");
  } else if (!user_weights.is_none()) {
    throw InvalidArgument("user_weights: only with eigenvalue_weighting=\"user\"");
  }
  return o;
}

// The keyword arguments of fragility_options, appended to a binding.
#define KEEL_FRAGILITY_ARGS                                                         \
  py::arg("perturbation") = "additive", py::arg("sensitivity_of") = "eigenvalue",   \
  py::arg("parameter_weighting") = "all", py::arg("eigenvalue_weighting") = "unit", \
  py::arg("user_weights") = py::none()

RealizationObjective objective_of(const std::string& name) {
  return parse_realization_objective(name);
}

// The fields RealStabilityRadius and ComplexStabilityRadius share.
template <class Radius>
py::dict radius_dict(const Radius& r) {
  py::dict d;
  d["radius"] = r.radius;
  d["frequency"] = r.frequency;
  d["certified"] = r.certified;
  d["note"] = r.not_certified_reason;
  return d;
}

// Median seconds of `repeats` runs of f (for scripts/python-overhead.py), without the GIL.
template <class F>
double median_seconds(int repeats, F&& f) {
  return without_gil([&] {
    std::vector<double> t;
    for (int r = 0; r < std::max(repeats, 1); ++r) {
      const auto a = std::chrono::steady_clock::now();
      f();
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  });
}

CaseFile case_from(const py::handle& source) {
  CaseFileOptions o;
  o.known_solvers = solver_names();
  // A Python error of the conversion (json.dumps of a complex entry, os.fspath of a number) as
  // a ValueError naming the argument.
  auto convert = [](const char* module, const char* function, const py::handle& value) {
    try {
      return std::string(py::str(py::module_::import(module).attr(function)(value)));
    } catch (py::error_already_set& e) {
      if (!e.matches(PyExc_Exception)) throw;
      throw InvalidArgument("case: " + std::string(py::str(e.value())) +
                            " (expected a case file's path, a built-in name or a dict of its "
                            "keys with JSON values)");
    }
  };
  if (py::isinstance<py::dict>(source)) {
    return parse_case_json(convert("json", "dumps", source), "(dict)", o);
  }
  const std::string path = convert("os", "fspath", source);
  if (path == "uh60" || path == "uh60-deg" || path == "quadrotor") return bench::builtin_case(path);
  return parse_case_file(path, o);
}

}  // namespace

py::object to_python(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return py::none();
    case json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case json::value_t::number_float:
      return py::float_(j.get<double>());
    case json::value_t::string:
      return py::str(j.get<std::string>());
    case json::value_t::array: {
      py::list l;
      for (const json& v : j) l.append(to_python(v));
      return std::move(l);
    }
    case json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = to_python(v);
      return std::move(d);
    }
    default:
      throw InvalidArgument("to_python: unsupported JSON value");
  }
}

void bind_studies(py::module_& m) {
  // ---- fragility of a loop
  m.def(
      "psi_total",
      [](const ClosedLoop& loop, const std::string& p, const std::string& s, const std::string& w,
         const std::string& e,
         const py::handle& uw) { return psi_total(loop, fragility_options(p, s, w, e, uw)); },
      py::arg("loop"), KEEL_FRAGILITY_ARGS,
      "Psi_total, the weighted closed-loop eigenvalue sensitivity to the controller parameters X "
      "(+inf when undefined)");
  m.def(
      "eigenvalue_sensitivities",
      [](const ClosedLoop& loop) {
        const EigenSensitivities s = closed_loop_eigen_sensitivity(loop);
        py::dict d;
        d["eigenvalues"] = s.eigenvalues;
        d["a"] = s.a;
        d["b"] = s.b;
        d["eigenvector_condition"] = s.eigenvector_condition;
        d["well_defined"] = s.well_defined;
        return d;
      },
      py::arg("loop"),
      "d lambda_k / d X = a_k b_k^T: {'eigenvalues', 'a', 'b', 'eigenvector_condition', "
      "'well_defined'}");
  py::class_<PsiOfTransform>(m, "PsiOfT",
                             "Psi_total(T) of the loop with the controller in coordinates T")
      .def(py::init([](const ClosedLoop& loop, const std::string& p, const std::string& s,
                       const std::string& w, const std::string& e, const py::handle& uw) {
             return PsiOfTransform(loop, fragility_options(p, s, w, e, uw));
           }),
           py::arg("loop"), KEEL_FRAGILITY_ARGS)
      .def(
          "value",
          [](const PsiOfTransform& f, const py::handle& T) { return f.value(to_matrix(T, "T")); },
          py::arg("T"))
      .def(
          "value_and_gradient",
          [](const PsiOfTransform& f, const py::handle& T) {
            Eigen::MatrixXd g;
            const double v = f.value_and_gradient(to_matrix(T, "T"), g);
            return py::make_tuple(v, g);
          },
          py::arg("T"), "(Psi_total(T), d Psi_total / d T)");
  m.def(
      "real_stability_radius",
      [](const ClosedLoop& loop) {
        const RealStabilityRadius r = without_gil([&] { return real_stability_radius(loop); });
        py::dict d = radius_dict(r);
        d["destabilizing_perturbation"] = r.destabilizing_perturbation;
        return d;
      },
      py::arg("loop"),
      "r_R: {'radius', 'frequency' (rad/s), 'certified', 'note', 'destabilizing_perturbation' "
      "(a real Delta of X, ||Delta||_2 = r_R)}");
  m.def(
      "complex_stability_radius",
      [](const ClosedLoop& loop) {
        return radius_dict(without_gil([&] { return complex_stability_radius(loop); }));
      },
      py::arg("loop"), "r_C: {'radius', 'frequency', 'certified', 'note'}");
  m.def(
      "fwl_margin",
      [](const ClosedLoop& loop, const std::string& p) {
        FragilityOptions o = fragility_options(p, "eigenvalue", "all", "unit", py::none());
        const FwlStability f = fwl_stability_measure(loop, o);
        return py::make_tuple(f.mu, f.bits);
      },
      py::arg("loop"), py::arg("perturbation") = "additive",
      "(mu, bits): the first-order max-norm FWL margin and the word length it implies");
  m.def(
      "realization_bounds",
      [](const ClosedLoop& loop) {
        const PsiLowerBound p = psi_lower_bound(loop);
        const RadiusUpperBound r = real_radius_upper_bound(loop);
        py::dict d;
        d["psi_lower_bound"] = p.valid ? py::object(py::float_(p.value)) : py::object(py::none());
        d["psi_note"] = p.reason;
        d["real_radius_upper_bound"] =
            r.valid ? py::object(py::float_(r.value)) : py::object(py::none());
        d["real_radius_note"] = r.reason;
        return d;
      },
      py::arg("loop"), "Psi_total and r_R bounds over every realization of the controller");

  // ---- solvers and Python-defined problems: python/bind_solve.cpp
  // ---- the realization search
  py::class_<RealizationSearch>(
      m, "RealizationSearch", "similarity transforms T of the controller, min Psi_total or max r_R")
      .def(py::init([](const StateSpace& plant, const StateSpace& controller,
                       const std::string& objective, int starts, unsigned seed,
                       const std::string& p, const std::string& s, const std::string& w,
                       const std::string& e, const py::handle& uw) {
             RealizationSearchOptions o;
             o.objective = objective_of(objective);
             o.random_starts = starts;
             o.random_seed = seed;
             o.fragility = fragility_options(p, s, w, e, uw);
             return RealizationSearch(plant, controller, o);
           }),
           py::arg("plant"), py::arg("controller"), py::arg("objective") = "psi",
           py::arg("starts") = 2, py::arg("seed") = 1u, KEEL_FRAGILITY_ARGS)
      .def(
          "solve",
          [](const RealizationSearch& search, const std::string& solver, double tolerance,
             const std::string& name, const StateSpace& controller) {
            const std::unique_ptr<Solver> s = make_solver(solver);
            Interruption stop;
            return to_python(run_interruptible(stop, [&] {
              return studies::realize(
                  name, search, *s, studies::realization_solver_options(solver, search, tolerance),
                  studies::case_controller_forms(controller));
            }));
          },
          py::arg("solver"), py::arg("tolerance"), py::arg("name"), py::arg("controller"));

  // ---- case files and the studies on them
  py::class_<CaseFile>(m, "CaseFile", "a validated case file (docs/case-format.md)")
      .def_readonly("name", &CaseFile::name)
      .def_readonly("source", &CaseFile::source)
      .def_readonly("description", &CaseFile::description)
      .def_readonly("plant", &CaseFile::plant)
      .def_readonly("controller", &CaseFile::controller)
      .def_readonly("dt", &CaseFile::sample_time)
      .def_property_readonly("sparse",
                             [](const CaseFile& c) { return c.sparse_plant.has_value(); });
  m.def("load_case", &case_from, py::arg("source"),
        "a case file from a path, a dict with the file's keys, or a built-in name (uh60, "
        "uh60-deg, quadrotor)");
  m.def(
      "_analyze",
      [](const CaseFile& c, std::optional<double> h, const std::string& h_field) {
        const studies::AnalyzeOptions o = studies::analyze_options(c, h, h_field);
        Interruption stop;
        const json a = run_interruptible(stop, [&] { return studies::analyze_case(c, o); });
        return py::make_tuple(to_python(a), a.dump(2), studies::analyze_case_markdown(a));
      },
      py::arg("case"), py::arg("h"), py::arg("h_field") = "h");
  m.def(
      "_realize_case",
      [](const CaseFile& c) {
        Interruption stop;
        return to_python(run_interruptible(stop, [&] { return studies::realize_case(c); }));
      },
      py::arg("case"));
  m.def(
      "_write_report",
      [](const std::string& dir, const std::map<std::string, std::string>& files) {
        studies::check_report_target(dir, "out");
        const studies::ReportLock lock(dir);
        studies::write_files_atomically(dir, files);
      },
      py::arg("dir"), py::arg("files"),
      "writes a report folder as keel does (refuses one it did not write)");

  m.def(
      "_check_report_target", [](const std::string& dir) { studies::check_report_target(dir); },
      py::arg("dir"),
      "refuses a report folder keel may not write (before the work, as the keel command does)");
  m.def(
      "_finite_precision",
      [](const CaseFile& c, std::optional<double> h, const std::string& solver) {
        const double hs = study_sample_time(c, h, 0.01, "h");
        Interruption stop;
        return to_python(
            run_interruptible(stop, [&] { return studies::case_finite_precision(c, hs, solver); }));
      },
      py::arg("case"), py::arg("h"), py::arg("solver"));
  m.def(
      "_tune_lqr",
      [](const StateSpace& plant, const py::handle& q, const py::handle& r, const py::handle& x0,
         const std::string& objective, const std::vector<std::string>& solvers, int starts,
         double cost_margin) {
        LqrTuningOptions o;
        o.objective = parse_lqr_tuning_objective(objective);
        o.random_starts = starts;
        o.cost_margin = cost_margin;
        const LqrWeightTuning problem(plant, to_vector(q, "q"), to_vector(r, "r"),
                                      to_vector(x0, "x0"), o);
        for (const std::string& name : solvers) solver_info(name);  // unknown names: ValueError
        Interruption stop;
        return to_python(run_interruptible(
            stop, [&] { return studies::lqr_tuning_report("python", problem, solvers, {}); }));
      },
      py::arg("plant"), py::arg("q"), py::arg("r"), py::arg("x0"), py::arg("objective"),
      py::arg("solvers"), py::arg("starts"), py::arg("cost_margin"));

  m.def(
      "_stability_analysis",
      [](const CaseFile& c, std::optional<double> h) {
        const studies::StabilityLoop loop = studies::case_stability_loop(c);
        studies::StabilityAnalysisOptions o;
        o.sample_time = study_sample_time(c, h, 0.01, "h");
        if (loop.plant.is_discrete()) o.sample_time = 0.0;  // its own loop, alone
        Interruption stop;
        return to_python(
            run_interruptible(stop, [&] { return studies::stability_analysis(loop, o); }));
      },
      py::arg("case"), py::arg("h"));

  // ---- the same calls timed in C++, for scripts/python-overhead.py (medians of `repeats` batches)
  m.def(
      "_time_psi_total",
      [](const ClosedLoop& loop, int calls, int repeats) {
        double sink = 0.0;
        const double t = median_seconds(repeats, [&] {
          for (int i = 0; i < calls; ++i) sink += psi_total(loop);
        });
        if (!(sink > 0.0)) throw NumericalError("psi_total: not positive");
        return t / calls;
      },
      py::arg("loop"), py::arg("calls"), py::arg("repeats"),
      "median seconds per psi_total call, timed in C++ (scripts/python-overhead.py)");
  m.def(
      "_time_realize",
      [](const StateSpace& plant, const StateSpace& controller, const std::string& solver,
         int starts, int repeats) {
        bool accepted = true;
        const double t = median_seconds(repeats, [&] {
          RealizationSearchOptions o;
          o.random_starts = starts;
          const RealizationSearch search(plant, controller, o);
          const std::unique_ptr<Solver> s = make_solver(solver);
          const json report = studies::realize(
              "python", search, *s, studies::realization_solver_options(solver, search, 1e-10),
              studies::case_controller_forms(controller));
          accepted = accepted && !report["best"].is_null();
        });
        if (!accepted) throw NumericalError("realize: no accepted run");
        return t;
      },
      py::arg("plant"), py::arg("controller"), py::arg("solver"), py::arg("starts"),
      py::arg("repeats"),
      "median seconds of the whole realization search, timed in C++ (scripts/python-overhead.py)");

  // ---- benchmarks
  m.def(
      "_bench",
      [](const std::string& suite_or_file, int jobs, const std::string& out_dir,
         const std::optional<std::vector<Eigen::Index>>& sizes, std::optional<int> repetitions,
         std::optional<int> grid_points) {
        if (jobs < 1) throw InvalidArgument("jobs: " + std::to_string(jobs) + ", expected >= 1");
        if (repetitions && *repetitions < 1) {
          throw InvalidArgument("repetitions: " + std::to_string(*repetitions) + ", expected >= 1");
        }
        if (grid_points && *grid_points < 100) {
          throw InvalidArgument("grid_points: " + std::to_string(*grid_points) +
                                ", expected >= 100");
        }
        for (const Eigen::Index n : sizes.value_or(std::vector<Eigen::Index>{})) {
          if (n < 1) throw InvalidArgument("sizes: " + std::to_string(n) + ", expected >= 1");
        }
        if (sizes && sizes->empty()) throw InvalidArgument("sizes: empty, expected orders >= 1");
        const bool file =
            suite_or_file.find('/') != std::string::npos ||
            (suite_or_file.size() > 5 && suite_or_file.substr(suite_or_file.size() - 5) == ".json");
        const bool scaling = !file && bench::suite_has_scaling(suite_or_file);
        const bool reference = !file && bench::suite_has_reference(suite_or_file);
        if (sizes && !scaling && !reference) {
          throw InvalidArgument("sizes: only for the large and reference suites");
        }
        if (grid_points && !reference) {
          throw InvalidArgument("grid_points: only for the reference suite");
        }
        // The report folder checked and locked before the work, as `keel bench` does.
        std::optional<studies::ReportLock> lock;
        if (!out_dir.empty()) {
          studies::check_report_target(out_dir, "out");
          lock.emplace(out_dir);
        }
        Interruption stop;
        const json results = run_interruptible(stop, [&] {
          const std::vector<bench::BenchCase> cases =
              file ? bench::case_file_cases(suite_or_file) : bench::suite_cases(suite_or_file);
          bench::BenchRunOptions o;
          o.jobs = jobs;
          o.suite = file ? cases.front().name : suite_or_file;
          o.stop = &stop.flag();  // no new entry after Ctrl-C; the running ones stop too
          o.repetitions = repetitions.value_or(1);
          json r = bench::run_bench(cases, o);
          // The parts of a suite beside its solver entries, as `keel bench` runs them: the
          // CAREX/DAREX equations, the large suite's scaling, keel against SLICOT.
          std::map<std::string, std::string> files = bench::bench_report_files(r);
          if (!file && bench::suite_has_riccati(suite_or_file)) {
            r["riccati"] = bench::riccati_benchmark(repetitions.value_or(5));
            if (!out_dir.empty()) {
              files["report.md"] += bench::riccati_markdown(r["riccati"]);
              files["riccati.csv"] = bench::riccati_csv(r["riccati"]);
            }
          }
          throw_if_interrupted();
          if (scaling) {
            bench::ScalingOptions so;
            if (sizes) so.sizes = *sizes;
            so.repetitions = repetitions.value_or(so.repetitions);
            r["scaling"] = bench::scaling_benchmark(so);
            if (!out_dir.empty())
              files["report.md"] += bench::scaling_markdown(r["scaling"], files);
          }
          if (reference) {
            bench::ReferenceOptions ro;
            if (sizes) ro.sizes = *sizes;
            ro.repetitions = repetitions.value_or(ro.repetitions);
            ro.grid_points = grid_points.value_or(ro.grid_points);
            r["reference"] = bench::reference_benchmark(ro);
            if (!out_dir.empty()) {
              files["report.md"] += bench::reference_markdown(r["reference"], files);
              files["reference.csv"] = bench::reference_csv(r["reference"]);
            }
          }
          throw_if_interrupted();
          if (!out_dir.empty()) studies::write_files_atomically(out_dir, files);
          return r;
        });
        return to_python(results);
      },
      py::arg("suite"), py::arg("jobs") = 1, py::arg("out") = "", py::arg("sizes") = py::none(),
      py::arg("repetitions") = py::none(), py::arg("grid_points") = py::none());
}

}  // namespace keel::python
