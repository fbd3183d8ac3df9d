#include "cli_common.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <unistd.h>

#include "rotkit/bench/report.h"

namespace rotkit {
namespace cli {

Args::Args(int argc, char** argv, const std::vector<OptionSpec>& specs, int max_positionals) {
  std::map<std::string, const OptionSpec*> by_name;
  for (const auto& s : specs) {
    by_name[s.name] = &s;
    if (!s.default_value.empty()) defaults_[s.name] = s.default_value;
  }
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      help_ = true;
      continue;
    }
    if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
      std::string value;
      bool inline_value = false;
      const auto eq = a.find('=');
      if (eq != std::string::npos) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
        inline_value = true;
      }
      const auto it = by_name.find(a);
      if (it == by_name.end()) throw UsageError("unknown option " + a);
      if (it->second->value_name.empty()) {
        if (inline_value) throw UsageError(a + " takes no value");
        values_[a] = "1";
      } else {
        if (!inline_value) {
          if (i + 1 >= argc) throw UsageError(a + " needs a value (" + it->second->value_name + ")");
          value = argv[++i];
        }
        values_[a] = value;
      }
      continue;
    }
    if (a.size() > 1 && a[0] == '-' && a != "-") {
      // Short options are the declared ones with a one-letter alias, e.g. -o.
      const auto it = by_name.find(a);
      if (it == by_name.end()) throw UsageError("unknown option " + a);
      if (it->second->value_name.empty()) {
        values_[a] = "1";
      } else {
        if (i + 1 >= argc) throw UsageError(a + " needs a value (" + it->second->value_name + ")");
        values_[a] = argv[++i];
      }
      continue;
    }
    positionals_.push_back(a);
  }
  if (static_cast<int>(positionals_.size()) > max_positionals) {
    throw UsageError("too many arguments: '" + positionals_.back() + "'");
  }
}

std::string Args::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end()) return it->second;
  auto d = defaults_.find(name);
  return d != defaults_.end() ? d->second : std::string();
}

double Args::get_double(const std::string& name) const {
  const std::string s = get(name);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) {
    throw UsageError(name + " needs a finite number, not '" + s + "'");
  }
  return v;
}

long long Args::get_int(const std::string& name) const {
  const std::string s = get(name);
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) {
    throw UsageError(name + " needs a whole number, not '" + s + "'");
  }
  return v;
}

void print_help(std::ostream& out, const std::string& usage, const std::string& description,
                const std::vector<OptionSpec>& specs) {
  out << "usage: " << usage << "\n\n" << description << "\n\noptions:\n";
  for (const auto& s : specs) {
    std::string left = "  " + s.name + (s.value_name.empty() ? "" : " " + s.value_name);
    out << std::left << std::setw(30) << left << " " << s.help;
    if (!s.default_value.empty()) out << " (default " << s.default_value << ")";
    out << "\n";
  }
  out << std::left << std::setw(30) << "  -h, --help" << " this help\n";
}

AtomicOutput::AtomicOutput(const std::string& path) : path_(path) {
  if (path_.empty() || path_ == "-") return;
  temp_path_ = path_ + ".tmp." + std::to_string(::getpid());
  file_ = std::make_unique<std::ofstream>(temp_path_, std::ios::binary | std::ios::trunc);
  if (!*file_) throw std::runtime_error(path_ + ": cannot open for writing");
}

AtomicOutput::~AtomicOutput() {
  if (file_ && !committed_) {
    file_->close();
    std::remove(temp_path_.c_str());
  }
}

std::ostream& AtomicOutput::stream() { return file_ ? static_cast<std::ostream&>(*file_) : std::cout; }

void AtomicOutput::commit() {
  if (!file_) {
    std::cout.flush();
    if (!std::cout) throw std::runtime_error("error writing to standard output");
    committed_ = true;
    return;
  }
  file_->flush();
  const bool ok = static_cast<bool>(*file_);
  file_->close();
  if (!ok || std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    std::remove(temp_path_.c_str());
    throw std::runtime_error(path_ + ": write failed");
  }
  committed_ = true;
}

std::string format_double(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v == 0.0 ? 0.0 : v);  // no "-0"
  return buf;
}

// One JSON string escaper for the tool and its benchmark reports.
std::string json_escape(const std::string& s) { return bench::json_string(s); }

std::string json_number(double v) { return std::isfinite(v) ? format_double(v) : "null"; }

JsonObject& JsonObject::add(const std::string& key, double v) {
  fields_.emplace_back(key, json_number(v));
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, long long v) {
  fields_.emplace_back(key, std::to_string(v));
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, bool v) {
  fields_.emplace_back(key, v ? "true" : "false");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const std::string& v) {
  fields_.emplace_back(key, json_escape(v));
  return *this;
}
JsonObject& JsonObject::add_null(const std::string& key) {
  fields_.emplace_back(key, "null");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_number(v[i]);
  fields_.emplace_back(key, s + "]");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const std::vector<long long>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  fields_.emplace_back(key, s + "]");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    s += r ? ", [" : "[";
    for (Eigen::Index c = 0; c < m.cols(); ++c) s += (c ? ", " : "") + json_number(m(r, c));
    s += "]";
  }
  fields_.emplace_back(key, s + "]");
  return *this;
}
JsonObject& JsonObject::add_raw(const std::string& key, const std::string& json) {
  fields_.emplace_back(key, json);
  return *this;
}
std::string JsonObject::str() const {
  std::string s = "{";
  for (std::size_t i = 0; i < fields_.size(); ++i) {
    s += (i ? ", " : "") + json_escape(fields_[i].first) + ": " + fields_[i].second;
  }
  return s + "}";
}

}  // namespace cli
}  // namespace rotkit
