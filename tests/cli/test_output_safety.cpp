// What `-o FILE` does to the file system, for every kind of target: regular
// files are replaced atomically with their mode and owner kept, symbolic links
// are followed and kept, FIFOs and devices are written through and never
// replaced; failures and signals leave no temporary file; several outputs
// appear together or not at all; a missing folder or input file is exit 2
// with the system's reason; a full standard output is an error.
#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cli_runner.h"

using rotkit_test::read_file;
using rotkit_test::run_cli;
using rotkit_test::scratch_dir;
using rotkit_test::write_file;
using rotkit_test::quoted;

namespace {

const char* kQuatCsv = "1,0,0,0\n0,1,0,0\n";

std::set<std::string> entries(const std::string& dir) { return rotkit_test::directory_entries(dir); }

struct stat lstat_of(const std::string& path) {
  struct stat st {};
  EXPECT_EQ(::lstat(path.c_str(), &st), 0) << path << ": " << std::strerror(errno);
  return st;
}

// `rotkit ARGS` with standard output going where `redirect` says (shell text).
int run_with_stdout(const std::string& args, const std::string& redirect) {
  const std::string cmd = std::string("'") + ROTKIT_CLI_PATH + "' " + args + " < /dev/null 2>/dev/null " + redirect;
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}


// A private character device in `dir`: the same driver as /dev/null (1, 3)
// or /dev/full (1, 7). A build that replaces devices then replaces this one,
// never the system's. Without root mknod fails, but then /dev cannot be
// written either and the system's node is safe to use.
std::string device_node(const std::string& dir, const char* name, unsigned minor) {
  const std::string path = dir + "/" + name;
  if (::mknod(path.c_str(), S_IFCHR | 0666, makedev(1, minor)) == 0) return path;
  return std::string("/dev/") + name;
}

bool is_char_device(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0 && S_ISCHR(st.st_mode);
}

TEST(CliOutputSafety, FifoIsWrittenThroughAndStaysAFifo) {
  const std::string dir = scratch_dir("out_fifo");
  const std::string fifo = dir + "/pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  // A second name for the FIFO, elsewhere: if rotkit replaced the FIFO, the
  // reader still waiting on it is released through this one.
  const std::string spare = scratch_dir("out_fifo_spare") + "/pipe";
  ASSERT_EQ(::link(fifo.c_str(), spare.c_str()), 0);
  std::string received;
  std::thread reader([&] { received = read_file(spare); });  // blocks until a writer opens it
  const auto r = run_cli("convert --from quat --to matrix -o " + quoted(fifo), kQuatCsv);
  const int release = ::open(spare.c_str(), O_WRONLY | O_NONBLOCK);  // ENXIO when the reader is done
  if (release >= 0) ::close(release);
  reader.join();
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(S_ISFIFO(lstat_of(fifo).st_mode)) << "the FIFO was replaced";
  // The identity and the rotation by pi about x, row-major.
  EXPECT_EQ(received, "1,0,0,0,1,0,0,0,1\n1,0,0,0,-1,0,0,0,-1\n");
  EXPECT_EQ(entries(dir), (std::set<std::string>{"pipe"})) << "a temporary file was left";
}

TEST(CliOutputSafety, DevNullStaysACharacterDevice) {
  const std::string dir = scratch_dir("out_devnull");
  const std::string null_node = device_node(dir, "null", 3);
  const char* points = "1 0 0 1 0 0\n0 1 0 0 1 0\n0 0 1 0 0 1\n";
  bool all_kept = true;
  for (const char* sub : {"convert --from quat --to quat", "average", "fit", "interpolate --steps 3"}) {
    const auto r = run_cli(std::string(sub) + " -o " + quoted(null_node), std::string(sub) == "fit" ? points : kQuatCsv);
    EXPECT_EQ(r.exit_code, 0) << sub << ": " << r.err;
    const bool kept = is_char_device(null_node);
    EXPECT_TRUE(kept) << sub << " replaced the device node " << null_node;
    all_kept = all_kept && kept;
  }
  // The system's /dev/null only once the private node was kept.
  ASSERT_TRUE(all_kept) << "not trying /dev/null with a build that replaces device nodes";
  const auto r = run_cli("convert --from quat --to quat -o /dev/null", kQuatCsv);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (!is_char_device("/dev/null") && ::geteuid() == 0) {  // put the system's node back
    ::unlink("/dev/null");
    ::mknod("/dev/null", S_IFCHR | 0666, makedev(1, 3));
    ::chmod("/dev/null", 0666);
    ADD_FAILURE() << "-o /dev/null replaced /dev/null (restored)";
  }
  EXPECT_TRUE(is_char_device("/dev/null"));
}

TEST(CliOutputSafety, DevStdoutIsTheOpenStandardOutput) {
  const std::string dir = scratch_dir("out_devstdout");
  const std::string in = dir + "/q.csv";
  write_file(in, kQuatCsv);
  const std::string rotkit = std::string("'") + ROTKIT_CLI_PATH + "' convert --from quat --to quat " + quoted(in);
  // Into a pipe: /proc/self/fd/1 links to "pipe:[...]", which is no path.
  const std::string piped = dir + "/piped.txt";
  EXPECT_EQ(std::system((rotkit + " -o /dev/fd/1 | cat > " + quoted(piped)).c_str()), 0);
  EXPECT_EQ(read_file(piped), "1,0,0,0\n0,1,0,0\n");
  // Into a file opened for appending: appended, the file is not replaced.
  const std::string log = dir + "/log.txt";
  write_file(log, "earlier\n");
  const ino_t inode = lstat_of(log).st_ino;
  // (Links of our own to /proc/self/fd/N stand for /dev/stdout and /dev/stderr:
  // a build that replaces links must not replace the system's.)
  const std::string my_stdout = dir + "/stdout", my_stderr = dir + "/stderr";
  ASSERT_EQ(::symlink("/proc/self/fd/1", my_stdout.c_str()), 0);
  ASSERT_EQ(::symlink("/proc/self/fd/2", my_stderr.c_str()), 0);
  for (const std::string& name : {my_stdout, std::string("/dev/fd/1"), std::string("/proc/self/fd/1")}) {
    EXPECT_EQ(std::system((rotkit + " -o " + quoted(name) + " >> " + quoted(log)).c_str()), 0) << name;
  }
  EXPECT_EQ(read_file(log), "earlier\n"
                            "1,0,0,0\n0,1,0,0\n1,0,0,0\n0,1,0,0\n1,0,0,0\n0,1,0,0\n");
  EXPECT_EQ(lstat_of(log).st_ino, inode);
  // Standard error, and a descriptor that is not open.
  const std::string err = dir + "/err.txt";
  EXPECT_EQ(std::system((rotkit + " -o " + quoted(my_stderr) + " 2> " + quoted(err)).c_str()), 0);
  EXPECT_TRUE(S_ISLNK(lstat_of(my_stderr).st_mode));
  EXPECT_EQ(read_file(err), "1,0,0,0\n0,1,0,0\n");
  const auto closed = run_cli("convert --from quat --to quat -o /dev/fd/9", kQuatCsv);
  EXPECT_EQ(closed.exit_code, 2);
  EXPECT_NE(closed.err.find(std::string("/dev/fd/9: cannot write: ") + std::strerror(EBADF)), std::string::npos)
      << closed.err;
}

TEST(CliOutputSafety, FullDeviceIsAnErrorWithTheReason) {
  const std::string full = device_node(scratch_dir("out_devfull"), "full", 7);
  const auto r = run_cli("convert --from quat --to quat -o " + quoted(full), kQuatCsv);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(full + ": cannot write: " + std::string(std::strerror(ENOSPC))), std::string::npos) << r.err;
  EXPECT_TRUE(is_char_device(full));
}

