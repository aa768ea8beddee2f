#include "boomsense/pipeline/calibration_files.hpp"

#include <nlohmann/json.hpp>

#include "boomsense/protocol/files.hpp"

#include <fstream>
#include <iterator>
#include <stdexcept>

namespace boomsense::pipeline {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int kPoseVersion = 2;
constexpr int kImpactVersion = 2;

void write_json_atomically(const nlohmann::json& j, const std::filesystem::path& path,
                           const std::vector<std::filesystem::path>& inputs) {
  protocol::write_file_atomically(path, j.dump(2) + "\n", inputs);
}

nlohmann::json read_json(const std::filesystem::path& path) {
  const std::string text = protocol::read_text_file(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw protocol::ParseError(path, protocol::line_of_offset(text, e.byte == 0 ? 0 : e.byte - 1),
                               "not valid JSON: " + protocol::plain_reason(e.what()));
  } catch (const nlohmann::json::exception& e) {
    // parse() also throws out_of_range ("number overflow" for 1e999):
    // caught too, or it escaped as a library exception with its internal
    // tag (fuzz_pose_json).
    throw protocol::ParseError(path, 0, "not valid JSON: " + protocol::plain_reason(e.what()));
  }
  if (!j.is_object()) throw protocol::ParseError(path, 1, "not a JSON object");
  return j;
}

void check_version(const nlohmann::json& j, int supported, const std::filesystem::path& path) {
  if (j.contains("version") && !j.at("version").is_number_integer())
    throw protocol::ParseError(path, 0, "version must be an integer");
  const int v = j.value("version", 0);
  if (v < 1 || v > supported)
    throw protocol::ParseError(
        path, 0,
        "unsupported version " + std::to_string(v) + " (this build reads 1.." + std::to_string(supported) + ")");
}

}  // namespace

std::filesystem::path pose_calibration_path(const std::filesystem::path& dir) { return dir / "pose.json"; }
std::filesystem::path impact_calibration_path(const std::filesystem::path& dir) { return dir / "impacts.json"; }

void write_pose_calibration(const pose::PoseCalibration& cal, const std::filesystem::path& path,
                            const std::vector<std::filesystem::path>& inputs) {
  nlohmann::json j = {{"version", kPoseVersion},
                      {"kind", "boomsense joint-angle calibration"},
                      {"method", cal.method == pose::PoseFitMethod::kRobust ? "robust" : "design-document"},
                      {"beta2_deg", cal.beta2_rad / kDeg},
                      {"beta3_deg", cal.beta3_rad / kDeg},
                      {"samples_used", cal.samples_used},
                      {"fit_spread_deg", cal.fit_spread_deg}};
  if (cal.beta3_unit2_rad) j["beta3_unit2_deg"] = *cal.beta3_unit2_rad / kDeg;
  nlohmann::json units = nlohmann::json::object();
  for (int k = 2; k <= 5; ++k) {
    const auto& g = cal.gyro[static_cast<size_t>(k)];
    if (!g) continue;
    nlohmann::json c = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) c.push_back({g->correction(r, 0), g->correction(r, 1), g->correction(r, 2)});
    nlohmann::json u = {{"gyro_correction", c},
                        {"slew_axis", {g->slew_axis.x(), g->slew_axis.y(), g->slew_axis.z()}},
                        {"joint_gain", g->joint_gain},
                        {"slew_gain", g->slew_gain},
                        {"residual_dps", g->residual_radps / kDeg},
                        {"joint_travel_deg", g->joint_travel_rad / kDeg},
                        {"slew_travel_deg", g->slew_travel_rad / kDeg},
                        {"samples", g->samples}};
    if (g->joint_axis) u["joint_axis"] = {g->joint_axis->x(), g->joint_axis->y(), g->joint_axis->z()};
    units[std::to_string(k)] = u;
  }
  if (!units.empty()) j["units"] = units;
  write_json_atomically(j, path, inputs);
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
    if (j.contains("units")) {
      const auto vec3 = [](const nlohmann::json& v, const char* what) {
        if (!v.is_array() || v.size() != 3) throw std::runtime_error(std::string(what) + " must hold 3 numbers");
        const Eigen::Vector3d x(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
        if (!x.allFinite()) throw std::runtime_error(std::string(what) + " must be finite");
        return x;
      };
      for (const auto& [key, u] : j.at("units").items()) {
        const int k = key.size() == 1 ? key[0] - '0' : 0;
        if (k < 2 || k > 5) throw std::runtime_error("units: unit \"" + key + "\" is not 2..5");
        pose::UnitGyroCalibration g;
        const auto& c = u.at("gyro_correction");
        if (!c.is_array() || c.size() != 3) throw std::runtime_error("units." + key + ".gyro_correction must be 3x3");
        for (int r = 0; r < 3; ++r)
          g.correction.row(r) = vec3(c[static_cast<size_t>(r)], "a gyro_correction row").transpose();
        if (std::abs(g.correction.determinant() - 1.0) > 0.2)
          throw std::runtime_error("units." + key + ".gyro_correction is not near a rotation (determinant " +
                                   std::to_string(g.correction.determinant()) + ")");
        g.slew_axis = vec3(u.at("slew_axis"), "slew_axis").normalized();
        if (u.contains("joint_axis")) g.joint_axis = vec3(u.at("joint_axis"), "joint_axis").normalized();
        g.joint_gain = u.value("joint_gain", 1.0);
        g.slew_gain = u.value("slew_gain", 1.0);
        g.residual_radps = u.value("residual_dps", 0.0) * kDeg;
        g.joint_travel_rad = u.value("joint_travel_deg", 0.0) * kDeg;
        g.slew_travel_rad = u.value("slew_travel_deg", 0.0) * kDeg;
        g.samples = u.value("samples", size_t{0});
        cal.gyro[static_cast<size_t>(k)] = g;
      }
    }
    return cal;
  } catch (const protocol::ParseError&) {
    throw;
  } catch (const std::exception& e) {
    throw protocol::ParseError(path, 0, protocol::plain_reason(e.what()));
  }
}

