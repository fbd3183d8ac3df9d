// Parsing speed of rotkit's text readers beside peers, in one run. Every
// reader is on number_table.h's block scanner: the number table itself (the
// layer under csv, tum, euroc, kitti and the correspondence files), the csv
// rotation reader (quaternions checked and normalised), the point readers
// (xyz with white space, csv points with commas) and the TUM and KITTI pose
// readers. For each file:
//   - rotkit's reader from the file and from standard input (a redirected
//     file, and a pipe fed by a writer thread as `cat FILE | rotkit ...`),
//     with 1 and 2 parsing threads;
//   - a plain `std::ifstream >> double` loop (the peer the issue names);
//   - std::from_chars over the file already in memory (the bound of any
//     reader built on it: no I/O, no lines, no checks; quaternion file only);
//   - numpy.loadtxt and, where installed, pandas.read_csv
//     (bench/parse_speed_peers.py, run with the same file and delimiter).
//
//   rotkit_bench_parse_speed [ROWS (default 2e6)] [--repeats N] [--no-python] [--python PATH]
//                            [--only quat|xyz|csvpoints|tum|kitti]
//
// Writes temporary files of ROWS rows of %.17g numbers (unit quaternions;
// points x y z; TUM t tx ty tz qx qy qz qw; KITTI 3x4 [R|t]), prints the
// median of N runs in seconds, MB/s of wall time, MB per CPU second (the
// "per core" figure: both threads' time counted) and ratios against the
// peers measured in the same run. Every reader's checksum must agree (the
// sum of the values; the format readers' quaternions and matrices are
// rebuilt from what they return), or the bench says so and exits 1. The
// machine's other load is not controlled: the program prints `uptime`'s
// load average with its figures.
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

#include <algorithm>

#include <Eigen/Geometry>

#include "rotkit/data/number_table.h"
#include "rotkit/data/point_cloud.h"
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

// The files: what one row holds, its separator, and the rotkit reader.
enum class Kind { quat, xyz, csv_points, tum, kitti };

struct Dataset {
  Kind kind;
  const char* name;     // --only
  const char* what;     // the title
  const char* reader;   // rotkit's reader, in the table
  char separator;       // ',' or ' '
};

const Dataset kDatasets[] = {
    {Kind::quat, "quat", "csv rotations: w,x,y,z (four %.17g per row)", "csv RotationReader", ','},
    {Kind::xyz, "xyz", "xyz points: x y z (three %.17g per row)", "xyz PointCloudReader", ' '},
    {Kind::csv_points, "csvpoints", "csv points: x,y,z (three %.17g per row)", "xyz PointCloudReader", ','},
    {Kind::tum, "tum", "TUM poses: t tx ty tz qx qy qz qw (eight %.17g per row)", "tum RotationReader", ' '},
    {Kind::kitti, "kitti", "KITTI poses: 3x4 [R|t] (twelve %.17g per row)", "kitti RotationReader", ' '},
};

std::size_t write_rows(const std::string& path, const Dataset& d, long long rows) {
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> position(-50.0, 50.0);
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::perror(path.c_str());
    std::exit(1);
  }
  std::size_t bytes = 0;
  std::string line;
  char number[40];
  auto put = [&](double v) {
    if (!line.empty()) line += d.separator;
    std::snprintf(number, sizeof number, "%.17g", v);
    line += number;
  };
  for (long long i = 0; i < rows; ++i) {
    line.clear();
    Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // canonical, as the readers return it
    switch (d.kind) {
      case Kind::quat:
        for (double v : {q.w(), q.x(), q.y(), q.z()}) put(v);
        break;
      case Kind::xyz:
      case Kind::csv_points:
        for (int k = 0; k < 3; ++k) put(position(rng));
        break;
      case Kind::tum:
        put(0.01 * static_cast<double>(i));
        for (int k = 0; k < 3; ++k) put(position(rng));
        for (double v : {q.x(), q.y(), q.z(), q.w()}) put(v);
        break;
      case Kind::kitti: {
        const Eigen::Matrix3d r = q.toRotationMatrix();
        for (int row = 0; row < 3; ++row) {
          for (int c = 0; c < 3; ++c) put(r(row, c));
          put(position(rng));
        }
        break;
      }
    }
    line += '\n';
    std::fwrite(line.data(), 1, line.size(), f);
    bytes += line.size();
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

// The format's reader; the checksum is the sum of the values the file
// holds, rebuilt from what the reader returns (quaternion components in the
// file's order, KITTI's matrix from the quaternion), so that it matches the
// raw readers' to rounding.
double read_format(const Dataset& d, const std::string& path, unsigned threads) {
  double sum = 0;
  if (d.kind == Kind::xyz || d.kind == Kind::csv_points) {
    auto reader = rotkit::data::PointCloudReader::open(path, "xyz");
    reader->set_text_reading(threads, 0);
    Eigen::Vector3d p;
    while (reader->next(p)) sum += p.x() + p.y() + p.z();
    return sum;
  }
  rotkit::data::RotationReaderOptions o;
  o.parse_threads = threads;
  const char* format = d.kind == Kind::quat ? "csv" : d.kind == Kind::tum ? "tum" : "kitti";
  auto reader = rotkit::data::open_rotation_reader(path, format, o);
  rotkit::data::RotationSample s;
  while (reader->next(s)) {
    const Eigen::Quaterniond& q = s.rotation;
    if (d.kind == Kind::quat) {
      sum += q.w() + q.x() + q.y() + q.z();
    } else if (d.kind == Kind::tum) {
      sum += s.time + s.translation.sum() + q.w() + q.x() + q.y() + q.z();
    } else {
      sum += q.toRotationMatrix().sum() + s.translation.sum();
    }
  }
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
    in.get(separator);  // ',', ' ' or '\n'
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
    p = r.ptr + 1;  // one separator
  }
  return sum;
}

