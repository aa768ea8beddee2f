// protocol/files.hpp: the one output mechanism (issue 14), and outputs that
// are one file (issue 24 item 2).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "boomsense/protocol/files.hpp"
#include "error_message.hpp"
#include "slurp.hpp"

namespace bp = boomsense::protocol;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("bs_files_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

using boomsense::testing::slurp;

std::string error_of(const std::vector<std::pair<std::string, fs::path>>& outputs) {
  return boomsense::testing::error_message([&] { bp::refuse_shared_outputs(outputs); });
}

bool any_temporary(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(RefuseSharedOutputs, GivenTwoOutputsThatAreOneFileByAnyNameThenRefusedNamingBoth) {
  const fs::path d = temp_dir("shared");
  std::ofstream(d / "x.csv") << "old\n";
  fs::create_symlink(d / "x.csv", d / "link.csv");
  fs::create_directories(d / "sub");
  // The same name, a path through .., a symbolic link, a file not yet there.
  EXPECT_EQ(error_of({{"--angles", d / "x.csv"}, {"--impacts", d / "x.csv"}}),
            (d / "x.csv").string() +
                ": given as both --angles and --impacts; each output needs a file of its own (nothing was written)");
  EXPECT_FALSE(error_of({{"--angles", d / "x.csv"}, {"--impacts", d / "sub" / ".." / "x.csv"}}).empty());
  EXPECT_FALSE(error_of({{"--angles", d / "link.csv"}, {"--impacts", d / "x.csv"}}).empty());
  EXPECT_FALSE(error_of({{"--angles", d / "new.csv"}, {"--impacts", d / "." / "new.csv"}}).empty());
  EXPECT_FALSE(error_of({{"--angles", d / "sub" / ".." / "new.csv"}, {"--impacts", d / "link2.csv"},
                         {"--x", d / "new.csv"}})
                   .empty());
  // Distinct files, and outputs not asked for (empty), pass.
  EXPECT_TRUE(error_of({{"--angles", d / "a.csv"}, {"--impacts", d / "e.csv"}}).empty());
  EXPECT_TRUE(error_of({{"--angles", ""}, {"--impacts", ""}}).empty());
  EXPECT_EQ(slurp(d / "x.csv"), "old\n");
  fs::remove_all(d);
}

TEST(OutputFile, GivenTwoOutputsOfOnePathThenEachHasItsOwnTemporaryAndTheLastCommitIsWhole) {
  // GIVEN two outputs at one path (a caller that did not refuse them)
  const fs::path d = temp_dir("twins");
  {
    bp::OutputFile a(d / "x.csv"), b(d / "x.csv");
    a.write("first\n");
    b.write("second\n");
    // WHEN both commit
    a.commit();
    EXPECT_EQ(slurp(d / "x.csv"), "first\n");
    b.commit();
  }
  // THEN the file is one of them, whole, never a mix, and no temporary is left
  EXPECT_EQ(slurp(d / "x.csv"), "second\n");
  EXPECT_FALSE(any_temporary(d));
  fs::remove_all(d);
}

TEST(OutputFile, GivenARenameThatFailsThenTheReasonIsTheRenamesNotSuccess) {
  const fs::path d = temp_dir("rename");
  bp::OutputFile out(d / "x.csv");
  out.write("data\n");
  fs::create_directories(d / "x.csv" / "inside");  // a directory (not empty) where the file goes
  try {
    out.commit();
    FAIL() << "committed over a directory";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("x.csv: cannot replace: "), std::string::npos) << what;
    EXPECT_EQ(what.find("Success"), std::string::npos) << what;
  }
  EXPECT_FALSE(any_temporary(d));
  fs::remove_all(d);
}
