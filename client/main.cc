// disktune: the command-line client of disktuned. Every call carries a deadline (--timeout); a
// failed call prints "error: <CODE_NAME>: <message>" to stderr and exits 1; usage errors exit 2.
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "CLI/CLI.hpp"
#include "client/mesh_export.h"
#include "client/render.h"
#include "disktune/v1/packing_service.grpc.pb.h"
#include "google/protobuf/util/json_util.h"
#include "google/protobuf/util/time_util.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"

namespace {

namespace v1 = disktune::v1;

// The sizing syntax, shown by `disktune --help` and `disktune create --help`.
constexpr char kSizingHelp[] =
    "  --radius R          uniform: every disk has radius R > 0\n"
    "  --sizing linear:ox,oy,r0,gx,gy,rmin,rmax\n"
    "                      r(x) = clamp(r0 + (gx, gy) . (x - (ox, oy)), rmin, rmax);\n"
    "                      |(gx, gy)| <= 1 (r must be 1-Lipschitz), 0 < rmin <= rmax\n"
    "  --sizing radial:cx,cy,rc,slope,rmin,rmax\n"
    "                      r(x) = clamp(rc + slope * |x - (cx, cy)|, rmin, rmax); |slope| <= 1\n"
    "                      (on the torus |x - c| is the periodic distance)\n"
    "  --sizing grid:FILE  bilinear radii on a regular grid; FILE holds\n"
    "                      \"minx miny maxx maxy nx ny\" then nx*ny radii, row-major (all i for\n"
    "                      j = 0, then j = 1, ...), whitespace-separated; on the torus the grid\n"
    "                      is periodic and the extent is ignored\n"
    "  Lengths are in the domain's units; a packing of area A holds about 0.7 A / r^2 disks.\n";

constexpr int kExitRpcFailure = 1;
constexpr int kExitUsage = 2;
// The shell's code for a command stopped by SIGINT.
constexpr int kExitInterrupted = 130;
// `disktune tune` runs long: its deadline unless --timeout is given.
constexpr double kDefaultTuneTimeoutSeconds = 600;
// `disktune analyze` and `render` may run half a minute on 10^5 disks (the server's periodogram
// budget), longer on a loaded machine.
constexpr double kDefaultAnalyzeTimeoutSeconds = 300;

// A usage mistake found after parsing (bad number, unreadable file, ...).
struct UsageError {
  std::string message;
};

const char* CodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "UNKNOWN";
  }
}

// `server` adds a hint when the server cannot be reached at all.
int Fail(const grpc::Status& status, const std::string& server = "") {
  std::cerr << "error: " << CodeName(status.error_code()) << ": " << status.error_message();
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE && !server.empty()) {
    std::cerr << " (is disktuned running at " << server << "? start it with deploy/serve.sh or "
              << "pass --server HOST:PORT)";
  }
  std::cerr << "\n";
  return kExitRpcFailure;
}

// While a long call runs, shows "<what> 3.2 s" on stderr, redrawn in place; only when stderr is
// a terminal, so scripts and logs never see it.
class Spinner {
 public:
  explicit Spinner(std::string what) : what_(std::move(what)) {
    if (!isatty(STDERR_FILENO)) return;
    thread_ = std::thread([this] { Run(); });
  }
  Spinner(const Spinner&) = delete;
  Spinner& operator=(const Spinner&) = delete;
  ~Spinner() {
    if (!thread_.joinable()) return;
    {
      const std::lock_guard<std::mutex> lock(mu_);
      done_ = true;
    }
    cv_.notify_one();
    thread_.join();
    std::fputs("\r\033[K", stderr);  // erase the line
    std::fflush(stderr);
  }

 private:
  void Run() {
    static constexpr char kFrames[] = "|/-\\";
    const auto start = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(mu_);
    for (int frame = 0;
         !cv_.wait_for(lock, std::chrono::milliseconds(100), [this] { return done_; }); ++frame) {
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (elapsed < 0.5) continue;  // quick calls never flash a line
      std::fprintf(stderr, "\r%c %s %.1f s", kFrames[frame % 4], what_.c_str(), elapsed);
      std::fflush(stderr);
    }
  }

  const std::string what_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false;  // guarded by mu_
  std::thread thread_;
};

// Accepts what strtod accepts (including nan and inf: the server, not the client, judges values).
double ParseDouble(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    throw UsageError{what + " must be a number, got \"" + text + "\""};
  }
  return value;
}

std::vector<double> ParseDoubleList(const std::string& text, const std::string& what) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) values.push_back(ParseDouble(item, what));
  return values;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError{"cannot read the file \"" + path + "\""};
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

bool IsUtf8(const std::string& text) {
  size_t i = 0;
  while (i < text.size()) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    const int extra = c < 0x80           ? 0
                      : (c >> 5) == 0x6  ? 1
                      : (c >> 4) == 0xe  ? 2
                      : (c >> 3) == 0x1e ? 3
                                         : -1;
    if (extra < 0 || i + extra >= text.size()) return false;
    for (int k = 1; k <= extra; ++k) {
      if ((static_cast<unsigned char>(text[i + k]) >> 6) != 0x2) return false;
    }
    i += 1 + extra;
  }
  return true;
}

// "minx miny maxx maxy nx ny" then nx * ny radii, row-major (j then i), whitespace-separated.
v1::GridSizing ReadGridFile(const std::string& path) {
  std::stringstream in(ReadFile(path));
  v1::GridSizing grid;
  double min_x, min_y, max_x, max_y;
  long long nx, ny;
  if (!(in >> min_x >> min_y >> max_x >> max_y >> nx >> ny) || nx < 1 || ny < 1 ||
      nx * ny > (1LL << 24)) {
    throw UsageError{"the grid file \"" + path +
                     "\" must start with \"minx miny maxx maxy nx ny\" (nx, ny >= 1)"};
  }
  grid.set_min_x(min_x);
  grid.set_min_y(min_y);
  grid.set_max_x(max_x);
  grid.set_max_y(max_y);
  grid.set_nx(static_cast<int>(nx));
  grid.set_ny(static_cast<int>(ny));
  for (long long k = 0; k < nx * ny; ++k) {
    double value;
    if (!(in >> value)) {
      throw UsageError{"the grid file \"" + path +
                       "\" must hold nx * ny = " + std::to_string(nx * ny) +
                       " values after its first line, got " + std::to_string(k)};
    }
    grid.add_values(value);
  }
  return grid;
}

v1::Sizing ParseSizing(const std::string& spec) {
  v1::Sizing sizing;
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string args = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "linear") {
    const std::vector<double> v = ParseDoubleList(args, "--sizing linear");
    if (v.size() != 7) throw UsageError{"--sizing linear:ox,oy,r0,gx,gy,rmin,rmax needs 7 numbers"};
    v1::LinearSizing* l = sizing.mutable_linear();
    l->set_origin_x(v[0]);
    l->set_origin_y(v[1]);
    l->set_r0(v[2]);
    l->set_gradient_x(v[3]);
    l->set_gradient_y(v[4]);
    l->set_r_min(v[5]);
    l->set_r_max(v[6]);
  } else if (kind == "radial") {
    const std::vector<double> v = ParseDoubleList(args, "--sizing radial");
    if (v.size() != 6) throw UsageError{"--sizing radial:cx,cy,rc,slope,rmin,rmax needs 6 numbers"};
    v1::RadialSizing* r = sizing.mutable_radial();
    r->set_center_x(v[0]);
    r->set_center_y(v[1]);
    r->set_r_center(v[2]);
    r->set_slope(v[3]);
    r->set_r_min(v[4]);
    r->set_r_max(v[5]);
  } else if (kind == "grid") {
    *sizing.mutable_grid() = ReadGridFile(args);
  } else {
    throw UsageError{"--sizing must be linear:..., radial:... or grid:FILE, got \"" + spec + "\""};
  }
  return sizing;
}

