// `disktune tune NAME --target D`: streams the Tune call, draws its progress on a terminal, and
// prints why it stopped with the final verified figures. Ctrl-C cancels the tune (exit 130).
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "client/args.h"
#include "client/commands/commands.h"
#include "client/interrupt_watcher.h"
#include "client/output.h"
#include "client/render.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

// A tune runs long: its deadline unless --timeout is given.
constexpr double kDefaultTuneTimeoutSeconds = 600;

const char* StopReasonText(v1::StopReason reason) {
  switch (reason) {
    case v1::STOP_REASON_TARGET_REACHED:
      return "target reached (within one disk's density)";
    case v1::STOP_REASON_SATURATED:
      return "saturated (no phase makes progress towards the target any more)";
    case v1::STOP_REASON_BUDGET_EXHAUSTED:
      return "budget used up (--max-ops, --max-changes or --max-seconds)";
    case v1::STOP_REASON_NON_OBTUSE:
      return "non-obtuse (no mesh angle above 90 degrees)";
    case v1::STOP_REASON_OBTUSE_LEFT:
      return "obtuse triangles left that no operation could mend (see why)";
    default:
      return "unknown";
  }
}

constexpr std::string_view kPhasePrefix = "TUNE_PHASE_";

// The CLI's name of a phase: the enum value's name without its prefix, in lower case.
std::string PhaseName(v1::TunePhase phase) {
  std::string name = v1::TunePhase_Name(phase);
  if (name.empty()) return "phase " + std::to_string(static_cast<int>(phase));
  name.erase(0, kPhasePrefix.size());
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return name;
}

// "auto" is TUNE_PHASE_UNSPECIFIED; other names are PhaseName's.
v1::TunePhase ParsePhaseName(const std::string& text) {
  if (text == "auto") return v1::TUNE_PHASE_UNSPECIFIED;
  std::string upper(kPhasePrefix);
  for (const unsigned char c : text) upper.push_back(static_cast<char>(std::toupper(c)));
  v1::TunePhase phase = v1::TUNE_PHASE_UNSPECIFIED;
  if (text.empty() || !v1::TunePhase_Parse(upper, &phase) || phase == v1::TUNE_PHASE_UNSPECIFIED) {
    throw UsageError{
        "--phase must be auto or one of inject_void_diameter, "
        "inject_neighbor_repeller, inject_crystal_growth, eject_void_diameter, "
        "eject_neighbor_attractor, eject_crystal_growth; got \"" +
        text + "\""};
  }
  return phase;
}

// The live one-line progress bar (stderr on a terminal only).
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
               bar.c_str(), PhaseName(p.phase()).c_str(), p.density(), target,
               static_cast<long long>(p.disk_count()), static_cast<long long>(p.attempts()), rate,
               p.elapsed_seconds());
  std::fflush(stderr);
}

// The live progress bar of non-obtuse tuning: obtuse triangles mended of those at the start.
void DrawNonObtuseProgress(const v1::TuneProgress& p, int64_t start_obtuse) {
  constexpr int kWidth = 20;
  const v1::NonObtuseProgress& n = p.non_obtuse();
  const double fraction =
      start_obtuse > 0
          ? std::clamp(1.0 - static_cast<double>(n.obtuse_count()) / start_obtuse, 0.0, 1.0)
          : 1.0;
  const int filled = static_cast<int>(std::lround(fraction * kWidth));
  const std::string bar = std::string(filled, '#') + std::string(kWidth - filled, '-');
  std::fprintf(stderr,
               "\r\033[K[%s] non-obtuse  obtuse %lld -> 0  max angle %.2f  %lld disks  "
               "%lld relocated, %lld ejected, %lld injected  %.1f s",
               bar.c_str(), static_cast<long long>(n.obtuse_count()), n.max_angle_deg(),
               static_cast<long long>(p.disk_count()), static_cast<long long>(n.relocations()),
               static_cast<long long>(n.ejections()), static_cast<long long>(n.injections()),
               p.elapsed_seconds());
  std::fflush(stderr);
}

