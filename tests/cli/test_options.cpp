// Option parsing of every subcommand: "--" ends the options, echoed values
// are quoted safely, numeric options reject NaN, Inf, out-of-range and
// wrapping values with the valid range in the message, boundary values are
// accepted, and the robust-mean warnings name the loss that was used.
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli_runner.h"

using rotkit_test::read_file;
using rotkit_test::run_cli;
using rotkit_test::scratch_dir;
using rotkit_test::write_file;
using rotkit_test::quoted;

namespace {

const char* kQuats = "1,0,0,0\n0.8,0.6,0,0\n0.8,0,0.6,0\n";
const char* kPoints = "1 0 0 1 0 0\n0 1 0 0 1 0\n0 0 1 0 0 1\n1 1 0 1 1 0\n";


TEST(CliOptions, DoubleDashEndsTheOptions) {
  const std::string dir = scratch_dir("opt_dashdash");
  const std::string in_dir = "cd " + quoted(dir) + " && '" + ROTKIT_CLI_PATH + "' ";
  // Files whose names look like options, read by their relative names.
  for (const std::string name : {"-x", "--foo", "--help", "-o", "-"}) {
    if (name != "-") write_file(dir + "/" + name, "1,0,0,0\n");
    const std::string err = dir + "/err.txt";
    const std::string cmd = in_dir + "convert --from quat --to matrix -- " + quoted(name) + " < /dev/null > " +
                            quoted(dir + "/out.txt") + " 2> " + quoted(err);
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << name << ": " << read_file(err);
    // "-" after "--" is still standard input (empty here).
    EXPECT_EQ(read_file(dir + "/out.txt"), name == "-" ? "" : "1,0,0,0,1,0,0,0,1\n") << name;
  }
  // Without "--" they are options: unknown ones are exit 2 and say how to read such a file.
  const auto unknown = run_cli("average -x");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("unknown option '-x'"), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find("--"), std::string::npos) << unknown.err;
  // "--help" after "--" is a file, not the option.
  const auto help_file = run_cli("average -- " + quoted(dir + "/--help"));
  EXPECT_EQ(help_file.exit_code, 0) << help_file.err;
  EXPECT_NE(help_file.out.find("\"quaternion\""), std::string::npos) << "--help after -- was taken as the option";
  // Options after "--" are positionals too: here one too many.
  const auto extra = run_cli("average -- " + quoted(dir + "/-x") + " --method");
  EXPECT_EQ(extra.exit_code, 2);
  EXPECT_NE(extra.err.find("too many arguments: '--method'"), std::string::npos) << extra.err;
  // "--" alone, then standard input.
  const auto stdin_run = run_cli("average --method chordal --", kQuats);
  EXPECT_EQ(stdin_run.exit_code, 0) << stdin_run.err;
  // generate's KIND after "--".
  const auto gen = run_cli("generate --n 2 -o " + quoted(dir + "/g") + " -- orientations");
  EXPECT_EQ(gen.exit_code, 0) << gen.err;
}

