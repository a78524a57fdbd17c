// Starts the real disktuned on 127.0.0.1 port 0 and drives it with the real disktune client,
// checking exit codes, stdout and stderr.
#include <cairo.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "disktune/v1/packing_service.pb.h"
#include "gmock/gmock.h"
#include "google/protobuf/util/json_util.h"
#include "grpcpp/generic/generic_stub.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"

extern char** environ;

namespace {

using ::testing::HasSubstr;

namespace fs = std::filesystem;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Spawns `argv` with stdout and stderr redirected to files; returns the pid (or -1).
pid_t Spawn(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err) {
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
int WaitExitCode(pid_t pid) {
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
RunResult RunClient(const fs::path& dir, const std::string& address,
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
    pid_ = Spawn({DISKTUNED_PATH, "--address", "127.0.0.1:0", "--port-file", port_file.string()},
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

  static fs::path* dir_;
  static Server* server_;
};

fs::path* DisktuneTest::dir_ = nullptr;
Server* DisktuneTest::server_ = nullptr;

// A number after "key": in protobuf's JSON (int64 values are quoted strings).
double JsonNumber(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\": \"?([-+0-9.eE]+)\"?");
  std::smatch m;
  if (!std::regex_search(json, m, re)) return std::nan("");
  return std::strtod(m[1].str().c_str(), nullptr);
}

void ExpectVerifiedStatsJson(const std::string& json) {
  EXPECT_THAT(json, HasSubstr("\"conflict_free\": true"));
  EXPECT_THAT(json, HasSubstr("\"maximal\": true"));
  EXPECT_THAT(json, HasSubstr("\"conflict_count\": \"0\""));
  EXPECT_GE(JsonNumber(json, "min_distance_ratio"), 1 - 1e-9);
  EXPECT_LE(JsonNumber(json, "max_gap_ratio"), 1 + 1e-9);
}

// The non-convex L with a square hole and a sharp notch.
constexpr char kWkt[] =
    "POLYGON ((0 0, 3 0, 3 1, 1.2 1, 1 3, 0 3, 0 0), (0.3 0.3, 0.8 0.3, 0.8 0.8, 0.3 0.8, 0.3 "
    "0.3))\n";

TEST_F(DisktuneTest, UniformTorusCreateStatsAndPoints) {
  const RunResult create = Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.01",
                                "--seed", "3", "--id", "uniform"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  EXPECT_EQ(create.out, "sessions/uniform\n");

  const RunResult stats = Run({"stats", "uniform", "--json"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  ExpectVerifiedStatsJson(stats.out);
  const double density = JsonNumber(stats.out, "density");
  EXPECT_GE(density, 0.5);
  EXPECT_LE(density, 0.6);
  const double disk_count = JsonNumber(stats.out, "disk_count");
  EXPECT_GT(disk_count, 1000);
  // Every field of PackingStats is printed, by its proto name.
  for (const char* field :
       {"disk_count", "density", "conflict_free", "maximal", "min_distance_ratio", "max_gap_ratio",
        "conflict_count", "max_gap_x", "max_gap_y", "revision", "verify_seconds"}) {
    EXPECT_THAT(stats.out, HasSubstr(std::string("\"") + field + "\": ")) << field;
  }

  const fs::path csv = Dir() / "uniform.csv";
  const RunResult points = Run({"points", "sessions/uniform", "--out", csv.string()});
  ASSERT_EQ(points.exit_code, 0) << points.err;
  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "x,y,radius");
  int64_t rows = 0;
  int64_t bad_values = 0;
  while (std::getline(in, line)) {
    ++rows;
    std::stringstream fields(line);
    std::string field;
    int count = 0;
    while (std::getline(fields, field, ',')) {
      ++count;
      // Printed with %.17g: reprinting the parsed value gives the same text.
      char reprinted[40];
      std::snprintf(reprinted, sizeof reprinted, "%.17g", std::strtod(field.c_str(), nullptr));
      if (field != reprinted) ++bad_values;
    }
    if (count != 3) ++bad_values;
  }
  EXPECT_EQ(rows, static_cast<int64_t>(disk_count));
  EXPECT_EQ(bad_values, 0);

  // --out - writes the same CSV to stdout.
  const RunResult to_stdout = Run({"points", "uniform", "--out", "-"});
  ASSERT_EQ(to_stdout.exit_code, 0) << to_stdout.err;
  EXPECT_EQ(to_stdout.out, ReadText(csv));
}

TEST_F(DisktuneTest, RadialTorusAndPolygonWithHole) {
  const RunResult radial = Run({"create", "--domain", "torus", "--side", "1", "--sizing",
                                "radial:0.5,0.5,0.01,0.05,0.01,0.04", "--id", "radial", "--json"});
  ASSERT_EQ(radial.exit_code, 0) << radial.err;
  EXPECT_THAT(radial.out, HasSubstr("\"name\": \"sessions/radial\""));
  EXPECT_THAT(radial.out, HasSubstr("\"radial\""));
  const RunResult radial_stats = Run({"stats", "radial", "--json"});
  ASSERT_EQ(radial_stats.exit_code, 0) << radial_stats.err;
  ExpectVerifiedStatsJson(radial_stats.out);

  const fs::path wkt = Dir() / "l_with_hole.wkt";
  WriteText(wkt, kWkt);
  const RunResult polygon =
      Run({"create", "--domain-wkt", wkt.string(), "--radius", "0.03", "--id", "polygon"});
  ASSERT_EQ(polygon.exit_code, 0) << polygon.err;
  EXPECT_EQ(polygon.out, "sessions/polygon\n");
  const RunResult polygon_stats = Run({"stats", "polygon", "--json"});
  ASSERT_EQ(polygon_stats.exit_code, 0) << polygon_stats.err;
  ExpectVerifiedStatsJson(polygon_stats.out);
  EXPECT_GT(JsonNumber(polygon_stats.out, "disk_count"), 100);

  const RunResult get = Run({"get", "polygon"});
  ASSERT_EQ(get.exit_code, 0) << get.err;
  EXPECT_THAT(get.out, ::testing::ContainsRegex("name: +sessions/polygon\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("domain: +polygon \\(95 bytes of WKT\\)\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("maximal: +yes \\(max gap ratio"));
}

// The rings of kWkt, for the conformity check of the exported mesh.
const std::vector<std::vector<std::pair<double, double>>> kRings = {
    {{0, 0}, {3, 0}, {3, 1}, {1.2, 1}, {1, 3}, {0, 3}},
    {{0.3, 0.3}, {0.8, 0.3}, {0.8, 0.8}, {0.3, 0.8}}};

TEST_F(DisktuneTest, ConformingPolygonMeshFollowsTheBoundaryAfterTune) {
  const fs::path wkt = Dir() / "l_conforming.wkt";
  WriteText(wkt, kWkt);
  const RunResult create = Run({"create", "--domain-wkt", wkt.string(), "--radius", "0.05",
                                "--conform-boundary", "--seed", "3", "--id", "conforming"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  EXPECT_THAT(create.err, ::testing::ContainsRegex("pinned on the boundary"));
  const RunResult got = Run({"get", "conforming", "--json"});
  ASSERT_EQ(got.exit_code, 0) << got.err;
  EXPECT_THAT(got.out, HasSubstr("\"boundary_conforming\": true"));
  const double pinned = JsonNumber(got.out, "pinned_disk_count");
  EXPECT_GT(pinned, 10);
  const RunResult tune = Run({"tune", "conforming", "--target", "0.7", "--json"});
  ASSERT_EQ(tune.exit_code, 0) << tune.err;
  const fs::path obj = Dir() / "conforming.obj";
  const RunResult mesh = Run({"mesh", "conforming", "--out", obj.string()});
  ASSERT_EQ(mesh.exit_code, 0) << mesh.err;

  // Read the OBJ back: vertices and 1-based faces.
  std::vector<std::pair<double, double>> v;
  std::set<std::pair<int, int>> edges;
  double area = 0;
  std::istringstream in(ReadText(obj));
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    std::string tag;
    fields >> tag;
    if (tag == "v") {
      double x, y;
      fields >> x >> y;
      v.emplace_back(x, y);
    } else if (tag == "f") {
      int a, b, c;
      fields >> a >> b >> c;
      --a, --b, --c;
      edges.insert(std::minmax(a, b));
      edges.insert(std::minmax(b, c));
      edges.insert(std::minmax(c, a));
      area += ((v[b].first - v[a].first) * (v[c].second - v[a].second) -
               (v[b].second - v[a].second) * (v[c].first - v[a].first)) /
              2;
    }
  }
  ASSERT_FALSE(edges.empty());
  // Along every ring, the vertices on its edges in order: each consecutive pair is a mesh edge.
  int on_boundary = 0, checked = 0, missing = 0;
  double polygon_area = 0;
  for (size_t ring = 0; ring < kRings.size(); ++ring) {
    const auto& r = kRings[ring];
    std::vector<int> chain;
    for (size_t k = 0; k < r.size(); ++k) {
      const auto [ax, ay] = r[k];
      const auto [bx, by] = r[(k + 1) % r.size()];
      polygon_area += (ring == 0 ? 1 : -1) * (ax * by - bx * ay) / 2;
      const double len = std::hypot(bx - ax, by - ay);
      std::vector<std::pair<double, int>> along;
      for (size_t i = 0; i < v.size(); ++i) {
        const double ux = v[i].first - ax, uy = v[i].second - ay;
        const double t = (ux * (bx - ax) + uy * (by - ay)) / len;
        const double off = (ux * (by - ay) - uy * (bx - ax)) / len;
        if (std::abs(off) <= 1e-12 && t >= -1e-12 && t <= len + 1e-12) {
          along.emplace_back(t, static_cast<int>(i));
        }
      }
      std::sort(along.begin(), along.end());
      for (const auto& [t, i] : along) {
        if (chain.empty() || v[chain.back()] != v[i]) chain.push_back(i);
      }
    }
    if (chain.size() > 1 && v[chain.back()] == v[chain.front()]) chain.pop_back();
    on_boundary += static_cast<int>(chain.size());
    for (size_t k = 0; k < chain.size(); ++k) {
      ++checked;
      missing += edges.count(std::minmax(chain[k], chain[(k + 1) % chain.size()])) == 0;
    }
  }
  EXPECT_EQ(on_boundary, static_cast<int>(pinned));  // the pinned disks, all still there
  EXPECT_GT(checked, 10);
  EXPECT_EQ(missing, 0);
  EXPECT_NEAR(area, polygon_area, 1e-9 * polygon_area);

  const RunResult torus =
      Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.05", "--conform-boundary"});
  EXPECT_EQ(torus.exit_code, 1);
  EXPECT_THAT(torus.err, HasSubstr("INVALID_ARGUMENT"));
  EXPECT_THAT(torus.err, HasSubstr("boundary_conforming needs a polygon domain"));
}

TEST_F(DisktuneTest, NonObtuseTuneEndsWithAMeshWithoutObtuseTrianglesOrSaysWhy) {
  const RunResult create = Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.02",
                                "--seed", "5", "--id", "acute"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  const RunResult before = Run({"mesh", "acute", "--json"});
  ASSERT_EQ(before.exit_code, 0) << before.err;
  const double obtuse_before = JsonNumber(before.out, "obtuse_count");
  EXPECT_GT(obtuse_before, 100);
  const fs::path angles = Dir() / "angles.svg";
  const RunResult tune = Run({"tune", "acute", "--non-obtuse", "--angles-out", angles.string()});
  ASSERT_EQ(tune.exit_code, 0) << tune.err;
  EXPECT_THAT(tune.out, HasSubstr("obtuse triangles:"));
  EXPECT_THAT(tune.out, HasSubstr("relocations"));
  EXPECT_THAT(tune.out, HasSubstr("conflict-free:       yes"));
  EXPECT_THAT(tune.out, HasSubstr("maximal:             yes"));
  EXPECT_THAT(ReadText(angles), HasSubstr("<svg"));
  const RunResult after = Run({"mesh", "acute", "--json"});
  ASSERT_EQ(after.exit_code, 0) << after.err;
  const double obtuse_after = JsonNumber(after.out, "obtuse_count");
  EXPECT_LT(obtuse_after, obtuse_before / 20);
  if (obtuse_after == 0) {
    EXPECT_THAT(tune.out, HasSubstr("non-obtuse (no mesh angle above 90 degrees)"));
  } else {
    EXPECT_THAT(tune.out, HasSubstr("why:"));
  }
  const fs::path picture = Dir() / "acute.svg";
  const RunResult render = Run({"render", "acute", "--what", "mesh", "--out", picture.string()});
  EXPECT_EQ(render.exit_code, 0) << render.err;

  // A plain polygon is refused with the reason; --target and --non-obtuse do not go together.
  const fs::path wkt = Dir() / "square.wkt";
  WriteText(wkt, "POLYGON((0 0, 1 0, 1 1, 0 1, 0 0))");
  ASSERT_EQ(
      Run({"create", "--domain-wkt", wkt.string(), "--radius", "0.05", "--id", "plain"}).exit_code,
      0);
  const RunResult plain = Run({"tune", "plain", "--non-obtuse"});
  EXPECT_EQ(plain.exit_code, 1);
  EXPECT_THAT(plain.err, HasSubstr("FAILED_PRECONDITION"));
  EXPECT_THAT(plain.err, HasSubstr("boundary-conforming"));
  const RunResult both = Run({"tune", "acute", "--non-obtuse", "--target", "0.6"});
  EXPECT_EQ(both.exit_code, 2);
}

TEST_F(DisktuneTest, ListDeleteAndNotFound) {
  for (const char* id : {"list-a", "list-b", "list-c"}) {
    const RunResult r =
        Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.05", "--id", id});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const RunResult list = Run({"list", "--page-size", "1", "--all"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  for (const char* name : {"sessions/list-a", "sessions/list-b", "sessions/list-c"}) {
    EXPECT_THAT(list.out, HasSubstr(name));
  }
  EXPECT_THAT(list.out, HasSubstr("NAME"));
  const RunResult one_page = Run({"list", "--page-size", "1", "--json"});
  ASSERT_EQ(one_page.exit_code, 0) << one_page.err;
  EXPECT_THAT(one_page.out, HasSubstr("\"next_page_token\": \""));

  const RunResult del = Run({"delete", "list-b"});
  ASSERT_EQ(del.exit_code, 0) << del.err;
  const RunResult get = Run({"get", "sessions/list-b"});
  EXPECT_EQ(get.exit_code, 1);
  EXPECT_THAT(get.err, HasSubstr("error: NOT_FOUND: "));
  EXPECT_THAT(get.err, HasSubstr("sessions/list-b"));
  const RunResult bad_name = Run({"get", "sessions/Bad"});
  EXPECT_EQ(bad_name.exit_code, 1);
  EXPECT_THAT(bad_name.err, HasSubstr("error: INVALID_ARGUMENT: "));
  const RunResult bad_token = Run({"list", "--page-token", "bogus"});
  EXPECT_EQ(bad_token.exit_code, 1);
  EXPECT_THAT(bad_token.err, HasSubstr("error: INVALID_ARGUMENT: page_token"));
}

TEST_F(DisktuneTest, BadInputFailsWithTheRightCode) {
  const RunResult nan_radius =
      Run({"create", "--domain", "torus", "--side", "1", "--radius", "nan"});
  EXPECT_EQ(nan_radius.exit_code, 1);
  EXPECT_THAT(nan_radius.err,
              HasSubstr("error: INVALID_ARGUMENT: session.sizing.uniform.radius must be a finite"));

  const fs::path bad_wkt = Dir() / "bad.wkt";
  WriteText(bad_wkt, "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0), (2 2, 3 2");
  const RunResult wkt = Run({"create", "--domain-wkt", bad_wkt.string(), "--radius", "0.1"});
  EXPECT_EQ(wkt.exit_code, 1);
  EXPECT_THAT(wkt.err, HasSubstr("error: INVALID_ARGUMENT: session.domain.polygon.wkt"));

  const fs::path bowtie = Dir() / "bowtie.wkt";
  WriteText(bowtie, "POLYGON ((0 0, 1 1, 1 0, 0 1, 0 0))");
  const RunResult crossing = Run({"create", "--domain-wkt", bowtie.string(), "--radius", "0.1"});
  EXPECT_EQ(crossing.exit_code, 1);
  EXPECT_THAT(crossing.err, HasSubstr("error: INVALID_ARGUMENT: session.domain.polygon.wkt"));

  const RunResult huge = Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.00001"});
  EXPECT_EQ(huge.exit_code, 1);
  EXPECT_THAT(huge.err, HasSubstr("error: RESOURCE_EXHAUSTED: the packing would hold about"));

  const RunResult usage = Run({"create", "--domain", "torus", "--side", "1"});
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_THAT(usage.err, HasSubstr("error: usage: "));
  const RunResult missing_file =
      Run({"create", "--domain-wkt", (Dir() / "absent.wkt").string(), "--radius", "1"});
  EXPECT_EQ(missing_file.exit_code, 2);
  const RunResult unknown_command = Run({"frobnicate"});
  EXPECT_EQ(unknown_command.exit_code, 2);
  EXPECT_THAT(unknown_command.err, HasSubstr("error: usage: give one command: create, get"));
  const RunResult no_name = Run({"stats"});
  EXPECT_EQ(no_name.exit_code, 2);
  EXPECT_THAT(no_name.err, HasSubstr("error: usage: NAME is required"));
  const RunResult bad_timeout = Run({"list", "--timeout", "-1"});
  EXPECT_EQ(bad_timeout.exit_code, 2);
  EXPECT_THAT(bad_timeout.err, HasSubstr("error: usage: --timeout"));
}

TEST_F(DisktuneTest, FourConcurrentClients) {
  std::vector<std::thread> threads;
  std::vector<std::string> failures(4);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([t, &failures] {
      const std::string id = "concurrent-" + std::to_string(t);
      const RunResult create = Run({"create", "--domain", "torus", "--side", "1", "--radius",
                                    "0.005", "--seed", std::to_string(t), "--id", id});
      if (create.exit_code != 0) {
        failures[t] = "create: " + create.err;
        return;
      }
      for (int k = 0; k < 3; ++k) {
        const RunResult stats = Run({"stats", id, "--json"});
        const RunResult points = Run({"points", id, "--out", "-"});
        const int64_t rows =
            std::count(points.out.begin(), points.out.end(), '\n') - 1;  // minus the header
        if (stats.exit_code != 0 || points.exit_code != 0 ||
            stats.out.find("\"maximal\": true") == std::string::npos ||
            rows != static_cast<int64_t>(JsonNumber(stats.out, "disk_count"))) {
          failures[t] = "read: " + stats.err + points.err;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures, std::vector<std::string>(4));
}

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

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST(DisktunedSignalTest, SigtermDrainsAndExitsZero) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  EXPECT_THAT(server.log(),
              HasSubstr("disktuned listening on 127.0.0.1:" + std::to_string(server.port())));
  EXPECT_EQ(server.Terminate(), 0);
  EXPECT_THAT(server.log(), HasSubstr("disktuned: drained, exiting"));
}

// Linux: no thread but the one in sigwait may take SIGTERM or SIGINT, or the default action
// would kill the process (exit status 143) instead of draining.
TEST(DisktunedSignalTest, NoServerThreadCanTakeTheStopSignals) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  // Touch the server so the call threads exist too.
  ASSERT_EQ(RunClient(dir.path(), server.address(), {"list"}).exit_code, 0);
  const uint64_t stop_bits = (uint64_t{1} << (SIGTERM - 1)) | (uint64_t{1} << (SIGINT - 1));
  int threads = 0;
  for (const auto& task :
       fs::directory_iterator(fs::path("/proc") / std::to_string(server.pid()) / "task")) {
    // The main thread sits in sigwait, which unblocks the set while it waits.
    if (task.path().filename() == std::to_string(server.pid())) continue;
    const std::string status = ReadText(task.path() / "status");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(status, m, std::regex("SigBlk:\\s*([0-9a-f]+)")));
    const uint64_t blocked = std::stoull(m[1].str(), nullptr, 16);
    EXPECT_EQ(blocked & stop_bits, stop_bits)
        << "thread " << task.path().filename() << " " << ReadText(task.path() / "comm");
    ++threads;
  }
  EXPECT_GE(threads, 3);  // gRPC's pollers, executors and call threads
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(DisktunedSignalTest, SigtermDuringALargeCreateLetsItFinishAndExitsZero) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  // About 600,000 disks: a couple of seconds of sampling and verification.
  RunResult create;
  std::thread client([&] {
    create = RunClient(dir.path(), server.address(),
                       {"create", "--domain", "torus", "--side", "1", "--radius", "0.00107",
                        "--seed", "5", "--id", "inflight"});
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  const auto start = std::chrono::steady_clock::now();
  const int exit_code = server.Terminate();
  const double drain_seconds = SecondsSince(start);
  client.join();
  EXPECT_EQ(exit_code, 0);
  EXPECT_THAT(server.log(), HasSubstr("draining calls"));
  EXPECT_THAT(server.log(), HasSubstr("drained, exiting"));
  // The call in flight either finished (within the 5 s drain) or got a clean status.
  if (create.exit_code == 0) {
    EXPECT_EQ(create.out, "sessions/inflight\n");
    EXPECT_THAT(create.err, HasSubstr("conflict-free, maximal"));
  } else {
    EXPECT_EQ(create.exit_code, 1);
    EXPECT_THAT(create.err, ::testing::AnyOf(HasSubstr("error: CANCELLED: "),
                                             HasSubstr("error: UNAVAILABLE: ")));
  }
  std::printf("in-flight create: exit %d; server drained in %.2f s\n", create.exit_code,
              drain_seconds);
}

TEST(DisktunedSignalTest, SecondSigtermStopsTheCallsInFlight) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  // About 2.8 M disks: some 10 s of work, more than we wait.
  RunResult create;
  std::thread client([&] {
    create = RunClient(
        dir.path(), server.address(),
        {"create", "--domain", "torus", "--side", "1", "--radius", "0.0005", "--id", "stopped"});
  });
  // Long enough for the client to start and send its call even on a loaded machine.
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  kill(server.pid(), SIGTERM);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto start = std::chrono::steady_clock::now();
  const int exit_code = server.Terminate();  // the second SIGTERM
  const double seconds = SecondsSince(start);
  client.join();
  EXPECT_EQ(exit_code, 0);
  EXPECT_LT(seconds, 2.0);
  EXPECT_THAT(server.log(), HasSubstr("second signal, stopping the calls in flight"));
  EXPECT_EQ(create.exit_code, 1);
  EXPECT_THAT(create.err, HasSubstr("error: UNAVAILABLE: "));
}

// gRPC 1.51's TCP backup poller parks an executor thread for up to 10 s after a large write; the
// server must not wait for it at exit.
TEST(DisktunedSignalTest, ExitIsPromptAfterStreamingALargeSession) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  const RunResult create = RunClient(
      dir.path(), server.address(),
      {"create", "--domain", "torus", "--side", "1", "--radius", "0.00107", "--id", "big"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  for (int k = 0; k < 2; ++k) {
    const RunResult points =
        RunClient(dir.path(), server.address(), {"points", "big", "--out", "/dev/null"});
    ASSERT_EQ(points.exit_code, 0) << points.err;
  }
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(server.Terminate(), 0);
  EXPECT_LT(SecondsSince(start), 2.0);
}

// Server reflection, called as a tool such as grpcurl would: a raw ServerReflectionInfo stream
// with a hand-encoded list_services request (field 7, the empty string).
TEST(DisktunedReflectionTest, ListsThePackingAndHealthServices) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  // An idle C++ channel answers the server's graceful-shutdown PING only from its backup poller,
  // every 5 s by default, which would hold Terminate below that long. Read at grpc_init, and this
  // is the only test that runs gRPC in this process.
  setenv("GRPC_CLIENT_CHANNEL_BACKUP_POLL_INTERVAL_MS", "50", 1);
  grpc::GenericStub stub(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  // Each step is one tag on the queue; a step that fails ends the exchange.
  auto await = [&cq](intptr_t tag) {
    void* got = nullptr;
    bool ok = false;
    return cq.Next(&got, &ok) && got == reinterpret_cast<void*>(tag) && ok;
  };
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(await(1));
  const char kListServices[] = {0x3a, 0x00};  // tag (7 << 3) | 2, length 0
  grpc::Slice slice(kListServices, sizeof kListServices);
  call->Write(grpc::ByteBuffer(&slice, 1), reinterpret_cast<void*>(2));
  ASSERT_TRUE(await(2));
  call->WritesDone(reinterpret_cast<void*>(3));
  ASSERT_TRUE(await(3));
  grpc::ByteBuffer response;
  call->Read(&response, reinterpret_cast<void*>(4));
  ASSERT_TRUE(await(4));
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  ASSERT_TRUE(await(5));
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(response.Dump(&slices).ok());
  std::string bytes;
  for (const grpc::Slice& s : slices)
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  EXPECT_THAT(bytes, HasSubstr("disktune.v1.PackingService"));
  EXPECT_THAT(bytes, HasSubstr("grpc.health.v1.Health"));
  EXPECT_THAT(bytes, HasSubstr("grpc.reflection.v1alpha.ServerReflection"));
  EXPECT_TRUE(status.ok()) << status.error_message();
  cq.Shutdown();
  void* tag = nullptr;
  bool ok = false;
  while (cq.Next(&tag, &ok)) {
  }
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(DisktuneCliTest, UnreachableServerSaysSo) {
  const TempDir dir;
  // Port 1 on loopback: nothing listens there.
  const RunResult list = RunClient(dir.path(), "127.0.0.1:1", {"list"});
  EXPECT_EQ(list.exit_code, 1);
  EXPECT_THAT(list.err, HasSubstr("error: UNAVAILABLE: "));
  EXPECT_THAT(list.err, HasSubstr("is disktuned running at 127.0.0.1:1?"));
}

TEST(DisktuneCliTest, HelpDocumentsTheSizingSyntax) {
  const TempDir dir;
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--help"}, std::vector<std::string>{"create", "--help"}}) {
    const RunResult help = RunClient(dir.path(), "", args);
    EXPECT_EQ(help.exit_code, 0) << help.err;
    for (const char* syntax :
         {"--radius R", "linear:ox,oy,r0,gx,gy,rmin,rmax", "radial:cx,cy,rc,slope,rmin,rmax",
          "grid:FILE", "minx miny maxx maxy nx ny", "1-Lipschitz"}) {
      EXPECT_THAT(help.out, HasSubstr(syntax)) << args[0];
    }
  }
  const RunResult create_help = RunClient(dir.path(), "", {"create", "--help"});
  EXPECT_THAT(create_help.out, HasSubstr("--domain-wkt"));
  EXPECT_THAT(create_help.out, HasSubstr("Examples:"));
}

TEST(DisktuneCliTest, HumanOutputIsReadable) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  const std::string at = server.address();
  const RunResult empty = RunClient(dir.path(), at, {"list"});
  ASSERT_EQ(empty.exit_code, 0) << empty.err;
  EXPECT_EQ(empty.out, "no sessions\n");

  const RunResult create = RunClient(dir.path(), at,
                                     {"create", "--domain", "torus", "--side", "1", "--radius",
                                      "0.02", "--seed", "9", "--id", "h"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  EXPECT_EQ(create.out, "sessions/h\n");
  EXPECT_THAT(create.err,
              ::testing::MatchesRegex("created sessions/h: [0-9]+ disks, density 0\\.5[0-9]+, "
                                      "conflict-free, maximal \\(seed 9; sampled in [0-9.]+ s, "
                                      "verified in [0-9.]+ s\\)\n"));

  const RunResult stats = RunClient(dir.path(), at, {"stats", "h"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_THAT(stats.out, ::testing::ContainsRegex("disks: +[0-9]+\n"));
  EXPECT_THAT(stats.out, ::testing::ContainsRegex("conflict-free: +yes \\(min distance ratio"));
  EXPECT_THAT(stats.out, ::testing::ContainsRegex("maximal: +yes \\(max gap ratio"));
  EXPECT_THAT(stats.out, ::testing::ContainsRegex("revision: +1\n"));

  const RunResult get = RunClient(dir.path(), at, {"get", "h"});
  ASSERT_EQ(get.exit_code, 0) << get.err;
  EXPECT_THAT(get.out, ::testing::ContainsRegex("name: +sessions/h\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("domain: +torus, side 1\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("sizing: +uniform, radius 0.02\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("seed: +9\n"));

  const RunResult list = RunClient(dir.path(), at, {"list"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_THAT(list.out, ::testing::StartsWith("NAME "));
  EXPECT_THAT(list.out, ::testing::ContainsRegex(
                            "\nsessions/h +[0-9]+ +0\\.5[0-9]+ +1 yes +yes +torus, side 1 / "
                            "uniform r 0.02\n"));

  // JSON: proto field names, and zero / false fields printed too.
  const RunResult json = RunClient(dir.path(), at, {"get", "h", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  for (const char* field : {"\"name\": \"sessions/h\"", "\"periodic_square\"", "\"disk_count\": \"",
                            "\"min_distance_ratio\": ", "\"conflict_count\": \"0\"",
                            "\"generate_seconds\": ", "\"create_time\": \"", "\"seed\": \"9\""}) {
    EXPECT_THAT(json.out, HasSubstr(field));
  }
  EXPECT_THAT(json.out, ::testing::Not(HasSubstr("diskCount")));
  const RunResult del = RunClient(dir.path(), at, {"delete", "h", "--json"});
  EXPECT_EQ(del.exit_code, 0);
  EXPECT_EQ(del.out, "{}\n");
  const RunResult empty_json = RunClient(dir.path(), at, {"list", "--json"});
  EXPECT_THAT(empty_json.out, HasSubstr("\"sessions\": []"));
  EXPECT_THAT(empty_json.out, HasSubstr("\"next_page_token\": \"\""));

  const fs::path latin1 = dir.path() / "latin1.wkt";
  WriteText(latin1, "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0)) \xe9");
  const RunResult bad_file =
      RunClient(dir.path(), at, {"create", "--domain-wkt", latin1.string(), "--radius", "0.1"});
  EXPECT_EQ(bad_file.exit_code, 2);
  EXPECT_THAT(bad_file.err, HasSubstr("is not UTF-8 text"));
  EXPECT_EQ(server.Terminate(), 0);
}

TEST_F(DisktuneTest, TuneToATargetThenStatsAreVerified) {
  ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.01", "--seed", "4",
                 "--id", "tune-up"})
                .exit_code,
            0);
  const RunResult tune = Run({"tune", "tune-up", "--target", "0.7"});
  ASSERT_EQ(tune.exit_code, 0) << tune.err;
  EXPECT_THAT(tune.out, HasSubstr("stopped:             target reached"));
  EXPECT_THAT(tune.out, HasSubstr("conflict-free:       yes"));
  EXPECT_THAT(tune.out, HasSubstr("maximal:             yes"));
  // Not a terminal: no progress bar escapes in the logs.
  EXPECT_EQ(tune.err.find('\r'), std::string::npos);
  const RunResult stats = Run({"stats", "tune-up", "--json"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  ExpectVerifiedStatsJson(stats.out);
  EXPECT_NEAR(JsonNumber(stats.out, "density"), 0.7, M_PI * 0.01 * 0.01 / 4);
  EXPECT_GT(JsonNumber(stats.out, "revision"), 1);

  // --json: the final TuneProgress with every field by its proto name, then down again.
  const RunResult json = Run({"tune", "sessions/tune-up", "--target", "0.45", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  EXPECT_THAT(json.out, HasSubstr("\"done\": true"));
  EXPECT_THAT(json.out, HasSubstr("\"stop_reason\": \"STOP_REASON_TARGET_REACHED\""));
  for (const char* field : {"phase", "attempts", "applied", "injected", "ejected", "moved",
                            "disk_count", "density", "elapsed_seconds", "revision", "stats"}) {
    EXPECT_THAT(json.out, HasSubstr(std::string("\"") + field + "\": ")) << field;
  }
  ExpectVerifiedStatsJson(json.out);
  EXPECT_NEAR(JsonNumber(json.out, "density"), 0.45, M_PI * 0.01 * 0.01 / 4);
  EXPECT_THAT(json.out, HasSubstr("\"phase\": \"TUNE_PHASE_EJECT_"));
  ASSERT_EQ(Run({"delete", "tune-up"}).exit_code, 0);
}

// Issue 11: variable sizing has two phases each way (paper section 5); through the real server
// the radial torus of the issue goes from MPS (about 0.55) to 0.72 or more and down to 0.36 or
// less (0.666 and 0.378 when neighbour-repeller injection refused variable radii).
TEST_F(DisktuneTest, VariableSizingTunesWithTwoPhasesEachWay) {
  struct Way {
    const char* id;
    const char* target;
    const char* last_phase;
  };
  for (const Way& way : {Way{"radial-up", "0.9", "TUNE_PHASE_INJECT_NEIGHBOR_REPELLER"},
                         Way{"radial-down", "0.3023", "TUNE_PHASE_EJECT_NEIGHBOR_ATTRACTOR"}}) {
    ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--sizing",
                   "radial:0.5,0.5,0.004,0.03,0.004,0.016", "--seed", "24", "--id", way.id})
                  .exit_code,
              0);
    const RunResult tune = Run({"tune", way.id, "--target", way.target, "--json"});
    ASSERT_EQ(tune.exit_code, 0) << tune.err;
    EXPECT_THAT(tune.out, HasSubstr("\"stop_reason\": \"STOP_REASON_SATURATED\""));
    EXPECT_THAT(tune.out, HasSubstr(std::string("\"phase\": \"") + way.last_phase + "\""));
    ExpectVerifiedStatsJson(tune.out);
    const double density = JsonNumber(tune.out, "density");
    if (std::string(way.target) == "0.9") {
      EXPECT_GE(density, 0.72);
    } else {
      EXPECT_LE(density, 0.36);
    }
    ASSERT_EQ(Run({"delete", way.id}).exit_code, 0);
  }
}

TEST_F(DisktuneTest, TuneRefusesBadRequestsWithInvalidArgument) {
  ASSERT_EQ(
      Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.05", "--id", "tune-bad"})
          .exit_code,
      0);
  const RunResult high = Run({"tune", "tune-bad", "--target", "2"});
  EXPECT_EQ(high.exit_code, 1);
  EXPECT_THAT(high.err, HasSubstr("error: INVALID_ARGUMENT: target_density must be a density in "
                                  "[0.30229989403903629, 0.90689968211710892]"));
  const RunResult phase = Run({"tune", "tune-bad", "--target", "0.6", "--phase", "fastest"});
  EXPECT_EQ(phase.exit_code, 2);
  EXPECT_THAT(phase.err, HasSubstr("--phase must be auto or one of"));
  EXPECT_THAT(phase.err, HasSubstr("inject_neighbor_repeller"));
  EXPECT_THAT(phase.err, HasSubstr("\"fastest\""));
  const RunResult budget = Run({"tune", "tune-bad", "--target", "0.6", "--max-ops", "-3"});
  EXPECT_EQ(budget.exit_code, 1);
  EXPECT_THAT(budget.err, HasSubstr("error: INVALID_ARGUMENT: max_attempts must be >= 0"));
  const RunResult missing = Run({"tune", "tune-bad"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("give --target (a density)"));
  const RunResult stats = Run({"stats", "tune-bad", "--json"});
  EXPECT_EQ(JsonNumber(stats.out, "revision"), 1);
  ASSERT_EQ(Run({"delete", "tune-bad"}).exit_code, 0);
}

TEST_F(DisktuneTest, SigintCancelsATuneAndLeavesTheSessionValid) {
  ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.005", "--seed", "8",
                 "--id", "tune-int"})
                .exit_code,
            0);
  // A tune to 0.89 on ~28,000 disks runs for minutes; SIGINT it after half a second.
  const fs::path out = Dir() / "tune-int.out", err = Dir() / "tune-int.err";
  const pid_t pid =
      Spawn({DISKTUNE_PATH, "--server", server_->address(), "tune", "tune-int", "--target", "0.89"},
            out, err);
  ASSERT_GT(pid, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto interrupted_at = std::chrono::steady_clock::now();
  kill(pid, SIGINT);
  EXPECT_EQ(WaitExitCode(pid), 130);
  EXPECT_LT(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - interrupted_at).count(),
      5.0);
  const std::string text = ReadText(err);
  EXPECT_THAT(text, HasSubstr("interrupted: the tune was cancelled; sessions/tune-int was left "
                              "valid at revision "));
  EXPECT_EQ(ReadText(out), "");
  const RunResult stats = Run({"stats", "tune-int", "--json"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  ExpectVerifiedStatsJson(stats.out);
  EXPECT_GT(JsonNumber(stats.out, "revision"), 1);
  EXPECT_GT(JsonNumber(stats.out, "density"), 0.56);
  // The server released the session: it can be tuned (a short budget) and deleted.
  RunResult again;
  for (int i = 0; i < 50; ++i) {
    again = Run({"tune", "tune-int", "--target", "0.89", "--max-ops", "100", "--json"});
    if (again.err.find("ABORTED") == std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_THAT(again.out, HasSubstr("\"stop_reason\": \"STOP_REASON_BUDGET_EXHAUSTED\""));
  ASSERT_EQ(Run({"delete", "tune-int"}).exit_code, 0);
}

// The vertices and faces of an OBJ file with "v x y z" and 1-based "f a b c" lines.
struct ObjMesh {
  std::vector<double> xy;
  std::vector<int64_t> faces;  // 0-based, 3 a face
  int64_t bad_lines = 0;
};

ObjMesh ReadObj(const fs::path& path) {
  ObjMesh mesh;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream fields(line);
    std::string tag;
    fields >> tag;
    if (tag == "v") {
      double x = 0, y = 0, z = 1;
      if (!(fields >> x >> y >> z) || z != 0) ++mesh.bad_lines;
      mesh.xy.push_back(x);
      mesh.xy.push_back(y);
    } else if (tag == "f") {
      int64_t a = 0, b = 0, c = 0;
      if (!(fields >> a >> b >> c)) ++mesh.bad_lines;
      for (const int64_t v : {a, b, c}) mesh.faces.push_back(v - 1);
    } else {
      ++mesh.bad_lines;
    }
  }
  return mesh;
}

TEST_F(DisktuneTest, MeshExportsReadBackAndAnalyzeJsonParses) {
  const double r = 0.02;
  ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.02", "--seed", "5",
                 "--id", "meshed"})
                .exit_code,
            0);
  const RunResult mesh_json = Run({"mesh", "meshed", "--json"});
  ASSERT_EQ(mesh_json.exit_code, 0) << mesh_json.err;
  disktune::v1::MeshChunk header;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(mesh_json.out, &header).ok())
      << mesh_json.out;
  const int64_t n = header.vertex_count();
  EXPECT_GT(n, 1500);
  EXPECT_EQ(header.triangle_count(), 2 * n);
  EXPECT_EQ(header.quality().triangle_count(), 2 * n);
  EXPECT_GE(header.quality().min_angle_deg(), 30 - 1e-6);  // edges >= r, circumradii <= r
  EXPECT_LE(header.quality().max_angle_deg(), 120 + 1e-6);
  EXPECT_EQ(header.reference().hausdorff_percent(), 0);
  EXPECT_EQ(header.triangles_size(), 0);

  const fs::path obj = Dir() / "meshed.obj";
  const RunResult written = Run({"mesh", "meshed", "--out", obj.string()});
  ASSERT_EQ(written.exit_code, 0) << written.err;
  EXPECT_THAT(written.out, HasSubstr("min"));
  const ObjMesh mesh = ReadObj(obj);
  EXPECT_EQ(mesh.bad_lines, 0);
  const int64_t vertices = static_cast<int64_t>(mesh.xy.size() / 2);
  ASSERT_EQ(static_cast<int64_t>(mesh.faces.size()), 3 * 2 * n);
  // The session's disks, then shifted copies for the triangles across the square.
  EXPECT_GT(vertices, n);
  EXPECT_THAT(written.err, HasSubstr("wrote " + std::to_string(vertices) + " vertices and " +
                                     std::to_string(2 * n) + " triangles"));
  // Unwrapped: every face is a small counter-clockwise triangle (edges in [r, 2r]).
  int64_t bad_faces = 0;
  for (size_t f = 0; f < mesh.faces.size(); f += 3) {
    const int64_t a = mesh.faces[f], b = mesh.faces[f + 1], c = mesh.faces[f + 2];
    if (std::min({a, b, c}) < 0 || std::max({a, b, c}) >= vertices) {
      ++bad_faces;
      continue;
    }
    const auto x = [&](int64_t v) { return mesh.xy[2 * v]; };
    const auto y = [&](int64_t v) { return mesh.xy[2 * v + 1]; };
    const double cross = (x(b) - x(a)) * (y(c) - y(a)) - (y(b) - y(a)) * (x(c) - x(a));
    const double longest =
        std::max({std::hypot(x(b) - x(a), y(b) - y(a)), std::hypot(x(c) - x(b), y(c) - y(b)),
                  std::hypot(x(a) - x(c), y(a) - y(c))});
    if (!(cross > 0) || longest > 2 * r * (1 + 1e-9)) ++bad_faces;
  }
  EXPECT_EQ(bad_faces, 0);

  // OFF and VTK carry the same counts in their headers.
  const fs::path off = Dir() / "meshed.off";
  ASSERT_EQ(Run({"mesh", "meshed", "--out", off.string()}).exit_code, 0);
  std::ifstream off_in(off);
  std::string magic;
  int64_t off_vertices = 0, off_faces = 0, off_edges = -1;
  off_in >> magic >> off_vertices >> off_faces >> off_edges;
  EXPECT_EQ(magic, "OFF");
  EXPECT_EQ(off_vertices, vertices);
  EXPECT_EQ(off_faces, 2 * n);
  const fs::path vtk = Dir() / "meshed.vtk";
  ASSERT_EQ(Run({"mesh", "meshed", "--out", vtk.string()}).exit_code, 0);
  const std::string vtk_text = ReadText(vtk);
  EXPECT_THAT(vtk_text,
              HasSubstr("DATASET POLYDATA\nPOINTS " + std::to_string(vertices) + " double\n"));
  EXPECT_THAT(vtk_text, HasSubstr("\nPOLYGONS " + std::to_string(2 * n) + " " +
                                  std::to_string(8 * n) + "\n"));
  const RunResult bad_ext = Run({"mesh", "meshed", "--out", (Dir() / "x.stl").string()});
  EXPECT_EQ(bad_ext.exit_code, 2);
  EXPECT_THAT(bad_ext.err, HasSubstr(".obj, .off or .vtk"));

  const fs::path csv = Dir() / "power.csv";
  const RunResult analyze = Run({"analyze", "meshed", "--json", "--csv", csv.string()});
  ASSERT_EQ(analyze.exit_code, 0) << analyze.err;
  disktune::v1::Analysis analysis;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(analyze.out, &analysis).ok())
      << analyze.out;
  EXPECT_EQ(analysis.disk_count(), n);
  EXPECT_LT(analysis.low_frequency_power(), 0.1);
  EXPECT_GE(analysis.peak_frequency(), 0.9);
  EXPECT_LE(analysis.peak_frequency(), 1.4);
  EXPECT_LT(analysis.psi6_global(), 0.05);
  std::ifstream csv_in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(csv_in, line));
  EXPECT_EQ(line, "frequency,power,anisotropy_db");
  int rows = 0;
  while (std::getline(csv_in, line)) ++rows;
  EXPECT_EQ(rows, analysis.frequency_size());
  EXPECT_GT(rows, 50);

  const RunResult missing = Run({"mesh", "absent"});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("error: NOT_FOUND"));
}

// A PNG read back with cairo: its size, and how many pixels pass a colour test.
struct PngPixels {
  int width = 0, height = 0;
  int64_t not_white = 0, red = 0;
};

bool ReadPng(const fs::path& path, PngPixels* out) {
  cairo_surface_t* surface = cairo_image_surface_create_from_png(path.c_str());
  const bool ok = cairo_surface_status(surface) == CAIRO_STATUS_SUCCESS;
  if (ok) {
    cairo_surface_flush(surface);
    out->width = cairo_image_surface_get_width(surface);
    out->height = cairo_image_surface_get_height(surface);
    const unsigned char* data = cairo_image_surface_get_data(surface);
    const int stride = cairo_image_surface_get_stride(surface);
    for (int y = 0; y < out->height; ++y) {
      const uint32_t* row = reinterpret_cast<const uint32_t*>(data + y * stride);
      for (int x = 0; x < out->width; ++x) {
        const uint32_t c = row[x] & 0xFFFFFF;
        out->not_white += c != 0xFFFFFF;
        out->red += (c >> 16) > 200 && ((c >> 8) & 0xFF) < 60 && (c & 0xFF) < 60;
      }
    }
  }
  cairo_surface_destroy(surface);
  return ok;
}

TEST_F(DisktuneTest, RenderDrawsEveryFigureOfATorusAndAPolygonSession) {
  ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.02", "--seed", "9",
                 "--id", "drawn-torus"})
                .exit_code,
            0);
  const fs::path wkt = Dir() / "render_shape.wkt";
  WriteText(wkt, kWkt);
  const RunResult polygon = Run({"create", "--domain-wkt", wkt.string(), "--radius", "0.05",
                                 "--seed", "2", "--id", "drawn-polygon"});
  ASSERT_EQ(polygon.exit_code, 0) << polygon.err;
  const std::vector<std::string> everything = {"packing",    "mesh",     "angles", "power",
                                               "anisotropy", "spectrum", "rdf"};
  for (const std::string& what : everything) {
    SCOPED_TRACE(what);
    const fs::path png = Dir() / ("torus_" + what + ".png");
    const RunResult torus = Run({"render", "drawn-torus", "--what", what, "--out", png.string(),
                                 "--width", "400", "--height", "300"});
    ASSERT_EQ(torus.exit_code, 0) << torus.err;
    EXPECT_THAT(torus.err, HasSubstr("wrote the " + what + " picture (400 x 300)"));
    PngPixels pixels;
    ASSERT_TRUE(ReadPng(png, &pixels));
    EXPECT_EQ(pixels.width, 400);
    EXPECT_EQ(pixels.height, 300);
    EXPECT_GT(pixels.not_white, 2000);
    // MPS meshes have obtuse triangles (angles up to 120 degrees), drawn red; nothing else is.
    if (what == "mesh") {
      EXPECT_GT(pixels.red, 200);
    } else {
      EXPECT_EQ(pixels.red, 0);
    }

    const fs::path poly_png = Dir() / ("polygon_" + what + ".png");
    const RunResult poly =
        Run({"render", "drawn-polygon", "--what", what, "--out", poly_png.string()});
    if (what == "power" || what == "anisotropy" || what == "spectrum") {
      EXPECT_EQ(poly.exit_code, 1);
      EXPECT_THAT(poly.err, HasSubstr("error: FAILED_PRECONDITION: no " + what));
      EXPECT_THAT(poly.err, HasSubstr("periodic square"));
      EXPECT_FALSE(fs::exists(poly_png));
      continue;
    }
    ASSERT_EQ(poly.exit_code, 0) << poly.err;
    ASSERT_TRUE(ReadPng(poly_png, &pixels));
    EXPECT_EQ(pixels.width, 800);
    EXPECT_EQ(pixels.height, what == "packing" || what == "mesh" ? 800 : 500);
    EXPECT_GT(pixels.not_white, 2000);
  }

  const fs::path svg = Dir() / "torus_mesh.svg";
  ASSERT_EQ(
      Run({"render", "drawn-torus", "--what", "mesh", "--out", svg.string(), "--width", "640"})
          .exit_code,
      0);
  const std::string svg_text = ReadText(svg);
  EXPECT_EQ(svg_text.rfind("<?xml", 0), 0u);
  EXPECT_THAT(svg_text, HasSubstr("<svg"));
  EXPECT_THAT(svg_text, HasSubstr("width=\"640px\" height=\"640px\""));
  EXPECT_THAT(svg_text, HasSubstr("rgb(100%,0%,0%)"));  // the obtuse triangles' red

  const RunResult bad_ext =
      Run({"render", "drawn-torus", "--what", "mesh", "--out", (Dir() / "x.jpg").string()});
  EXPECT_EQ(bad_ext.exit_code, 2);
  EXPECT_THAT(bad_ext.err, HasSubstr("--out must name a .svg or .png file"));
  const RunResult bad_what =
      Run({"render", "drawn-torus", "--what", "histogram", "--out", (Dir() / "x.png").string()});
  EXPECT_EQ(bad_what.exit_code, 2);
  const RunResult missing =
      Run({"render", "nope", "--what", "packing", "--out", (Dir() / "x.png").string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("error: NOT_FOUND"));

  // analyze --rdf-csv: g = 0 below the conflict distance r / d_hex.
  const fs::path rdf_csv = Dir() / "rdf.csv";
  const RunResult analyze = Run({"analyze", "drawn-torus", "--rdf-csv", rdf_csv.string(),
                                 "--rdf-bins", "40", "--max-frequency", "10"});
  ASSERT_EQ(analyze.exit_code, 0) << analyze.err;
  EXPECT_THAT(analyze.out, HasSubstr("g(r):"));
  std::ifstream rdf_in(rdf_csv);
  std::string line;
  std::getline(rdf_in, line);
  EXPECT_EQ(line, "distance,g");
  int rows = 0;
  while (std::getline(rdf_in, line)) {
    double distance = 0, g = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf", &distance, &g), 2) << line;
    if (distance < 0.5) {
      EXPECT_EQ(g, 0) << line;  // r / d_hex is about 0.78 for MPS
    }
    ++rows;
  }
  EXPECT_EQ(rows, 40);
}

}  // namespace
