#include "boomsense/offline/report_files.hpp"

#include <stdexcept>

#include "boomsense/protocol/files.hpp"

namespace boomsense::offline {
namespace fs = std::filesystem;

void prepare_report_folder(const fs::path& dir, const std::vector<fs::path>& inputs) {
  std::error_code ec;
  for (const auto& in : inputs) {
    const std::string name = in.filename().string();
    if (report::is_report_file_name(name) && fs::exists(dir, ec) &&
        fs::equivalent(fs::absolute(in).parent_path(), dir, ec))
      throw std::runtime_error((dir / name).string() + ": is an input of this command; refusing to overwrite it");
  }
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw std::runtime_error(dir.string() + ": cannot create output directory");
}

void write_report(const report::ReportDocument& document, const fs::path& dir, const std::vector<fs::path>& inputs) {
  for (const auto& [name, content] : document.files()) {
    protocol::write_file_atomically(dir / name, content, inputs);
  }
}

}  // namespace boomsense::offline
