// Parsing speed of rotkit's number-table reader (the layer under csv, tum,
// euroc, kitti and the correspondence files) beside peers, in one run:
//   - rotkit NumberTableReader and the csv RotationReader (quaternions checked
//     and normalised), from a file and from standard input (a redirected file
//     and a pipe fed by a writer thread, as `cat FILE | rotkit ...`), with 1
//     and 2 parsing threads;
//   - a plain `std::ifstream >> double` loop (the peer the issue names);
//   - std::from_chars over the file already in memory (the bound of any
//     reader built on it: no I/O, no lines, no checks);
//   - numpy.loadtxt and, where installed, pandas.read_csv
//     (bench/parse_speed_peers.py, run with the same file).
//
//   rotkit_bench_parse_speed [ROWS (default 2e6)] [--repeats N] [--no-python] [--python PATH]
//
// Writes a temporary CSV of ROWS rows of four %.17g numbers (unit
// quaternions), prints seconds (best of N), MB/s of wall time, MB per CPU
// second (the "per core" figure: both threads' time counted) and ratios.
// Every reader's checksum (the sum of all values) must agree, or the bench
// says so and exits 1. The machine's other load is not controlled: run it
// on a quiet machine for figures to quote.
#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rotkit/data/number_table.h"
#include "rotkit/data/rotation_reader.h"

namespace {

using rotkit::data::NumberRow;
using rotkit::data::NumberTableReader;

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double cpu_now() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::size_t write_csv(const std::string& path, long long rows) {
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::perror(path.c_str());
    std::exit(1);
  }
  std::size_t bytes = 0;
  char line[160];
  for (long long i = 0; i < rows; ++i) {
    double q[4];
    double n = 0;
    for (double& v : q) {
      v = normal(rng);
      n += v * v;
    }
    n = std::sqrt(n);
    const int len = std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g\n", q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    std::fwrite(line, 1, static_cast<std::size_t>(len), f);
    bytes += static_cast<std::size_t>(len);
  }
  std::fclose(f);
  return bytes;
}

double read_table(const std::string& path, unsigned threads) {
  NumberTableReader::Options o;
  o.threads = threads;
  auto reader = NumberTableReader::open(path, o);
  NumberRow row;
  double sum = 0;
  while (reader->next(row)) {
    for (double v : row.values) sum += v;
  }
  return sum;
}

double read_rotations(const std::string& path, unsigned threads) {
  rotkit::data::RotationReaderOptions o;
  o.parse_threads = threads;
  auto reader = rotkit::data::open_rotation_reader(path, "csv", o);
  rotkit::data::RotationSample s;
  double sum = 0;
  while (reader->next(s)) sum += s.rotation.w() + s.rotation.x() + s.rotation.y() + s.rotation.z();
  return sum;
}

// Runs `read` with standard input (fd 0) taken from the file (as `- < FILE`)
// or from a pipe a writer thread fills from the file (as `cat FILE | ...`).
double with_stdin(const std::string& path, bool pipe, const std::function<double()>& read) {
  const int saved = ::dup(0);
  std::thread writer;
  if (!pipe) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    ::dup2(fd, 0);
    ::close(fd);
  } else {
    int p[2];
    if (::pipe(p) != 0) std::exit(1);
    writer = std::thread([path, out = p[1]] {
      const int fd = ::open(path.c_str(), O_RDONLY);
      std::vector<char> buffer(1 << 16);  // cat's block size
      while (true) {
        const ssize_t n = ::read(fd, buffer.data(), buffer.size());
        if (n <= 0) break;
        for (ssize_t done = 0; done < n;) {
          const ssize_t w = ::write(out, buffer.data() + done, static_cast<std::size_t>(n - done));
          if (w <= 0) break;
          done += w;
        }
      }
      ::close(fd);
      ::close(out);
    });
    ::dup2(p[0], 0);
    ::close(p[0]);
  }
  const double sum = read();
  if (writer.joinable()) writer.join();
  ::dup2(saved, 0);
  ::close(saved);
  return sum;
}

double ifstream_loop(const std::string& path) {
  std::ifstream in(path);
  double v = 0, sum = 0;
  char separator;
  while (in >> v) {
    sum += v;
    in.get(separator);  // ',' or '\n'
  }
  return sum;
}

// std::from_chars over the bytes already in memory: the reading and the
// line structure left out (the file is read before the clock starts).
double from_chars_in_memory(const std::string& text) {
  const char* p = text.data();
  const char* end = p + text.size();
  double sum = 0, v = 0;
  while (p < end) {
    const auto r = std::from_chars(p, end, v);
    if (r.ec != std::errc()) break;
    sum += v;
    p = r.ptr + 1;  // ',' or '\n'
  }
  return sum;
}

struct Result {
  std::string name;
  double seconds = 0, cpu_seconds = 0, checksum = 0;
  bool available = true;
  std::string note;
  bool rotations = false;  // sums canonical quaternions, not the raw values
};