std::string SessionName(const std::string& name_or_id) {
  return name_or_id.rfind("sessions/", 0) == 0 ? name_or_id : "sessions/" + name_or_id;
}

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(message, &json, options).ok()) {
    return "{}\n";
  }
  return json;
}

std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* format, ...) {
  char text[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  return text;
}

// One "label:   value" line, labels padded so the values line up.
void PrintField(const char* label, const std::string& value) {
  std::printf("%-20s %s\n", (std::string(label) + ":").c_str(), value.c_str());
}

void PrintStats(const v1::PackingStats& s) {
  PrintField("disks", std::to_string(s.disk_count()));
  PrintField("density", Format("%.6f", s.density()));
  PrintField("conflict-free",
             s.conflict_free()
                 ? Format("yes (min distance ratio %.9g >= 1)", s.min_distance_ratio())
                 : Format("NO: %lld conflicting pairs (min distance ratio %.9g < 1)",
                          static_cast<long long>(s.conflict_count()), s.min_distance_ratio()));
  PrintField("maximal",
             Format("%s (max gap ratio %.9g %s 1, at %.9g, %.9g)", s.maximal() ? "yes" : "NO",
                    s.max_gap_ratio(), s.maximal() ? "<=" : ">", s.max_gap_x(), s.max_gap_y()));
  PrintField("revision", std::to_string(s.revision()));
  PrintField("verified in", Format("%.3f s", s.verify_seconds()));
}

std::string DomainSummary(const v1::Domain& d) {
  switch (d.kind_case()) {
    case v1::Domain::kPeriodicSquare:
      return Format("torus, side %.9g", d.periodic_square().side());
    case v1::Domain::kPolygon:
      return Format("polygon (%zu bytes of WKT)", d.polygon().wkt().size());
    default:
      return "(none)";
  }
}

std::string SizingSummary(const v1::Sizing& s) {
  switch (s.kind_case()) {
    case v1::Sizing::kUniform:
      return Format("uniform, radius %.9g", s.uniform().radius());
    case v1::Sizing::kLinear: {
      const v1::LinearSizing& l = s.linear();
      return Format("linear, r0 %.9g at (%.9g, %.9g), gradient (%.9g, %.9g), r in [%.9g, %.9g]",
                    l.r0(), l.origin_x(), l.origin_y(), l.gradient_x(), l.gradient_y(), l.r_min(),
                    l.r_max());
    }
    case v1::Sizing::kRadial: {
      const v1::RadialSizing& r = s.radial();
      return Format("radial, r %.9g at (%.9g, %.9g), slope %.9g, r in [%.9g, %.9g]", r.r_center(),
                    r.center_x(), r.center_y(), r.slope(), r.r_min(), r.r_max());
    }
    case v1::Sizing::kGrid:
      return Format("grid, %d x %d nodes", s.grid().nx(), s.grid().ny());
    default:
      return "(none)";
  }
}

// Short form for the list table.
std::string SizingKind(const v1::Sizing& s) {
  switch (s.kind_case()) {
    case v1::Sizing::kUniform:
      return Format("uniform r %.6g", s.uniform().radius());
    case v1::Sizing::kLinear:
      return Format("linear r in [%.6g, %.6g]", s.linear().r_min(), s.linear().r_max());
    case v1::Sizing::kRadial:
      return Format("radial r in [%.6g, %.6g]", s.radial().r_min(), s.radial().r_max());
    case v1::Sizing::kGrid:
      return Format("grid %d x %d", s.grid().nx(), s.grid().ny());
    default:
      return "(none)";
  }
}

void PrintSession(const v1::Session& s) {
  PrintField("name", s.name());
  PrintField("domain", DomainSummary(s.domain()));
  PrintField("sizing", SizingSummary(s.sizing()));
  PrintField("seed", std::to_string(s.seed()));
  if (s.boundary_conforming()) {
    PrintField("boundary", Format("conforming, %lld pinned disks",
                                  static_cast<long long>(s.pinned_disk_count())));
  }
  PrintField("created", google::protobuf::util::TimeUtil::ToString(s.create_time()));
  PrintField("generated in", Format("%.3f s", s.generate_seconds()));
  PrintStats(s.stats());
}

// The one-line verdict `create` writes to stderr (stdout keeps just the name, for scripts).
std::string CreatedSummary(const v1::Session& s) {
  const v1::PackingStats& st = s.stats();
  const std::string pinned =
      s.boundary_conforming()
          ? Format(" (%lld pinned on the boundary)", static_cast<long long>(s.pinned_disk_count()))
          : "";
  return Format(
      "created %s: %lld disks%s, density %.4f, %s, %s (seed %llu; sampled in %.2f s, "
      "verified in %.2f s)",
      s.name().c_str(), static_cast<long long>(st.disk_count()), pinned.c_str(), st.density(),
      st.conflict_free() ? "conflict-free" : "NOT conflict-free",
      st.maximal() ? "maximal" : "NOT maximal", static_cast<unsigned long long>(s.seed()),
      s.generate_seconds(), st.verify_seconds());
}

class Client {
 public:
  Client(const std::string& server, double timeout_seconds)
      : server_(server), timeout_(timeout_seconds) {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(256 << 20);
    args.SetMaxSendMessageSize(256 << 20);
    channel_ = grpc::CreateCustomChannel(server, grpc::InsecureChannelCredentials(), args);
    stub_ = v1::PackingService::NewStub(channel_);
  }

  // Every call gets the same relative deadline.
  void Prepare(grpc::ClientContext* context) const {
    context->set_deadline(std::chrono::system_clock::now() +
                          std::chrono::duration_cast<std::chrono::system_clock::duration>(
                              std::chrono::duration<double>(timeout_)));
  }
  v1::PackingService::Stub& stub() { return *stub_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  const std::string& server() const { return server_; }

 private:
  std::string server_;
  double timeout_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::PackingService::Stub> stub_;
};

const char* StopReasonText(v1::StopReason reason) {
  switch (reason) {
    case v1::TARGET_REACHED:
      return "target reached (within one disk's density)";
    case v1::SATURATED:
      return "saturated (no phase makes progress towards the target any more)";
    case v1::BUDGET_EXHAUSTED:
      return "budget used up (--max-ops, --max-changes or --max-seconds)";
    case v1::CANCELLED:
      return "cancelled";
    case v1::DEADLINE_EXCEEDED:
      return "deadline exceeded";
    default:
      return "unknown";
  }
}

// Waits for SIGINT on its own thread (the signal is blocked everywhere else) and cancels the call
// with ClientContext::TryCancel, which is not async-signal-safe and so cannot run in a handler.
// A second SIGINT exits at once.
class InterruptWatcher {
 public:
  // SIGINT must already be blocked in every thread (BlockInterrupts, before any thread exists).
  explicit InterruptWatcher(grpc::ClientContext* context)
      : context_(context), thread_([this] { Run(); }) {}
  InterruptWatcher(const InterruptWatcher&) = delete;
  InterruptWatcher& operator=(const InterruptWatcher&) = delete;
  ~InterruptWatcher() {
    done_.store(true);
    thread_.join();
  }
  bool interrupted() const { return interrupted_.load(); }

  static void BlockInterrupts() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
  }

 private:
  void Run() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    const timespec poll{0, 50'000'000};
    while (!done_.load()) {
      if (sigtimedwait(&set, nullptr, &poll) != SIGINT) continue;
      if (interrupted_.exchange(true)) std::_Exit(kExitInterrupted);
      if (isatty(STDERR_FILENO)) std::fputs("\r\033[K", stderr);
      std::fputs("interrupt: cancelling the tune (Ctrl-C again to quit at once)\n", stderr);
      context_->TryCancel();
    }
  }

  grpc::ClientContext* const context_;
  std::atomic<bool> done_{false};
  std::atomic<bool> interrupted_{false};
  std::thread thread_;  // last: starts after everything it uses
};

