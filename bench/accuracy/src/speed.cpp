#include "rotkit/bench/speed.h"

#include <dirent.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "rotkit/bench/report.h"
#include "rotkit/bench/scipy_peer.h"
#include "rotkit/bench/sweep.h"

namespace rotkit {
namespace bench {

namespace {
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
// Removes terminal colour sequences (ESC [ ... letter).
std::string strip_ansi(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\x1b' && i + 1 < text.size() && text[i + 1] == '[') {
      std::size_t j = i + 2;
      while (j < text.size() && !std::isalpha(static_cast<unsigned char>(text[j]))) ++j;
      i = j;
      continue;
    }
    out += text[i];
  }
  return out;
}

}  // namespace

bool is_google_benchmark(const std::string& program) {
  // Google Benchmark's flag names are compiled into every program linking it.
  const std::string bytes = read_text_file(program);
  return bytes.find("benchmark_min_time") != std::string::npos;
}

std::vector<std::string> find_speed_programs(const std::string& dir) {
  std::vector<std::string> out;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (const dirent* e = ::readdir(d)) {
      const std::string name = e->d_name;
      // Not the accuracy library nor the registration benchmark: that one is
      // `rotkit bench registration`, with a report of its own (registration.md).
      if (name.rfind("rotkit_bench_", 0) != 0 || name == "rotkit_bench_accuracy" ||
          name == "rotkit_bench_registration")
        continue;
      if (name.find('.') != std::string::npos) continue;  // .a, .json, ...
      const std::string path = dir + "/" + name;
      struct stat st {};
      if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0) {
        out.push_back(path);
      }
    }
    ::closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<SpeedRun> run_speed_programs(const std::vector<std::string>& programs, const std::string& extra_args,
                                         const std::string& work_dir, const std::atomic<bool>* stop) {
  std::vector<SpeedRun> runs;
  for (const std::string& program : programs) {
    if (stop && stop->load()) throw Interrupted{};
    SpeedRun run;
    run.program = program.substr(program.find_last_of('/') + 1);
    const std::string json_path = work_dir + "/speed_" + run.program + ".json";
    const std::string console_path = work_dir + "/speed_" + run.program + ".txt";
    // Google Benchmark programs get its flags (JSON copy, no colours, the
    // caller's extra arguments); plain programs run as they are.
    const bool google = is_google_benchmark(program);
    const std::string cmd = shell_quote(program) +
                            (google ? " --benchmark_color=false --benchmark_out=" + shell_quote(json_path) +
                                          " --benchmark_out_format=json " + extra_args
                                    : std::string()) +
                            " > " + shell_quote(console_path) + " 2>&1";
    std::fprintf(stderr, "rotkit bench speed: running %s\n", run.program.c_str());
    const int status = run_shell(cmd, stop);
    if ((stop && stop->load()) || child_interrupted(status)) {
      std::remove(console_path.c_str());
      throw Interrupted{};
    }
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.google_benchmark = google;
    run.console = read_text_file(console_path);
    run.json = read_text_file(json_path);
    // A Google Benchmark program that left no JSON keeps its console beside
    // the report (speed.md never pastes Google Benchmark's own table).
    if (!google || !run.json.empty()) std::remove(console_path.c_str());
    runs.push_back(run);
  }
  return runs;
}

namespace {

// ---- Google Benchmark JSON (--benchmark_out): the flat objects of its
// "benchmarks" array, and one string of its "context". Just enough of JSON
// for that file (strings with escapes, numbers, nested objects skipped). ----

// The JSON string starting at text[i] == '"'; i is left after it.
std::string json_string_at(const std::string& text, std::size_t& i) {
  std::string out;
  for (++i; i < text.size() && text[i] != '"'; ++i) {
    if (text[i] == '\\' && i + 1 < text.size()) {
      ++i;
      const char c = text[i];
      out += c == 'n' ? '\n' : c == 't' ? '\t' : c;  // \uXXXX is not in Google Benchmark's names
    } else {
      out += text[i];
    }
  }
  ++i;
  return out;
}

struct GbRun {
  std::string name;  // without "/repeats:N"
  double ns = 0.0;   // per item when the program counts items, else per iteration
  bool per_item = false;
};

// Every "iteration" run of the file (aggregates are recomputed here from the
// repetitions, so that the median and the spread come from the same samples).
std::vector<GbRun> parse_benchmark_runs(const std::string& json) {
  std::vector<GbRun> runs;
  const std::size_t list = json.find("\"benchmarks\"");
  if (list == std::string::npos) return runs;
  std::size_t i = json.find('[', list);
  while (i != std::string::npos && i < json.size()) {
    const std::size_t open = json.find_first_of("{]", i);
    if (open == std::string::npos || json[open] == ']') break;
    std::map<std::string, std::string> fields;
    std::size_t k = open + 1;
    int depth = 1;
    std::string key;
    bool expect_key = true;
    while (k < json.size() && depth > 0) {
      const char c = json[k];
      if (c == '"') {
        const std::string str = json_string_at(json, k);
        if (depth == 1 && expect_key) {
          key = str;
          expect_key = false;
        } else if (depth == 1) {
          fields[key] = str;
        }
        continue;
      }
      if (c == '{' || c == '[' || c == '}' || c == ']') {
        depth += c == '{' || c == '[' ? 1 : -1;
        ++k;
        continue;
      }
      if (c == ',' && depth == 1) expect_key = true;
      if (depth == 1 && !expect_key && c != ':' && c != ',' && !std::isspace(static_cast<unsigned char>(c))) {
        const std::size_t stop = json.find_first_of(",}", k);
        fields[key] = json.substr(k, stop - k);
        k = stop;
        continue;
      }
      ++k;
    }
    i = k;
    if (fields["run_type"] != "iteration" || fields.count("error_occurred")) continue;
    GbRun r;
    r.name = fields["run_name"].empty() ? fields["name"] : fields["run_name"];
    r.name = r.name.substr(0, r.name.find("/repeats:"));
    const double items = std::atof(fields["items_per_second"].c_str());
    if (items > 0.0) {
      r.ns = 1e9 / items;  // CPU time per item, as Google Benchmark computes the rate
      r.per_item = true;
    } else {
      const std::string unit = fields["time_unit"];
      const double scale = unit == "us" ? 1e3 : unit == "ms" ? 1e6 : unit == "s" ? 1e9 : 1.0;
      r.ns = std::atof(fields["cpu_time"].c_str()) * scale;
    }
    if (r.ns > 0.0) runs.push_back(r);
  }
  return runs;
}

std::string json_context_string(const std::string& json, const std::string& key) {
  const std::size_t at = json.find("\"" + key + "\"");
  if (at == std::string::npos) return "";
  std::size_t i = json.find('"', json.find(':', at));
  return i == std::string::npos ? "" : json_string_at(json, i);
}

struct Samples {
  std::vector<double> ns;
  bool per_item = false;
  double median() const {
    std::vector<double> v = ns;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  }
  double low() const { return *std::min_element(ns.begin(), ns.end()); }
  double high() const { return *std::max_element(ns.begin(), ns.end()); }
};

std::string format_ns(double ns) {
  char buf[32];
  if (ns >= 1e6) {
    std::snprintf(buf, sizeof buf, "%.3g ms", ns * 1e-6);
  } else if (ns >= 1e4) {
    std::snprintf(buf, sizeof buf, "%.3g us", ns * 1e-3);
  } else {
    std::snprintf(buf, sizeof buf, ns < 10 ? "%.2f ns" : ns < 100 ? "%.1f ns" : "%.0f ns", ns);
  }
  return buf;
}

std::string median_and_spread(const Samples& s) {
  std::string out = format_ns(s.median());
  if (s.ns.size() > 1) out += " [" + format_ns(s.low()) + " .. " + format_ns(s.high()) + "]";
  return out + (s.per_item ? "" : " per iteration");
}

// A Google Benchmark program's table: benchmarks named "<side>/<operation>",
// each "rotkit/<op>" beside every other side of the same operation (its
// peer), with peer / rotkit of the medians. Empty when the JSON has no runs.
std::string google_benchmark_table(const SpeedRun& r) {
  const std::vector<GbRun> runs = parse_benchmark_runs(r.json);
  if (runs.empty()) return "";
  std::map<std::string, Samples> by_name;
  std::vector<std::string> operations;  // first-seen order, then sorted for a stable report
  for (const GbRun& run : runs) {
    Samples& s = by_name[run.name];
    s.ns.push_back(run.ns);
    s.per_item = run.per_item;
    const std::size_t slash = run.name.find('/');
    const std::string op = slash == std::string::npos ? run.name : run.name.substr(slash + 1);
    if (std::find(operations.begin(), operations.end(), op) == operations.end()) operations.push_back(op);
  }
  std::sort(operations.begin(), operations.end());
  std::ostringstream md;
  const std::string timing = json_context_string(r.json, "rotkit_timing");
  md << (timing.empty() ? "Timing: not stated by the program (warm or cold unknown)." : "Timing: " + timing)
     << "\n\nMedian CPU time of the repetitions [fastest .. slowest]; ratio = peer / rotkit of the medians "
        "(above 1: rotkit is faster).\n\n"
     ;
  std::ostringstream paired_rows, alone;
  for (const std::string& op : operations) {
    const auto mine = by_name.find("rotkit/" + op);
    bool paired = false;
    for (const auto& [name, samples] : by_name) {
      const std::size_t slash = name.find('/');
      if (slash == std::string::npos || name.substr(slash + 1) != op || name.compare(0, slash, "rotkit") == 0) {
        continue;
      }
      if (mine == by_name.end()) continue;
      paired = true;
      char ratio[32];
      std::snprintf(ratio, sizeof ratio, "%.2f", samples.median() / mine->second.median());
      paired_rows << "| " << op << " | " << median_and_spread(mine->second) << " | " << name.substr(0, slash) << " | "
                  << median_and_spread(samples) << " | " << ratio << " |\n";
    }
    if (!paired) {
      for (const auto& [name, samples] : by_name) {
        const std::size_t slash = name.find('/');
        const std::string name_op = slash == std::string::npos ? name : name.substr(slash + 1);
        if (name_op == op) alone << "| " << name << " | " << median_and_spread(samples) << " |\n";
      }
    }
  }
  // Only the tables that have rows (a program without peers has no pair table).
  if (!paired_rows.str().empty()) {
    md << "| operation | rotkit | peer | peer time | peer / rotkit |\n|---|---|---|---|---|\n" << paired_rows.str();
  }
  if (!alone.str().empty()) {
    md << (paired_rows.str().empty() ? "" : "\n") << "Without a peer in this run:\n\n| benchmark | time |\n|---|---|\n"
       << alone.str();
  }
  return md.str();
}

// Whether a plain program's text says which state its figures were taken in.
bool states_warm_or_cold(const std::string& text) {
  return text.find("warm") != std::string::npos || text.find("cold") != std::string::npos;
}

}  // namespace

std::string speed_markdown(const std::vector<SpeedRun>& runs, const std::string& machine_line,
                           const std::string& searched_dir) {
  std::ostringstream md;
  md << "## Speed\n\nGenerated by `rotkit bench speed`. " << machine_line << "\n"
     << "Each program times rotkit's function and its peer (Eigen, OpenGV, scipy quoted where a peer cannot run "
        "in-process) in the same run, and every ratio is computed from that run. Two states of the machine are "
        "told apart, because a call that allocates is timed differently in each:\n\n"
     << "- **warm**: what a program that calls the function over and over sees: warm-up calls first, inputs "
        "in cache, the allocator settled (freed blocks reused, no page faults), the median of several "
        "repetitions;\n"
     << "- **cold**: what a call pays when its buffers are new memory (freed memory returned to the kernel "
        "before each call, so that the call faults in fresh pages); given where a call allocates more than a "
        "few KB.\n\n"
     << "Each section says which state its figures are in and what one time includes. Plain programs print "
        "their own tables (below as they print them); the `rotkit_bench_crosscheck_*` programs time the "
        "surprising peer ratios again, with separate code. Raw output: `speed_<program>.json` beside this "
        "report.\n\n";
  if (runs.empty()) {
    md << "No benchmark program (rotkit_bench_*) was found in `" << searched_dir
       << "`: build them (`cmake --build BUILD --target rotkit_bench_core ...`) or pass `--bench-dir DIR`.\n";
    return md.str();
  }
  for (const SpeedRun& r : runs) {
    md << "### " << r.program << "\n\n";
    if (r.exit_code != 0) md << "(exited with status " << r.exit_code << ")\n\n";
    const std::string table = google_benchmark_table(r);
    if (!table.empty()) {
      md << table << "\n";
      continue;
    }
    if (r.google_benchmark) {
      // No JSON: no figures; Google Benchmark's console table is not pasted.
      md << "(no results: the program wrote no JSON; its output is kept in `speed_" << r.program << ".txt` beside "
         << "this report)\n\n";
      continue;
    }
    // A plain program: its own tables as it printed them, colour codes removed.
    const std::string console = strip_ansi(r.console);
    if (!states_warm_or_cold(console)) {
      md << "(This program does not say whether its figures are warm or cold.)\n\n";
    }
    md << "```\n" << console << (console.empty() || console.back() == '\n' ? "" : "\n") << "```\n\n";
  }
  return md.str();
}

}  // namespace bench
}  // namespace rotkit