Result best_of(int repeats, const std::string& name, const std::function<double()>& run) {
  Result r;
  r.name = name;
  r.seconds = 1e300;
  for (int k = 0; k < repeats; ++k) {
    const double w0 = wall_now(), c0 = cpu_now();
    r.checksum = run();
    const double w = wall_now() - w0, c = cpu_now() - c0;
    if (w < r.seconds) {
      r.seconds = w;
      r.cpu_seconds = c;
    }
  }
  return r;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

int main(int argc, char** argv) {
  long long rows = 2000000;
  int repeats = 3;
  bool python = true;
  std::string python_exe = "/usr/bin/python3";
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--repeats" && k + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++k]));
    } else if (a == "--no-python") {
      python = false;
    } else if (a == "--python" && k + 1 < argc) {
      python_exe = argv[++k];
    } else if (a == "--help" || a == "-h") {
      std::cout << "rotkit_bench_parse_speed [ROWS (default 2e6)] [--repeats N] [--no-python] [--python PATH]\n";
      return 0;
    } else {
      rows = static_cast<long long>(std::atof(a.c_str()));
      if (rows < 1) {
        std::cerr << "ROWS must be >= 1\n";
        return 2;
      }
    }
  }
  const char* tmp = std::getenv("TMPDIR");
  const std::string path = std::string(tmp && *tmp ? tmp : "/tmp") + "/rotkit_parse_speed_" + std::to_string(::getpid()) + ".csv";
  const std::size_t bytes = write_csv(path, rows);
  const double mb = static_cast<double>(bytes) / 1e6;
  std::printf("rows=%lld file=%.1f MB (four %%.17g numbers per row, %.1f bytes per row), best of %d, %u hardware threads\n",
              rows, mb, static_cast<double>(bytes) / static_cast<double>(rows), repeats,
              std::thread::hardware_concurrency());

  std::vector<Result> results;
  {
    // Warm the page cache so that the first reader is not charged the disk.
    std::ifstream warm(path, std::ios::binary);
    std::vector<char> sink(1 << 20);
    while (warm.read(sink.data(), static_cast<std::streamsize>(sink.size()))) {
    }
  }
  for (unsigned threads : {1u, 2u}) {
    const std::string t = threads == 1 ? ", 1 thread" : ", 2 threads";
    results.push_back(best_of(repeats, "rotkit NumberTableReader file" + t, [&] { return read_table(path, threads); }));
    results.push_back(best_of(repeats, "rotkit NumberTableReader stdin<file" + t,
                              [&] { return with_stdin(path, false, [&] { return read_table("-", threads); }); }));
    results.push_back(best_of(repeats, "rotkit NumberTableReader stdin|pipe" + t,
                              [&] { return with_stdin(path, true, [&] { return read_table("-", threads); }); }));
    results.push_back(best_of(repeats, "rotkit csv RotationReader file" + t, [&] { return read_rotations(path, threads); }));
    results.back().rotations = true;
    results.push_back(best_of(repeats, "rotkit csv RotationReader stdin|pipe" + t,
                              [&] { return with_stdin(path, true, [&] { return read_rotations("-", threads); }); }));
    results.back().rotations = true;
  }
  const std::size_t ifstream_index = results.size();
  results.push_back(best_of(repeats, "peer: std::ifstream >> double loop", [&] { return ifstream_loop(path); }));
  {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    results.push_back(best_of(repeats, "bound: std::from_chars over memory", [&] { return from_chars_in_memory(text); }));
  }
  std::size_t numpy_index = results.size();
  if (python) {
    const std::string script = std::string(ROTKIT_SOURCE_DIR) + "/bench/parse_speed_peers.py";
    const std::string command = shell_quote(python_exe) + " " + shell_quote(script) + " " + shell_quote(path) + " " +
                                std::to_string(rows) + " " + std::to_string(repeats);
    if (std::FILE* p = ::popen(command.c_str(), "r")) {
      char line[512];
      while (std::fgets(line, sizeof line, p)) {
        std::istringstream words(line);
        Result r;
        std::string seconds;
        words >> r.name >> seconds;
        if (seconds == "unavailable") {
          r.available = false;
          std::getline(words, r.note);
        } else {
          r.seconds = std::atof(seconds.c_str());
          words >> r.checksum;
          r.cpu_seconds = std::nan("");
        }
        results.push_back(r);
      }
      ::pclose(p);
    }
  }
  ::unlink(path.c_str());

  const double reference = results[0].checksum, rotation_reference = results[3].checksum;
  bool agree = true;
  std::printf("\n%-48s %9s %9s %12s %11s %9s\n", "reader", "seconds", "MB/s", "MB/cpu-s", "x ifstream", "x numpy");
  const double ifstream_s = results[ifstream_index].seconds;
  const bool have_numpy = numpy_index < results.size() && results[numpy_index].available;
  for (const Result& r : results) {
    if (!r.available) {
      std::printf("%-48s unavailable:%s\n", r.name.c_str(), r.note.c_str());
      continue;
    }
    const double tolerance = 1e-9 * static_cast<double>(rows);
    const bool same = std::abs(r.checksum - (r.rotations ? rotation_reference : reference)) <= tolerance;
    agree = agree && same;
    char cpu[32] = "-";
    if (!std::isnan(r.cpu_seconds)) std::snprintf(cpu, sizeof cpu, "%.0f", mb / r.cpu_seconds);
    char vs_numpy[32] = "-";
    if (have_numpy) std::snprintf(vs_numpy, sizeof vs_numpy, "%.2f", results[numpy_index].seconds / r.seconds);
    std::printf("%-48s %9.3f %9.0f %12s %11.2f %9s%s\n", r.name.c_str(), r.seconds, mb / r.seconds, cpu,
                ifstream_s / r.seconds, vs_numpy, same ? "" : "  CHECKSUM DIFFERS");
  }
  std::printf("\nx ifstream / x numpy: that peer's time over this reader's (above 1: this reader is faster).\n"
              "MB/cpu-s: MB per second of CPU time of the whole process (both threads counted): the per-core rate.\n"
              "The rotation readers also check and normalise every quaternion (csv format's rules).\n");
  if (!agree) {
    std::printf("ERROR: the readers disagree on the sum of the values\n");
    return 1;
  }
  return 0;
}