// The live one-line progress bar of `disktune tune` (stderr on a terminal only).
void DrawTuneProgress(const v1::TuneProgress& p, double start_density, double target) {
  constexpr int kWidth = 20;
  const double span = target - start_density;
  const double fraction =
      std::abs(span) > 0 ? std::clamp((p.density() - start_density) / span, 0.0, 1.0) : 1.0;
  const int filled = static_cast<int>(std::lround(fraction * kWidth));
  const std::string bar = std::string(filled, '#') + std::string(kWidth - filled, '-');
  const double rate = p.elapsed_seconds() > 0 ? p.applied() / p.elapsed_seconds() : 0;
  std::fprintf(stderr,
               "\r\033[K[%s] %s  density %.4f -> %.4f  %lld disks  %lld attempts  %.0f applied/s"
               "  %.1f s",
               bar.c_str(), p.phase().c_str(), p.density(), target,
               static_cast<long long>(p.disk_count()), static_cast<long long>(p.attempts()), rate,
               p.elapsed_seconds());
  std::fflush(stderr);
}

void PrintTuneSummary(const v1::TuneProgress& p, double target) {
  PrintField("stopped", StopReasonText(p.stop_reason()));
  PrintField("target", Format("%.6f", target));
  PrintField("last phase", p.phase());
  PrintField("attempts",
             Format("%lld (%lld applied: %lld injected, %lld ejected, %lld moved)",
                    static_cast<long long>(p.attempts()), static_cast<long long>(p.applied()),
                    static_cast<long long>(p.injected()), static_cast<long long>(p.ejected()),
                    static_cast<long long>(p.moved())));
  const double rate = p.elapsed_seconds() > 0 ? p.applied() / p.elapsed_seconds() : 0;
  PrintField("tuned in", Format("%.3f s (%.0f applied/s)", p.elapsed_seconds(), rate));
  PrintStats(p.stats());
}

// `disktune tune`: streams the Tune call, draws progress, prints the result; the exit code.
int RunTune(Client& client, const std::string& name, const v1::TuneRequest& request, bool json) {
  const bool tty = isatty(STDERR_FILENO) != 0;
  double start_density = request.target_density();
  if (tty) {
    // Only for the bar's left end; cached by the server, so cheap.
    grpc::ClientContext context;
    client.Prepare(&context);
    v1::GetStatsRequest stats_request;
    stats_request.set_name(name);
    v1::PackingStats stats;
    if (client.stub().GetStats(&context, stats_request, &stats).ok()) {
      start_density = stats.density();
    }
  }
  grpc::ClientContext context;
  client.Prepare(&context);
  v1::TuneProgress last;
  bool done = false;
  grpc::Status status;
  bool interrupted = false;
  {
    const InterruptWatcher watcher(&context);
    std::unique_ptr<grpc::ClientReader<v1::TuneProgress>> reader =
        client.stub().Tune(&context, request);
    v1::TuneProgress message;
    while (reader->Read(&message)) {
      done = message.done();
      if (tty && !done) DrawTuneProgress(message, start_density, request.target_density());
      last = message;
    }
    status = reader->Finish();
    interrupted = watcher.interrupted();
    if (tty) {
      std::fputs("\r\033[K", stderr);
      std::fflush(stderr);
    }
  }
  if (interrupted) {
    // The server stops at its next check, a few ms after the cancel reaches it, and may finish
    // the 50 ms slice it was in; wait that long so the figures below are those it stopped at.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    grpc::ClientContext stats_context;
    stats_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    v1::GetStatsRequest stats_request;
    stats_request.set_name(name);
    v1::PackingStats stats;
    const grpc::Status stats_status = client.stub().GetStats(&stats_context, stats_request, &stats);
    if (!stats_status.ok()) {
      std::cerr << "interrupted: the tune was cancelled; reading the session's state failed: ";
      Fail(stats_status, client.server());
      return kExitInterrupted;
    }
    std::cerr << Format(
        "interrupted: the tune was cancelled; %s was left %s at revision %lld (%lld disks, "
        "density %.6f, %s, %s)\n",
        name.c_str(), stats.conflict_free() && stats.maximal() ? "valid" : "INVALID",
        static_cast<long long>(stats.revision()), static_cast<long long>(stats.disk_count()),
        stats.density(), stats.conflict_free() ? "conflict-free" : "NOT conflict-free",
        stats.maximal() ? "maximal" : "NOT maximal");
    return kExitInterrupted;
  }
  if (!status.ok()) {
    if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
      std::cerr << "error: DEADLINE_EXCEEDED: " << status.error_message()
                << " (the session stays valid; tune's default deadline is 600 s, give a larger "
                   "--timeout SECONDS)\n";
      return kExitRpcFailure;
    }
    return Fail(status, client.server());
  }
  if (!done) {
    return Fail(grpc::Status(grpc::StatusCode::DATA_LOSS,
                             "the tune stream ended without its final message"));
  }
  if (json) {
    std::cout << ToJson(last);
  } else {
    PrintTuneSummary(last, request.target_density());
  }
  return 0;
}

// Writes the points as CSV with 17 significant digits; returns the disks written.
int StreamPointsCsv(Client& client, const std::string& name, std::FILE* out, int64_t* written) {
  grpc::ClientContext context;
  client.Prepare(&context);
  v1::StreamPointsRequest request;
  request.set_name(name);
  std::unique_ptr<grpc::ClientReader<v1::PointsChunk>> reader =
      client.stub().StreamPoints(&context, request);
  std::fputs("x,y,radius\n", out);
  v1::PointsChunk chunk;
  int64_t total = -1, revision = -1;
  *written = 0;
  std::vector<char> line(3 * 32 + 4);
  std::vector<char> buffer;
  while (reader->Read(&chunk)) {
    if (chunk.offset() != *written || (total >= 0 && chunk.total() != total) ||
        (revision >= 0 && chunk.revision() != revision) || chunk.xyr_size() % 3 != 0) {
      context.TryCancel();
      reader->Finish();
      return Fail(grpc::Status(grpc::StatusCode::DATA_LOSS,
                               "the server sent an inconsistent points stream"));
    }
    total = chunk.total();
    revision = chunk.revision();
    buffer.clear();
    for (int k = 0; k < chunk.xyr_size(); ++k) {
      char* p = line.data();
      // to_chars in general format with precision 17 is %.17g, several times faster.
      p = std::to_chars(p, line.data() + line.size(), chunk.xyr(k), std::chars_format::general, 17)
              .ptr;
      *p++ = (k % 3 == 2) ? '\n' : ',';
      buffer.insert(buffer.end(), line.data(), p);
    }
    std::fwrite(buffer.data(), 1, buffer.size(), out);
    *written += chunk.xyr_size() / 3;
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return Fail(status, client.server());
  if (total >= 0 && *written != total) {
    return Fail(grpc::Status(grpc::StatusCode::DATA_LOSS, "the points stream ended early"));
  }
  return 0;
}

// The session's centres (x, y), optionally their radii, and their revision, from StreamPoints.
grpc::Status FetchCenters(Client& client, const std::string& name, std::vector<double>* xy,
                          int64_t* revision, std::vector<double>* radii = nullptr) {
  grpc::ClientContext context;
  client.Prepare(&context);
  v1::StreamPointsRequest request;
  request.set_name(name);
  std::unique_ptr<grpc::ClientReader<v1::PointsChunk>> reader =
      client.stub().StreamPoints(&context, request);
  xy->clear();
  if (radii != nullptr) radii->clear();
  *revision = -1;
  v1::PointsChunk chunk;
  bool consistent = true;
  while (reader->Read(&chunk)) {
    if (chunk.offset() != static_cast<int64_t>(xy->size() / 2) || chunk.xyr_size() % 3 != 0 ||
        (*revision >= 0 && chunk.revision() != *revision)) {
      consistent = false;
      context.TryCancel();
      break;
    }
    *revision = chunk.revision();
    for (int k = 0; k < chunk.xyr_size(); k += 3) {
      xy->push_back(chunk.xyr(k));
      xy->push_back(chunk.xyr(k + 1));
      if (radii != nullptr) radii->push_back(chunk.xyr(k + 2));
    }
  }
  const grpc::Status status = reader->Finish();
  if (!consistent) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS,
                        "the server sent an inconsistent points stream");
  }
  return status;
}

