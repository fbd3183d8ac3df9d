// cli/cli_common.cpp on its own: cli_quote against hand-written expectations,
// OutputSet's all-or-nothing commit and
// its rollback when a rename fails, AtomicOutput's cleanup, the numeric
// option ranges.
#include <dirent.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <limits>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_runner.h"
#include "cli_common.h"

namespace {

using rotkit::cli::AtomicOutput;
using rotkit::cli::cli_printable;
using rotkit::cli::cli_quote;
using rotkit::cli::OutputError;
using rotkit::cli::OutputSet;

std::string scratch(const std::string& name) { return rotkit_test::scratch_dir("unit_" + name); }

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::set<std::string> entries(const std::string& dir) { return rotkit_test::directory_entries(dir); }

TEST(CliQuote, EscapesWhatATerminalWouldObey) {
  EXPECT_EQ(cli_quote("plain"), "'plain'");
  EXPECT_EQ(cli_quote(""), "''");
  EXPECT_EQ(cli_quote("it's"), "'it\\'s'");
  EXPECT_EQ(cli_quote("a\\b"), "'a\\\\b'");
  EXPECT_EQ(cli_quote("a\nb\tc\rd"), "'a\\nb\\tc\\rd'");
  EXPECT_EQ(cli_quote("\x1b[2J"), "'\\x1B[2J'");
  EXPECT_EQ(cli_quote(std::string("nul\0x", 5)), "'nul\\x00x'");
  EXPECT_EQ(cli_quote("\x7f"), "'\\x7F'");
  EXPECT_EQ(cli_printable("it's\n"), "it's\\n");  // no quotes, so none to escape
}

TEST(CliQuote, EscapesEveryNonAsciiByte) {
  // Even valid UTF-8: U+202E (right-to-left override) would reorder the line,
  // "\xc2\x9b" is the C1 control CSI.
  EXPECT_EQ(cli_quote("\xc3\xa9"), "'\\xC3\\xA9'");
  EXPECT_EQ(cli_quote("a\xe2\x80\xae" "b"), "'a\\xE2\\x80\\xAEb'");
  EXPECT_EQ(cli_quote("\xc2\x9b"), "'\\xC2\\x9B'");
  EXPECT_EQ(cli_quote("\x80\xff"), "'\\x80\\xFF'");
  // A byte-order mark shows as such.
  EXPECT_EQ(cli_quote("\xef\xbb\xbf" "x"), "'\\xEF\\xBB\\xBFx'");
}

TEST(CliQuote, LongValuesAreCut) {
  EXPECT_EQ(cli_quote(std::string(10000, 'x')), "'" + std::string(200, 'x') + "'... (10000 bytes)");
  EXPECT_EQ(cli_quote(std::string(200, 'y')), "'" + std::string(200, 'y') + "'");
}

TEST(CliOutputSet, CommitsEveryFileOrNone) {
  const std::string dir = scratch("set_ok");
  write(dir + "/a", "old a");
  {
    OutputSet set;
    set.add(dir + "/a").stream() << "new a";
    set.add(dir + "/b").stream() << "new b";
    // Before commit only temporary files are new, the targets are untouched.
    EXPECT_EQ(read(dir + "/a"), "old a");
    EXPECT_EQ(entries(dir).size(), 3u);
    set.commit();
  }
  EXPECT_EQ(read(dir + "/a"), "new a");
  EXPECT_EQ(read(dir + "/b"), "new b");
  EXPECT_EQ(entries(dir), (std::set<std::string>{"a", "b"}));

  // Destroyed without commit: nothing changes, no temporary file stays.
  {
    OutputSet set;
    set.add(dir + "/a").stream() << "newer a";
    set.add(dir + "/c").stream() << "c";
  }
  EXPECT_EQ(read(dir + "/a"), "new a");
  EXPECT_EQ(entries(dir), (std::set<std::string>{"a", "b"}));
}

TEST(CliOutputSet, FailedRenameRollsBackTheEarlierOnes) {
  const std::string dir = scratch("set_rollback");
  ::mkdir((dir + "/sub").c_str(), 0755);
  write(dir + "/a", "old a");
  try {
    OutputSet set;
    set.add(dir + "/a").stream() << "new a";      // replaces a file: put back from its hard link
    set.add(dir + "/fresh").stream() << "fresh";  // a new file: removed again
    set.add(dir + "/sub/c").stream() << "c";
    // The last target turns into a non-empty directory after it was opened:
    // its rename fails (EISDIR) after the first two succeeded.
    ::mkdir((dir + "/sub/c").c_str(), 0755);
    write(dir + "/sub/c/inside", "x");
    set.commit();
    ADD_FAILURE() << "commit should have failed";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("sub/c: cannot write: "), std::string::npos) << e.what();
  }
  EXPECT_EQ(read(dir + "/a"), "old a");
  EXPECT_EQ(entries(dir), (std::set<std::string>{"a", "sub"}));
  EXPECT_EQ(entries(dir + "/sub"), (std::set<std::string>{"c"}));
}

