#include "rotkit/bench/accuracy.h"
#include "rotkit/bench/report.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <cstdio>
#include <sstream>

namespace rotkit {
namespace bench {

namespace {

constexpr const char* kNoScripts =
    "no rotkit checkout found for scripts/ (run from the checkout, or set ROTKIT_SOURCE_DIR or --scripts-dir)";

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string task_title(Task t) {
  switch (t) {
    case Task::average: return "Single rotation averaging";
    case Task::fit: return "Point-set rotation fitting (target = R source + t)";
    case Task::wahba: return "Wahba's problem (vector observations)";
  }
  return "";
}

std::string sweep_title(const std::string& sweep) {
  if (sweep == "noise") return "error vs noise";
  if (sweep == "n") return "error vs N";
  return "error vs outlier fraction";
}

// "One solve includes": the methods of a sweep grouped by what their timed
// call computes (Method::timed), in first-seen order.
std::string timed_list(const std::vector<Record>& records, Task task, const std::string& sweep, NoiseKind noise) {
  std::vector<std::pair<std::string, std::vector<std::string>>> groups;
  for (const Record& r : records) {
    if (r.task != task || r.sweep != sweep || r.noise != noise) continue;
    const std::string what = r.timed.empty() ? "not stated" : r.timed;
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == what; });
    if (it == groups.end()) {
      groups.push_back({what, {}});
      it = groups.end() - 1;
    }
    if (std::find(it->second.begin(), it->second.end(), r.method) == it->second.end()) it->second.push_back(r.method);
  }
  std::ostringstream o;
  o << "One timed solve includes:\n\n";
  for (const auto& [what, methods] : groups) {
    o << "- ";
    for (std::size_t i = 0; i < methods.size(); ++i) o << (i ? ", " : "") << methods[i];
    o << ": " << what << "\n";
  }
  return o.str();
}

}  // namespace

// ---- measuring -------------------------------------------------------------------

std::vector<Cell> accuracy_grid(const AccuracyOptions& options) {
  std::vector<Cell> grid;
  for (Cell c : default_grid(options.quick)) {
    if (!options.tasks.count(to_string(c.task))) continue;
    if (options.max_n > 0 && c.n > options.max_n) continue;
    if (options.trials > 0) c.trials = options.trials;
    grid.push_back(c);
  }
  return grid;
}

AccuracyResults measure_accuracy(const AccuracyOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto say = [&](const std::string& text) {
    if (options.message) options.message(text);
  };
  const std::atomic<bool>* stop = options.run.stop;
  const auto check_stop = [&] {
    if (stop && stop->load()) throw Interrupted{};
  };
  AccuracyResults results;
  results.quick = options.quick;
  results.machine = machine_info();
  results.grid = accuracy_grid(options);
  const std::vector<Method> methods = default_methods();
  std::size_t total = 0;
  for (const auto& c : results.grid) total += work_units(c, methods);

  // Every trial of a cell, as for rotkit's methods: a peer measured on fewer
  // trials shows another error and breakdown point for the same estimator.
  ScipyPeer scipy(options.work_dir, std::numeric_limits<int>::max(), 10000);
  RunOptions run = options.run;
  if (options.scipy) {
    run.on_problem = [&](const Cell& c, int trial, const Problem& p) { scipy.collect(c, trial, p); };
  }
  std::size_t done = 0;
  for (const auto& cell : results.grid) {
    for (auto& r : run_cell(cell, methods, run, &done, total)) results.records.push_back(std::move(r));
  }
  if (options.scipy && options.scripts_dir.empty()) {
    results.scipy_message = "scipy peer not run: " + std::string(kNoScripts);
    say(results.scipy_message);
  } else if (options.scipy) {
    say("running the scipy peer on " + std::to_string(scipy.problems()) + " problems");
    if (!scipy.run(options.python, options.scripts_dir + "/bench_scipy_peer.py", &results.records, &results.scipy,
                   &results.scipy_message, stop)) {
      say(results.scipy_message);
    }
  } else {
    results.scipy_message = "scipy peer not run (--no-scipy).";
  }
  if (!results.scipy_message.empty()) results.skipped.push_back(results.scipy_message);
  check_stop();
  if (options.real_data) {
    results.real_data.push_back(broad_section(options.broad_file));
    if (!options.broad_note.empty()) {
      RealDataSection& broad = results.real_data.back();
      broad.messages.insert(broad.messages.begin(), options.broad_note);
      const std::string title = "### BROAD trial 05: still segments\n\n";
      if (broad.markdown.rfind(title, 0) == 0) {
        broad.markdown.insert(title.size(), "**" + options.broad_note + "**\n\n");
      }
    }
    check_stop();
    results.real_data.push_back(trajectory_section(options.trajectory_dir));
    for (const auto& s : results.real_data) {
      for (const auto& m : s.messages) {
        say(m);
        results.skipped.push_back(m);
      }
    }
  } else {
    results.skipped.push_back("real data (BROAD, TUM, EuRoC) not run (--no-real-data)");
  }
  check_stop();
  results.breakdowns = breakdown_points(results.records);
  results.recommendations = recommend(results.records, results.breakdowns);
  results.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return results;
}

