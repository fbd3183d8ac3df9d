// `rotkit average` reads a file, standard input redirected from the file and
// a pipe alike: the same JSON, the same FILE:LINE of a bad row (the input is
// several blocks long, so the block reader's helper thread takes part).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "cli_runner.h"

namespace {

using rotkit_test::run_cli;
using rotkit_test::scratch_dir;
using rotkit_test::write_file;

// `rows` unit quaternions near the identity, %.17g, CRLF on every third line,
// a comment every 1000 lines; `bad_line` (1-based, 0 for none) is "1,0,x,0".
std::string quaternion_csv(int rows, int bad_line) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 0.05);
  std::string text;
  int line = 0;
  for (int k = 0; k < rows; ++k) {
    ++line;
    if (line == bad_line) {
      text += "1,0,x,0\n";
      continue;
    }
    if (line % 1000 == 0) {
      text += "# a comment\n";
      continue;
    }
    double q[4] = {1, g(rng), g(rng), g(rng)};
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, "%.17g,%.17g,%.17g,%.17g%s", q[0] / n, q[1] / n, q[2] / n, q[3] / n,
                  line % 3 == 0 ? "\r\n" : "\n");
    text += buffer;
  }
  return text;
}

TEST(CliParseInput, FileStandardInputAndPipeGiveTheSameMean) {
  const std::string dir = scratch_dir("parse_input");
  const std::string path = dir + "/q.csv";
  const std::string text = quaternion_csv(60000, 0);  // about 5 MB: several blocks
  write_file(path, text);
  const auto from_file = run_cli("average --method chordal '" + path + "'");
  ASSERT_EQ(from_file.exit_code, 0) << from_file.err;
  EXPECT_NE(from_file.out.find("\"count\": 59940"), std::string::npos) << from_file.out;
  const auto from_stdin = run_cli("average --method chordal -", text);
  EXPECT_EQ(from_stdin.exit_code, 0) << from_stdin.err;
  EXPECT_EQ(from_stdin.out, from_file.out);
  // A pipe (short reads, no file size to know).
  std::string piped;
  if (std::FILE* p = ::popen(("cat '" + path + "' | '" ROTKIT_CLI_PATH "' average --method chordal -").c_str(), "r")) {
    char buffer[4096];
    std::size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, p)) > 0) piped.append(buffer, n);
    EXPECT_EQ(::pclose(p), 0);
  }
  EXPECT_EQ(piped, from_file.out);
  // A method that holds the samples: the same too.
  const auto karcher_file = run_cli("average --method karcher '" + path + "'");
  const auto karcher_stdin = run_cli("average --method karcher -", text);
  EXPECT_EQ(karcher_file.exit_code, 0) << karcher_file.err;
  EXPECT_EQ(karcher_stdin.out, karcher_file.out);
}

TEST(CliParseInput, ABadRowDeepInTheInputIsReportedAtItsLineFromEverySource) {
  const std::string dir = scratch_dir("parse_input_bad");
  const std::string path = dir + "/bad.csv";
  const std::string text = quaternion_csv(50000, 41234);
  write_file(path, text);
  const auto from_file = run_cli("average --method chordal '" + path + "'");
  EXPECT_EQ(from_file.exit_code, 2);
  EXPECT_NE(from_file.err.find(path + ":41234: column 3 'x' is not a number"), std::string::npos) << from_file.err;
  const auto from_stdin = run_cli("average --method chordal -", text);
  EXPECT_EQ(from_stdin.exit_code, 2);
  EXPECT_NE(from_stdin.err.find("<stdin>:41234: column 3 'x' is not a number"), std::string::npos) << from_stdin.err;
}

}  // namespace