TEST(CliOptions, EchoedValuesAreQuotedAndEscaped) {
  // An escape sequence and a newline in an option value (printf: /bin/sh has no $'...').
  const auto method = run_cli("average --method \"$(printf 'evil\\033[2J\\nline')\"", kQuats);
  EXPECT_EQ(method.exit_code, 2);
  EXPECT_EQ(method.err.find('\033'), std::string::npos) << "raw ESC reached the terminal";
  EXPECT_NE(method.err.find("'evil\\x1B[2J\\nline'"), std::string::npos) << method.err;
  EXPECT_EQ(method.err.find('\n'), method.err.size() - 1) << "one line: " << method.err;

  const auto option = run_cli("fit \"$(printf -- '--\\033]0;title\\007')\"", kPoints);
  EXPECT_EQ(option.exit_code, 2);
  EXPECT_EQ(option.err.find('\033'), std::string::npos);
  EXPECT_NE(option.err.find("unknown option '--\\x1B]0;title\\x07'"), std::string::npos) << option.err;

  // A quote inside the value is escaped, and so is every non-ASCII byte.
  const auto quote = run_cli("interpolate --steps 3 --method \"$(printf \"it's-\\303\\251\")\"", kQuats);
  EXPECT_EQ(quote.exit_code, 2);
  EXPECT_NE(quote.err.find("'it\\'s-\\xC3\\xA9'"), std::string::npos) << quote.err;
  // Invalid UTF-8 (a lone continuation byte, an overlong '/') is escaped.
  const auto bad_utf8 = run_cli("generate \"$(printf 'x\\200y\\300\\257')\" -o " + quoted(scratch_dir("opt_utf8") + "/g"));
  EXPECT_EQ(bad_utf8.exit_code, 2);
  EXPECT_NE(bad_utf8.err.find("'x\\x80y\\xC0\\xAF'"), std::string::npos) << bad_utf8.err;
  // A huge value is cut.
  const auto huge = run_cli("average --method " + std::string(5000, 'a'), kQuats);
  EXPECT_EQ(huge.exit_code, 2);
  EXPECT_LT(huge.err.size(), 600u);
  EXPECT_NE(huge.err.find("'... (5000 bytes)"), std::string::npos) << huge.err;
  // Unknown subcommands too.
  const auto sub = run_cli("\"$(printf 'nope\\033[31m')\"");
  EXPECT_EQ(sub.exit_code, 2);
  EXPECT_EQ(sub.err.find('\033'), std::string::npos) << sub.err;
  EXPECT_NE(sub.err.find("'nope\\x1B[31m'"), std::string::npos) << sub.err;
}

struct BadValue {
  std::string command;  // with the bad option
  std::string option;
  std::string range;    // the interval the message states
  std::string input;
};