// ---- rendering ---------------------------------------------------------------------

std::string scipy_table(const std::vector<PeerComparison>& rows) {
  if (rows.empty()) return "";
  std::ostringstream o;
  o << "| task | sweep | sigma (deg) | N | trials | rotkit method | rotkit RMS (deg) | scipy RMS (deg) | max "
       "disagreement (deg) | rotkit s/solve | scipy s/solve | scipy / rotkit time |\n"
       "|---|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    o << "| " << to_string(r.cell.task) << " | " << r.cell.sweep << " | " << fmt("%g", r.cell.sigma_deg) << " | "
      << r.cell.n << " | " << r.trials << " | " << r.rotkit_method << " | " << fmt("%.4g", r.rotkit_rms_deg) << " | "
      << fmt("%.4g", r.peer_rms_deg) << " | " << fmt("%.1e", r.max_disagreement_deg) << " | "
      << fmt("%.2e", r.rotkit_seconds) << " | " << fmt("%.2e", r.peer_seconds) << " | "
      << fmt("%.1f", r.peer_seconds / r.rotkit_seconds) << " |\n";
  }
  return o.str();
}


std::string accuracy_markdown(const AccuracyResults& results, const std::set<std::string>& plots) {
  const std::vector<Record>& records = results.records;
  const std::vector<Breakdown>& breakdowns = results.breakdowns;
  const std::vector<Cell>& grid = results.grid;
  const bool quick = results.quick;
  std::ostringstream md;
  md << "## Accuracy\n\nGenerated by `rotkit bench accuracy" << (quick ? " --quick" : "") << "` in "
     << fmt("%.0f", results.seconds) << " s (" << grid.size() << " cells, " << records.size() << " records). "
     << machine_markdown(results.machine) << "\n"
     << "Each cell draws seeded trials (the same problems for every method); the error of a trial is the geodesic "
        "angle |log(R_true^T R_est)|. RMS, median and 95th percentile are over the trials. The limit is computed "
        "per trial and combined as the root mean square over the trials:\n\n"
        "- averaging, isotropic Gaussian tangent noise (sigma per axis): sqrt(3) sigma / sqrt(N) (first-order "
        "Cramer-Rao bound);\n"
        "- averaging, heavy-tailed noise (multivariate Student t, 3 degrees of freedom, scale sigma): "
        "sqrt(3 (nu + 5) / (nu + 3)) sigma / sqrt(N) = 2 sigma / sqrt(N); bounded-angle noise has no regular CRB "
        "(no limit);\n"
        "- point sets (source uniform in [-1, 1]^3, RMS radius 1, coordinate noise s = sigma in radians, "
        "translation estimated): the Cramer-Rao bound s sqrt(trace(H^-1)), H = sum (|c_i|^2 I - c_i c_i^T) over the "
        "centered source points;\n"
        "- Wahba (one sensor, tangential noise sigma, QUEST model): sqrt(trace P), P = (sum sigma^-2 (I - b_i b_i^T))^-1 "
        "(Shuster and Oh 1981);\n"
        "- with outliers, the limit of the inliers alone (an oracle that knows them).\n\n"
        "Robust means use the loss scale 2 sqrt(3) sigma (twice an inlier's RMS residual; sigma known to the "
        "benchmark). The outlier-robust fits use the same knowledge: RANSAC (OpenGV sample consensus, then Kabsch / "
        "q-method on the inliers) with the inlier threshold 3x an inlier's RMS residual (sqrt(3) s for points, "
        "sqrt(2) sigma for directions), Ceres with a Cauchy loss of scale 2x that, started from the least-squares fit. "
        "Times are the median over the trials of one solve, on a shared machine; under each time table a list says "
        "what one solve includes. The means are timed twice on the same problems: the whole call, as `rotkit "
        "average` reports it (the rotation and its diagnostics: residuals, covariance, uniqueness ball, robust "
        "weights), and the rotation alone (`MeanOptions::rotation_only`); the diagnostics can cost far more than "
        "the rotation (the uniqueness ball's search when the samples spread widely or hold outliers). Every peer "
        "sees every trial of the cells it runs in (scipy up to N = 10^4), so its errors compare with rotkit's "
        "directly; a row measured on another number of trials would say so in its cells. Each plot shows the RMS "
        "error (left) and, where the cell has a limit, error / limit (right), where lines that overlap on the "
        "log scale come apart. The breakdown point is the smallest outlier fraction swept at which the median error exceeds "
        "10x the limit. Peers marked `peer` implement the same estimator: eigen-umeyama and opengv-threept_arun "
        "(Kabsch), opengv-rotationOnly (Arun's SVD on centered bearing vectors: not exactly Wahba's estimator), "
        "scipy-mean (quaternion-eigen), scipy-align_vectors (Kabsch / SVD). Ceres' rotation.h conversions are "
        "timed and checked near pi in the representation scorecard (`rotkit bench scorecard`). Raw results: [results.json](results.json), "
        "[results.csv](results.csv).\n\n";
  if (plots.count("headline.png")) md << "![headline](headline.png)\n\n";
  for (Task task : {Task::average, Task::fit, Task::wahba}) {
    bool any = false;
    for (const auto& r : records) any = any || r.task == task;
    if (!any) continue;
    md << "### " << task_title(task) << "\n\n";
    for (NoiseKind noise : {NoiseKind::gaussian, NoiseKind::bounded, NoiseKind::heavy}) {
      for (const std::string sweep : {"noise", "n", "outliers"}) {
        const std::string rms = sweep_table(records, task, sweep, noise, "rms");
        if (rms.empty()) continue;
        md << "#### " << sweep_title(sweep) << ", " << to_string(noise) << " noise";
        for (const auto& c : grid) {
          if (c.task == task && c.sweep == sweep && c.noise == noise) {
            md << (sweep == "noise" ? " (N = " + std::to_string(c.n) + ")"
                                    : " (sigma = " + fmt("%g", c.sigma_deg) + " deg" +
                                          (sweep == "n" ? ")" : ", N = " + std::to_string(c.n) + ")"));
            break;
          }
        }
        md << "\n\n";
        const std::string plot = std::string(to_string(task)) + "_" + sweep + "_" + to_string(noise) + ".png";
        if (plots.count(plot)) md << "![" << plot << "](" << plot << ")\n\n";
        md << "RMS error (deg):\n\n" << rms << "\n";
        const std::string ratio = sweep_table(records, task, sweep, noise, "ratio");
        bool any_limit = false;
        for (const auto& r : records) {
          any_limit = any_limit || (r.task == task && r.sweep == sweep && r.noise == noise && r.limit_deg);
        }
        if (any_limit) md << "Error / limit:\n\n" << ratio << "\n";
        const std::string whole = sweep_table(records, task, sweep, noise, "seconds");
        const std::string rotation_only = sweep_table(records, task, sweep, noise, "seconds_rotation_only");
        md << "Seconds per solve" << (rotation_only.empty() ? "" : ", the whole call")
           << " (median over the trials; what one solve includes is listed below):\n\n"
           << whole << "\n";
        if (!rotation_only.empty()) {
          md << "Seconds per solve, the rotation only (`MeanOptions::rotation_only`: no residuals, covariance, "
                "uniqueness ball or outlier list; the same problems):\n\n"
             << rotation_only << "\n";
        }
        md << timed_list(records, task, sweep, noise) << "\n";
      }
    }
    std::vector<Breakdown> own;
    for (const auto& b : breakdowns) {
      if (b.task == task) own.push_back(b);
    }
    if (!own.empty()) md << "Breakdown points (median error > 10x limit):\n\n" << breakdown_table(own) << "\n";
  }
  md << "### scipy in the same run\n\n"
        "The same problems (every trial of each Gaussian cell up to N = 10^4) solved by scipy and by the rotkit "
        "method of the same estimator; both times are the best of 1 to 5 repetitions of one solve: for the mean "
        "the rotation only on both sides (rotkit's quat-eigen with `rotation_only`, scipy's from_quat + mean), for "
        "the fits rotkit's whole FitResult against scipy's rotation and rssd.\n\n";
  if (!results.scipy_message.empty()) md << results.scipy_message << "\n\n";
  md << scipy_table(results.scipy) << "\n";
  return md.str();
}