void PrintNonObtuseSummary(const v1::TuneProgress& p) {
  const v1::NonObtuseProgress& n = p.non_obtuse();
  const v1::MeshQuality& a = n.initial_quality();
  const v1::MeshQuality& b = n.quality();
  PrintField("stopped", StopReasonText(p.stop_reason()));
  if (!p.stop_detail().empty()) PrintField("why", p.stop_detail());
  PrintField(
      "obtuse triangles",
      Format("%lld -> %lld (of %lld)", static_cast<long long>(a.obtuse_count()),
             static_cast<long long>(b.obtuse_count()), static_cast<long long>(b.triangle_count())));
  PrintField("angles", Format("[%.2f, %.2f] -> [%.2f, %.2f] degrees", a.min_angle_deg(),
                              a.max_angle_deg(), b.min_angle_deg(), b.max_angle_deg()));
  PrintField("L_min", Format("%.3f -> %.3f", a.l_min(), b.l_min()));
  const double change =
      a.vertex_count() > 0
          ? 100.0 * static_cast<double>(b.vertex_count() - a.vertex_count()) / a.vertex_count()
          : 0;
  PrintField("vertices", Format("%lld -> %lld (%+.2f%%)", static_cast<long long>(a.vertex_count()),
                                static_cast<long long>(b.vertex_count()), change));
  PrintField("operations",
             Format("%lld relocations, %lld ejections, %lld injections, %lld resamplings in %lld "
                    "passes (%lld attempts; %lld disks injected, %lld ejected, %lld moved)",
                    static_cast<long long>(n.relocations()), static_cast<long long>(n.ejections()),
                    static_cast<long long>(n.injections()), static_cast<long long>(n.resamplings()),
                    static_cast<long long>(n.passes()), static_cast<long long>(p.attempts()),
                    static_cast<long long>(p.injected()), static_cast<long long>(p.ejected()),
                    static_cast<long long>(p.moved())));
  PrintField("tuned in", Format("%.3f s", p.elapsed_seconds()));
  PrintStats(p.stats());
}

// The angle histograms before and after, in one picture (the paper's Figure 11).
bool WriteAnglesPicture(const v1::TuneProgress& p, const std::string& path, std::string* error) {
  Canvas canvas;
  if (!ImageFormatForPath(path, &canvas.format)) {
    *error = "--angles-out must name a .svg or .png file, got \"" + path + "\"";
    return false;
  }
  canvas.path = path;
  canvas.width = 800;
  canvas.height = 500;
  const v1::MeshQuality& a = p.non_obtuse().initial_quality();
  const v1::MeshQuality& b = p.non_obtuse().quality();
  const std::vector<int64_t> before(a.angle_histogram().counts().begin(),
                                    a.angle_histogram().counts().end());
  const std::vector<int64_t> after(b.angle_histogram().counts().begin(),
                                   b.angle_histogram().counts().end());
  return RenderHistogramComparison(
      {Format("triangle angles before and after non-obtuse tuning (max %.2f -> %.2f deg)",
              a.max_angle_deg(), b.max_angle_deg()),
       "angle (degrees)", "angles"},
      a.angle_histogram().lo(), a.angle_histogram().hi(), before,
      Format("initial: %lld obtuse", static_cast<long long>(a.obtuse_count())), after,
      Format("tuned: %lld obtuse", static_cast<long long>(b.obtuse_count())), 90, canvas, error);
}

void PrintTuneSummary(const v1::TuneProgress& p, const std::string& target) {
  PrintField("stopped", StopReasonText(p.stop_reason()));
  PrintField("target", target);
  PrintField("last phase", PhaseName(p.phase()));
  PrintField("attempts",
             Format("%lld (%lld applied: %lld injected, %lld ejected, %lld moved)",
                    static_cast<long long>(p.attempts()), static_cast<long long>(p.applied()),
                    static_cast<long long>(p.injected()), static_cast<long long>(p.ejected()),
                    static_cast<long long>(p.moved())));
  const double rate = p.elapsed_seconds() > 0 ? p.applied() / p.elapsed_seconds() : 0;
  PrintField("tuned in", Format("%.3f s (%.0f applied/s)", p.elapsed_seconds(), rate));
  PrintStats(p.stats());
}