TEST(CliOptions, NumericOptionsRejectNanInfAndOutOfRange) {
  const std::string dir = scratch_dir("opt_numeric");
  // A folder that does not exist: the range check comes first, and a build
  // without it fails at once on the folder instead of generating 1e8 rows.
  const std::string out = " -o " + quoted(dir + "/missing/g");
  const std::vector<BadValue> cases = {
      {"generate orientations --noise-deg 1e300" + out, "--noise-deg", "[0, 180]", ""},
      {"generate orientations --noise-deg nan" + out, "--noise-deg", "[0, 180]", ""},
      {"generate orientations --noise-deg -1" + out, "--noise-deg", "[0, 180]", ""},
      {"generate graph --noise-deg inf" + out, "--noise-deg", "[0, 180]", ""},
      {"generate orientations --n -5" + out, "--n", "[1, 1000000000]", ""},
      {"generate orientations --n 0" + out, "--n", "[1, 1000000000]", ""},
      {"generate orientations --n 1e30" + out, "--n", "[1, 1000000000]", ""},
      {"generate orientations --n 18446744073709551617" + out, "--n", "[1, 1000000000]", ""},
      {"generate points --n 100000000" + out, "--n", "[1, 10000000]", ""},
      {"generate graph --n 1" + out, "--n", "[2, 1000000]", ""},
      {"generate graph --n 3037000500" + out, "--n", "[2, 1000000]", ""},  // n (n - 1) overflows int64
      {"generate graph --n 4 --edges 7" + out, "--edges", "[3, 6]", ""},
      {"generate graph --n 4 --edges 2" + out, "--edges", "[3, 6]", ""},
      {"generate orientations --outliers 1.5" + out, "--outliers", "[0, 1]", ""},
      {"generate orientations --outliers nan" + out, "--outliers", "[0, 1]", ""},
      {"generate orientations --seed -1" + out, "--seed", "[0, 9223372036854775807]", ""},
      {"generate orientations --seed 9223372036854775808" + out, "--seed", "[0, 9223372036854775807]", ""},
      {"generate points --point-noise 1e300" + out, "--point-noise", "[0, 1e+06]", ""},
      {"generate vectors --sigmas-deg 1,inf" + out, "--sigmas-deg", "[0, 180]", ""},
      {"generate vectors --sigmas-deg 1,nan" + out, "--sigmas-deg", "[0, 180]", ""},
      {"generate vectors --sigmas-deg 1,200" + out, "--sigmas-deg", "[0, 180]", ""},
      {"interpolate --steps 0", "--steps", "[1, 1000000000]", kQuats},
      {"interpolate --steps -3", "--steps", "[1, 1000000000]", kQuats},
      {"interpolate --steps 9223372036854775808", "--steps", "[1, 1000000000]", kQuats},
      {"interpolate --steps 3 --tolerance -1", "--tolerance", "[0, 0.1]", kQuats},
      {"interpolate --steps 3 --tolerance nan", "--tolerance", "[0, 0.1]", kQuats},
      {"convert --from quat --to quat --tolerance -1", "--tolerance", "[0, 0.1]", kQuats},
      {"convert --from quat --to quat --tolerance 10", "--tolerance", "[0, 0.1]", kQuats},
      {"convert --from quat --to quat --tolerance inf", "--tolerance", "[0, 0.1]", kQuats},
      {"average --method huber --scale 0", "--scale", "(0, 180]", kQuats},
      {"average --method huber --scale nan", "--scale", "(0, 180]", kQuats},
      {"average --method tls --scale 1e300", "--scale", "(0, 180]", kQuats},
      {"average --max-iterations -1", "--max-iterations", "[0, 1000000000]", kQuats},
      {"average --max-iterations 4294967296", "--max-iterations", "[0, 1000000000]", kQuats},
      {"fit --method ransac --threshold 0", "--threshold", "(0, inf)", kPoints},
      {"fit --method ransac --threshold inf", "--threshold", "(0, inf)", kPoints},
      {"fit --method ransac --threshold -1", "--threshold", "(0, inf)", kPoints},
      {"still-segments --robust-scale 0 x", "--robust-scale", "(0, 180]", ""},
      {"still-segments --gyro-threshold 0 x", "--gyro-threshold", "(0, inf)", ""},
      {"still-segments --min-duration -1 x", "--min-duration", "[0, inf)", ""},
      {"still-segments --min-duration inf x", "--min-duration", "[0, inf)", ""},
      {"still-segments --calibration-segment -1 x", "--calibration-segment", "[0, 9223372036854775807]", ""},
      // (small otherwise: a build that wraps 2^32 + 1 to 1 trial finishes soon)
      {"bench accuracy --json --trials 4294967297 --quick --max-n 10 --tasks wahba --no-scipy --no-real-data "
       "--no-plots --no-progress",
       "--trials", "[1, 1000000]", ""},
      {"bench accuracy --json --max-n 0", "--max-n", "[1, 9223372036854775807]", ""},
  };
  for (const auto& c : cases) {
    const auto r = run_cli(c.command, c.input);
    EXPECT_EQ(r.exit_code, 2) << c.command << ": " << r.err;
    EXPECT_NE(r.err.find(c.option), std::string::npos) << c.command << ": " << r.err;
    EXPECT_NE(r.err.find(c.range), std::string::npos) << c.command << " should state " << c.range << ": " << r.err;
  }
  EXPECT_EQ(read_file(dir + "/missing/g"), "") << "nothing is written on a usage error";
}