void write_impact_calibration(const ImpactCalibration& cal, const std::filesystem::path& path,
                              const std::vector<std::filesystem::path>& inputs) {
  const auto& b = cal.band;
  const auto& d = cal.design_document_detector;
  nlohmann::json locator;
  impacts::to_json(locator, cal.locator);
  nlohmann::json j = {{"version", kImpactVersion},
                      {"kind", "boomsense impact calibration"},
                      {"detector",
                       {{"kind", cal.detector == DetectorKind::kBand ? "band" : "design-document"},
                        {"band",
                         {{"highpass_hz", b.highpass_hz},
                          {"trigger_snr", b.trigger_snr},
                          {"participate_snr", b.participate_snr},
                          {"rise_ratio", b.rise_ratio},
                          {"floor_tau_s", b.floor_tau_s}}},
                        {"design_document",
                         {{"trigger_threshold_mps2", d.trigger_threshold_mps2},
                          {"tau_min_mps2", d.tau_min_mps2},
                          {"tau_margin_mps2", d.tau_margin_mps2},
                          {"window_s", d.window_s}}}}},
                      {"locator", locator}};
  if (!cal.selection.is_null()) j["selection"] = cal.selection;
  write_json_atomically(j, path, inputs);
}

ImpactCalibration read_impact_calibration(const std::filesystem::path& path) {
  const nlohmann::json j = read_json(path);
  check_version(j, kImpactVersion, path);
  if (j.value("version", 0) < kImpactVersion)
    throw protocol::ParseError(path, 0,
                               "version " + std::to_string(j.value("version", 0)) +
                                   " was written for an older detector; run `boomsense calib impacts` again");
  try {
    ImpactCalibration cal;
    const auto& det = j.at("detector");
    const std::string kind = det.at("kind").get<std::string>();
    if (kind != "band" && kind != "design-document")
      throw std::runtime_error("detector.kind must be \"band\" or \"design-document\"");
    cal.detector = kind == "band" ? DetectorKind::kBand : DetectorKind::kDesignDocument;
    const auto& b = det.at("band");
    cal.band.highpass_hz = b.at("highpass_hz").get<double>();
    cal.band.trigger_snr = b.at("trigger_snr").get<double>();
    cal.band.participate_snr = b.at("participate_snr").get<double>();
    cal.band.rise_ratio = b.at("rise_ratio").get<double>();
    cal.band.floor_tau_s = b.at("floor_tau_s").get<double>();
    if (!(cal.band.highpass_hz > 0 && cal.band.highpass_hz < 0.5 * cal.band.sample_rate_hz))
      throw std::runtime_error("detector.band.highpass_hz must lie between 0 and half the sample rate");
    if (!(cal.band.trigger_snr > 0 && cal.band.participate_snr > 0 && cal.band.rise_ratio > 0 &&
          cal.band.floor_tau_s > 0))
      throw std::runtime_error("detector.band: trigger_snr, participate_snr, rise_ratio and floor_tau_s must be > 0");
    const auto& d = det.at("design_document");
    cal.design_document_detector.trigger_threshold_mps2 = d.at("trigger_threshold_mps2").get<impacts::PerUnit>();
    cal.design_document_detector.tau_min_mps2 = d.at("tau_min_mps2").get<impacts::PerUnit>();
    cal.design_document_detector.tau_margin_mps2 = d.at("tau_margin_mps2").get<double>();
    cal.design_document_detector.window_s = d.at("window_s").get<double>();
    cal.locator = impacts::impact_locator_from_json(j.at("locator"));
    if (j.contains("selection")) cal.selection = j.at("selection");
    return cal;
  } catch (const protocol::ParseError&) {
    throw;
  } catch (const std::exception& e) {
    throw protocol::ParseError(path, 0, protocol::plain_reason(e.what()));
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

PipelineInputs load_pipeline_inputs(const std::filesystem::path& crane_toml, const std::filesystem::path& calib_dir,
                                    LoadCalibrations which) {
  PipelineInputs in;
  in.crane = crane::load_crane_config(crane_toml);
  if (in.crane.serial_by_unit.empty())
    throw std::runtime_error(crane_toml.string() + ": [units] maps no unit to a serial");
  if (!std::filesystem::is_directory(calib_dir))
    throw std::runtime_error(calib_dir.string() + ": calibration directory does not exist");
  in.imu = calibration::CalibrationSet::load_directory(calib_dir);
  if (which.pose) in.pose = load_pose_calibration(calib_dir);
  if (which.impacts) in.impacts = load_impact_calibration(calib_dir);
  in.files.push_back(crane_toml);
  in.files.insert(in.files.end(), in.imu.files().begin(), in.imu.files().end());
  if (in.pose) in.files.push_back(pose_calibration_path(calib_dir));
  if (in.impacts) in.files.push_back(impact_calibration_path(calib_dir));
  return in;
}

}  // namespace boomsense::pipeline