// The mesh's chunks: the first one's figures in `header` (triangles cleared), the triangles and
// offsets gathered.
grpc::Status FetchMesh(Client& client, const std::string& name, v1::MeshChunk* header,
                       std::vector<int32_t>* triangles, std::vector<int32_t>* offsets) {
  grpc::ClientContext context;
  client.Prepare(&context);
  v1::GetMeshRequest request;
  request.set_name(name);
  std::unique_ptr<grpc::ClientReader<v1::MeshChunk>> reader =
      client.stub().GetMesh(&context, request);
  triangles->clear();
  offsets->clear();
  v1::MeshChunk chunk;
  bool first = true, consistent = true;
  while (reader->Read(&chunk)) {
    if (chunk.triangle_offset() != static_cast<int64_t>(triangles->size() / 3) ||
        (!first && chunk.revision() != header->revision())) {
      consistent = false;
      context.TryCancel();
      break;
    }
    triangles->insert(triangles->end(), chunk.triangles().begin(), chunk.triangles().end());
    offsets->insert(offsets->end(), chunk.offsets().begin(), chunk.offsets().end());
    if (first) {
      *header = chunk;
      header->clear_triangles();
      header->clear_offsets();
      first = false;
    }
  }
  const grpc::Status status = reader->Finish();
  if (!consistent || (status.ok() && (first || static_cast<int64_t>(triangles->size() / 3) !=
                                                   header->triangle_count()))) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS, "the server sent an inconsistent mesh stream");
  }
  return status;
}

void PrintHistogramLine(const char* label, const v1::Histogram& h, double scale) {
  // The occupied range, so a reader sees where the values lie.
  int lo = -1, hi = -1;
  for (int i = 0; i < h.counts_size(); ++i) {
    if (h.counts(i) == 0) continue;
    if (lo < 0) lo = i;
    hi = i;
  }
  if (lo < 0) {
    PrintField(label, "empty");
    return;
  }
  const double width = (h.hi() - h.lo()) / h.counts_size();
  PrintField(label, Format("occupied bins [%.4g, %.4g) of %d over [%.4g, %.4g)",
                           (h.lo() + lo * width) * scale, (h.lo() + (hi + 1) * width) * scale,
                           h.counts_size(), h.lo() * scale, h.hi() * scale));
}

int RunMesh(Client& client, const std::string& name, const std::string& out_path, bool json) {
  disktune::MeshFormat format = disktune::MeshFormat::kObj;
  if (!out_path.empty() && !disktune::MeshFormatForPath(out_path, &format)) {
    throw UsageError{"--out must name a .obj, .off or .vtk file, got \"" + out_path + "\""};
  }
  v1::MeshChunk header;
  std::vector<int32_t> triangles, offsets;
  std::vector<double> xy;
  int64_t points_revision = -1;
  // The vertices come from StreamPoints; a Tune between the two calls changes the revision, so
  // both are fetched again (a few times) until they agree.
  constexpr int kAttempts = 3;
  for (int attempt = 0;; ++attempt) {
    grpc::Status status = FetchMesh(client, name, &header, &triangles, &offsets);
    if (!status.ok()) return Fail(status, client.server());
    if (out_path.empty()) break;
    status = FetchCenters(client, name, &xy, &points_revision);
    if (!status.ok()) return Fail(status, client.server());
    if (points_revision == header.revision()) break;
    if (attempt + 1 == kAttempts) {
      return Fail(grpc::Status(grpc::StatusCode::ABORTED,
                               "the session kept changing (is a tune running?); its mesh and "
                               "points came from different revisions; retry when it is idle"));
    }
  }
  if (!out_path.empty()) {
    disktune::PlanarMesh mesh;
    if (static_cast<int64_t>(xy.size() / 2) != header.vertex_count() ||
        !disktune::UnwrapMesh(xy, triangles, offsets, header.period(), &mesh)) {
      return Fail(grpc::Status(grpc::StatusCode::DATA_LOSS,
                               "the mesh's indices or offsets do not match the session's points"));
    }
    std::ofstream file(out_path, std::ios::binary);
    if (!file) throw UsageError{"cannot write the file \"" + out_path + "\""};
    disktune::WriteMesh(mesh, format, file);
    file.close();
    if (!file) throw UsageError{"writing \"" + out_path + "\" failed"};
    std::cerr << "wrote " << mesh.vertex_count() << " vertices and " << mesh.triangle_count()
              << " triangles to " << out_path
              << (header.period() > 0 ? " (torus unwrapped: shifted copies of the vertices of "
                                        "triangles across the square)\n"
                                      : "\n");
  }
  if (json) {
    std::cout << ToJson(header);
    return 0;
  }
  const v1::MeshQuality& q = header.quality();
  PrintField("revision", std::to_string(header.revision()));
  PrintField("mesh", Format("%lld vertices, %lld triangles, %lld edges (%lld on the boundary)%s",
                            static_cast<long long>(q.vertex_count()),
                            static_cast<long long>(q.triangle_count()),
                            static_cast<long long>(q.edge_count()),
                            static_cast<long long>(q.boundary_edge_count()),
                            header.period() > 0 ? ", periodic" : ""));
  PrintField("angles", Format("min %.4f deg, max %.4f deg, mean smallest %.4f deg",
                              q.min_angle_deg(), q.max_angle_deg(), q.mean_min_angle_deg()));
  PrintField("obtuse triangles",
             Format("%lld (%.3f %%)", static_cast<long long>(q.obtuse_count()),
                    q.triangle_count() > 0 ? 100.0 * q.obtuse_count() / q.triangle_count() : 0));
  PrintField("edge lengths",
             Format("min %.6g, max %.6g, mean %.6g; L_min %.4f", q.min_edge_length(),
                    q.max_edge_length(), q.mean_edge_length(), q.l_min()));
  PrintHistogramLine("angle histogram", q.angle_histogram(), 1);
  PrintHistogramLine("edge histogram", q.edge_length_histogram(), q.edge_length_unit());
  PrintField("Voronoi aspect",
             Format("mean %.4f, max %.4f over %lld cells", q.mean_voronoi_aspect(),
                    q.max_voronoi_aspect(), static_cast<long long>(q.voronoi_cell_count())));
  const v1::ReferenceComparison& r = header.reference();
  PrintField("vs initial",
             Format("vertices %lld -> %lld (%+.3f %%); Hausdorff %.4f %%, RMS "
                    "%.4f %% of the diagonal",
                    static_cast<long long>(r.initial_vertex_count()),
                    static_cast<long long>(r.vertex_count()), r.vertex_count_change_percent(),
                    r.hausdorff_percent(), r.rms_percent()));
  return 0;
}

// What Analyze is asked for by `analyze` and `render`.
struct AnalyzeOptions {
  int max_frequency = 0;
  int rdf_bins = 0;
  double rdf_max_distance = 0;
  bool include_spectrum_image = false;
};