TEST(CliOptions, BoundaryValuesAreAccepted) {
  const std::string dir = scratch_dir("opt_boundary");
  const std::string out = " -o " + quoted(dir + "/g");
  for (const std::string& command :
       {"generate orientations --n 3 --noise-deg 180" + out, "generate orientations --n 3 --noise-deg 0" + out,
        "generate orientations --n 3 --outliers 1" + out, "generate orientations --n 1 --outliers 0" + out,
        "generate graph --n 4 --edges 6" + out, "generate graph --n 4 --edges 3" + out,
        "generate graph --n 2" + out, "generate graph --n 3" + out,
        "generate vectors --n 3 --sigmas-deg 0,180" + out,
        "generate orientations --n 2 --seed 9223372036854775807" + out}) {
    const auto r = run_cli(command);
    EXPECT_EQ(r.exit_code, 0) << command << ": " << r.err;
  }
  for (const std::string& command :
       {std::string("average --method huber --scale 180"), std::string("average --max-iterations 0"),
        std::string("convert --from quat --to quat --tolerance 0.1"),
        std::string("convert --from quat --to quat --tolerance 0"), std::string("interpolate --steps 1"),
        std::string("interpolate --steps 2 --tolerance 0.1")}) {
    const auto r = run_cli(command, kQuats);
    EXPECT_EQ(r.exit_code, 0) << command << ": " << r.err;
  }
  // A generated graph with the default edge count: 2N capped at all pairs.
  const auto g = run_cli("generate graph --n 3" + out);
  ASSERT_EQ(g.exit_code, 0) << g.err;
  std::size_t edges = 0;
  const std::string text = read_file(dir + "/g");
  for (std::size_t p = text.find("\nEDGE_SE3:QUAT"); p != std::string::npos; p = text.find("\nEDGE_SE3:QUAT", p + 1)) {
    ++edges;  // data lines (the '#' header names the format too)
  }
  EXPECT_EQ(edges, 3u);
}

TEST(CliOptions, InterpolateRejectsNonFiniteTimesAndHandlesHugeOnes) {
  const auto nan_time = run_cli("interpolate --steps 3", "nan,1,0,0,0\n1,1,0,0,0\n");
  EXPECT_EQ(nan_time.exit_code, 2);
  EXPECT_NE(nan_time.err.find("<stdin>:1:"), std::string::npos) << nan_time.err;
  const auto inf_time = run_cli("interpolate --steps 3", "0,1,0,0,0\ninf,1,0,0,0\n");
  EXPECT_EQ(inf_time.exit_code, 2);
  EXPECT_NE(inf_time.err.find("<stdin>:2:"), std::string::npos) << inf_time.err;
  // Times of opposite sign near DBL_MAX: t1 - t0 overflows, the samples must not.
  // Half way between the identity and a rotation by pi/2 about z, at t = 0.
  const auto r = run_cli("interpolate --steps 3 --method slerp",
                         "-1.5e308,1,0,0,0\n1.5e308,0.70710678118654752,0,0,0.70710678118654752\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = rotkit_test::parse_csv(r.out);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][0], 0.0);
  EXPECT_NEAR(rows[1][1], 0.92387953251128674, 1e-15);  // cos(pi/8)
  EXPECT_NEAR(rows[1][4], 0.38268343236508978, 1e-15);  // sin(pi/8)
  EXPECT_EQ(rows[2][0], 1.5e308);
}

TEST(CliOptions, FlatRobustCostNamesTheLossUsed) {
  // Readings 90 degrees apart, a scale so small that every weight is zero.
  for (const std::string loss : {"cauchy", "tls", "geman-mcclure"}) {
    const auto r = run_cli("average --method " + loss + " --scale 1e-300",
                           "1,0,0,0\n0.70710678118654752,0.70710678118654752,0,0\n");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto reason = r.out.find("\"uniqueness_reason\"");
    ASSERT_NE(reason, std::string::npos) << r.out;
    const std::string text = r.out.substr(reason, r.out.find('"', reason + 22) - reason);
    EXPECT_NE(text.find(loss + " loss"), std::string::npos) << text;
    if (loss != "tls") {
      EXPECT_EQ(text.find("tls"), std::string::npos) << text;
    }
  }
}

}  // namespace