TEST(CliOutputSafety, SymbolicLinkIsFollowedAndKept) {
  const std::string dir = scratch_dir("out_symlink");
  ::mkdir((dir + "/sub").c_str(), 0755);
  write_file(dir + "/sub/real.csv", "old\n");
  ASSERT_EQ(::chmod((dir + "/sub/real.csv").c_str(), 0600), 0);
  // A chain: link1 -> sub/link2 -> real.csv (relative to sub/).
  ASSERT_EQ(::symlink("real.csv", (dir + "/sub/link2").c_str()), 0);
  ASSERT_EQ(::symlink("sub/link2", (dir + "/link1").c_str()), 0);
  const auto r = run_cli("convert --from quat --to quat -o " + quoted(dir + "/link1"), kQuatCsv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(S_ISLNK(lstat_of(dir + "/link1").st_mode));
  EXPECT_TRUE(S_ISLNK(lstat_of(dir + "/sub/link2").st_mode));
  const struct stat real = lstat_of(dir + "/sub/real.csv");
  EXPECT_TRUE(S_ISREG(real.st_mode));
  EXPECT_EQ(real.st_mode & 07777, 0600u);
  EXPECT_EQ(read_file(dir + "/sub/real.csv"), "1,0,0,0\n0,1,0,0\n");
  EXPECT_EQ(entries(dir), (std::set<std::string>{"link1", "sub"}));
  EXPECT_EQ(entries(dir + "/sub"), (std::set<std::string>{"link2", "real.csv"}));

  // A dangling link: its target is created, the link stays.
  ASSERT_EQ(::symlink("new.csv", (dir + "/dangling").c_str()), 0);
  const auto d = run_cli("convert --from quat --to quat -o " + quoted(dir + "/dangling"), kQuatCsv);
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_TRUE(S_ISLNK(lstat_of(dir + "/dangling").st_mode));
  EXPECT_EQ(read_file(dir + "/new.csv"), "1,0,0,0\n0,1,0,0\n");

  // A link to a null device: written through, the device stays.
  const std::string null_node = device_node(scratch_dir("out_symlink_dev"), "null", 3);
  ASSERT_EQ(::symlink(null_node.c_str(), (dir + "/to_null").c_str()), 0);
  EXPECT_EQ(run_cli("convert --from quat --to quat -o " + quoted(dir + "/to_null"), kQuatCsv).exit_code, 0);
  EXPECT_TRUE(is_char_device(null_node));
  EXPECT_TRUE(S_ISLNK(lstat_of(dir + "/to_null").st_mode));

  // A loop is an error, not a hang.
  ASSERT_EQ(::symlink("loop_b", (dir + "/loop_a").c_str()), 0);
  ASSERT_EQ(::symlink("loop_a", (dir + "/loop_b").c_str()), 0);
  const auto loop = run_cli("convert --from quat --to quat -o " + quoted(dir + "/loop_a"), kQuatCsv);
  EXPECT_EQ(loop.exit_code, 2);
  EXPECT_NE(loop.err.find(std::strerror(ELOOP)), std::string::npos) << loop.err;
}

TEST(CliOutputSafety, ExistingFileKeepsItsModeAndNewFilesFollowTheUmask) {
  const std::string dir = scratch_dir("out_mode");
  for (const mode_t mode : {0600u, 0640u, 0604u, 0755u}) {
    const std::string path = dir + "/out_" + std::to_string(mode);
    write_file(path, "old\n");
    ASSERT_EQ(::chmod(path.c_str(), mode), 0);
    const auto r = run_cli("average -o " + quoted(path), kQuatCsv);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(lstat_of(path).st_mode & 07777, mode);
    EXPECT_NE(read_file(path).find("\"quaternion\""), std::string::npos);
  }
  const mode_t mask = ::umask(0);
  ::umask(mask);
  const std::string fresh = dir + "/fresh.json";
  ASSERT_EQ(run_cli("average -o " + quoted(fresh), kQuatCsv).exit_code, 0);
  EXPECT_EQ(lstat_of(fresh).st_mode & 07777, 0666u & ~mask);
}

TEST(CliOutputSafety, ExistingFileKeepsItsOwner) {
  if (::geteuid() != 0) GTEST_SKIP() << "giving a file to another owner needs root";
  const std::string dir = scratch_dir("out_owner");
  const std::string path = dir + "/owned.csv";
  write_file(path, "old\n");
  ASSERT_EQ(::chown(path.c_str(), 12345, 23456), 0);
  const auto r = run_cli("convert --from quat --to quat -o " + quoted(path), kQuatCsv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const struct stat st = lstat_of(path);
  EXPECT_EQ(st.st_uid, 12345u);
  EXPECT_EQ(st.st_gid, 23456u);
  EXPECT_EQ(read_file(path), "1,0,0,0\n0,1,0,0\n");
}

TEST(CliOutputSafety, MissingOrUnwritableFolderIsExitTwoWithTheReason) {
  const std::string dir = scratch_dir("out_missing");
  const std::string missing = dir + "/no/such/folder/out";
  const std::string reason = std::string(": cannot write: ") + std::strerror(ENOENT);
  for (const std::string sub : {"convert --from quat --to quat", "average", "fit", "interpolate --steps 2"}) {
    const auto r = run_cli(sub + " -o " + quoted(missing), kQuatCsv);
    EXPECT_EQ(r.exit_code, 2) << sub << ": " << r.err;
    EXPECT_NE(r.err.find(missing + reason), std::string::npos) << sub << ": " << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  }
  const auto g = run_cli("generate orientations --n 3 -o " + quoted(missing));
  EXPECT_EQ(g.exit_code, 2) << g.err;
  EXPECT_NE(g.err.find(reason), std::string::npos) << g.err;

  // A directory as the target, and a file where a folder should be.
  const auto isdir = run_cli("average -o " + quoted(dir), kQuatCsv);
  EXPECT_EQ(isdir.exit_code, 2);
  EXPECT_NE(isdir.err.find(std::strerror(EISDIR)), std::string::npos) << isdir.err;
  write_file(dir + "/plain", "x");
  const auto notdir = run_cli("average -o " + quoted(dir + "/plain/out"), kQuatCsv);
  EXPECT_EQ(notdir.exit_code, 2);
  EXPECT_NE(notdir.err.find(std::strerror(ENOTDIR)), std::string::npos) << notdir.err;
  EXPECT_EQ(entries(dir), (std::set<std::string>{"plain"}));
}

// Runs `rotkit ARGS...` as the unprivileged user nobody (needs root) and
// returns its exit code; its standard error goes to `err_path`.
int run_as_nobody(const std::vector<std::string>& args, const std::string& err_path) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open("/dev/null", O_WRONLY);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(126);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(ROTKIT_CLI_PATH));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(ROTKIT_CLI_PATH, argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(CliOutputSafety, UnwritableFolderOrFileIsExitTwoWithTheReason) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to run as another user (root itself writes anywhere)";
  const std::string dir = scratch_dir("out_unwritable");  // root's, 0755: nobody may not write here
  ASSERT_EQ(::chmod(dir.c_str(), 0755), 0);
  const std::string in = dir + "/q.csv", err = scratch_dir("out_unwritable_err") + "/err.txt";
  write_file(in, kQuatCsv);
  ::chmod(in.c_str(), 0644);
  const std::string denied = std::string(": cannot write: ") + std::strerror(EACCES);
  EXPECT_EQ(run_as_nobody({"average", "-o", dir + "/new.json", in}, err), 2);
  EXPECT_NE(read_file(err).find(dir + "/new.json" + denied), std::string::npos) << read_file(err);
  // A file nobody may write, in a folder nobody may write: not replaced.
  const std::string locked = dir + "/locked.json";
  write_file(locked, "previous\n");
  ::chmod(locked.c_str(), 0644);
  EXPECT_EQ(run_as_nobody({"convert", "--from", "quat", "--to", "quat", "-o", locked, in}, err), 2);
  EXPECT_NE(read_file(err).find(locked + denied), std::string::npos) << read_file(err);
  EXPECT_EQ(read_file(locked), "previous\n");
  // An input nobody may read.
  const std::string secret = dir + "/secret.csv";
  write_file(secret, kQuatCsv);
  ::chmod(secret.c_str(), 0600);
  EXPECT_EQ(run_as_nobody({"average", secret}, err), 2);
  EXPECT_NE(read_file(err).find(secret + ": cannot read: " + std::strerror(EACCES)), std::string::npos)
      << read_file(err);
  EXPECT_EQ(entries(dir), (std::set<std::string>{"q.csv", "locked.json", "secret.csv"}));
}

TEST(CliOutputSafety, MissingOrUnreadableInputNamesTheReason) {
  const std::string dir = scratch_dir("in_missing");
  const std::string missing = dir + "/absent.csv";
  for (const std::string sub : {"convert --from quat --to quat", "average", "fit", "interpolate --steps 2",
                                "still-segments", "average --format tum", "interpolate --steps 2 --format tum"}) {
    const auto r = run_cli(sub + " " + quoted(missing));
    EXPECT_EQ(r.exit_code, 2) << sub;
    EXPECT_NE(r.err.find(missing + ": cannot read: " + std::strerror(ENOENT)), std::string::npos) << sub << ": " << r.err;
    const auto d = run_cli(sub + " " + quoted(dir));
    EXPECT_EQ(d.exit_code, 2) << sub;
    EXPECT_NE(d.err.find(dir + ": cannot read: " + std::strerror(EISDIR)), std::string::npos) << sub << ": " << d.err;
  }
  if (::geteuid() != 0) {  // root reads any file
    const std::string locked = dir + "/locked.csv";
    write_file(locked, kQuatCsv);
    ::chmod(locked.c_str(), 0);
    const auto r = run_cli("average " + quoted(locked));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find(std::strerror(EACCES)), std::string::npos) << r.err;
  }
}