grpc::Status CallAnalyze(Client& client, const std::string& name, const AnalyzeOptions& options,
                         v1::Analysis* analysis) {
  grpc::ClientContext context;
  client.Prepare(&context);
  v1::AnalyzeRequest request;
  request.set_name(name);
  request.set_max_frequency(options.max_frequency);
  request.set_rdf_bins(options.rdf_bins);
  request.set_rdf_max_distance(options.rdf_max_distance);
  request.set_include_spectrum_image(options.include_spectrum_image);
  const Spinner spinner("analysing");
  return client.stub().Analyze(&context, request, analysis);
}

int RunAnalyze(Client& client, const std::string& name, const AnalyzeOptions& options,
               const std::string& csv_path, const std::string& rdf_csv_path, bool json) {
  v1::Analysis analysis;
  const grpc::Status status = CallAnalyze(client, name, options, &analysis);
  if (!status.ok()) return Fail(status, client.server());
  if (!rdf_csv_path.empty()) {
    if (!analysis.rdf_unavailable_reason().empty()) {
      std::cerr << "no g(r) to write: " << analysis.rdf_unavailable_reason() << "\n";
      return kExitRpcFailure;
    }
    std::ofstream file(rdf_csv_path, std::ios::binary);
    if (!file) throw UsageError{"cannot write the file \"" + rdf_csv_path + "\""};
    file << "distance,g\n";
    for (int k = 0; k < analysis.rdf_value_size(); ++k) {
      file << Format("%.17g,%.17g\n", analysis.rdf_distance(k), analysis.rdf_value(k));
    }
    file.close();
    if (!file) throw UsageError{"writing \"" + rdf_csv_path + "\" failed"};
    std::cerr << "wrote " << analysis.rdf_value_size() << " g(r) bins to " << rdf_csv_path << "\n";
  }
  if (!csv_path.empty()) {
    if (!analysis.spectrum_unavailable_reason().empty()) {
      std::cerr << "no spectrum to write: " << analysis.spectrum_unavailable_reason() << "\n";
      return kExitRpcFailure;
    }
    std::ofstream file(csv_path, std::ios::binary);
    if (!file) throw UsageError{"cannot write the file \"" + csv_path + "\""};
    file << "frequency,power,anisotropy_db\n";
    for (int k = 0; k < analysis.frequency_size(); ++k) {
      file << Format("%.17g,%.17g,%.17g\n", analysis.frequency(k), analysis.power(k),
                     analysis.anisotropy_db(k));
    }
    file.close();
    if (!file) throw UsageError{"writing \"" + csv_path + "\" failed"};
    std::cerr << "wrote " << analysis.frequency_size() << " annuli to " << csv_path << "\n";
  }
  if (json) {
    std::cout << ToJson(analysis);
    return 0;
  }
  PrintField("revision", std::to_string(analysis.revision()));
  PrintField("disks", std::to_string(analysis.disk_count()));
  PrintField("psi6", Format("global %.4f, mean local %.4f", analysis.psi6_global(),
                            analysis.psi6_mean_local()));
  if (!analysis.rdf_unavailable_reason().empty()) {
    PrintField("g(r)", analysis.rdf_unavailable_reason());
  } else if (analysis.rdf_value_size() > 0) {
    int peak = 0, first = -1;
    for (int k = 0; k < analysis.rdf_value_size(); ++k) {
      if (analysis.rdf_value(k) > analysis.rdf_value(peak)) peak = k;
      if (first < 0 && analysis.rdf_value(k) > 0) first = k;
    }
    const double width = analysis.rdf_value_size() > 1
                             ? analysis.rdf_distance(1) - analysis.rdf_distance(0)
                             : 2 * analysis.rdf_distance(0);
    PrintField(
        "g(r)",
        Format("zero below %.3f d_hex, peak %.3f at %.3f d_hex (%d bins to %.3g "
               "d_hex = %.6g; %lld reference disks)",
               first < 0 ? 0 : analysis.rdf_distance(first) - width / 2, analysis.rdf_value(peak),
               analysis.rdf_distance(peak), analysis.rdf_value_size(),
               analysis.rdf_distance(analysis.rdf_value_size() - 1) + width / 2,
               analysis.rdf_hex_spacing(), static_cast<long long>(analysis.rdf_reference_count())));
  }
  if (!analysis.spectrum_unavailable_reason().empty()) {
    PrintField("spectrum", analysis.spectrum_unavailable_reason());
    return 0;
  }
  PrintField("spectrum", Format("%d annuli (max frequency %d / side)", analysis.frequency_size(),
                                analysis.max_frequency()));
  PrintField("peak", Format("power %.4f at frequency %.4f sqrt(N)", analysis.peak_power(),
                            analysis.peak_frequency()));
  PrintField("low-frequency power",
             Format("%.5f (mean over (0, 0.5] sqrt(N))", analysis.low_frequency_power()));
  double mean_anisotropy = 0;
  int counted = 0;
  for (int k = 0; k < analysis.frequency_size(); ++k) {
    if (analysis.frequency(k) >= 0.5 && std::isfinite(analysis.anisotropy_db(k))) {
      mean_anisotropy += analysis.anisotropy_db(k);
      ++counted;
    }
  }
  if (counted > 0) {
    PrintField("anisotropy",
               Format("mean %.3f dB over frequencies >= 0.5 sqrt(N)", mean_anisotropy / counted));
  }
  return 0;
}

// `disktune render`: a picture of one figure of a session.
struct RenderRequest {
  std::string what;
  std::string out;
  int width = 0;
  int height = 0;
  AnalyzeOptions analyze;
};

// The domain outline of the session (torus square or the WKT's rings).
grpc::Status FetchOutline(Client& client, const std::string& name, disktune::Outline* outline) {
  grpc::ClientContext context;
  client.Prepare(&context);
  v1::GetSessionRequest request;
  request.set_name(name);
  v1::Session session;
  const grpc::Status status = client.stub().GetSession(&context, request, &session);
  if (!status.ok()) return status;
  *outline = disktune::Outline();
  if (session.domain().has_periodic_square()) {
    outline->torus_side = session.domain().periodic_square().side();
  } else if (!disktune::ParseWktRings(session.domain().polygon().wkt(), &outline->rings)) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS,
                        "the session's domain WKT has no ring the client can read");
  }
  return grpc::Status::OK;
}

