// One scratch directory per test process, under GoogleTest's TempDir()
// ($TEST_TMPDIR, else /tmp), removed with everything in it when the process
// exits: running the suite leaves nothing behind in the temporary directory
// (before, every run left ~200 files and directories there, named by pid).
// A process killed by a signal or a sanitizer's abort keeps its directory,
// which is then the evidence one wants.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace rotkit_test {

/// The process's scratch directory, with a trailing '/'; created on first use.
inline const std::string& scratch_root() {
  static const std::string root = [] {
    // mkdtemp: a fresh name that no other process (another shard, another
    // checkout's suite) can hold, unlike a name made from the pid alone.
    static std::string made = std::string(::testing::TempDir()) + "rotkit_test_XXXXXX";
    if (::mkdtemp(made.data()) == nullptr) {
      ADD_FAILURE() << "cannot create a scratch directory under " << ::testing::TempDir();
      std::abort();
    }
    // mkdtemp makes it 0700; the CLI's permission tests run the tool as
    // `nobody`, which must be able to enter it (and is refused below it).
    ::chmod(made.c_str(), 0755);
    // Only the creating process removes it: a test that forks (the CLI's
    // signal tests) must not have its child delete the parent's files.
    static const pid_t owner = ::getpid();
    std::atexit([] {
      if (::getpid() != owner) return;
      std::error_code ignored;
      std::filesystem::remove_all(made, ignored);
    });
    return made + "/";
  }();
  return root;
}

/// A path for `name` inside the process's scratch directory (not created).
inline std::string scratch_path(const std::string& name) { return scratch_root() + name; }

}  // namespace rotkit_test
