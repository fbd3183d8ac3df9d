// `rotkit bench` end to end on tiny configurations: the JSON records carry
// the required fields, a complete run writes the report, an interrupted run
// leaves none, bad usage exits 2.
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <dirent.h>
#include <fcntl.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cli/cli_runner.h"

#ifdef ROTKIT_CLI_PATH
namespace {

using rotkit_test::run_cli;
using rotkit_test::scratch_dir;

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

std::set<std::string> entries(const std::string& dir) { return rotkit_test::directory_entries(dir); }

// Starts `rotkit ARGS...` in a child with its output sent to /dev/null (the
// tests below interrupt it); returns the child's pid.
pid_t start_quiet(std::vector<std::string> args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 1);
    ::dup2(devnull, 2);
    std::vector<char*> argv{const_cast<char*>(ROTKIT_CLI_PATH)};
    for (auto& a : args) argv.push_back(&a[0]);
    argv.push_back(nullptr);
    ::execv(ROTKIT_CLI_PATH, argv.data());
    ::_exit(127);
  }
  return pid;
}

// "" when the folder is empty, else what was left in it (for a failure message).
std::string left_behind(const std::string& dir) {
  const auto names = entries(dir);
  return names.empty() ? "" : "left behind: " + *names.begin();
}

const char* kTiny = "--quick --trials 2 --max-n 100 --no-scipy --no-real-data --no-plots --no-progress";

TEST(BenchCli, QuickJsonRecordsHaveTheRequiredFields) {
  const auto r = run_cli(std::string("bench accuracy --json ") + kTiny);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(r.out.front(), '[');
  std::istringstream lines(r.out);
  std::string line;
  int records = 0, bounded = 0;
  std::set<std::string> tasks;
  const std::vector<std::string> keys = {"task", "method", "noise", "sigma_deg", "n", "outlier_fraction", "trials",
                                         "rms_error_deg", "limit_deg", "ratio", "seconds_per_solve"};
  while (std::getline(lines, line)) {
    if (line.find('{') == std::string::npos) continue;
    ++records;
    for (const auto& k : keys) EXPECT_NE(line.find("\"" + k + "\": "), std::string::npos) << k << " in " << line;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(line, m, std::regex("\"task\": \"(\\w+)\"")));
    tasks.insert(m[1]);
    ASSERT_TRUE(std::regex_search(line, m, std::regex("\"rms_error_deg\": ([-+0-9.eE]+)"))) << line;
    EXPECT_GE(std::stod(m[1]), 0.0);
    if (line.find("\"noise\": \"bounded\"") != std::string::npos) {
      ++bounded;
      EXPECT_NE(line.find("\"limit_deg\": null"), std::string::npos) << line;
      EXPECT_NE(line.find("\"ratio\": null"), std::string::npos) << line;
    }
    if (line.find("\"task\": \"average\"") != std::string::npos &&
        line.find("\"noise\": \"gaussian\"") != std::string::npos) {
      EXPECT_EQ(line.find("\"limit_deg\": null"), std::string::npos) << line;
    }
  }
  EXPECT_GT(records, 50);
  EXPECT_GT(bounded, 0);
  EXPECT_EQ(tasks, (std::set<std::string>{"average", "fit", "wahba"}));
}

// Every peer sees every trial of the cells it runs in (scipy's mean had 20
// trials against rotkit's 300, so the same estimator showed another error);
// the means carry a rotation-only time, the fits none.
TEST(BenchCli, PeersSeeEveryTrialAndMeansHaveARotationOnlyTime) {
  const auto r = run_cli("bench accuracy --json --quick --trials 3 --max-n 10 --tasks average,fit --no-real-data "
                         "--no-plots --no-progress");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  int scipy = 0, means = 0, fits = 0;
  const std::regex trials("\"trials\": ([0-9]+), \"failures\": ([0-9]+)");
  while (std::getline(lines, line)) {
    if (line.find("\"task\": ") == std::string::npos) continue;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(line, m, trials)) << line;
    EXPECT_EQ(std::stoi(m[1]) + std::stoi(m[2]), 3) << line;
    if (line.find("\"method\": \"scipy-") != std::string::npos) ++scipy;
    const bool rotation_only_time = line.find("\"seconds_rotation_only\": null") == std::string::npos;
    if (line.find("\"task\": \"average\"") != std::string::npos && line.find("\"peer\": false") != std::string::npos) {
      ++means;
      EXPECT_TRUE(rotation_only_time) << line;
    }
    if (line.find("\"task\": \"fit\"") != std::string::npos) {
      ++fits;
      EXPECT_FALSE(rotation_only_time) << line;
    }
  }
  EXPECT_GT(means, 0);
  EXPECT_GT(fits, 0);
  if (scipy == 0) {
    EXPECT_NE(r.err.find("scipy peer"), std::string::npos) << "no scipy record and no reason: " << r.err;
    GTEST_SKIP() << "scipy peer did not run: " << r.err;
  }
}

