// keel command-line interface. With no subcommand it runs the built-in default, `keel uh60`.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/analyze.hpp"
#include "cli/report.hpp"
#include "synthesis/error.hpp"

namespace {

int run_uh60(const std::string& variant_name, const std::string& out_dir, bool json_stdout) {
  keel::models::Uh60Variant variant;
  if (variant_name == "uh60") {
    variant = keel::models::Uh60Variant::RadianConsistent;
  } else if (variant_name == "uh60-deg") {
    variant = keel::models::Uh60Variant::Tabulated;
  } else {
    std::cerr << "keel: --variant: unknown case '" << variant_name
              << "', expected uh60 or uh60-deg\n";
    return 2;
  }
  const nlohmann::json overview = keel::cli::uh60_overview(variant);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / variant_name;
  keel::cli::write_files_atomically(dir,
                                    {{"report.md", keel::cli::uh60_overview_markdown(overview)},
                                     {"report.json", overview.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << overview.dump(2) << "\n";
  } else {
    std::cout << keel::cli::uh60_overview_text(overview);
    std::cout << "report: " << (dir / "report.md").string() << "\n";
  }
  return 0;
}

std::optional<keel::models::Uh60Variant> parse_case(const std::string& name) {
  if (name == "uh60") return keel::models::Uh60Variant::RadianConsistent;
  if (name == "uh60-deg") return keel::models::Uh60Variant::Tabulated;
  return std::nullopt;
}

int run_analyze(const std::string& case_name, double h, const std::string& out_dir,
                bool json_stdout) {
  const auto variant = parse_case(case_name);
  if (!variant) {
    std::cerr << "keel: analyze: unknown case '" << case_name << "', expected uh60 or uh60-deg\n";
    return 2;
  }
  const nlohmann::json table = keel::cli::uh60_fragility_table(*variant, h);
  const std::string text = keel::cli::fragility_table_text(table);
  const std::filesystem::path dir = std::filesystem::path(out_dir) / ("analyze-" + case_name);
  keel::cli::write_files_atomically(
      dir, {{"report.md", "# keel analyze " + case_name +
                              "\n\nFragility of each controller realization "
                              "(docs/fragility.md).\n\n```\n" +
                              text + "```\n"},
            {"table.json", table.dump(2) + "\n"}});
  if (json_stdout) {
    std::cout << table.dump(2) << "\n";
  } else {
    std::cout << text << "report: " << (dir / "report.md").string() << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"keel: non-fragile controller synthesis"};
  app.require_subcommand(0, 1);
  app.fallthrough();  // `keel analyze uh60 --out DIR` as well as `keel --out DIR analyze uh60`
  std::string out_dir = "out";
  std::string variant = "uh60";
  bool json_stdout = false;
  app.add_option("--out", out_dir, "output folder for reports")->capture_default_str();

  CLI::App* uh60 = app.add_subcommand(
      "uh60",
      "UH-60 pitch-hold loop: plant poles, controller realizations, closed-loop poles "
      "(the default when no subcommand is given)");
  uh60->add_option("--variant", variant, "uh60 (radian-consistent, default) or uh60-deg")
      ->capture_default_str();
  uh60->add_flag("--json", json_stdout, "print the JSON report on stdout instead of the summary");

  CLI::App* analyze = app.add_subcommand(
      "analyze", "fragility table of a built-in case: Psi_total, r_R, r_C, FWL margin per form");
  std::string analyze_case = "uh60";
  double sample_time = 0.01;
  bool analyze_json = false;
  analyze->add_option("case", analyze_case, "uh60 or uh60-deg")->capture_default_str();
  analyze->add_option("--h", sample_time, "sample time of the discrete loop, s")
      ->capture_default_str();
  analyze->add_flag("--json", analyze_json, "print the table as JSON on stdout");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help, or the one-line parse error
    return rc == 0 ? 0 : 2;
  }
  try {
    if (analyze->parsed()) return run_analyze(analyze_case, sample_time, out_dir, analyze_json);
    return run_uh60(variant, out_dir, json_stdout);
  } catch (const keel::InvalidArgument& e) {
    std::cerr << "keel: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "keel: error: " << e.what() << "\n";
    return 1;
  }
}
