// What every integration test shares: spawning the real binaries, a disktuned on a loopback port
// (one per suite in DisktuneTest), temporary folders, and readers of the client's JSON output.
#ifndef DISKTUNE_TESTS_INTEGRATION_INTEGRATION_TEST_UTIL_H_
#define DISKTUNE_TESTS_INTEGRATION_INTEGRATION_TEST_UTIL_H_

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

extern char** environ;

namespace disktune::integration {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

inline std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Spawns `argv` with stdout and stderr redirected to files; returns the pid (or -1).
inline pid_t Spawn(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// -1 when the process did not exit normally.
inline int WaitExitCode(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs disktune against `address` (no --server when empty); safe from several threads.
inline RunResult RunClient(const fs::path& dir, const std::string& address,
                           const std::vector<std::string>& args) {
  static std::atomic<int> counter{0};
  const int k = counter++;
  const fs::path out = dir / ("run" + std::to_string(k) + ".out");
  const fs::path err = dir / ("run" + std::to_string(k) + ".err");
  std::vector<std::string> argv = {DISKTUNE_PATH, "--timeout", "120"};
  if (!address.empty()) argv.insert(argv.end(), {"--server", address});
  argv.insert(argv.end(), args.begin(), args.end());
  RunResult result;
  const pid_t pid = Spawn(argv, out, err);
  if (pid < 0) return result;
  result.exit_code = WaitExitCode(pid);
  result.out = ReadText(out);
  result.err = ReadText(err);
  return result;
}

class Server {
 public:
  explicit Server(const fs::path& dir) : dir_(dir) {
    const fs::path port_file = dir_ / "port";
    // A data folder of its own: the default one is the user's.
    pid_ = Spawn({DISKTUNED_PATH, "--address", "127.0.0.1:0", "--port-file", port_file.string(),
                  "--data-dir", (dir_ / "data").string()},
                 dir_ / "server.out", dir_ / "server.err");
    for (int i = 0; i < 200 && pid_ > 0 && !fs::exists(port_file); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    port_ = std::atoi(ReadText(port_file).c_str());
  }
  ~Server() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      WaitExitCode(pid_);
    }
  }
  // SIGTERM, then the exit code (the server drains and exits 0).
  int Terminate() {
    kill(pid_, SIGTERM);
    const int code = WaitExitCode(pid_);
    pid_ = -1;
    return code;
  }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string log() const { return ReadText(dir_ / "server.out"); }

 private:
  fs::path dir_;
  pid_t pid_ = -1;
  int port_ = 0;
};

class DisktuneTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string pattern = (fs::temp_directory_path() / "disktune-it-XXXXXX").string();
    dir_ = new fs::path(mkdtemp(pattern.data()));
    server_ = new Server(*dir_);
  }
  static void TearDownTestSuite() {
    delete server_;
    fs::remove_all(*dir_);
    delete dir_;
  }
  void SetUp() override {
    ASSERT_GT(server_->port(), 0) << "the server did not write its port file";
    // Wait until the health service answers SERVING.
    RunResult health;
    for (int i = 0; i < 100; ++i) {
      health = Run({"health"});
      if (health.exit_code == 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ASSERT_EQ(health.exit_code, 0) << health.err;
    ASSERT_EQ(health.out, "SERVING\n");
  }

  // Runs disktune with --server set; safe to call from several threads.
  static RunResult Run(const std::vector<std::string>& args) {
    return RunClient(*dir_, server_->address(), args);
  }

  static fs::path Dir() { return *dir_; }

  inline static fs::path* dir_ = nullptr;
  inline static Server* server_ = nullptr;
};

// A number after "key": in protobuf's JSON (int64 values are quoted strings).
inline double JsonNumber(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\": \"?([-+0-9.eE]+)\"?");
  std::smatch m;
  if (!std::regex_search(json, m, re)) return std::nan("");
  return std::strtod(m[1].str().c_str(), nullptr);
}

inline void ExpectVerifiedStatsJson(const std::string& json) {
  EXPECT_THAT(json, HasSubstr("\"conflict_free\": true"));
  EXPECT_THAT(json, HasSubstr("\"maximal\": true"));
  EXPECT_THAT(json, HasSubstr("\"conflict_count\": \"0\""));
  EXPECT_GE(JsonNumber(json, "min_distance_ratio"), 1 - 1e-9);
  EXPECT_LE(JsonNumber(json, "max_gap_ratio"), 1 + 1e-9);
}

// The non-convex L with a square hole and a sharp notch.
inline constexpr char kWkt[] =
    "POLYGON ((0 0, 3 0, 3 1, 1.2 1, 1 3, 0 3, 0 0), (0.3 0.3, 0.8 0.3, 0.8 0.8, 0.3 0.8, 0.3 "
    "0.3))\n";

// A fresh temporary folder, removed with the object.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "disktune-it-XXXXXX").string();
    path_ = mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace disktune::integration

#endif  // DISKTUNE_TESTS_INTEGRATION_INTEGRATION_TEST_UTIL_H_