std::string real_data_markdown(const AccuracyResults& results) {
  std::ostringstream md;
  md << "## Real data\n\nGenerated by `rotkit bench accuracy`. " << machine_markdown(results.machine) << "\n";
  if (results.real_data.empty()) md << "Not run (--no-real-data).\n";
  for (const auto& s : results.real_data) md << s.markdown << "\n";
  return md.str();
}

std::string accuracy_results_json(const AccuracyResults& results) {
  const auto& breakdowns = results.breakdowns;
  const auto& peers = results.scipy;
  const auto& real = results.real_data;
  std::ostringstream js;
  js << "{\"generator\": \"rotkit bench accuracy" << (results.quick ? " --quick" : "") << "\", \"machine\": "
     << machine_json(results.machine) << ", \"seconds\": " << json_number(results.seconds) << ",\n\"records\": "
     << records_json(results.records) << ", \"breakdown\": [";
  for (std::size_t i = 0; i < breakdowns.size(); ++i) {
    js << (i ? ", " : "") << "{\"task\": " << json_string(to_string(breakdowns[i].task))
       << ", \"method\": " << json_string(breakdowns[i].method)
       << ", \"fraction\": " << json_number(breakdowns[i].fraction)
       << ", \"largest_swept\": " << json_number(breakdowns[i].largest_swept) << "}";
  }
  js << "],\n\"scipy\": [";
  for (std::size_t i = 0; i < peers.size(); ++i) {
    const auto& p = peers[i];
    js << (i ? ", " : "") << "{\"task\": " << json_string(to_string(p.cell.task))
       << ", \"sweep\": " << json_string(p.cell.sweep) << ", \"sigma_deg\": " << json_number(p.cell.sigma_deg)
       << ", \"n\": " << p.cell.n << ", \"trials\": " << p.trials << ", \"rotkit_method\": " << json_string(p.rotkit_method)
       << ", \"rotkit_rms_deg\": " << json_number(p.rotkit_rms_deg)
       << ", \"scipy_rms_deg\": " << json_number(p.peer_rms_deg)
       << ", \"max_disagreement_deg\": " << json_number(p.max_disagreement_deg)
       << ", \"rotkit_seconds\": " << json_number(p.rotkit_seconds)
       << ", \"scipy_seconds\": " << json_number(p.peer_seconds) << "}";
  }
  js << "],\n\"real_data\": {\"broad\": " << (real.size() > 0 ? real[0].json : "null")
     << ", \"trajectories\": " << (real.size() > 1 ? real[1].json : "null") << "}}\n";
  return js.str();
}