TEST(CliOutputSafety, FailedRunLeavesTheTargetAndNoTemporaryFile) {
  const std::string dir = scratch_dir("out_failed");
  const std::string target = dir + "/out.csv";
  write_file(target, "previous\n");
  // The second row is no rotation: exit 2 after the output was opened.
  const auto r = run_cli("convert --from quat --to quat -o " + quoted(target), "1,0,0,0\n0,0,0,0\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(read_file(target), "previous\n");
  EXPECT_EQ(entries(dir), (std::set<std::string>{"out.csv"}));
  const auto f = run_cli("fit -o " + quoted(target), "1 2 3 4 5\n");
  EXPECT_EQ(f.exit_code, 2);
  EXPECT_EQ(read_file(target), "previous\n");
  EXPECT_EQ(entries(dir), (std::set<std::string>{"out.csv"}));
}

// Starts `rotkit ARGS...` with standard input a pipe that stays open, writes
// `input`, waits until a temporary file appears in `dir` beside `target`,
// sends `sig`, and returns the wait status.
int interrupt_while_reading(const std::vector<std::string>& args, const std::string& input, const std::string& dir,
                            const std::set<std::string>& before, int sig) {
  int in[2];
  if (::pipe(in) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid == 0) {
    // A test started as a background job inherits SIGINT ignored, and rotkit
    // keeps a signal its parent ignored (as a shell's job control expects):
    // start it with the default dispositions that the test is about.
    for (const int s : {SIGTERM, SIGINT, SIGHUP}) ::signal(s, SIG_DFL);
    ::dup2(in[0], 0);
    ::close(in[0]);
    ::close(in[1]);
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 1);
    ::dup2(devnull, 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(ROTKIT_CLI_PATH));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(ROTKIT_CLI_PATH, argv.data());
    ::_exit(127);
  }
  ::close(in[0]);
  EXPECT_EQ(::write(in[1], input.data(), input.size()), static_cast<ssize_t>(input.size()));
  bool temp_seen = false;
  for (int k = 0; k < 500 && !temp_seen; ++k) {  // up to 5 s
    temp_seen = entries(dir) != before;
    if (!temp_seen) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(temp_seen) << "rotkit never opened its temporary file";
  ::kill(pid, sig);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(in[1]);
  return status;
}

TEST(CliOutputSafety, SignalRemovesTheTemporaryFileAndLeavesTheTarget) {
  struct Run {
    std::vector<std::string> args;
    std::string first_rows;  // valid rows; the input then never ends
  };
  for (const int sig : {SIGTERM, SIGINT, SIGHUP}) {
    const std::string dir = scratch_dir("out_signal_" + std::to_string(sig));
    const std::string target = dir + "/out.csv";
    write_file(target, "previous\n");
    for (const Run& run : {Run{{"convert", "--from", "quat", "--to", "matrix", "-o", target}, "1 0 0 0\n"},
                           Run{{"fit", "-o", target}, "1 0 0 1 0 0\n"}, Run{{"average", "-o", target}, "1 0 0 0\n"},
                           Run{{"interpolate", "--steps", "5", "-o", target}, "1 0 0 0\n"}}) {
      const int status = interrupt_while_reading(run.args, run.first_rows, dir, {"out.csv"}, sig);
      // The default action, as if no handler had run: killed by the signal.
      EXPECT_TRUE(WIFSIGNALED(status)) << run.args[0] << " status " << status;
      if (WIFSIGNALED(status)) {
        EXPECT_EQ(WTERMSIG(status), sig) << run.args[0];
      }
      EXPECT_EQ(entries(dir), (std::set<std::string>{"out.csv"})) << run.args[0] << " signal " << sig;
      EXPECT_EQ(read_file(target), "previous\n") << run.args[0];
    }
  }
}

TEST(CliOutputSafety, GenerateWritesBothFilesOrNeither) {
  const std::string dir = scratch_dir("out_set");
  const std::string data = dir + "/data.csv";
  // FILE.truth cannot be opened (a directory): FILE is not written either.
  ::mkdir((data + ".truth").c_str(), 0755);
  const auto r = run_cli("generate orientations --n 5 -o " + quoted(data));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(entries(dir), (std::set<std::string>{"data.csv.truth"}));
  ::rmdir((data + ".truth").c_str());

  // FILE.truth fails only when flushed (a link to the full device): the old
  // FILE stays as it was, and no temporary file is left.
  write_file(data, "old data\n");
  const std::string full_node = device_node(scratch_dir("out_set_dev"), "full", 7);
  ASSERT_EQ(::symlink(full_node.c_str(), (data + ".truth").c_str()), 0);
  const auto full = run_cli("generate points --n 5 -o " + quoted(data));
  EXPECT_EQ(full.exit_code, 2) << full.err;
  EXPECT_NE(full.err.find(std::strerror(ENOSPC)), std::string::npos) << full.err;
  EXPECT_EQ(read_file(data), "old data\n");
  EXPECT_EQ(entries(dir), (std::set<std::string>{"data.csv", "data.csv.truth"}));
  ::unlink((data + ".truth").c_str());

  // FILE a link to FILE.truth: one file for two outputs is an error, not a lost one.
  const std::string same = dir + "/same.csv";
  write_file(same + ".truth", "old truth\n");
  ASSERT_EQ(::symlink("same.csv.truth", same.c_str()), 0);
  const auto one_file = run_cli("generate orientations --n 3 -o " + quoted(same));
  EXPECT_EQ(one_file.exit_code, 2) << one_file.err;
  EXPECT_NE(one_file.err.find("same file"), std::string::npos) << one_file.err;
  EXPECT_EQ(read_file(same + ".truth"), "old truth\n");
  ::unlink(same.c_str());
  ::unlink((same + ".truth").c_str());

  // And both are written when both can be.
  const auto ok = run_cli("generate vectors --n 5 -o " + quoted(data));
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(read_file(data), "old data\n");
  EXPECT_NE(read_file(data + ".truth").find("rotation_wxyz"), std::string::npos);
  EXPECT_EQ(entries(dir), (std::set<std::string>{"data.csv", "data.csv.truth"}));
}

TEST(CliOutputSafety, FullOrClosedStandardOutputIsAnError) {
  const std::string sample = std::string(ROTKIT_SOURCE_DIR) + "/data/samples/broad_trial05_excerpt.csv";
  const std::string quats = scratch_dir("stdout_full") + "/q.csv";
  write_file(quats, kQuatCsv);
  const std::vector<std::string> runs = {
      "still-segments " + quoted(sample),
      "still-segments --json " + quoted(sample),
      "average " + quoted(quats),
      "convert --from quat --to matrix " + quoted(quats),
      "interpolate --steps 100000 " + quoted(quats),  // more than one buffer
      "average --help",
      "generate --help",
      "bench --help",
      "--help",
  };
  for (const auto& args : runs) {
    EXPECT_EQ(run_with_stdout(args, "> /dev/null"), 0) << args;
    EXPECT_EQ(run_with_stdout(args, "> /dev/full"), 2) << args << " > /dev/full";
    EXPECT_EQ(run_with_stdout(args, ">&-"), 2) << args << " >&-";
  }
  const std::string err = quats + ".err";
  EXPECT_EQ(run_with_stdout("convert --from quat --to quat " + quoted(quats), "2> " + quoted(err) + " > /dev/full"), 2);
  EXPECT_NE(read_file(err).find(std::string("rotkit convert: error writing to standard output: ") + std::strerror(ENOSPC)),
            std::string::npos)
      << read_file(err);
}

TEST(CliOutputSafety, ClosedStandardStreamsDoNotLandInTheOutputFile) {
  const std::string dir = scratch_dir("stderr_closed");
  const std::string target = dir + "/out.json";
  const std::string quats = dir + "/q.csv";
  write_file(quats, "1,0,0,0\n0.8,0.6,0,0\n0.8,0,0.6,0\n");
  // With fd 2 closed the temporary file would become fd 2, and the warning
  // (no iteration allowed: not converged) would be written into it.
  const std::string cmd = std::string("'") + ROTKIT_CLI_PATH + "' average --max-iterations 0 -o " + quoted(target) +
                          " " + quoted(quats) + " < /dev/null > /dev/null 2>&-";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const std::string json = read_file(target);
  EXPECT_EQ(json.find('{'), 0u) << json;
  EXPECT_EQ(json.find("warning"), std::string::npos) << json;
  EXPECT_EQ(json.find('\n'), json.size() - 1) << "one JSON line: " << json;
}

}  // namespace
