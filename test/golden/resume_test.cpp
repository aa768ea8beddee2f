// The whole Pipeline is resumable (issue 25, item 3): a golden recording
// pushed in one go gives exactly (bit for bit) what its first part in one
// pipeline, that pipeline's state() set into a new pipeline of the same
// inputs, and the rest in the new one give. The cut falls where every part
// holds something: mid-recording, and 20 ms into an impact's event window
// (the detector's open event, the attitude filters, the clock alignments,
// the output grid's watermark, the span-2 tracker). Both detectors.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>
#include <variant>
#include <vector>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/can/reference.hpp"
#include "boomsense/offline/replay.hpp"
#include "boomsense/protocol/recording.hpp"

#include "golden_files.hpp"

namespace fs = std::filesystem;
namespace bp = boomsense::pipeline;
namespace cf = boomsense::calibration_files;

namespace {

using golden::kDir;

// A recording as the replay feeds it: rows, the `# path` comments where they
// stand, and the ECU's reference samples by receive time.
struct Input {
  struct Step {
    std::optional<boomsense::protocol::RecordingRow> row;
    std::optional<boomsense::protocol::PathDelayComment> path;
  };
  std::vector<Step> steps;
  boomsense::crane::JointReferenceSeries references;
};

Input read_input(const std::string& recording, const std::string& can_log) {
  Input in;
  in.references = boomsense::can::load_reference_log(kDir / can_log).series;
  boomsense::protocol::RecordingReader reader(kDir / recording);
  reader.set_path_delay_sink([&in](const boomsense::protocol::PathDelayComment& c) {
    in.steps.push_back({std::nullopt, c});
  });
  while (auto row = reader.next()) in.steps.push_back({*row, std::nullopt});
  // A `# path` line a third of the way in (the strike recording has none), for the
  // first row's serial: a restored pipeline must keep subtracting it.
  const size_t third = in.steps.size() / 3;
  for (size_t i = 0; i < in.steps.size(); ++i)
    if (in.steps[i].row) {
      boomsense::protocol::PathDelayComment c;
      c.serial = in.steps[i].row->frame.serial;
      c.min_delay_us = 412;
      in.steps.insert(in.steps.begin() + static_cast<std::ptrdiff_t>(third), {std::nullopt, c});
      break;
    }
  return in;
}

std::string hex(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

// Everything the pipeline says, as text that differs when one bit does.
void record_outputs(bp::Pipeline& pipe, std::vector<std::string>& out) {
  pipe.on_angles = [&out](const bp::AngleOutput& a) {
    std::string s = "A " + hex(a.t_s) + ' ' + hex(a.q2_rad) + ' ' + hex(a.q3_rad) + ' ' + hex(a.q1_rad) + ' ' +
                    hex(a.q1_rate_radps) + (a.still ? " still" : "") + (a.q2_extrapolated ? " x2" : "") +
                    (a.q3_extrapolated ? " x3" : "");
    for (size_t k = 0; k < a.gamma_rad.size(); ++k) s += ' ' + (a.gamma_valid[k] ? hex(a.gamma_rad[k]) : "-");
    out.push_back(s);
  };
  pipe.on_impact_event = [&out](const boomsense::impacts::ImpactEvent& e, std::optional<double> span2_m) {
    std::string s = "E " + hex(e.trigger_s) + ' ' + hex(e.time_s) + ' ' + std::to_string(e.primary_unit) + ' ' +
                    hex(e.magnitude_mps2) + ' ' + (span2_m ? hex(*span2_m) : "-");
    for (const auto& u : e.units) s += ' ' + hex(u.onset_s) + ' ' + hex(u.peak_mps2);
    out.push_back(s);
  };
  pipe.on_impact = [&out](const bp::ImpactOutput& o) {
    out.push_back("I " + hex(o.event.time_s) + ' ' + std::to_string(o.location.span) + ' ' + hex(o.location.position) +
                  ' ' + hex(o.location.cost) + ' ' + hex(o.span2_scale));
  };
}

// Steps [from, to) through the replay's feed (the references due by each
// row's receive time first). A second pipeline's feed gives it the earlier
// references again, oldest first: the pipeline keeps only the latest.
void feed(boomsense::offline::ReplayFeed& f, const Input& in, size_t from, size_t to) {
  for (size_t i = from; i < to; ++i) {
    const auto& step = in.steps[i];
    if (step.path)
      f.push_path_delay(*step.path);
    else
      f.push(*step.row);
  }
}

std::string stats_text(const bp::PipelineStats& s) {
  std::string t;
  for (const uint64_t n : {s.rows, s.unknown_serial, s.duplicates, s.out_of_order, s.counter_restarts, s.rejected_time,
                           s.rejected_non_finite, s.angles, s.impacts, s.rejected_impacts})
    t += std::to_string(n) + ' ';
  return t;
}

// What each unit's status says at the end (intake and attitude).
std::string units_text(const bp::Pipeline& pipe) {
  std::string t;
  for (int k = 1; k <= bp::kUnits; ++k) {
    const bp::UnitState u = pipe.unit(k);
    t += std::to_string(k) + ": " + std::to_string(u.serial) + ' ' + std::to_string(u.frames) + ' ' +
         std::to_string(u.last_recv_us) + ' ' + hex(u.temp_degC) + ' ' + hex(u.clock_offset_s) + ' ' +
         hex(u.clock_drift_ppm) + ' ' + hex(u.path_delay_s) + ' ' + std::to_string(u.counter_restarts) + ' ' +
         hex(u.last_t_s) + ' ' + hex(u.up.x()) + ' ' + hex(u.up.y()) + ' ' + hex(u.up.z()) + ' ' +
         hex(u.transient_mps2.norm()) + (u.at_rest ? " rest" : "") + (u.seen ? " seen" : "") + '\n';
  }
  return t;
}

using MakePipeline = std::function<bp::Pipeline()>;

struct Outputs {
  std::vector<std::string> outputs;
  std::string stats;
  std::string units;
};

Outputs in_one_go(const MakePipeline& make, const Input& in) {
  Outputs r;
  bp::Pipeline pipe = make();
  record_outputs(pipe, r.outputs);
  boomsense::offline::ReplayFeed f(pipe, &in.references);
  feed(f, in, 0, in.steps.size());
  f.finish();
  r.stats = stats_text(pipe.stats());
  r.units = units_text(pipe);
  return r;
}

// The first `cut` steps in one pipeline; the rest in a new one, with the
// first one's state (or without it: `resume` false).
Outputs resumed(const MakePipeline& make, const Input& in, size_t cut, bool resume = true) {
  Outputs r;
  bp::PipelineState state;
  {
    bp::Pipeline first = make();
    record_outputs(first, r.outputs);
    boomsense::offline::ReplayFeed f(first, &in.references);
    feed(f, in, 0, cut);
    state = first.state();
  }
  bp::Pipeline second = make();
  if (resume) second.set_state(state);
  record_outputs(second, r.outputs);
  boomsense::offline::ReplayFeed f(second, &in.references);
  feed(f, in, cut, in.steps.size());
  f.finish();
  r.stats = stats_text(second.stats());
  r.units = units_text(second);
  return r;
}

// The step at which the receive time first passes t_s.
size_t step_after(const Input& in, double t_s) {
  for (size_t i = 0; i < in.steps.size(); ++i)
    if (in.steps[i].row && static_cast<double>(in.steps[i].row->recv_time_us) * 1e-6 > t_s) return i;
  return in.steps.size();
}

double first_event_trigger_s(const std::vector<std::string>& outputs) {
  for (const auto& s : outputs)
    if (s.rfind("E ", 0) == 0) return std::strtod(s.c_str() + 2, nullptr);
  return -1;
}

void expect_same(const Outputs& got, const Outputs& want, const std::string& what) {
  EXPECT_EQ(got.stats, want.stats) << what;
  EXPECT_EQ(got.units, want.units) << what;
  ASSERT_EQ(got.outputs.size(), want.outputs.size()) << what;
  size_t differ = 0;
  for (size_t i = 0; i < got.outputs.size(); ++i)
    if (got.outputs[i] != want.outputs[i] && differ++ < 3)
      ADD_FAILURE() << what << ", output " << i << ":\n got  " << got.outputs[i] << "\n want " << want.outputs[i];
  EXPECT_EQ(differ, 0u) << what;
}

// expected_impact_outputs: events plus located impacts (0: at least 3 events).
void check_resume(const MakePipeline& make, const Input& in, size_t expected_impact_outputs) {
  const Outputs whole = in_one_go(make, in);
  size_t angles = 0, impacts = 0;
  for (const auto& s : whole.outputs) {
    angles += s[0] == 'A';
    impacts += s[0] == 'I' || s[0] == 'E';
  }
  ASSERT_GT(angles, 300u);
  if (expected_impact_outputs > 0)
    ASSERT_EQ(impacts, expected_impact_outputs) << "the recording's impacts";
  else
    ASSERT_GE(impacts, 3u) << "the detector's events of the recording's three strikes";
  const double trigger_s = first_event_trigger_s(whole.outputs);
  ASSERT_GT(trigger_s, 0);

  expect_same(resumed(make, in, in.steps.size() / 2), whole, "cut mid-recording");
  const size_t in_event = step_after(in, trigger_s + 0.02);
  ASSERT_LT(in_event, in.steps.size());
  expect_same(resumed(make, in, in_event), whole, "cut inside the first event's window");
  // Without the state the rest differs: the state is what carries it.
  const Outputs fresh = resumed(make, in, in_event, false);
  EXPECT_NE(fresh.outputs, whole.outputs) << "a new pipeline gave the same outputs without the state";
}

}  // namespace

TEST(PipelineResume, GivenTheStrikeRecordingCutAnywhereThenTheResumedPipelineGivesTheSameOutputsBitForBit) {
  const Input in = read_input("strikes.tsv", "strikes_can.log");
  const cf::PipelineInputs inputs = cf::load_pipeline_inputs(golden::kCraneToml, kDir / "calib");
  ASSERT_TRUE(inputs.pose && inputs.impacts) << "the golden calibration has both";
  const MakePipeline make = [&inputs] {
    return bp::Pipeline(inputs.crane, inputs.imu, inputs.pose, inputs.impacts, bp::PipelineParams{});
  };
  check_resume(make, in, 6);  // three impacts: each an event and its location
}

TEST(PipelineResume, GivenTheDesignDocumentDetectorThenItsStateResumesToo) {
  const Input in = read_input("strikes.tsv", "strikes_can.log");
  const cf::PipelineInputs inputs = cf::load_pipeline_inputs(golden::kCraneToml, kDir / "calib");
  const auto params = boomsense::offline::offline_pipeline_params(boomsense::offline::AttitudeVariant::kCrane, true,
                                                                  boomsense::offline::PipelineChoice::kDesignDocument);
  // No impact calibration: the detector the params name runs, unlocated.
  const MakePipeline make = [&inputs, &params] {
    return bp::Pipeline(inputs.crane, inputs.imu, inputs.pose, std::nullopt, params);
  };
  // Its events, unlocated: at least the recording's three strikes.
  check_resume(make, in, 0);
}

TEST(PipelineResume, GivenTheStateOfAPipelineWithTheOtherDetectorThenSetStateRefusesIt) {
  const cf::PipelineInputs inputs = cf::load_pipeline_inputs(golden::kCraneToml, kDir / "calib");
  bp::PipelineParams design_document;
  design_document.detector = bp::DetectorKind::kDesignDocument;
  const bp::Pipeline other(inputs.crane, inputs.imu, inputs.pose, std::nullopt, design_document);
  bp::Pipeline band(inputs.crane, inputs.imu, inputs.pose, std::nullopt, bp::PipelineParams{});
  EXPECT_THROW(band.set_state(other.state()), std::invalid_argument);
  bp::Pipeline same(inputs.crane, inputs.imu, inputs.pose, std::nullopt, design_document);
  EXPECT_NO_THROW(same.set_state(other.state()));
}