std::set<std::string> render_accuracy_plots(const std::string& python, const std::string& scripts_dir,
                                            const std::string& results_json, const std::string& out_dir,
                                            const std::string& log_file, const std::atomic<bool>* stop,
                                            const std::function<void(const std::string&)>& message) {
  if (scripts_dir.empty()) {
    if (message) message("plots skipped: " + std::string(kNoScripts));
    return {};
  }
  return run_plot_script(python, scripts_dir + "/bench_plots.py", results_json, out_dir, log_file, stop, message);
}

std::set<std::string> run_plot_script(const std::string& python, const std::string& script,
                                      const std::string& results_json, const std::string& out_dir,
                                      const std::string& log_file, const std::atomic<bool>* stop,
                                      const std::function<void(const std::string&)>& message) {
  const std::string cmd = shell_quote(python) + " " + shell_quote(script) + " " + shell_quote(results_json) + " " +
                          shell_quote(out_dir) + " > " + shell_quote(log_file) + " 2>&1";
  const int status = run_shell(cmd, stop);
  if ((stop && stop->load()) || child_interrupted(status)) throw Interrupted{};
  const std::string log = file_exists(log_file) ? read_text_file(log_file) : std::string();
  if (status != 0 && message) {
    std::string text = log;
    while (!text.empty() && text.back() == '\n') text.pop_back();
    message("plots skipped: " + text);
  }
  std::set<std::string> plots;
  std::istringstream names(log);
  std::string name;
  while (std::getline(names, name)) {
    if (name.size() > 4 && name.substr(name.size() - 4) == ".png" && file_exists(out_dir + "/" + name)) {
      plots.insert(name);
    }
  }
  return plots;
}

}  // namespace bench
}  // namespace rotkit