int RunRender(Client& client, const std::string& name, RenderRequest r) {
  disktune::ImageFormat format;
  if (!disktune::ImageFormatForPath(r.out, &format)) {
    throw UsageError{"--out must name a .svg or .png file, got \"" + r.out + "\""};
  }
  const bool square = r.what == "packing" || r.what == "mesh" || r.what == "spectrum";
  disktune::Canvas canvas;
  canvas.path = r.out;
  canvas.format = format;
  canvas.width = r.width > 0 ? r.width : 800;
  canvas.height = r.height > 0 ? r.height : (square ? canvas.width : canvas.width * 5 / 8);
  if (canvas.height < 16) canvas.height = 16;
  std::string error;
  bool ok = false;
  if (r.what == "packing" || r.what == "mesh") {
    disktune::Outline outline;
    grpc::Status status = FetchOutline(client, name, &outline);
    if (!status.ok()) return Fail(status, client.server());
    std::vector<double> xy, radii;
    int64_t revision = -1;
    if (r.what == "packing") {
      status = FetchCenters(client, name, &xy, &revision, &radii);
      if (!status.ok()) return Fail(status, client.server());
      ok = disktune::RenderPacking(outline, xy, radii, canvas, &error);
    } else {
      v1::MeshChunk header;
      std::vector<int32_t> triangles, offsets;
      // As `mesh --out`: the triangles and the points must come from one revision.
      for (int attempt = 0;; ++attempt) {
        status = FetchMesh(client, name, &header, &triangles, &offsets);
        if (!status.ok()) return Fail(status, client.server());
        status = FetchCenters(client, name, &xy, &revision);
        if (!status.ok()) return Fail(status, client.server());
        if (revision == header.revision()) break;
        if (attempt + 1 == 3) {
          return Fail(grpc::Status(grpc::StatusCode::ABORTED,
                                   "the session kept changing (is a tune running?); retry when "
                                   "it is idle"));
        }
      }
      ok = disktune::RenderMesh(outline, xy, triangles, offsets, header.period(), canvas, &error);
    }
  } else if (r.what == "angles") {
    v1::MeshChunk header;
    std::vector<int32_t> triangles, offsets;
    const grpc::Status status = FetchMesh(client, name, &header, &triangles, &offsets);
    if (!status.ok()) return Fail(status, client.server());
    const v1::Histogram& h = header.quality().angle_histogram();
    const std::vector<int64_t> counts(h.counts().begin(), h.counts().end());
    const std::string title =
        Format("triangle angles: min %.2f, max %.2f deg; %lld obtuse of %lld triangles",
               header.quality().min_angle_deg(), header.quality().max_angle_deg(),
               static_cast<long long>(header.quality().obtuse_count()),
               static_cast<long long>(header.quality().triangle_count()));
    ok = disktune::RenderHistogram({title, "angle (degrees)", "angles"}, h.lo(), h.hi(), counts,
                                   canvas, &error);
  } else {
    r.analyze.include_spectrum_image = r.what == "spectrum";
    v1::Analysis analysis;
    const grpc::Status status = CallAnalyze(client, name, r.analyze, &analysis);
    if (!status.ok()) return Fail(status, client.server());
    const double nan = std::nan("");
    if (r.what == "rdf") {
      if (!analysis.rdf_unavailable_reason().empty()) {
        return Fail(grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                 "no g(r) for this session: " + analysis.rdf_unavailable_reason()));
      }
      const std::vector<double> x(analysis.rdf_distance().begin(), analysis.rdf_distance().end());
      const std::vector<double> y(analysis.rdf_value().begin(), analysis.rdf_value().end());
      ok = disktune::RenderLinePlot({Format("radial distribution g(r), %lld disks",
                                            static_cast<long long>(analysis.disk_count())),
                                     "r / d_hex", "g(r)"},
                                    x, y, 1.0, canvas, &error);
    } else {
      if (!analysis.spectrum_unavailable_reason().empty()) {
        return Fail(grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                 "no " + r.what + " picture for this session: " +
                                     analysis.spectrum_unavailable_reason()));
      }
      const std::vector<double> x(analysis.frequency().begin(), analysis.frequency().end());
      if (r.what == "power") {
        const std::vector<double> y(analysis.power().begin(), analysis.power().end());
        ok = disktune::RenderLinePlot({Format("radial power, %lld disks (peak %.3f at %.3f)",
                                              static_cast<long long>(analysis.disk_count()),
                                              analysis.peak_power(), analysis.peak_frequency()),
                                       "frequency / sqrt(N)", "power"},
                                      x, y, 1.0, canvas, &error);
      } else if (r.what == "anisotropy") {
        std::vector<double> y(analysis.anisotropy_db().begin(), analysis.anisotropy_db().end());
        for (double& v : y) {
          if (v <= -99) v = nan;  // the engine's mark of an annulus without variance
        }
        ok = disktune::RenderLinePlot(
            {Format("anisotropy, %lld disks", static_cast<long long>(analysis.disk_count())),
             "frequency / sqrt(N)", "anisotropy (dB)"},
            x, y, nan, canvas, &error);
      } else {
        const std::vector<float> image(analysis.spectrum_image().begin(),
                                       analysis.spectrum_image().end());
        ok = disktune::RenderSpectrumImage(
            {Format("periodogram log10 P(f), |a|, |b| <= %d, %lld disks", analysis.max_frequency(),
                    static_cast<long long>(analysis.disk_count())),
             "frequency a (1 / side)", "frequency b"},
            analysis.spectrum_image_side(), image, canvas, &error);
      }
    }
  }
  if (!ok) throw UsageError{error};
  std::cerr << "wrote the " << r.what << " picture (" << canvas.width << " x " << canvas.height
            << ") to " << r.out << "\n";
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "disktune: client of the disktuned packing server.\n"
      "Session names may be given as sessions/ID or ID. On failure prints\n"
      "\"error: <CODE_NAME>: <message>\" to stderr; exit 1 for a failed call, 2 for usage."};
  app.footer(std::string("Sizing (disktune create):\n") + kSizingHelp);
  app.require_subcommand(1);
  app.fallthrough();  // global flags may come after the command, too
  std::string server = "127.0.0.1:50051";
  double timeout = 60;
  bool json = false;
  app.add_option("--server", server, "HOST:PORT of disktuned")->capture_default_str();
  app.add_option("--timeout", timeout, "deadline of every call, in seconds")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 86400.0));
  app.add_flag("--json", json, "print results as JSON (protobuf's JSON mapping)");

  CLI::App* create = app.add_subcommand("create", "sample a packing into a new session");
  std::string domain_kind, side_text, wkt_file, radius_text, sizing_spec, id;
  std::optional<uint64_t> seed;
  bool conform_boundary = false;
  create->add_option("--domain", domain_kind, "domain kind: torus (with --side)")
      ->check(CLI::IsMember({"torus"}));
  create->add_option("--side", side_text, "torus side length");
  create->add_option("--domain-wkt", wkt_file,
                     "polygon domain: a file holding WKT POLYGON or "
                     "MULTIPOLYGON (outer ring, then holes)");
  create->add_option("--radius", radius_text, "uniform sizing: the disk radius R");
  create->add_option("--sizing", sizing_spec,
                     "variable sizing: linear:ox,oy,r0,gx,gy,rmin,rmax | "
                     "radial:cx,cy,rc,slope,rmin,rmax | grid:FILE (see below)");
  create->footer(std::string("Sizing:\n") + kSizingHelp +
                 "\nPrints the session name on stdout and a one-line verdict on stderr.\n"
                 "Examples:\n"
                 "  disktune create --domain torus --side 1 --radius 0.01 --seed 7\n"
                 "  disktune create --domain-wkt shape.wkt --radius 0.02\n"
                 "  disktune create --domain-wkt shape.wkt --radius 0.02 --conform-boundary\n"
                 "  disktune create --domain torus --side 1 --sizing "
                 "radial:0.5,0.5,0.005,0.05,0.005,0.02\n");
  create->add_option("--seed", seed, "random seed (the server picks one when unset)");
  create->add_option("--id", id, "session id, [a-z][a-z0-9-]{0,62} (default: server-chosen)");
  create->add_flag("--conform-boundary", conform_boundary,
                   "polygon domains: pin disks at every vertex and along every edge first, so "
                   "that tuning keeps them and `mesh` conforms to the boundary");

  std::string name;
  CLI::App* get = app.add_subcommand("get", "show a session");
  get->add_option("NAME", name, "sessions/ID or ID")->required();
  CLI::App* list = app.add_subcommand("list", "list sessions");
  int page_size = 0;
  std::string page_token;
  bool all = false;
  list->add_option("--page-size", page_size, "sessions a page (server default 50, max 1000)");
  list->add_option("--page-token", page_token, "next_page_token of a previous list");
  list->add_flag("--all", all, "follow next_page_token to the last page");
  CLI::App* del = app.add_subcommand("delete", "delete a session");
  del->add_option("NAME", name, "sessions/ID or ID")->required();
  CLI::App* stats = app.add_subcommand("stats", "show a session's verified figures");
  stats->add_option("NAME", name, "sessions/ID or ID")->required();
  CLI::App* points = app.add_subcommand("points", "write a session's disks as CSV x,y,radius");
  std::string out_path;
  points->add_option("NAME", name, "sessions/ID or ID")->required();
  points->add_option("--out", out_path, "CSV file, or - for stdout")->required();
  CLI::App* mesh = app.add_subcommand(
      "mesh", "show a session's Delaunay mesh quality figures and optionally write the mesh");
  mesh->add_option("NAME", name, "sessions/ID or ID")->required();
  std::string mesh_out;
  mesh->add_option("--out", mesh_out, "mesh file: .obj, .off or .vtk (legacy VTK POLYDATA)");
  mesh->footer(
      "Prints the mesh's angles, obtuse triangles, edge lengths (L_min = shortest / longest),\n"
      "histogram ranges, Voronoi aspect ratios and the comparison with the session's initial\n"
      "packing (vertex-count change, Hausdorff and RMS distance as % of the bounding-box\n"
      "diagonal); --json prints the first MeshChunk (figures, no triangles). On the torus the\n"
      "written file is planar: triangles across the square use shifted copies of their\n"
      "vertices, appended after the session's disks.\n"
      "Examples:\n"
      "  disktune mesh my-session\n"
      "  disktune mesh my-session --out mesh.vtk\n");
  CLI::App* analyze =
      app.add_subcommand("analyze", "show a session's periodogram figures and |psi6|");
  analyze->add_option("NAME", name, "sessions/ID or ID")->required();
  std::string csv_out, rdf_csv_out;
  AnalyzeOptions analyze_options;
  const auto add_analyze_options = [&analyze_options](CLI::App* command) {
    command
        ->add_option("--max-frequency", analyze_options.max_frequency,
                     "largest integer frequency of the periodogram (0: ceil(2.5 sqrt(N)), shrunk "
                     "to the server's work budget)")
        ->check(CLI::NonNegativeNumber);
    command
        ->add_option("--rdf-bins", analyze_options.rdf_bins,
                     "bins of g(r) (0: 100; at most 100000)")
        ->check(CLI::Range(0, 100000));
    command
        ->add_option("--rdf-max", analyze_options.rdf_max_distance,
                     "largest distance of g(r) in units of d_hex = sqrt(2 A / (sqrt(3) N)) "
                     "(0: 4, lowered to half a small torus)")
        ->check(CLI::NonNegativeNumber);
  };
  analyze->add_option("--csv", csv_out,
                      "write the radial power as CSV frequency,power,anisotropy_db");
  analyze->add_option("--rdf-csv", rdf_csv_out, "write g(r) as CSV distance,g (distance / d_hex)");
  add_analyze_options(analyze);
  analyze->footer(
      "Frequencies are normalised by sqrt(N) (PSA's convention): MPS peaks near 1.1 with a\n"
      "low-frequency power under 0.1. g(r), the radial distribution function (1 for\n"
      "uncorrelated points, 0 below the conflict distance r / d_hex), is computed on the torus\n"
      "over all disks and in polygons over the disks at least --rdf-max d_hex inside (the\n"
      "border estimator). Polygon sessions report |psi6| and g(r) only (the periodogram needs\n"
      "the torus). --json prints the Analysis message. The deadline is 300 s unless\n"
      "--timeout is given (10^5 disks take several seconds at the default frequency).\n");
  CLI::App* render = app.add_subcommand("render", "draw a session's packing, mesh or figures");
  RenderRequest render_request;
  render->add_option("NAME", name, "sessions/ID or ID")->required();
  render
      ->add_option("--what", render_request.what,
                   "packing | mesh | angles | power | anisotropy | spectrum | rdf")
      ->required()
      ->check(
          CLI::IsMember({"packing", "mesh", "angles", "power", "anisotropy", "spectrum", "rdf"}));
  render->add_option("--out", render_request.out, "picture file: .svg or .png")->required();
  render->add_option("--width", render_request.width, "width in pixels (default 800)")
      ->check(CLI::Range(16, 8192));
  render
      ->add_option("--height", render_request.height,
                   "height in pixels (default: the width for packing, mesh and spectrum, 5/8 "
                   "of it for the plots)")
      ->check(CLI::Range(16, 8192));
  add_analyze_options(render);
  render->footer(
      "What is drawn (--what):\n"
      "  packing     the disks at half their radius (the non-overlapping disks of the density,\n"
      "              as the paper's figures show them) in the domain outline; on the torus the\n"
      "              disks across an edge show on both sides\n"
      "  mesh        the Delaunay triangles, obtuse ones filled red (the paper's Figures 8 and\n"
      "              9); torus triangles drawn with their periodic offsets, clipped to the square\n"
      "  angles      the histogram of triangle angles (degrees)\n"
      "  power       the radial power against frequency / sqrt(N) (torus only)\n"
      "  anisotropy  the anisotropy in dB against frequency / sqrt(N) (torus only)\n"
      "  spectrum    the periodogram P(f) on [-m, m]^2, log-scaled grey (torus only;\n"
      "              --max-frequency sets m)\n"
      "  rdf         g(r) against r / d_hex, with g = 1 dashed (--rdf-bins, --rdf-max)\n"
      "The format follows --out's extension (.svg or .png). Polygon sessions have no power,\n"
      "anisotropy or spectrum: those exit 1 with the reason. The deadline is 300 s unless\n"
      "--timeout is given.\n"
      "Examples:\n"
      "  disktune render my-session --what mesh --out mesh.svg\n"
      "  disktune render my-session --what spectrum --out spectrum.png --max-frequency 200\n");
  CLI::App* health = app.add_subcommand("health", "grpc.health.v1 Check of the server");
  CLI::App* tune =
      app.add_subcommand("tune", "tune a session's density to a target, one disk at a time");
  std::string target_text, phase = "auto";
  int64_t max_ops = 0, max_changes = 0;
  double max_seconds = 0;
  tune->add_option("NAME", name, "sessions/ID or ID")->required();
  tune->add_option("--target", target_text,
                   "target density (area fraction) in [0.30229989403903630, "
                   "0.90689968211710892]; MPS gives about 0.547")
      ->required();
  tune->add_option("--phase", phase,
                   "auto (default: the least aggressive phase that progresses), or one of "
                   "inject_void_diameter, inject_neighbor_repeller, inject_crystal_growth, "
                   "eject_void_diameter, eject_neighbor_attractor, eject_crystal_growth");
  tune->add_option("--max-ops", max_ops, "stop after N phase attempts (0: no budget)");
  tune->add_option("--max-changes", max_changes,
                   "stop after N changes: disks injected, ejected or moved (0: no budget)");
  tune->add_option("--max-seconds", max_seconds, "stop after S seconds of tuning (0: no budget)");
  tune->footer(
      "The deadline of a tune is 600 s unless --timeout is given; a passed deadline stops the\n"
      "tuning (exit 1, DEADLINE_EXCEEDED) with the session valid. On a terminal a progress bar\n"
      "is drawn on stderr. At the end prints the stop reason and the final verified stats\n"
      "(--json: the final TuneProgress message). Exit 0 when the target was reached, the\n"
      "phases saturated or a budget ran out; 1 when the call failed. Ctrl-C cancels the\n"
      "tune, prints the revision the session was left at (valid) and exits 130.\n"
      "Examples:\n"
      "  disktune tune my-session --target 0.75\n"
      "  disktune tune my-session --target 0.35 --max-seconds 30 --json\n");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::string what = e.what();
    if (what == "A subcommand is required") {
      what =
          "give one command: create, get, list, delete, stats, points, tune, mesh, analyze, "
          "render or health";
    }
    std::cerr << "error: usage: " << what << " (see disktune --help)\n";
    return kExitUsage;
  }

  try {
    if ((*analyze || *render) && app.get_option("--timeout")->count() == 0) {
      timeout = kDefaultAnalyzeTimeoutSeconds;
    }
    if (*tune) {
      if (app.get_option("--timeout")->count() == 0) timeout = kDefaultTuneTimeoutSeconds;
      // Before the channel starts gRPC's threads, so that they all inherit the mask and only
      // the tune's watcher thread takes SIGINT.
      InterruptWatcher::BlockInterrupts();
    }
    Client client(server, timeout);
    if (*create) {
      v1::CreateSessionRequest request;
      request.set_session_id(id);
      v1::Session* session = request.mutable_session();
      if (!wkt_file.empty() && !domain_kind.empty()) {
        throw UsageError{"give either --domain torus --side L or --domain-wkt FILE, not both"};
      }
      if (!wkt_file.empty()) {
        std::string wkt = ReadFile(wkt_file);
        // The field is a proto3 string: gRPC would refuse non-UTF-8 bytes with a bare INTERNAL.
        if (!IsUtf8(wkt)) {
          throw UsageError{"the WKT file \"" + wkt_file + "\" is not UTF-8 text"};
        }
        session->mutable_domain()->mutable_polygon()->set_wkt(std::move(wkt));
      } else if (domain_kind == "torus") {
        if (side_text.empty()) throw UsageError{"--domain torus needs --side L"};
        session->mutable_domain()->mutable_periodic_square()->set_side(
            ParseDouble(side_text, "--side"));
      } else {
        throw UsageError{"give a domain: --domain torus --side L, or --domain-wkt FILE"};
      }
      if (radius_text.empty() == sizing_spec.empty()) {
        throw UsageError{"give exactly one of --radius R (uniform) or --sizing SPEC"};
      }
      if (!radius_text.empty()) {
        session->mutable_sizing()->mutable_uniform()->set_radius(
            ParseDouble(radius_text, "--radius"));
      } else {
        *session->mutable_sizing() = ParseSizing(sizing_spec);
      }
      if (seed.has_value()) session->set_seed(*seed);
      session->set_boundary_conforming(conform_boundary);
      grpc::ClientContext context;
      client.Prepare(&context);
      v1::Session response;
      grpc::Status status;
      {
        const Spinner spinner("sampling and verifying");
        status = client.stub().CreateSession(&context, request, &response);
      }
      if (!status.ok()) return Fail(status, server);
      if (json) {
        std::cout << ToJson(response);
      } else {
        std::cout << response.name() << "\n";
        std::cerr << CreatedSummary(response) << "\n";
      }
      return 0;
    }
    if (*get) {
      grpc::ClientContext context;
      client.Prepare(&context);
      v1::GetSessionRequest request;
      request.set_name(SessionName(name));
      v1::Session response;
      const grpc::Status status = client.stub().GetSession(&context, request, &response);
      if (!status.ok()) return Fail(status, server);
      if (json) {
        std::cout << ToJson(response);
      } else {
        PrintSession(response);
      }
      return 0;
    }
    if (*list) {
      v1::ListSessionsResponse merged;
      std::string token = page_token;
      do {
        grpc::ClientContext context;
        client.Prepare(&context);
        v1::ListSessionsRequest request;
        request.set_page_size(page_size);
        request.set_page_token(token);
        v1::ListSessionsResponse response;
        const grpc::Status status = client.stub().ListSessions(&context, request, &response);
        if (!status.ok()) return Fail(status, server);
        for (v1::Session& s : *response.mutable_sessions()) *merged.add_sessions() = std::move(s);
        token = response.next_page_token();
        merged.set_next_page_token(token);
      } while (all && !token.empty());
      if (json) {
        std::cout << ToJson(merged);
      } else {
        if (merged.sessions().empty()) {
          std::printf("no sessions\n");
        } else {
          std::printf("%-28s %10s %8s %4s %-13s %-7s %s\n", "NAME", "DISKS", "DENSITY", "REV",
                      "CONFLICT-FREE", "MAXIMAL", "DOMAIN / SIZING");
        }
        for (const v1::Session& s : merged.sessions()) {
          std::printf("%-28s %10lld %8.4f %4lld %-13s %-7s %s / %s\n", s.name().c_str(),
                      static_cast<long long>(s.stats().disk_count()), s.stats().density(),
                      static_cast<long long>(s.revision()),
                      s.stats().conflict_free() ? "yes" : "NO", s.stats().maximal() ? "yes" : "NO",
                      DomainSummary(s.domain()).c_str(), SizingKind(s.sizing()).c_str());
        }
        if (!merged.next_page_token().empty()) {
          std::printf("more: disktune list --page-token %s (or --all)\n",
                      merged.next_page_token().c_str());
        }
      }
      return 0;
    }
    if (*del) {
      grpc::ClientContext context;
      client.Prepare(&context);
      v1::DeleteSessionRequest request;
      request.set_name(SessionName(name));
      google::protobuf::Empty response;
      const grpc::Status status = client.stub().DeleteSession(&context, request, &response);
      if (!status.ok()) return Fail(status, server);
      if (!json) std::cout << "deleted " << request.name() << "\n";
      if (json) std::cout << "{}\n";
      return 0;
    }
    if (*stats) {
      grpc::ClientContext context;
      client.Prepare(&context);
      v1::GetStatsRequest request;
      request.set_name(SessionName(name));
      v1::PackingStats response;
      const grpc::Status status = client.stub().GetStats(&context, request, &response);
      if (!status.ok()) return Fail(status, server);
      if (json) {
        std::cout << ToJson(response);
      } else {
        PrintStats(response);
      }
      return 0;
    }
    if (*points) {
      std::FILE* out = out_path == "-" ? stdout : std::fopen(out_path.c_str(), "wb");
      if (out == nullptr) throw UsageError{"cannot write the file \"" + out_path + "\""};
      int64_t written = 0;
      int rc = 0;
      {
        // Not with --out -: the spinner would land among the CSV lines on a terminal.
        const std::optional<Spinner> spinner =
            out == stdout ? std::nullopt : std::make_optional<Spinner>("streaming points");
        rc = StreamPointsCsv(client, SessionName(name), out, &written);
      }
      const bool closed = out == stdout ? std::fflush(out) == 0 : std::fclose(out) == 0;
      if (rc != 0) return rc;
      if (!closed) throw UsageError{"writing \"" + out_path + "\" failed"};
      if (out_path != "-") std::cerr << "wrote " << written << " disks to " << out_path << "\n";
      return 0;
    }
    if (*tune) {
      v1::TuneRequest request;
      request.set_name(SessionName(name));
      request.set_target_density(ParseDouble(target_text, "--target"));
      request.set_phase(phase);
      request.set_max_attempts(max_ops);
      request.set_max_changes(max_changes);
      request.set_max_seconds(max_seconds);
      return RunTune(client, request.name(), request, json);
    }
    if (*mesh) return RunMesh(client, SessionName(name), mesh_out, json);
    if (*analyze) {
      return RunAnalyze(client, SessionName(name), analyze_options, csv_out, rdf_csv_out, json);
    }
    if (*render) {
      render_request.analyze = analyze_options;
      return RunRender(client, SessionName(name), render_request);
    }
    if (*health) {
      auto stub = grpc::health::v1::Health::NewStub(client.channel());
      grpc::ClientContext context;
      client.Prepare(&context);
      grpc::health::v1::HealthCheckRequest request;
      grpc::health::v1::HealthCheckResponse response;
      const grpc::Status status = stub->Check(&context, request, &response);
      if (!status.ok()) return Fail(status, server);
      std::cout << grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status())
                << "\n";
      return response.status() == grpc::health::v1::HealthCheckResponse::SERVING ? 0 : 1;
    }
  } catch (const UsageError& e) {
    std::cerr << "error: usage: " << e.message << "\n";
    return kExitUsage;
  }
  return kExitUsage;
}
