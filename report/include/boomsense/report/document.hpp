// The report `boomsense report` writes (docs/report.md): the design
// document's result figures and numbers (section 5: Figures 10-14, Table 3)
// as an HTML page with SVG figures and a text summary. Built in memory; the
// caller writes the files (offline::write_report) and prints the text.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "boomsense/crane/joint_reference.hpp"
#include "boomsense/crane/kinematics.hpp"
#include "boomsense/report/evaluation.hpp"

namespace boomsense::report {

class ReportDocument {
 public:
  // A figure file (SVG text) shown with its caption.
  void figure(const std::string& file, const std::string& svg_text, const std::string& caption);
  void heading(const std::string& text);
  void raw_html(const std::string& html);
  // Text for stdout, summary.txt and a <pre> block of the page.
  void text(const std::string& text);

  const std::string& summary() const { return summary_; }
  // Every file of the report in write order: the figures, summary.txt, index.html.
  std::vector<std::pair<std::string, std::string>> files() const;

 private:
  std::vector<std::pair<std::string, std::string>> figures_;
  std::string html_, summary_;
};

// The names of the report's own files: an input with one of them inside the
// output folder would be overwritten.
bool is_report_file_name(const std::string& file_name);

// Joint angles against the reference: statistics (eq. 7), trajectories
// (Figure 10), error over time (Figure 11), box plots (Figure 12), per label
// when `labels` is not empty. Throws std::runtime_error naming the files
// when no estimate has a reference.
void add_angle_section(ReportDocument& doc, const std::vector<AngleSample>& estimates,
                       const crane::JointReferenceSeries& reference, const std::vector<Label>& labels,
                       const std::string& estimates_name, const std::string& reference_name);

// Impacts against the strikes: pairing, right span, location error in spans
// and metres (the crane's state at the strike from `reference`, or the
// default q4 without one), misses, false detections (not counting events at
// true non-reference impacts of `truth`), confusion matrix (Table 3),
// Figures 13 and 14. `strikes` in any order. Throws std::runtime_error
// naming the files when the events and strikes do not overlap in time.
void add_impact_section(ReportDocument& doc, const std::vector<ImpactEvent>& events,
                        std::vector<ReferenceStrike> strikes, const std::vector<TrueImpact>& truth,
                        const crane::JointReferenceSeries* reference, const crane::Kinematics& kinematics,
                        double tolerance_s, const std::string& events_name, const std::string& strikes_name);

}  // namespace boomsense::report