struct Result {
  std::string name;
  double seconds = 0, cpu_seconds = 0, checksum = 0;
  bool available = true;
  std::string note;
};

// The median of `repeats` runs (wall and CPU seconds of the same run).
Result median_of(int repeats, const std::string& name, const std::function<double()>& run) {
  Result r;
  r.name = name;
  std::vector<std::pair<double, double>> runs;
  for (int k = 0; k < repeats; ++k) {
    const double w0 = wall_now(), c0 = cpu_now();
    r.checksum = run();
    runs.emplace_back(wall_now() - w0, cpu_now() - c0);
  }
  std::sort(runs.begin(), runs.end());
  r.seconds = runs[runs.size() / 2].first;
  r.cpu_seconds = runs[runs.size() / 2].second;
  return r;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

// One file: writes it, times every reader, prints the table; false when
// the checksums disagree.
bool run_dataset(const Dataset& d, long long rows, int repeats, bool python, const std::string& python_exe) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string path = std::string(tmp && *tmp ? tmp : "/tmp") + "/rotkit_parse_speed_" +
                           std::to_string(::getpid()) + "_" + d.name + (d.separator == ',' ? ".csv" : ".txt");
  const std::size_t bytes = write_rows(path, d, rows);
  const double mb = static_cast<double>(bytes) / 1e6;
  {
    // Warm the page cache so that the first reader is not charged the disk.
    std::ifstream warm(path, std::ios::binary);
    std::vector<char> sink(1 << 20);
    while (warm.read(sink.data(), static_cast<std::streamsize>(sink.size()))) {
    }
  }
  std::printf("\n== %s: rows=%lld file=%.1f MB (%.1f bytes per row), median of %d, load average %s\n", d.what, rows, mb,
              static_cast<double>(bytes) / static_cast<double>(rows), repeats, load_average().c_str());
  std::vector<Result> results;
  auto add = [&](Result r, bool /*format reader: its checksum is rebuilt from what it returns*/) {
    results.push_back(std::move(r));
  };
  for (unsigned threads : {1u, 2u}) {
    const std::string t = threads == 1 ? ", 1 thread" : ", 2 threads";
    const std::string reader = std::string("rotkit ") + d.reader;
    add(median_of(repeats, reader + " file" + t, [&] { return read_format(d, path, threads); }), true);
    add(median_of(repeats, reader + " stdin<file" + t,
                  [&] { return with_stdin(path, false, [&] { return read_format(d, "-", threads); }); }),
        true);
    add(median_of(repeats, reader + " stdin|pipe" + t,
                  [&] { return with_stdin(path, true, [&] { return read_format(d, "-", threads); }); }),
        true);
    if (d.kind == Kind::quat) {
      add(median_of(repeats, "rotkit NumberTableReader file" + t, [&] { return read_table(path, threads); }), false);
      add(median_of(repeats, "rotkit NumberTableReader stdin|pipe" + t,
                    [&] { return with_stdin(path, true, [&] { return read_table("-", threads); }); }),
          false);
    }
  }
  const std::size_t ifstream_index = results.size();
  add(median_of(repeats, "peer: std::ifstream >> double loop", [&] { return ifstream_loop(path); }), false);
  if (d.kind == Kind::quat) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    add(median_of(repeats, "bound: std::from_chars over memory", [&] { return from_chars_in_memory(text); }), false);
  }
  const std::size_t numpy_index = results.size();
  if (python) {
    const std::string script = std::string(ROTKIT_SOURCE_DIR) + "/bench/parse_speed_peers.py";
    const std::string command = shell_quote(python_exe) + " " + shell_quote(script) + " " + shell_quote(path) + " " +
                                std::to_string(rows) + " " + std::to_string(repeats) + " " +
                                (d.separator == ',' ? "comma" : "space");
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
        add(r, false);
      }
      ::pclose(p);
    }
  }
  ::unlink(path.c_str());

  const double reference = results[ifstream_index].checksum;
  bool agree = true;
  std::printf("%-52s %9s %9s %10s %11s %9s %9s\n", "reader", "seconds", "MB/s", "MB/cpu-s", "x ifstream", "x numpy",
              "x pandas");
  const double ifstream_s = results[ifstream_index].seconds;
  const bool have_numpy = numpy_index < results.size() && results[numpy_index].available;
  double pandas_s = std::nan("");
  for (const Result& r : results) {
    if (r.available && r.name == "pandas.read_csv(default)") pandas_s = r.seconds;
  }
  for (std::size_t k = 0; k < results.size(); ++k) {
    const Result& r = results[k];
    if (!r.available) {
      std::printf("%-52s unavailable:%s\n", r.name.c_str(), r.note.c_str());
      continue;
    }
    // Rebuilt quaternions and matrices differ from the printed digits by a
    // few ulps per value, and the sums are taken in other orders (TUM's
    // times add up to ~1e10).
    const double tolerance = 1e-9 * static_cast<double>(rows) + 1e-9 * std::abs(reference);
    const bool same = std::abs(r.checksum - reference) <= tolerance;
    agree = agree && same;
    char cpu[32] = "-";
    if (!std::isnan(r.cpu_seconds)) std::snprintf(cpu, sizeof cpu, "%.0f", mb / r.cpu_seconds);
    char vs_numpy[32] = "-", vs_pandas[32] = "-";
    if (have_numpy) std::snprintf(vs_numpy, sizeof vs_numpy, "%.2f", results[numpy_index].seconds / r.seconds);
    if (!std::isnan(pandas_s)) std::snprintf(vs_pandas, sizeof vs_pandas, "%.2f", pandas_s / r.seconds);
    std::printf("%-52s %9.3f %9.0f %10s %11.2f %9s %9s%s\n", r.name.c_str(), r.seconds, mb / r.seconds, cpu,
                ifstream_s / r.seconds, vs_numpy, vs_pandas, same ? "" : "  CHECKSUM DIFFERS");
  }
  return agree;
}

}  // namespace

