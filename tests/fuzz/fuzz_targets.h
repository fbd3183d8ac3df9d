// The bodies of rotkit's fuzz targets, shared by the libFuzzer harnesses
// (fuzz_main.cpp, one executable per target) and by the GoogleTest that
// replays tests/fuzz/regressions/ with the plain g++ build
// (tests/data/test_fuzz_regressions.cpp).
//
// Each target takes arbitrary bytes and either returns normally (the input was
// read, or refused with a rotkit::Error) or calls std::abort() when a property
// breaks: a sample that is not a finite canonical unit quaternion, a writer's
// output that its own reader refuses or reads back as other rotations, a
// number the parser reads differently from strtod. Anything but a rotkit
// error escaping (std::out_of_range, std::bad_alloc, ...) is a crash too.
// Inputs that need a file are written to one private temporary directory
// (mkdtemp under $TMPDIR), removed at exit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace rotkit_fuzz {

/// A target: its name (the folder under tests/fuzz/regressions/ and the
/// executable fuzz_<name>) and its body.
struct Target {
  std::string name;
  std::function<void(const std::uint8_t* data, std::size_t size)> run;
};

/// Every target but cli_args (which needs the command line's sources, see
/// fuzz_cli_args.cpp): one per reading format of the registry (formats.h),
/// then lzf (PCD binary_compressed's LZF), number_table and number_parser. tests/fuzz/CMakeLists.txt and
/// scripts/fuzz.sh name them too (a data test checks they agree).
const std::vector<Target>& targets();
/// The target of that name; nullptr if none.
const Target* find_target(const std::string& name);

/// Aborts with a message on standard error naming the broken property.
[[noreturn]] void fail(const std::string& what);

}  // namespace rotkit_fuzz
