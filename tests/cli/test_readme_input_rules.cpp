// The README's "Input rules" section is checked, line by line: every command of
// its first ```sh block runs as written (bash, in a scratch folder, with the
// built `rotkit` first on PATH and the built Python package on PYTHONPATH) and
// must end as its trailing comment says:
//   COMMAND   # exit N                 exit code N
//   COMMAND   # exit N: TEXT           ... and TEXT somewhere in stderr
//   COMMAND   # raises NAME            (Python) exit 1 and "rotkit.NAME" or "NAME:" in stderr
// so the documented rules cannot drift from what the tool does.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace {

struct Rule {
  int line = 0;
  std::string command;
  int exit_code = 0;
  std::string stderr_text;  // expected in stderr; empty: anything
  bool python = false;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::vector<Rule> readme_rules(std::string* error) {
  std::ifstream in(std::string(ROTKIT_SOURCE_DIR) + "/README.md");
  if (!in) {
    *error = "README.md not found";
    return {};
  }
  std::vector<Rule> rules;
  std::string text;
  int n = 0;
  bool in_section = false, in_block = false;
  while (std::getline(in, text)) {
    ++n;
    if (text.rfind("## ", 0) == 0) {
      if (in_section) break;
      in_section = text == "## Input rules";
      continue;
    }
    if (!in_section) continue;
    if (text.rfind("```", 0) == 0) {
      if (in_block) break;  // the first block only
      in_block = text == "```sh";
      continue;
    }
    if (!in_block || trim(text).empty() || trim(text)[0] == '#') continue;
    // The expectation is the last " # " comment of the line.
    const auto hash = text.rfind("  # ");
    if (hash == std::string::npos) {
      *error = "README.md:" + std::to_string(n) + ": no '# exit N' or '# raises NAME' comment";
      return {};
    }
    Rule r;
    r.line = n;
    r.command = trim(text.substr(0, hash));
    const std::string expect = trim(text.substr(hash + 3));
    if (expect.rfind("exit ", 0) == 0) {
      r.exit_code = std::atoi(expect.c_str() + 5);
      const auto colon = expect.find(':');
      if (colon != std::string::npos) r.stderr_text = trim(expect.substr(colon + 1));
    } else if (expect.rfind("raises ", 0) == 0) {
      r.python = true;
      r.exit_code = 1;
      r.stderr_text = trim(expect.substr(7));
    } else {
      *error = "README.md:" + std::to_string(n) + ": cannot read the expectation '" + expect + "'";
      return {};
    }
    rules.push_back(r);
  }
  if (rules.empty()) *error = "README.md has no ```sh block under '## Input rules'";
  return rules;
}

std::string dirname_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

TEST(ReadmeInputRules, EveryDocumentedRuleHolds) {
  std::string error;
  const std::vector<Rule> rules = readme_rules(&error);
  ASSERT_TRUE(error.empty()) << error;
  ASSERT_GE(rules.size(), 10u) << "the input rules should show each kind of input";

  const std::string cli_dir = dirname_of(ROTKIT_CLI_PATH);
  const std::string python_dir = dirname_of(cli_dir) + "/python";
  const bool have_python = std::ifstream(python_dir + "/rotkit/__init__.py").good();
  const std::string dir = rotkit_test::scratch_dir("readme_rules");
  int python_skipped = 0;
  for (const Rule& r : rules) {
    if (r.python && !have_python) {
      ++python_skipped;
      continue;
    }
    // In a sanitizer build the instrumented Python extension needs the
    // sanitizer runtime preloaded into the interpreter (scripts/sanitize.sh).
    const std::string preload = ROTKIT_PYTHON_TEST_PRELOAD;
    const bool python_line = r.command.rfind("python3 ", 0) == 0;
    const std::string prefix =
        python_line && !preload.empty() ? "export LD_PRELOAD='" + preload + "' ASAN_OPTIONS=detect_leaks=0\n" : "";
    rotkit_test::write_file(dir + "/cmd.sh", prefix + r.command + "\n");
    const std::string run = "cd '" + dir + "' && PATH='" + cli_dir + "':/usr/bin:/bin PYTHONPATH='" + python_dir +
                            "' PYTHONDONTWRITEBYTECODE=1 bash cmd.sh < /dev/null > out.txt 2> err.txt";
    const int status = std::system(run.c_str());
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    const std::string err = rotkit_test::read_file(dir + "/err.txt");
    EXPECT_EQ(code, r.exit_code) << "README.md:" << r.line << ": " << r.command << "\nstderr: " << err;
    if (r.python) {
      EXPECT_TRUE(err.find("rotkit." + r.stderr_text) != std::string::npos ||
                  err.find(r.stderr_text + ":") != std::string::npos)
          << "README.md:" << r.line << ": " << r.command << " should raise " << r.stderr_text << "\nstderr: " << err;
    } else if (!r.stderr_text.empty()) {
      EXPECT_NE(err.find(r.stderr_text), std::string::npos)
          << "README.md:" << r.line << ": " << r.command << "\nstderr should contain '" << r.stderr_text
          << "'\nstderr: " << err;
    }
    if (code == 2) {  // exit 2 always says what is wrong
      EXPECT_FALSE(trim(err).empty()) << "README.md:" << r.line << ": exit 2 without a message";
    }
  }
  std::system(("rm -rf '" + dir + "'").c_str());
  if (python_skipped) GTEST_SKIP() << python_skipped << " Python rules skipped: the Python package is not built";
}

}  // namespace
