#include "boomsense/pipeline/calibration_files.hpp"

#include <nlohmann/json.hpp>

#include "boomsense/protocol/files.hpp"

#include <fstream>
#include <iterator>
#include <stdexcept>

namespace boomsense::pipeline {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int kPoseVersion = 1;
constexpr int kImpactVersion = 1;

void write_json_atomically(const nlohmann::json& j, const std::filesystem::path& path) {
  protocol::write_file_atomically(path, j.dump(2) + "\n");
}

nlohmann::json read_json(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw protocol::ParseError(path, 0, "cannot open");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw protocol::ParseError(path, protocol::line_of_offset(text, e.byte == 0 ? 0 : e.byte - 1),
                               std::string("not valid JSON: ") + e.what());
  }
}

void check_version(const nlohmann::json& j, int supported, const std::filesystem::path& path) {
  const int v = j.value("version", 0);
  if (v < 1 || v > supported)
    throw protocol::ParseError(path, 0, "unsupported version " + std::to_string(v) + " (this build reads 1.." +
                                            std::to_string(supported) + ")");
}

}  // namespace

std::filesystem::path pose_calibration_path(const std::filesystem::path& dir) { return dir / "pose.json"; }
std::filesystem::path impact_calibration_path(const std::filesystem::path& dir) { return dir / "impacts.json"; }

void write_pose_calibration(const pose::PoseCalibration& cal, const std::filesystem::path& path) {
  nlohmann::json j = {{"version", kPoseVersion},
                      {"kind", "boomsense joint-angle calibration"},
                      {"method", cal.method == pose::PoseFitMethod::kRobust ? "robust" : "design-document"},
                      {"beta2_deg", cal.beta2_rad / kDeg},
                      {"beta3_deg", cal.beta3_rad / kDeg},
                      {"samples_used", cal.samples_used},
                      {"fit_spread_deg", cal.fit_spread_deg}};
  if (cal.beta3_unit2_rad) j["beta3_unit2_deg"] = *cal.beta3_unit2_rad / kDeg;
  write_json_atomically(j, path);
}

pose::PoseCalibration read_pose_calibration(const std::filesystem::path& path) {
  const nlohmann::json j = read_json(path);
  check_version(j, kPoseVersion, path);
  try {
    pose::PoseCalibration cal;
    const std::string method = j.at("method").get<std::string>();
    if (method != "robust" && method != "design-document")
      throw std::runtime_error("method must be robust or design-document");
    cal.method = method == "robust" ? pose::PoseFitMethod::kRobust : pose::PoseFitMethod::kDesignDocument;
    cal.beta2_rad = j.at("beta2_deg").get<double>() * kDeg;
    cal.beta3_rad = j.at("beta3_deg").get<double>() * kDeg;
    if (j.contains("beta3_unit2_deg")) cal.beta3_unit2_rad = j.at("beta3_unit2_deg").get<double>() * kDeg;
    cal.samples_used = j.value("samples_used", size_t{0});
    cal.fit_spread_deg = j.value("fit_spread_deg", 0.0);
    return cal;
  } catch (const protocol::ParseError&) {
    throw;
  } catch (const std::exception& e) {
    throw protocol::ParseError(path, 0, e.what());
  }
}

void write_impact_calibration(const ImpactCalibration& cal, const std::filesystem::path& path) {
  nlohmann::json wave, dd;
  cal.wave.to_json(wave);
  const auto& d = cal.detector;
  nlohmann::json j = {{"version", kImpactVersion},
                      {"kind", "boomsense impact locator calibration"},
                      {"method", to_string(cal.method)},
                      {"detector",
                       {{"trigger_threshold_mps2", d.trigger_threshold_mps2},
                        {"tau_min_mps2", d.tau_min_mps2},
                        {"tau_margin_mps2", d.tau_margin_mps2},
                        {"window_s", d.window_s},
                        {"peak_fraction", d.peak_fraction}}},
                      {"wave", wave}};
  if (cal.design_document) {
    cal.design_document->to_json(dd);
    j["design_document"] = dd;
  }
  write_json_atomically(j, path);
}

ImpactCalibration read_impact_calibration(const std::filesystem::path& path) {
  const nlohmann::json j = read_json(path);
  check_version(j, kImpactVersion, path);
  try {
    ImpactCalibration cal;
    const auto method = parse_locator_method(j.value("method", std::string("wave")));
    if (!method) throw std::runtime_error("method must be wave or design-document");
    cal.method = *method;
    const auto& d = j.at("detector");
    cal.detector.trigger_threshold_mps2 = d.at("trigger_threshold_mps2").get<impacts::PerUnit>();
    cal.detector.tau_min_mps2 = d.at("tau_min_mps2").get<impacts::PerUnit>();
    cal.detector.tau_margin_mps2 = d.at("tau_margin_mps2").get<double>();
    cal.detector.window_s = d.at("window_s").get<double>();
    cal.detector.peak_fraction = d.at("peak_fraction").get<double>();
    cal.wave = impacts::WaveLocator::from_json(j.at("wave"));
    if (j.contains("design_document")) cal.design_document = impacts::DesignDocumentLocator::from_json(j.at("design_document"));
    if (cal.method == LocatorMethod::kDesignDocument && !cal.design_document)
      throw std::runtime_error("method design-document but no design_document section");
    return cal;
  } catch (const protocol::ParseError&) {
    throw;
  } catch (const std::exception& e) {
    throw protocol::ParseError(path, 0, e.what());
  }
}

std::optional<pose::PoseCalibration> load_pose_calibration(const std::filesystem::path& dir) {
  const auto p = pose_calibration_path(dir);
  if (!std::filesystem::exists(p)) return std::nullopt;
  return read_pose_calibration(p);
}

std::optional<ImpactCalibration> load_impact_calibration(const std::filesystem::path& dir) {
  const auto p = impact_calibration_path(dir);
  if (!std::filesystem::exists(p)) return std::nullopt;
  return read_impact_calibration(p);
}

PipelineInputs load_pipeline_inputs(const std::filesystem::path& crane_toml, const std::filesystem::path& calib_dir) {
  PipelineInputs in;
  in.crane = crane::load_crane_config(crane_toml);
  if (in.crane.serial_by_unit.empty())
    throw std::runtime_error(crane_toml.string() + ": [units] maps no unit to a serial");
  if (!std::filesystem::is_directory(calib_dir))
    throw std::runtime_error(calib_dir.string() + ": calibration directory does not exist");
  in.imu = calibration::CalibrationSet::load_directory(calib_dir);
  in.pose = load_pose_calibration(calib_dir);
  in.impacts = load_impact_calibration(calib_dir);
  return in;
}

}  // namespace boomsense::pipeline
