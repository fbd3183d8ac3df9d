// Every input the fuzzers found (tests/fuzz/regressions/<target>/, one folder
// per libFuzzer target) replayed through the same target body as the fuzz
// build (tests/fuzz/fuzz_targets.cpp), so that the ordinary g++ suite guards
// each fixed crasher too. A broken property aborts, as under the fuzzer.
// (cli_args inputs need the command line's sources: scripts/fuzz.sh replays
// those.)
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_targets.h"

namespace fs = std::filesystem;

TEST(DataFuzzRegressions, EveryKeptInputReplaysCleanly) {
  const fs::path root = fs::path(ROTKIT_SOURCE_DIR) / "tests" / "fuzz" / "regressions";
  if (!fs::is_directory(root)) GTEST_SKIP() << root << " has no regressions";
  std::size_t replayed = 0;
  std::vector<fs::path> folders;
  for (const auto& entry : fs::directory_iterator(root)) {
    if (entry.is_directory()) folders.push_back(entry.path());
  }
  std::sort(folders.begin(), folders.end());
  for (const auto& folder : folders) {
    const std::string name = folder.filename().string();
    if (name == "cli_args") continue;
    const rotkit_fuzz::Target* target = rotkit_fuzz::find_target(name);
    ASSERT_NE(target, nullptr) << "regressions for an unknown target: " << folder;
    std::vector<fs::path> inputs;
    for (const auto& entry : fs::directory_iterator(folder)) {
      if (entry.is_regular_file()) inputs.push_back(entry.path());
    }
    std::sort(inputs.begin(), inputs.end());
    for (const auto& input : inputs) {
      SCOPED_TRACE(input.string());
      std::ifstream in(input, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      target->run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
      ++replayed;
    }
  }
  EXPECT_GT(replayed, 0u);
}

TEST(DataFuzzRegressions, TheTargetsHoldOnTheirSeedsOfEveryFormat) {
  // A smoke run of each target body on a small well-formed and a broken
  // input, so that the harness code itself is exercised by the g++ build.
  const std::string inputs[] = {"1,0,0,0\n0,0,0,1\n", "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n \t\r\r\n", "\xEF\xBB\xBF",
                                std::string("\0\r\n", 3)};
  for (const auto& t : rotkit_fuzz::targets()) {
    for (const auto& input : inputs) {
      SCOPED_TRACE(std::string(t.name));
      t.run(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
    }
  }
}

namespace {
// The words of the first `( ... )` (bash array) or `set(NAME ...)` (CMake)
// after `start` in the file `path`.
std::vector<std::string> listed_after(const fs::path& path, const std::string& start, char close) {
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t begin = text.find(start);
  if (begin == std::string::npos) return {};
  const std::size_t end = text.find(close, begin + start.size());
  std::vector<std::string> words;
  std::string word;
  for (std::size_t k = begin + start.size(); k < end && k < text.size(); ++k) {
    const char c = text[k];
    if (c == ' ' || c == '\n' || c == '\t') {
      if (!word.empty()) words.push_back(word);
      word.clear();
    } else {
      word += c;
    }
  }
  if (!word.empty()) words.push_back(word);
  return words;
}
}  // namespace

TEST(DataFuzzRegressions, TheBuildScriptsNameEveryTargetOfTheRegistry) {
  // targets() follows the format registry; the fuzz build (CMake) and
  // scripts/fuzz.sh keep lists of executables, which must name the same
  // targets (plus cli_args), so that a new format is fuzzed too.
  std::vector<std::string> expected;
  for (const auto& t : rotkit_fuzz::targets()) expected.push_back(t.name);
  std::sort(expected.begin(), expected.end());
  const fs::path root(ROTKIT_SOURCE_DIR);
  auto cmake = listed_after(root / "tests" / "fuzz" / "CMakeLists.txt", "set(ROTKIT_FUZZ_TARGETS", ')');
  std::sort(cmake.begin(), cmake.end());
  EXPECT_EQ(cmake, expected) << "tests/fuzz/CMakeLists.txt ROTKIT_FUZZ_TARGETS";
  auto script = listed_after(root / "scripts" / "fuzz.sh", "TARGETS=(", ')');
  script.erase(std::remove(script.begin(), script.end(), "cli_args"), script.end());
  std::sort(script.begin(), script.end());
  EXPECT_EQ(script, expected) << "scripts/fuzz.sh TARGETS";
}