// After Ctrl-C: the state the session was left in, on stderr; exit 130.
int ReportInterrupted(Client& client, const std::string& name) {
  // The server stops at its next check, a few ms after the cancel reaches it, and may finish the
  // 50 ms slice it was in; wait that long so the figures below are those it stopped at.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  grpc::ClientContext context;
  // Its own deadline: the tune's may be spent.
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  v1::GetStatsRequest request;
  request.set_name(name);
  client.Authorize(&context, SessionIdOf(request));
  v1::PackingStats stats;
  const grpc::Status status = client.stub().GetStats(&context, request, &stats);
  if (!status.ok()) {
    std::cerr << "interrupted: the tune was cancelled; reading the session's state failed: ";
    client.Fail(status);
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

class TuneCommand final : public Command {
 public:
  explicit TuneCommand(CLI::App* app)
      : Command(app->add_subcommand("tune",
                                    "tune a session's density to a target, one disk at a time")) {
    CLI::App* c = subcommand();
    AddNameArgument(c, &name_);
    c->add_option("--target", target_text_,
                  "target density (area fraction) in [0.30229989403903630, "
                  "0.90689968211710892]; MPS gives about 0.547");
    c->add_option("--target-vf", target_vf_text_,
                  "fibre sessions: the target fibre volume fraction N pi R^2 / A instead of "
                  "--target (within one fibre)");
    c->add_flag("--non-obtuse", non_obtuse_,
                "instead of a density: tune until the mesh has no obtuse triangle (relocation, "
                "ejection, injection; paper section 6.1); polygons must be boundary-conforming");
    c->add_option("--angles-out", angles_out_,
                  "with --non-obtuse: write the angle histograms before and after to this .svg or "
                  ".png (the paper's Figure 11)");
    c->add_option("--phase", phase_,
                  "auto (default: the least aggressive phase that progresses), or one of "
                  "inject_void_diameter, inject_neighbor_repeller, inject_crystal_growth, "
                  "eject_void_diameter, eject_neighbor_attractor, eject_crystal_growth");
    c->add_option("--max-ops", max_ops_, "stop after N phase attempts (0: no budget)");
    c->add_option("--max-changes", max_changes_,
                  "stop after N changes: disks injected, ejected or moved (0: no budget)");
    c->add_option("--max-seconds", max_seconds_, "stop after S seconds of tuning (0: no budget)");
    c->footer(
        "The deadline of a tune is 600 s unless --timeout is given; a passed deadline stops the\n"
        "tuning (exit 1, DEADLINE_EXCEEDED) with the session valid. On a terminal a progress bar\n"
        "is drawn on stderr. At the end prints the stop reason and the final verified stats\n"
        "(--json: the final TuneProgress message). Exit 0 when the target was reached, the\n"
        "phases saturated or a budget ran out; 1 when the call failed. Ctrl-C cancels the\n"
        "tune, prints the revision the session was left at (valid) and exits 130.\n"
        "--non-obtuse tunes for a mesh without obtuse triangles instead (no --target, no\n"
        "--phase); it ends non-obtuse, or says which triangles are left and why.\n"
        "Examples:\n"
        "  disktune tune my-session --target 0.75\n"
        "  disktune tune my-session --non-obtuse --angles-out angles.svg\n"
        "  disktune tune my-session --target 0.35 --max-seconds 30 --json\n");
  }

  double default_timeout_seconds() const override { return kDefaultTuneTimeoutSeconds; }
  bool watches_interrupts() const override { return true; }

  int Run(Client& client, const GlobalOptions& global) override {
    v1::TuneRequest request;
    request.set_name(SessionName(name_));
    if (non_obtuse_) {
      if (!target_text_.empty() || !target_vf_text_.empty() || phase_ != "auto") {
        throw UsageError{"--non-obtuse takes no --target, --target-vf or --phase"};
      }
      request.set_objective(v1::TUNE_OBJECTIVE_NON_OBTUSE);
    } else {
      if (target_text_.empty() == target_vf_text_.empty()) {
        throw UsageError{
            "give --target (a density) or --target-vf (a fibre volume fraction), or --non-obtuse"};
      }
      if (!angles_out_.empty()) throw UsageError{"--angles-out needs --non-obtuse"};
      if (!target_text_.empty()) {
        request.set_target_density(ParseDouble(target_text_, "--target"));
      } else {
        request.set_target_fibre_volume_fraction(ParseDouble(target_vf_text_, "--target-vf"));
      }
      request.set_phase(ParsePhaseName(phase_));
    }
    request.set_max_attempts(max_ops_);
    request.set_max_changes(max_changes_);
    request.set_max_seconds(max_seconds_);
    return RunTune(client, request, global.json);
  }

 private:
  int RunTune(Client& client, const v1::TuneRequest& request, bool json) const {
    const bool tty = isatty(STDERR_FILENO) != 0;
    double start_density = request.target_density();
    int64_t start_obtuse = -1;
    const double vf = request.target_fibre_volume_fraction();
    // The density a Vf target stands for, for the bar: Vf / density is fixed for a session.
    double target = request.target_density();
    if ((tty || vf != 0) && !non_obtuse_) {
      // Only for the bar's left end; cached by the server, so cheap.
      v1::GetStatsRequest stats_request;
      stats_request.set_name(request.name());
      v1::PackingStats stats;
      if (client.Call(&v1::PackingService::Stub::GetStats, stats_request, &stats).ok()) {
        start_density = stats.density();
        if (vf != 0 && stats.fibre_volume_fraction() > 0) {
          target = vf * stats.density() / stats.fibre_volume_fraction();
        }
      }
    }
    grpc::ClientContext context;
    client.Prepare(&context, SessionIdOf(request));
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
        if (tty && !done && non_obtuse_) {
          if (start_obtuse < 0) start_obtuse = message.non_obtuse().obtuse_count();
          DrawNonObtuseProgress(message, start_obtuse);
        } else if (tty && !done) {
          DrawTuneProgress(message, start_density, target);
        }
        last = message;
      }
      status = reader->Finish();
      interrupted = watcher.interrupted();
      if (tty) {
        std::fputs("\r\033[K", stderr);
        std::fflush(stderr);
      }
    }
    if (interrupted) return ReportInterrupted(client, request.name());
    if (!status.ok()) {
      if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
        std::cerr << "error: DEADLINE_EXCEEDED: " << status.error_message()
                  << " (the session stays valid; tune's default deadline is 600 s, give a larger "
                     "--timeout SECONDS)\n";
        return kExitRpcFailure;
      }
      return client.Fail(status);
    }
    if (!done) {
      return client.Fail(grpc::Status(grpc::StatusCode::DATA_LOSS,
                                      "the tune stream ended without its final message"));
    }
    if (json) {
      std::cout << ToJson(last);
    } else if (non_obtuse_) {
      PrintNonObtuseSummary(last);
    } else {
      PrintTuneSummary(last, vf != 0 ? Format("fibre Vf %.6f (density %.6f)", vf, target)
                                     : Format("%.6f", target));
    }
    if (!angles_out_.empty()) {
      std::string error;
      if (!WriteAnglesPicture(last, angles_out_, &error)) {
        std::cerr << "error: the angle picture was not written: " << error << "\n";
        return kExitRpcFailure;
      }
      std::cerr << "wrote the angle histograms before and after to " << angles_out_ << "\n";
    }
    return 0;
  }

  std::string name_;
  std::string target_text_;
  std::string target_vf_text_;
  std::string phase_ = "auto";
  int64_t max_ops_ = 0;
  int64_t max_changes_ = 0;
  double max_seconds_ = 0;
  bool non_obtuse_ = false;
  std::string angles_out_;
};

}  // namespace

std::unique_ptr<Command> AddTuneCommand(CLI::App* app) {
  return std::make_unique<TuneCommand>(app);
}

}  // namespace disktune::cli