int main(int argc, char** argv) {
  long long rows = 2000000;
  int repeats = 3;
  bool python = true;
  std::string python_exe = "/usr/bin/python3", only;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--repeats" && k + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++k]));
    } else if (a == "--no-python") {
      python = false;
    } else if (a == "--python" && k + 1 < argc) {
      python_exe = argv[++k];
    } else if (a == "--only" && k + 1 < argc) {
      only = argv[++k];
    } else if (a == "--help" || a == "-h") {
      std::cout << "rotkit_bench_parse_speed [ROWS (default 2e6)] [--repeats N] [--no-python] [--python PATH] "
                   "[--only quat|xyz|csvpoints|tum|kitti]\n";
      return 0;
    } else {
      rows = static_cast<long long>(std::atof(a.c_str()));
      if (rows < 1) {
        std::cerr << "ROWS must be >= 1\n";
        return 2;
      }
    }
  }
  bool known = only.empty();
  for (const Dataset& d : kDatasets) known = known || only == d.name;
  if (!known) {
    std::cerr << "--only: unknown file kind '" << only << "' (quat, xyz, csvpoints, tum or kitti)\n";
    return 2;
  }
  std::printf("rotkit_bench_parse_speed: %u hardware threads\n", std::thread::hardware_concurrency());
  bool agree = true;
  for (const Dataset& d : kDatasets) {
    if (only.empty() || only == d.name) agree = run_dataset(d, rows, repeats, python, python_exe) && agree;
  }
  std::printf("\nx ifstream / x numpy / x pandas: that peer's time over this reader's (above 1: this reader is faster);\n"
              "x pandas is against pandas.read_csv with its default (not round-trip) float parser.\n"
              "MB/cpu-s: MB per second of CPU time of the whole process (both threads counted): the per-core rate.\n"
              "The rotation readers also check and normalise every quaternion or rotation matrix (each format's rules).\n");
  if (!agree) {
    std::printf("ERROR: the readers disagree on the sum of the values\n");
    return 1;
  }
  return 0;
}
