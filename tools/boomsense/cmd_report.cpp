// `boomsense report --out DIR [--config CRANE.toml] [--angles A.csv --can CAN.log]
//  [--impacts E.csv --impact-reference REF.csv [--impact-truth TRUTH.csv]]
//  [--labels labels.csv]`: the design document's result figures and numbers
// (section 5: Figures 10-14, Table 3) for estimator outputs against their
// references, as DIR/index.html with SVG figures, and the numbers as text on
// stdout (and DIR/summary.txt): report::add_angle_section and
// add_impact_section build it, offline:: reads the inputs and writes it; this
// file parses the arguments.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "boomsense/can/reference.hpp"
#include "boomsense/cli/numeric.hpp"
#include "boomsense/crane/config.hpp"
#include "boomsense/offline/csv_files.hpp"
#include "boomsense/offline/report_files.hpp"
#include "boomsense/report/document.hpp"
#include "boomsense/report/svg.hpp"
#include "command_registry.hpp"
#include "offline.hpp"

namespace {

namespace br = boomsense::report;
namespace bo = boomsense::offline;
namespace fs = std::filesystem;

struct ReportArgs {
  std::string out, config, angles, can, impacts, reference, truth, labels;
  double tolerance_ms = 50.0;
};

void progress(const std::string& what) {
  if (isatty(STDERR_FILENO)) std::fprintf(stderr, "report: %s\n", what.c_str());
}

void run_report(const ReportArgs& a) {
  if (a.angles.empty() && a.impacts.empty())
    throw std::runtime_error(
        "report: nothing to report: give --angles with --can, or --impacts with --impact-reference");
  if (!a.angles.empty() && a.can.empty()) throw std::runtime_error("report: --angles needs --can (the reference)");
  if (!a.impacts.empty() && a.reference.empty()) throw std::runtime_error("report: --impacts needs --impact-reference");
  if (a.tolerance_ms <= 0) throw std::runtime_error("report: --tolerance-ms must be positive");
  std::vector<fs::path> inputs;
  for (const auto* p : {&a.config, &a.angles, &a.can, &a.impacts, &a.reference, &a.truth, &a.labels})
    if (!p->empty()) inputs.emplace_back(*p);
  bo::prepare_report_folder(a.out, inputs);

  boomsense::crane::Geometry geometry = boomsense::crane::default_geometry();
  if (!a.config.empty()) geometry = boomsense::crane::load_crane_config(a.config).geometry;
  const boomsense::crane::Kinematics kin(geometry);
  std::optional<boomsense::can::ReferenceLog> track;
  if (!a.can.empty()) {
    progress("reading " + a.can);
    track = boomsense::tool::load_reference(
        a.can, a.config.empty() ? boomsense::can::ReferenceLayout{} : boomsense::can::load_reference_layout(a.config),
        "report");
  }
  br::ReportDocument doc;
  std::string list = "<p>Inputs:</p><ul>\n";
  for (const auto& in : inputs) list += "<li><code>" + br::svg::escape(in.string()) + "</code></li>\n";
  doc.raw_html(list + "</ul>\n");
  if (!a.angles.empty()) {
    progress("reading " + a.angles);
    const auto labels = a.labels.empty() ? std::vector<br::Label>{} : bo::read_labels_csv(a.labels);
    br::add_angle_section(doc, bo::read_angles_csv(a.angles), track->series, labels, a.angles, a.can);
  }
  if (!a.impacts.empty()) {
    progress("reading " + a.impacts + " and " + a.reference);
    const auto truth = a.truth.empty() ? std::vector<br::TrueImpact>{} : bo::read_impact_truth_csv(a.truth);
    br::add_impact_section(doc, bo::read_impacts_csv(a.impacts), bo::read_strikes_csv(a.reference), truth,
                           track ? &track->series : nullptr, kin, a.tolerance_ms * 1e-3, a.impacts, a.reference);
  }
  bo::write_report(doc, a.out, inputs);
  std::fputs(doc.summary().c_str(), stdout);
  progress("wrote " + (fs::path(a.out) / "index.html").string());
}

void add_report_command(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand("report", "Figures and numbers of estimates against references (HTML + SVG)");
  cmd->add_option("--out", args->out, "Output directory (index.html, *.svg, summary.txt)")->required();
  cmd->add_option("--config", args->config, "Crane TOML (geometry for metres along the boom)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--angles", args->angles, "Joint angles A.csv (time_s,q2_deg,q3_deg) from replay")
      ->check(CLI::ExistingFile);
  cmd->add_option("--can", args->can, "ECU reference, candump -l (angles; q4 for metres)")->check(CLI::ExistingFile);
  cmd->add_option("--impacts", args->impacts, "Impacts E.csv (time_s,primary_unit,span,position,magnitude_ms2)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--impact-reference", args->reference, "Reference strikes REF.csv (time_s,span,position)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--impact-truth", args->truth,
                  "All true impacts (time_s,kind,...; the simulator's impacts_truth.csv): events matching one are "
                  "not false detections")
      ->check(CLI::ExistingFile);
  cmd->add_option("--labels", args->labels, "Motion labels (time_s,motion): error box plots per label")
      ->check(CLI::ExistingFile);
  cmd->add_option("--tolerance-ms", args->tolerance_ms, "Pairing window of an event and a strike (default 50)")
      ->check(boomsense::cli::in_range(0.001, 10000.0));
  cmd->footer(
      "Example:\n  boomsense report --out rep --config config/crane.toml --angles a.csv --can can.log \\\n"
      "      --impacts e.csv --impact-reference impacts_reference.csv --impact-truth impacts_truth.csv");
  cmd->callback([args] { run_report(*args); });
}

BOOMSENSE_REGISTER_COMMAND("report", add_report_command);

}  // namespace
