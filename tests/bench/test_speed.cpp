// `rotkit bench speed`'s report section from the programs' output: Google
// Benchmark JSON turned into rotkit-beside-peer tables (medians and spreads
// recomputed from the repetitions, peer / rotkit), the timing statement of
// each program carried over or its absence said.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "rotkit/bench/speed.h"
#include "scratch.h"

namespace rotkit {
namespace bench {
namespace {

// One repetition as Google Benchmark writes it (one key per line).
std::string repetition(const std::string& name, int index, double items_per_second) {
  return "    {\n      \"name\": \"" + name + "\",\n      \"run_name\": \"" + name +
         "\",\n      \"run_type\": \"iteration\",\n      \"repetitions\": 3,\n      \"repetition_index\": " +
         std::to_string(index) + ",\n      \"cpu_time\": 1.0e+03,\n      \"time_unit\": \"ns\",\n" +
         "      \"items_per_second\": " + std::to_string(items_per_second) + "\n    }";
}

std::string gb_json(const std::string& context_extra) {
  std::string j = "{\n  \"context\": {\n    \"date\": \"x\",\n    \"caches\": [\n      {\"type\": \"Data\", "
                  "\"size\": 32768}\n    ]" + context_extra + "\n  },\n  \"benchmarks\": [\n";
  // rotkit/compose: 1, 2, 3 ns per item (median 2); eigen/compose: 4, 3.9, 4.5 ns (median 4).
  j += repetition("rotkit/compose", 0, 1e9) + ",\n" + repetition("rotkit/compose", 1, 5e8) + ",\n" +
       repetition("rotkit/compose", 2, 1e9 / 3.0) + ",\n";
  j += repetition("eigen/compose", 0, 2.5e8) + ",\n" + repetition("eigen/compose", 1, 1e9 / 3.9) + ",\n" +
       repetition("eigen/compose", 2, 1e9 / 4.5) + ",\n";
  // An aggregate (must not enter the samples) and a benchmark without a peer.
  j += "    {\n      \"name\": \"eigen/compose_median\",\n      \"run_name\": \"eigen/compose\",\n"
       "      \"run_type\": \"aggregate\",\n      \"aggregate_name\": \"median\",\n      \"cpu_time\": 9.0e+09,\n"
       "      \"time_unit\": \"ns\",\n      \"items_per_second\": 1.0\n    },\n";
  j += "    {\n      \"name\": \"rotkit/lonely\",\n      \"run_name\": \"rotkit/lonely\",\n"
       "      \"run_type\": \"iteration\",\n      \"cpu_time\": 2.5e+00,\n      \"time_unit\": \"us\"\n    }\n";
  return j + "  ]\n}\n";
}

TEST(BenchSpeed, GoogleBenchmarkJsonBecomesAPeerTableWithTheMedianRatio) {
  SpeedRun run;
  run.program = "rotkit_bench_fake";
  run.json = gb_json(",\n    \"rotkit_timing\": \"warm (nothing allocates)\"");
  run.console = "RAW CONSOLE DUMP";
  const std::string md = speed_markdown({run}, "machine", "/dir");
  EXPECT_NE(md.find("Timing: warm (nothing allocates)"), std::string::npos) << md;
  // Medians 2 ns and 4 ns, spreads from the repetitions, ratio 4 / 2.
  EXPECT_NE(md.find("| compose | 2.00 ns [1.00 ns .. 3.00 ns] | eigen | 4.00 ns [3.90 ns .. 4.50 ns] | 2.00 |"),
            std::string::npos)
      << md;
  // No peer: listed apart, per iteration (no item count), in its unit.
  EXPECT_NE(md.find("| rotkit/lonely | 2500 ns per iteration |"), std::string::npos) << md;
  // The table replaces the raw console.
  EXPECT_EQ(md.find("RAW CONSOLE DUMP"), std::string::npos) << md;
}

TEST(BenchSpeed, MissingTimingStatementsAreSaid) {
  SpeedRun google;
  google.program = "rotkit_bench_a";
  google.json = gb_json("");
  SpeedRun silent;
  silent.program = "rotkit_bench_b";
  silent.console = "method ns\nrotkit 1.0\n";
  SpeedRun stated;
  stated.program = "rotkit_bench_c";
  stated.console = "method state ns\nrotkit warm 1.0\n";
  const std::string md = speed_markdown({google, silent, stated}, "machine", "/dir");
  EXPECT_NE(md.find("Timing: not stated by the program"), std::string::npos) << md;
  const std::size_t b = md.find("### rotkit_bench_b"), c = md.find("### rotkit_bench_c");
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(c, std::string::npos);
  const std::string flag = "does not say whether its figures are warm or cold";
  EXPECT_NE(md.substr(b, c - b).find(flag), std::string::npos) << md;
  EXPECT_EQ(md.substr(c).find(flag), std::string::npos) << md;
  // Plain programs keep their own tables, as printed.
  EXPECT_NE(md.find("rotkit warm 1.0"), std::string::npos) << md;
}

// A Google Benchmark program without peers has no empty pair table; one that
// wrote no JSON gets no pasted console (Google Benchmark's own table), only a
// note naming the file that keeps it.
TEST(BenchSpeed, NoEmptyTablesAndNoRawGoogleBenchmarkConsole) {
  SpeedRun alone;
  alone.program = "rotkit_bench_alone";
  alone.google_benchmark = true;
  alone.json = "{\n  \"benchmarks\": [\n    {\n      \"name\": \"angles/kernel/1000\",\n      \"run_name\": "
               "\"angles/kernel/1000\",\n      \"run_type\": \"iteration\",\n      \"cpu_time\": 3.5e+00,\n"
               "      \"time_unit\": \"ns\"\n    }\n  ]\n}\n";
  SpeedRun broken;
  broken.program = "rotkit_bench_broken";
  broken.google_benchmark = true;
  broken.exit_code = 1;
  broken.console = "Benchmark   Time   CPU   Iterations\n-----\nrotkit/x  1 ns  1 ns  100\n";
  const std::string md = speed_markdown({alone, broken}, "machine", "/dir");
  EXPECT_EQ(md.find("| operation | rotkit | peer |"), std::string::npos) << md;
  EXPECT_NE(md.find("| angles/kernel/1000 | 3.50 ns per iteration |"), std::string::npos) << md;
  EXPECT_EQ(md.find("Iterations"), std::string::npos) << md;
  EXPECT_NE(md.find("`speed_rotkit_bench_broken.txt`"), std::string::npos) << md;
  EXPECT_NE(md.find("(exited with status 1)"), std::string::npos) << md;
}

}  // namespace
}  // namespace bench
}  // namespace rotkit

TEST(BenchSpeed, FindsTheSpeedProgramsOnly) {
  // Executables named rotkit_bench_*, but not the accuracy library nor the
  // registration benchmark (`rotkit bench registration`, its own report), nor
  // files that are not executable or have an extension.
  const std::string dir = rotkit_test::scratch_path("speed_find");
  ASSERT_EQ(std::system(("rm -rf '" + dir + "' && mkdir -p '" + dir + "'").c_str()), 0);
  for (const char* name : {"rotkit_bench_core", "rotkit_bench_registration", "rotkit_bench_accuracy",
                           "rotkit_bench_core.json", "other_program"}) {
    std::ofstream(dir + "/" + name) << "#!/bin/sh\n";
    ::chmod((dir + "/" + name).c_str(), 0755);
  }
  std::ofstream(dir + "/rotkit_bench_not_executable") << "x";
  const std::vector<std::string> found = rotkit::bench::find_speed_programs(dir);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0], dir + "/rotkit_bench_core");
  std::system(("rm -rf '" + dir + "'").c_str());
}