TEST(BenchCli, CompleteRunWritesTheReportAndNoStagingDirectory) {
  const std::string dir = scratch_dir("bench_complete");
  const auto r = run_cli(std::string("bench accuracy --tasks wahba --out '") + dir + "' " + kTiny);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"report.md", "accuracy.md", "real_data.md", "results.json", "results.csv"}) {
    EXPECT_TRUE(exists(dir + "/" + f)) << f;
  }
  for (const auto& e : entries(dir)) EXPECT_EQ(e.find(".staging"), std::string::npos) << e;
  const std::string report = rotkit_test::read_file(dir + "/report.md");
  EXPECT_NE(report.find("## Accuracy"), std::string::npos);
  EXPECT_NE(report.find("logical CPUs"), std::string::npos);  // the machine it ran on
  EXPECT_NE(report.find("q-method"), std::string::npos);
  const std::string csv = rotkit_test::read_file(dir + "/results.csv");
  EXPECT_EQ(csv.rfind("task,sweep,method,", 0), 0u);
}

TEST(BenchCli, InterruptedRunLeavesNoReport) {
  const std::string dir = scratch_dir("bench_interrupt");
  // The full grid: minutes of work, interrupted after a moment.
  const pid_t pid = start_quiet({"bench", "accuracy", "--out", dir, "--no-scipy", "--no-plots", "--no-progress"});
  ASSERT_GE(pid, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_EQ(left_behind(dir), "");
}

TEST(BenchCli, InterruptedRunInANewFolderLeavesNoFolder) {
  const std::string dir = scratch_dir("bench_interrupt_new");
  const std::string out = dir + "/reports/bench";  // neither folder exists yet
  const pid_t pid = start_quiet({"bench", "accuracy", "--out", out, "--no-scipy", "--no-plots", "--no-progress"});
  ASSERT_GE(pid, 0);
  // Wait for the staging directory, then interrupt.
  for (int k = 0; k < 500 && !exists(out); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(exists(out)) << "the run never made its folder";
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_EQ(left_behind(dir), "");
}

TEST(BenchCli, InterruptedScorecardLeavesNoFileAndNoFolder) {
  const std::string dir = scratch_dir("bench_scorecard_interrupt");
  const std::string out = dir + "/scorecard.md", report = dir + "/reports/bench";
  // The full scorecard: about a minute of measuring, interrupted.
  const pid_t pid = start_quiet({"bench", "scorecard", "--out", out, "--report-dir", report});
  ASSERT_GE(pid, 0);
  // Wait for the scorecard's temporary file, then terminate.
  for (int k = 0; k < 500 && entries(dir).empty(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(entries(dir).empty()) << "the run never opened its output";
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
  EXPECT_EQ(left_behind(dir), "");
}

TEST(BenchCli, SpeedWithoutProgramsIsAnErrorBeforeWritingAnything) {
  const std::string dir = scratch_dir("bench_speed_missing");
  const std::string out = dir + "/out";
  const auto missing = run_cli("bench speed --bench-dir '" + dir + "/nonexistent' --out '" + out + "'");
  EXPECT_EQ(missing.exit_code, 2) << missing.err;
  EXPECT_NE(missing.err.find(dir + "/nonexistent: cannot read: " + std::strerror(ENOENT)), std::string::npos)
      << missing.err;
  ::mkdir((dir + "/empty").c_str(), 0755);
  const auto empty = run_cli("bench speed --bench-dir '" + dir + "/empty' --out '" + out + "'");
  EXPECT_EQ(empty.exit_code, 2) << empty.err;
  EXPECT_NE(empty.err.find("no rotkit_bench_* program"), std::string::npos) << empty.err;
  EXPECT_FALSE(exists(out));
  EXPECT_EQ(entries(dir), std::set<std::string>{"empty"});
}

TEST(BenchCli, BenchmarkArgsReachTheProgramAsWordsNotShellCode) {
  const std::string dir = scratch_dir("bench_speed_args");
  ::mkdir((dir + "/bin").c_str(), 0755);
  // A stand-in benchmark: Google Benchmark's flag name marks it as one; it
  // prints each argument it gets in brackets.
  const std::string program = dir + "/bin/rotkit_bench_fake";
  rotkit_test::write_file(program, "#!/bin/sh\n# benchmark_min_time\nfor a in \"$@\"; do echo \"[$a]\"; done\n");
  ASSERT_EQ(::chmod(program.c_str(), 0755), 0);
  const auto r = run_cli("bench speed --bench-dir '" + dir + "/bin' --out '" + dir +
                         "/out' --benchmark-args '--x=1 ;touch " + dir + "/PWNED $(touch " + dir + "/PWNED2)'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(exists(dir + "/PWNED"));
  EXPECT_FALSE(exists(dir + "/PWNED2"));
  // It writes no JSON: its console is kept beside the report, not pasted into it.
  const std::string console = rotkit_test::read_file(dir + "/out/speed_rotkit_bench_fake.txt");
  EXPECT_NE(console.find("[--x=1]"), std::string::npos) << console;
  EXPECT_NE(console.find("[;touch]"), std::string::npos) << console;
  const std::string md = rotkit_test::read_file(dir + "/out/speed.md");
  EXPECT_EQ(md.find("[--x=1]"), std::string::npos) << md;
  EXPECT_NE(md.find("speed_rotkit_bench_fake.txt"), std::string::npos) << md;
}

TEST(BenchCli, UnwritableOutputIsExitTwoWithTheReason) {
  const std::string dir = scratch_dir("bench_unwritable");
  rotkit_test::write_file(dir + "/file", "x");
  const auto card = run_cli("bench scorecard --quick --out '" + dir + "/file/scorecard.md'");
  EXPECT_EQ(card.exit_code, 2) << card.err;
  EXPECT_NE(card.err.find(std::string("cannot write: ") + std::strerror(ENOTDIR)), std::string::npos) << card.err;
  const auto acc = run_cli(std::string("bench accuracy --tasks wahba --out '") + dir + "/file/sub' " + kTiny);
  EXPECT_EQ(acc.exit_code, 2) << acc.err;
  EXPECT_NE(acc.err.find(std::string("cannot write: ") + std::strerror(ENOTDIR)), std::string::npos) << acc.err;
  EXPECT_EQ(entries(dir), std::set<std::string>{"file"});
}

TEST(BenchCli, BadUsageExitsTwo) {
  EXPECT_EQ(run_cli("bench").exit_code, 2);
  EXPECT_EQ(run_cli("bench nonsense").exit_code, 2);
  EXPECT_EQ(run_cli("bench accuracy --tasks average,bogus --json").exit_code, 2);
  EXPECT_EQ(run_cli("bench accuracy --max-n 0 --json").exit_code, 2);
  EXPECT_EQ(run_cli("bench accuracy --help").exit_code, 0);
}

TEST(BenchCli, ScorecardQuickHasEveryRepresentation) {
  const std::string dir = scratch_dir("bench_scorecard");
  const auto r = run_cli("bench scorecard --quick --out '" + dir + "/scorecard.md' --report-dir '" + dir + "/bench'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string md = rotkit_test::read_file(dir + "/scorecard.md");
  for (const char* rep : {"3x3 matrix", "Euler angles", "axis-angle", "unit quaternion", "rotation vector", "Gimbal lock",
                          "SLERP", "NLERP", "Ceres"}) {
    EXPECT_NE(md.find(rep), std::string::npos) << rep;
  }
  EXPECT_TRUE(exists(dir + "/bench/scorecard.json"));
  EXPECT_TRUE(exists(dir + "/bench/report.md"));
}

// Runs `command` with /bin/sh; returns its exit status, stdout and stderr.
rotkit_test::CliResult run_shell(const std::string& dir, const std::string& command) {
  rotkit_test::CliResult r;
  const int status = std::system(("cd '" + dir + "' && " + command + " > out.txt 2> err.txt").c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = rotkit_test::read_file(dir + "/out.txt");
  r.err = rotkit_test::read_file(dir + "/err.txt");
  return r;
}

TEST(BenchCli, RotkitWithoutTheHarnessSaysHowToGetIt) {
  const std::string dir = scratch_dir("bench_no_harness");
  ::mkdir((dir + "/bin").c_str(), 0755);
  ASSERT_EQ(std::system(("cp '" + std::string(ROTKIT_CLI_PATH) + "' '" + dir + "/bin/rotkit'").c_str()), 0);
  for (const char* args : {"bench accuracy --quick", "bench --help", "bench"}) {
    const auto r = run_shell(dir, std::string("env -u ROTKIT_BENCH bin/rotkit ") + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find("rotkit bench: the benchmark harness rotkit-bench is not here"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(dir + "/bin/rotkit-bench"), std::string::npos) << r.err;  // where it looked
    EXPECT_NE(r.err.find("--target rotkit-bench"), std::string::npos) << r.err;     // how to get it
  }
  const auto named = run_shell(dir, "ROTKIT_BENCH='" + dir + "/missing' bin/rotkit bench accuracy");
  EXPECT_EQ(named.exit_code, 2) << named.err;
  EXPECT_NE(named.err.find(dir + "/missing"), std::string::npos) << named.err;
}

TEST(BenchCli, RotkitBenchRunsTheHarnessWithTheSameArgumentsAndExitCode) {
  const std::string dir = scratch_dir("bench_stand_in");
  rotkit_test::write_file(dir + "/stand-in", "#!/bin/sh\nfor a in \"$@\"; do echo \"[$a]\"; done\nexit 7\n");
  ASSERT_EQ(::chmod((dir + "/stand-in").c_str(), 0755), 0);
  const auto r = run_shell(dir, "ROTKIT_BENCH='" + dir + "/stand-in' '" + ROTKIT_CLI_PATH +
                                    "' bench accuracy --out 'a b' ';x'");
  EXPECT_EQ(r.exit_code, 7) << r.err;
  EXPECT_EQ(r.out, "[accuracy]\n[--out]\n[a b]\n[;x]\n");
  // The real harness names itself after the command that started it.
  const auto help = run_cli("bench accuracy --help");
  EXPECT_EQ(help.exit_code, 0) << help.err;
  EXPECT_EQ(help.out.rfind("usage: rotkit bench accuracy ", 0), 0u) << help.out;
  EXPECT_NE(help.out.find("ROTKIT_SOURCE_DIR"), std::string::npos) << help.out;  // where its paths come from
}

// The folders `rotkit bench` made in `dir` for its reports (rotkit-bench-*).
std::vector<std::string> report_folders(const std::string& dir) {
  std::vector<std::string> out;
  for (const std::string& e : entries(dir)) {
    if (e.rfind("rotkit-bench-", 0) == 0) out.push_back(e);
  }
  return out;
}

// Without --out a run writes into a new folder of its own, named on stderr,
// and never over a report already there (a checkout's tracked
// docs/benchmarks); stdout carries the recommendations.
TEST(BenchCli, WithoutOutARunMakesAFreshFolderAndTouchesNothingElse) {
  const std::string dir = scratch_dir("bench_fresh");
  ASSERT_EQ(std::system(("mkdir -p '" + dir + "/docs/benchmarks'").c_str()), 0);
  const std::string tracked = "# the project's report, tracked\n";
  rotkit_test::write_file(dir + "/docs/benchmarks/report.md", tracked);
  const std::string command = std::string("'") + ROTKIT_CLI_PATH + "' bench accuracy --tasks wahba " + kTiny;
  const auto first = run_shell(dir, command);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const auto second = run_shell(dir, command);  // usually within the same second: a -2 folder
  ASSERT_EQ(second.exit_code, 0) << second.err;
  EXPECT_EQ(rotkit_test::read_file(dir + "/docs/benchmarks/report.md"), tracked);
  EXPECT_EQ(entries(dir + "/docs/benchmarks"), std::set<std::string>{"report.md"});
  const std::vector<std::string> folders = report_folders(dir);
  ASSERT_EQ(folders.size(), 2u) << left_behind(dir);
  for (const std::string& f : folders) {
    EXPECT_TRUE(std::regex_match(f, std::regex("rotkit-bench-[0-9]{8}-[0-9]{6}(-[0-9]+)?"))) << f;
    for (const char* name : {"report.md", "summary.md", "accuracy.md", "results.json"}) {
      EXPECT_TRUE(exists(dir + "/" + f + "/" + name)) << f << "/" << name;
    }
  }
  // The folder is named; the answer is on stdout, as in the report's summary.
  EXPECT_NE(first.err.find("rotkit-bench-"), std::string::npos) << first.err;
  EXPECT_NE(first.out.find("Recommendations measured in this run (--quick"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("wahba, gaussian noise, no outliers"), std::string::npos) << first.out;
  const std::string report = rotkit_test::read_file(dir + "/" + folders[0] + "/report.md");
  const std::size_t summary = report.find("## Summary"), accuracy = report.find("## Accuracy");
  ASSERT_NE(summary, std::string::npos) << report;
  EXPECT_LT(summary, accuracy);
  EXPECT_NE(report.find("| wahba | gaussian noise, no outliers"), std::string::npos) << report;
}

// Without the shared data the run says what it measured instead and what it
// skipped, on stdout and in the report, rather than passing the excerpt off
// as the full trial.
TEST(BenchCli, MissingSharedDataIsSaidNotHidden) {
  const std::string dir = scratch_dir("bench_no_shared");
  const auto r = run_shell(dir, std::string("ROTKIT_SOURCE_DIR='") + ROTKIT_SOURCE_DIR +
                                    "' ROTKIT_SHARED_DATA_DIR='" + dir + "/absent' '" + ROTKIT_CLI_PATH +
                                    "' bench accuracy --quick --trials 2 --max-n 10 --tasks wahba --no-scipy "
                                    "--no-plots --no-progress --out rep");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const std::string& text :
       {std::string("BROAD: the full trial 05 (") + dir + "/absent/broad/", std::string("bundled excerpt"),
        std::string("trajectories (TUM freiburg1_xyz, EuRoC V1_02) skipped: ") + dir + "/absent/trajectories",
        std::string("scipy peer not run (--no-scipy)"), std::string("plots not drawn (--no-plots)")}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << "\n" << r.out;
  }
  const std::string summary = rotkit_test::read_file(dir + "/rep/summary.md");
  EXPECT_NE(summary.find("bundled excerpt"), std::string::npos) << summary;
  const std::string real = rotkit_test::read_file(dir + "/rep/real_data.md");
  EXPECT_NE(real.find("**BROAD: the full trial 05"), std::string::npos) << real;
}

TEST(BenchCli, ScorecardWithoutOutGoesToAFreshFolderWithItsReport) {
  const std::string dir = scratch_dir("bench_scorecard_fresh");
  const auto r = run_shell(dir, std::string("'") + ROTKIT_CLI_PATH + "' bench scorecard --quick");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> folders = report_folders(dir);
  ASSERT_EQ(folders.size(), 1u) << left_behind(dir);
  const std::string out = dir + "/" + folders[0];
  EXPECT_EQ(entries(out), (std::set<std::string>{"report.md", "scorecard.json", "scorecard.md"}));
  EXPECT_NE(rotkit_test::read_file(out + "/report.md").find("[representation scorecard](scorecard.md)"),
            std::string::npos);
}

#ifdef ROTKIT_BENCH_PATH
TEST(BenchCli, HarnessRunsDirectly) {
  const std::string dir = scratch_dir("bench_direct");
  const auto help = run_shell(dir, std::string("'") + ROTKIT_BENCH_PATH + "' --help");
  EXPECT_EQ(help.exit_code, 0) << help.err;
  EXPECT_EQ(help.out.rfind("usage: rotkit-bench accuracy|scorecard|speed", 0), 0u) << help.out;
  const auto bad = run_shell(dir, std::string("'") + ROTKIT_BENCH_PATH + "' nonsense");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("rotkit-bench: unknown benchmark"), std::string::npos) << bad.err;
  // The scorecard needs no checkout: run from an empty folder with none named.
  const auto card = run_shell(dir, "env -u ROTKIT_SOURCE_DIR -u ROTKIT_SHARED_DATA_DIR '" +
                                       std::string(ROTKIT_BENCH_PATH) + "' scorecard --quick --out card.md "
                                       "--report-dir bench");
  EXPECT_EQ(card.exit_code, 0) << card.err;
  EXPECT_NE(rotkit_test::read_file(dir + "/card.md").find("Gimbal lock"), std::string::npos);
  EXPECT_TRUE(exists(dir + "/bench/report.md"));
}

TEST(BenchCli, BinariesCarryNoSourcePathsAndRotkitNoHarness) {
  const std::string rotkit = rotkit_test::read_file(ROTKIT_CLI_PATH);
  const std::string harness = rotkit_test::read_file(ROTKIT_BENCH_PATH);
  ASSERT_FALSE(rotkit.empty());
  ASSERT_FALSE(harness.empty());
  const std::string src = ROTKIT_SOURCE_DIR;
  // The paths the harness once had compiled in (no source file lives under
  // them, so not even debug information names them).
  for (const std::string& path : {src + "/scripts", src + "/../shared/data", src + "/data/samples"}) {
    EXPECT_EQ(rotkit.find(path), std::string::npos) << path;
    EXPECT_EQ(harness.find(path), std::string::npos) << path;
  }
  // A text of the harness's reports: in rotkit-bench, not in rotkit.
  const std::string probe = "Rotation representations: the scorecard, measured";
  EXPECT_NE(harness.find(probe), std::string::npos);
  EXPECT_EQ(rotkit.find(probe), std::string::npos);
}
#endif

}  // namespace
#endif
