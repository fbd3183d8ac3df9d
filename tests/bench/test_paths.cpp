// The harness finds its checkout, shared data and programs at run time: the
// environment first, then the current directory, then the folders above the
// executable; nothing depends on where it was compiled.
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "rotkit/bench/paths.h"
#include "scratch.h"

namespace rotkit {
namespace bench {
namespace {

// A fake checkout: <root>/scripts/bench_scipy_peer.py, a build tree inside
// it, and a folder that is not a checkout.
struct FakeTree {
  std::string root, checkout, exe, elsewhere;
  FakeTree() {
    root = rotkit_test::scratch_path("bench_paths");
    std::system(("rm -rf '" + root + "'").c_str());
    checkout = root + "/src/rotkit";
    for (const std::string& d : {root, root + "/src", checkout, checkout + "/scripts", checkout + "/build",
                                 checkout + "/build/bench", root + "/elsewhere", checkout + "/data",
                                 checkout + "/data/samples"}) {
      ::mkdir(d.c_str(), 0755);
    }
    std::ofstream(checkout + "/scripts/bench_scipy_peer.py") << "# stand-in\n";
    std::ofstream(checkout + "/data/samples/broad_trial05_excerpt.csv") << "x\n";
    exe = checkout + "/build/bench/rotkit-bench";
    elsewhere = root + "/elsewhere";
  }
  ~FakeTree() { std::system(("rm -rf '" + root + "'").c_str()); }
};

TEST(BenchPaths, CheckoutFoundAboveTheExecutable) {
  const FakeTree t;
  const HarnessPaths p = locate_harness_paths(t.elsewhere, t.exe, {});
  EXPECT_EQ(p.checkout, t.checkout);
  EXPECT_EQ(p.executable_dir, t.checkout + "/build/bench");
  EXPECT_EQ(p.scripts_dir(), t.checkout + "/scripts");
  EXPECT_EQ(p.shared_data, t.checkout + "/../shared/data");
  EXPECT_EQ(p.trajectory_dir(), t.checkout + "/../shared/data/trajectories");
  // No shared BROAD file: the bundled excerpt.
  EXPECT_EQ(p.broad_file(), t.checkout + "/data/samples/broad_trial05_excerpt.csv");
}

TEST(BenchPaths, CurrentDirectoryBeforeTheExecutableAndEnvironmentBeforeBoth) {
  const FakeTree t;
  const FakeTree other_exe;  // another checkout holding the executable
  EXPECT_EQ(locate_harness_paths(t.checkout, "/nonexistent/bin/rotkit-bench", {}).checkout, t.checkout);
  PathEnvironment env;
  env.source_dir = t.elsewhere;
  env.shared_data_dir = t.root + "/shared";
  const HarnessPaths p = locate_harness_paths(t.checkout, t.exe, env);
  EXPECT_EQ(p.checkout, t.elsewhere);
  EXPECT_EQ(p.shared_data, t.root + "/shared");
  // Neither BROAD file exists there: the shared path, which the skip message names.
  EXPECT_EQ(p.broad_file(), t.root + "/shared/broad/05_undisturbed_slow_rotation_with_breaks_B.csv.gz");
}

TEST(BenchPaths, NoCheckoutFoundLeavesItEmpty) {
  const FakeTree t;
  const HarnessPaths p = locate_harness_paths(t.elsewhere, t.elsewhere + "/rotkit-bench", {});
  EXPECT_EQ(p.checkout, "");
  EXPECT_EQ(p.scripts_dir(), "");
  EXPECT_EQ(p.shared_data, "../shared/data");  // relative to the current directory
  EXPECT_TRUE(is_checkout(t.checkout));
  EXPECT_FALSE(is_checkout(t.elsewhere));
}

}  // namespace
}  // namespace bench
}  // namespace rotkit
