// Reads a rotation file through rotkit::data::open_rotation_reader and prints
// the count and a checksum: the program whose peak RSS
// tests/data/measure_csv_rss.sh measures (streaming: memory must not grow
// with the number of rows). Not a test.
#include <cstdio>
#include <exception>
#include <string>

#include "rotkit/data/rotation_reader.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: read_rotations_rss FILE [FORMAT]\n");
    return 2;
  }
  try {
    const auto& format = rotkit::data::file_format(argc > 2 ? argv[2] : "csv", rotkit::data::FormatUse::read_rotations);
    auto reader = rotkit::data::open_rotation_reader(argv[1], format, {});
    rotkit::data::RotationSample s;
    std::size_t n = 0;
    double checksum = 0;
    while (reader->next(s)) {
      ++n;
      checksum += s.rotation.w();
    }
    std::printf("%zu rows, sum of w %.6f\n", n, checksum);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
