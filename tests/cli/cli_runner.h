// Runs the rotkit binary in a test: arguments, standard input, and what came
// back (exit code, stdout, stderr). ROTKIT_CLI_PATH is set by CMake.
#pragma once

#include <dirent.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "scratch.h"

namespace rotkit_test {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

/// The names in a folder, without "." and ".." (none if it cannot be read).
inline std::set<std::string> directory_entries(const std::string& dir) {
  std::set<std::string> out;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (const dirent* e = ::readdir(d)) {
      const std::string name = e->d_name;
      if (name != "." && name != "..") out.insert(name);
    }
    ::closedir(d);
  }
  return out;
}

/// A fresh scratch directory for one test.
inline std::string scratch_dir(const std::string& name) {
  std::string dir = rotkit_test::scratch_path("cli_" + name);
  std::system(("rm -rf '" + dir + "' && mkdir -p '" + dir + "'").c_str());
  return dir;
}

/// Runs `rotkit ARGS` (ARGS is passed to the shell as written) with `input`
/// on standard input.
inline CliResult run_cli(const std::string& args, const std::string& input = "") {
  static int counter = 0;
  const std::string base = rotkit_test::scratch_path("run_" + std::to_string(counter++));
  write_file(base + ".in", input);
  const std::string cmd = std::string("'") + ROTKIT_CLI_PATH + "' " + args + " < '" + base + ".in' > '" + base +
                          ".out' 2> '" + base + ".err'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(base + ".out");
  r.err = read_file(base + ".err");
  std::remove((base + ".in").c_str());
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

// The numbers of the first field called `key`, flattened (a number, an array or a nested matrix).
inline std::vector<double> json_numbers(const std::string& json, const std::string& key) {
  const std::size_t at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return {};
  std::size_t pos = json.find(':', at) + 1;
  while (json[pos] == ' ') ++pos;
  std::vector<double> out;
  if (json[pos] != '[') {
    if (json.compare(pos, 4, "null") != 0) out.push_back(std::strtod(json.c_str() + pos, nullptr));
    return out;
  }
  int depth = 0;
  std::string token;
  for (; pos < json.size(); ++pos) {
    const char c = json[pos];
    if (c == '[') ++depth;
    if (c == ']' || c == ',' || c == '[') {
      if (!token.empty()) out.push_back(std::strtod(token.c_str(), nullptr));
      token.clear();
      if (c == ']' && --depth == 0) break;
      continue;
    }
    if (c != ' ') token += c;
  }
  return out;
}

/// The first number after `"key": ` (NaN when the key is absent or null).
inline double json_number(const std::string& json, const std::string& key) {
  const std::vector<double> v = json_numbers(json, key);
  return v.empty() ? std::nan("") : v[0];
}

/// Every scalar number after `"key": `, in order of appearance (the key repeated in
/// the objects of a list: one number per object).
inline std::vector<double> json_numbers_of_every(const std::string& json, const std::string& key) {
  std::vector<double> out;
  const std::string needle = "\"" + key + "\": ";
  for (std::size_t at = json.find(needle); at != std::string::npos; at = json.find(needle, at + 1)) {
    const char* start = json.c_str() + at + needle.size();
    char* end = nullptr;
    const double v = std::strtod(start, &end);
    if (end != start) out.push_back(v);
  }
  return out;
}

/// A path in single quotes for the shell.
inline std::string quoted(const std::string& path) { return "'" + path + "'"; }

inline bool file_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

/// Splits CSV output into rows of numbers.
inline std::vector<std::vector<double>> parse_csv(const std::string& text) {
  std::vector<std::vector<double>> rows;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) {
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace rotkit_test