TEST(CliOutputSet, WriteErrorRenamesNothing) {
  const std::string dir = scratch("set_write_error");
  write(dir + "/a", "old a");
  if (::mknod((dir + "/full").c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0) GTEST_SKIP() << "mknod needs root";
  OutputSet set;
  set.add(dir + "/a").stream() << "new a";
  set.add(dir + "/full").stream() << "no space";
  EXPECT_THROW(set.commit(), OutputError);
  EXPECT_EQ(read(dir + "/a"), "old a");
}

TEST(CliAtomicOutput, TemporaryFileIsInTheTargetsFolderAndGoneAfterwards) {
  const std::string dir = scratch("atomic_temp");
  {
    AtomicOutput out(dir + "/x.json");
    out.stream() << "{}";
    ASSERT_FALSE(out.temp_path().empty());
    EXPECT_EQ(out.temp_path().rfind(dir + "/", 0), 0u) << out.temp_path();
    struct stat st {};
    EXPECT_EQ(::stat(out.temp_path().c_str(), &st), 0);
  }
  EXPECT_TRUE(entries(dir).empty());
}

}  // namespace

// ---- option suggestions and number text (issue 17) ------------------------------

namespace {

TEST(CliSuggestion, EditDistanceIsLevenshteins) {
  using rotkit::cli::edit_distance;
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);  // the textbook case: k->s, e->i, +g
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(edit_distance("abc", ""), 3u);
  EXPECT_EQ(edit_distance("--method", "--method"), 0u);
  EXPECT_EQ(edit_distance("--metod", "--method"), 1u);
  EXPECT_EQ(edit_distance("--mehtod", "--method"), 2u);  // a swap is two edits
}

TEST(CliSuggestion, OnlyAnUnambiguousNearNameIsSuggested) {
  using rotkit::cli::closest_name;
  const std::vector<std::string> names = {"--method", "--scale", "--format", "--order", "--tolerance", "-o"};
  EXPECT_EQ(closest_name("--metod", names), "--method");
  EXPECT_EQ(closest_name("--tolerence", names), "--tolerance");
  EXPECT_EQ(closest_name("--tol", names), "--tolerance");  // a prefix of one name
  EXPECT_EQ(closest_name("--xyzzy", names), "");          // nothing near
  EXPECT_EQ(closest_name("--o", {"--on", "--of"}), "");   // two as near: no guess
}

TEST(CliNumbers, FormatDoubleIsTheShortestRoundTrip) {
  using rotkit::cli::format_double;
  EXPECT_EQ(format_double(0.1), "0.1");
  EXPECT_EQ(format_double(-0.0), "0");
  EXPECT_EQ(format_double(1305031098.6758), "1305031098.6758");
  EXPECT_EQ(format_double(1e-6), "1e-06");
  EXPECT_EQ(format_double(std::nan("")), "nan");
  EXPECT_EQ(rotkit::cli::json_number(-std::numeric_limits<double>::infinity()), "null");
  for (double v : {1.0 / 3.0, 2.0 / 3.0, 1e300, 5e-324, -123.456}) {
    EXPECT_EQ(std::strtod(format_double(v).c_str(), nullptr), v) << format_double(v);
  }
}

}  // namespace
