// libFuzzer entry point of one target of fuzz_targets.h, chosen at compile
// time by ROTKIT_FUZZ_TARGET (its name): one executable fuzz_<name> each.
#include <cstddef>
#include <cstdint>

#include "fuzz_targets.h"

#ifndef ROTKIT_FUZZ_TARGET
#error "ROTKIT_FUZZ_TARGET names the target (tests/fuzz/CMakeLists.txt sets it)"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const rotkit_fuzz::Target* const target = rotkit_fuzz::find_target(ROTKIT_FUZZ_TARGET);
  if (!target) rotkit_fuzz::fail("no target named " ROTKIT_FUZZ_TARGET);
  target->run(data, size);
  return 0;
}
