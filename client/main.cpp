// apsis: the command-line client of the Apsis transfer-planning service.
//
//   apsis [--server ADDR] [--timeout SECONDS] [--format table|json|csv]
//         plan|sweep|trade|fit|export|health ...
//
// Exit codes: see kExitCodesHelp below (and client/README.md).

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "apsis/client/channel.hpp"
#include "apsis/client/client.hpp"
#include "apsis/client/exit_code.hpp"
#include "apsis/client/fit.hpp"
#include "apsis/client/format.hpp"
#include "apsis/client/progress.hpp"
#include "apsis/client/request.hpp"
#include "apsis/client/status_report.hpp"
#include "apsis/client/trade.hpp"
#include "apsis/version.hpp"

namespace {

using apsis::client::ExitCode;
using apsis::client::to_int;
namespace v1 = apsis::v1;

constexpr const char* kDefaultServer = "127.0.0.1:50051";
// `health` must answer promptly even without --timeout (it is a container health check).
constexpr std::chrono::milliseconds kDefaultHealthTimeout{5000};
// Every other command without --timeout: no call runs unbounded on the server.
constexpr std::chrono::seconds kDefaultTimeout{300};

constexpr const char* kExitCodesHelp =
    "Exit codes: 0 success; 1 other failure; 2 usage error (bad option or --server);\n"
    "  3 INVALID_ARGUMENT (an input was rejected; the message names the field);\n"
    "  4 UNAVAILABLE (server unreachable or shutting down); 5 DEADLINE_EXCEEDED (--timeout);\n"
    "  6 health: server not SERVING; 7 RESOURCE_EXHAUSTED (server busy, retry later);\n"
    "  8 FAILED_PRECONDITION / OUT_OF_RANGE (the planner could not finish).\n"
    "--server ADDR: HOST:PORT, dns:///HOST:PORT, or a comma-separated list HOST:PORT,HOST:PORT\n"
    "  (calls are spread round-robin over every address); also from $APSIS_SERVER.";

struct GlobalOptions {
  std::string server = kDefaultServer;
  apsis::client::ChannelSecurity security;
  std::optional<double> timeout_s;
  std::string format = "table";
};

void add_double(CLI::App* app, const std::string& name, std::optional<double>& target,
                const std::string& help) {
  app->add_option_function<double>(
         name, [&target](const double& value) { target = value; }, help)
      ->type_name("NUMBER");
}

// The orbits, Isp and eccentricity tolerance: every subcommand that plans.
void add_orbit_options(CLI::App* app, apsis::client::TransferInputs& in) {
  add_double(app, "--initial-radius-km", in.initial_radius_km,
             "Initial circular orbit radius (default: the paper's 7000 km)");
  add_double(app, "--initial-inclination-deg", in.initial_inclination_deg,
             "Initial orbit inclination (default: the paper's 28.5 deg)");
  add_double(app, "--target-radius-km", in.target_radius_km,
             "Target circular orbit radius (default: the paper's 42241 km)");
  add_double(app, "--target-inclination-deg", in.target_inclination_deg,
             "Target orbit inclination (default: the paper's 0 deg)");
  add_double(app, "--isp", in.specific_impulse_s,
             "Specific impulse in seconds (default: the server's, 1000 s)");
  add_double(app, "--final-eccentricity", in.final_eccentricity_tolerance,
             "Eccentricity at which recircularization stops (default: the paper's 0.01)");
}

void add_transfer_options(CLI::App* app, apsis::client::TransferInputs& in,
                          std::string& placement) {
  add_orbit_options(app, in);
  add_double(app, "--history-step-s", in.history_step_s,
             "Also return the element history sampled every this many seconds");
  app->add_option("--first-burn-placement", placement,
                  "Where the first burn is placed: apsides-on-nodes (default) or "
                  "end-at-node-crossing (the paper's literal text)")
      ->check(CLI::IsMember({"apsides-on-nodes", "end-at-node-crossing"}));
}

// --strategy and --max-transfer-time-s (plan and sweep).
void add_strategy_options(CLI::App* app, apsis::client::TransferInputs& in, std::string& strategy) {
  app->add_option("--strategy", strategy,
                  "How the transfer is steered: spencer-culp (the paper's, default), "
                  "minimum-time or minimum-propellant")
      ->check(CLI::IsMember({"spencer-culp", "minimum-time", "minimum-propellant"}));
  add_double(app, "--max-transfer-time-s", in.max_transfer_time_s,
             "Longest transfer time accepted, seconds (0 = no limit; minimum-propellant trades "
             "delta-v against it)");
}

// --epoch, --time-system, --initial-raan-deg and --initial-argument-of-latitude-deg.
void add_epoch_options(CLI::App* app, apsis::client::TransferInputs& in, std::string& time_system) {
  app->add_option_function<std::string>(
         "--epoch", [&in](const std::string& epoch) { in.epoch = epoch; },
         "Instant of the transfer's start, ISO 8601 YYYY-MM-DDThh:mm:ss[.fff] in --time-system "
         "(default: J2000.0, 2000-01-01T12:00:00 TT)")
      ->type_name("ISO8601");
  app->add_option("--time-system", time_system,
                  "Time scale of --epoch and of the epochs written: utc (default), tai or tt")
      ->check(CLI::IsMember({"utc", "tai", "tt", "UTC", "TAI", "TT"}));
  add_double(app, "--initial-raan-deg", in.initial_raan_deg,
             "RAAN of the initial orbit, degrees (default 0: the ascending node on EME2000 +x)");
  add_double(app, "--initial-argument-of-latitude-deg", in.initial_argument_of_latitude_deg,
             "Where on the circular initial orbit the transfer starts, degrees from the "
             "ascending node (default: where the strategy starts best; elsewhere the plan "
             "first coasts there)");
}

// The elliptical start, the spacecraft in kg and N, shadow, J2 and the fidelity (plan, sweep,
// export).
void add_electric_options(CLI::App* app, apsis::client::TransferInputs& in, std::string& fidelity) {
  add_double(app, "--initial-perigee-radius-km", in.initial_perigee_radius_km,
             "Perigee radius of an elliptical start orbit (with --initial-apogee-radius-km; "
             "instead of --initial-radius-km; minimum-time only)");
  add_double(app, "--initial-apogee-radius-km", in.initial_apogee_radius_km,
             "Apogee radius of an elliptical start orbit");
  add_double(app, "--initial-argument-of-perigee-deg", in.initial_argument_of_perigee_deg,
             "Argument of perigee of the elliptical start (default 0; 180 for an Ariane GTO)");
  add_double(app, "--initial-true-anomaly-deg", in.initial_true_anomaly_deg,
             "True anomaly of the start on the elliptical orbit (default 0, at perigee)");
  add_double(app, "--mass-kg", in.mass_kg,
             "Initial mass in kg: the plan then reports propellant and final mass in kg");
  add_double(app, "--thrust-n", in.thrust_n,
             "Thrust in newtons (with --mass-kg, instead of --thrust-to-mass)");
  app->add_flag("--earth-shadow", in.earth_shadow,
                "Engine off in the Earth's shadow (needs --epoch; averaged fidelity)");
  app->add_flag("--j2", in.j2, "Model the Earth's oblateness J2 (averaged fidelity)");
  app->add_option("--fidelity", fidelity,
                  "averaged or osculating (default: the planner chooses, and reports it)")
      ->check(CLI::IsMember({"averaged", "osculating"}));
}

void apply_placement(const std::string& placement, apsis::client::TransferInputs& in) {
  if (placement == "apsides-on-nodes") {
    in.first_burn_placement = v1::FIRST_BURN_PLACEMENT_APSIDES_ON_NODES;
  } else if (placement == "end-at-node-crossing") {
    in.first_burn_placement = v1::FIRST_BURN_PLACEMENT_END_AT_NODE_CROSSING;
  }
}

int fail(const grpc::Status& status, const std::string& server) {
  std::cerr << "apsis: " << apsis::client::describe_failure(status, server) << "\n";
  return to_int(apsis::client::exit_code_for(status.error_code()));
}

// Samples of the history --plot asks for when --history-step-s is not given.
constexpr double kPlotSamples = 1500.0;

int run_plan(apsis::client::Client& client, v1::PlanTransferRequest request,
             apsis::client::OutputFormat format, const std::string& plot_path,
             const std::string& server) {
  v1::PlanTransferResponse response;
  grpc::Status status = client.plan(request, &response);
  if (!status.ok()) return fail(status, server);
  if (!plot_path.empty()) {
    v1::PlanTransferResponse with_history;
    if (request.history_step_s() == 0.0) {
      // The plan once more, with a history of about kPlotSamples samples over its length.
      request.set_history_step_s(std::max(response.transfer_time_s() / kPlotSamples, 1e-3));
      status = client.plan(request, &with_history);
      if (!status.ok()) return fail(status, server);
    }
    std::ofstream plot(plot_path);
    plot << apsis::client::plan_svg(with_history.arcs_size() > 0 ? with_history : response);
    if (!plot.flush()) {
      std::cerr << "apsis: cannot write " << plot_path << "\n";
      return to_int(ExitCode::kUsage);
    }
  }
  switch (format) {
    case apsis::client::OutputFormat::kTable:
      std::cout << apsis::client::plan_table(response);
      break;
    case apsis::client::OutputFormat::kJson:
      std::cout << apsis::client::to_json_line(response);
      break;
    case apsis::client::OutputFormat::kCsv:
      std::cout << (response.history_size() > 0 ? apsis::client::plan_history_csv(response)
                                                : apsis::client::plan_arcs_csv(response));
      break;
  }
  std::cout << std::flush;
  return to_int(ExitCode::kOk);
}

struct SweepSettings {
  apsis::client::OutputFormat format = apsis::client::OutputFormat::kTable;
  apsis::client::SweepTableOptions table;
  int concurrent_calls = 1;  // 1: one SweepThrustLevels stream; more: PlanTransfer per level
};

int run_sweep(apsis::client::Client& client, const v1::SweepThrustLevelsRequest& request,
              const SweepSettings& settings, const std::string& server) {
  using apsis::client::OutputFormat;
  const auto level_count = apsis::client::sweep_levels(request).size();
  apsis::client::SweepProgress progress(std::cerr, level_count, isatty(STDERR_FILENO) == 1);
  std::vector<v1::SweepThrustLevelsResponse> levels;
  if (settings.format == OutputFormat::kCsv) {
    std::cout << apsis::client::sweep_csv_header(settings.table) << std::flush;
  }
  const auto sink = [&](const v1::SweepThrustLevelsResponse& level) {
    progress.hide();
    switch (settings.format) {
      case OutputFormat::kTable:
        levels.push_back(level);
        break;
      case OutputFormat::kJson:
        std::cout << apsis::client::to_json_line(level) << std::flush;
        break;
      case OutputFormat::kCsv:
        std::cout << apsis::client::sweep_csv_row(level, settings.table) << std::flush;
        break;
    }
    progress.level_done(level);
  };
  const grpc::Status status = settings.concurrent_calls > 1
                                  ? client.sweep_fan_out(request, settings.concurrent_calls, sink)
                                  : client.sweep(request, sink);
  progress.finish();
  if (!status.ok()) return fail(status, server);
  if (settings.format == OutputFormat::kTable) {
    std::cout << apsis::client::sweep_table(levels, settings.table) << std::flush;
  }
  return to_int(ExitCode::kOk);
}

struct FitSettings {
  std::string phase = "all";
  std::string basis = "fourier";
  std::string plot_path;    // empty: no plot
  std::string export_path;  // empty: no guidance set
};

int run_fit(apsis::client::Client& client, const v1::FitControlHistoryRequest& request,
            apsis::client::OutputFormat format, const FitSettings& settings,
            const std::string& server) {
  const std::string& plot_path = settings.plot_path;
  v1::FitControlHistoryResponse response;
  const grpc::Status status = client.fit(request, &response);
  if (!status.ok()) return fail(status, server);
  if (!settings.export_path.empty()) {
    std::ofstream set(settings.export_path);
    set << response.guidance_set_json();
    if (!set.flush()) {
      std::cerr << "apsis: cannot write " << settings.export_path << "\n";
      return to_int(ExitCode::kOther);
    }
  }
  response.clear_guidance_set_json();  // written to the file, not printed
  if (!plot_path.empty()) {
    std::ofstream plot(plot_path);
    plot << apsis::client::fit_svg(response);
    if (!plot.flush()) {
      std::cerr << "apsis: cannot write " << plot_path << "\n";
      return to_int(ExitCode::kOther);
    }
  }
  // The samples are for the plot; they are not printed.
  for (v1::ArcFit& f : *response.mutable_fits()) f.clear_samples();
  switch (format) {
    case apsis::client::OutputFormat::kTable:
      std::cout << apsis::client::fit_table(response);
      break;
    case apsis::client::OutputFormat::kJson:
      std::cout << apsis::client::to_json_line(response);
      break;
    case apsis::client::OutputFormat::kCsv:
      std::cout << apsis::client::fit_csv(response);
      break;
  }
  std::cout << std::flush;
  return to_int(ExitCode::kOk);
}

int run_trade(apsis::client::Client& client, const v1::TradePropellantAgainstTimeRequest& request,
              apsis::client::OutputFormat format, const std::string& plot_path,
              const std::string& server) {
  apsis::client::TradePoints points;
  const grpc::Status status = client.trade(request, [&](const auto& point) {
    if (format == apsis::client::OutputFormat::kJson) {
      std::cout << apsis::client::to_json_line(point) << std::flush;
    }
    points.push_back(point);
  });
  if (!status.ok()) return fail(status, server);
  if (!plot_path.empty()) {
    std::ofstream plot(plot_path);
    plot << apsis::client::trade_svg(points);
    if (!plot.flush()) {
      std::cerr << "apsis: cannot write " << plot_path << "\n";
      return to_int(ExitCode::kOther);
    }
  }
  switch (format) {
    case apsis::client::OutputFormat::kTable:
      std::cout << apsis::client::trade_table(points);
      break;
    case apsis::client::OutputFormat::kJson:
      break;  // printed as the points arrived
    case apsis::client::OutputFormat::kCsv:
      std::cout << apsis::client::trade_csv(points);
      break;
  }
  std::cout << std::flush;
  return to_int(ExitCode::kOk);
}

// Writes `text` to `path`; false (and a message) when it cannot.
bool write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out.flush()) {
    std::cerr << "apsis: cannot write " << path.string() << "\n";
    return false;
  }
  return true;
}

// The GMAT thrust history file beside the script `output`: its stem with ".thf".
std::filesystem::path thrust_history_path(const std::filesystem::path& output) {
  return output.parent_path() / (output.stem().string() + ".thf");
}

int run_export(apsis::client::Client& client, const v1::ExportTrajectoryRequest& request,
               const std::string& output, const std::string& server) {
  v1::ExportTrajectoryResponse response;
  const grpc::Status status = client.export_trajectory(request, &response);
  if (!status.ok()) return fail(status, server);
  if (output.empty()) {
    std::cout << response.text() << std::flush;
    return to_int(std::cout ? ExitCode::kOk : ExitCode::kOther);
  }
  if (!write_file(output, response.text())) return to_int(ExitCode::kOther);
  if (request.format() == v1::EXPORT_FORMAT_GMAT &&
      !write_file(thrust_history_path(output), response.thrust_history_text())) {
    return to_int(ExitCode::kOther);
  }
  return to_int(ExitCode::kOk);
}

int run_health(apsis::client::Client& client, const std::string& service,
               apsis::client::OutputFormat format, const std::string& server) {
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = client.health(service, &response);
  if (!status.ok()) return fail(status, server);
  if (format == apsis::client::OutputFormat::kJson) {
    std::cout << apsis::client::to_json_line(response);
  } else {
    std::cout << grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status())
              << "\n";
  }
  std::cout << std::flush;
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING
             ? to_int(ExitCode::kOk)
             : to_int(ExitCode::kNotServing);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "apsis: plans near-optimal continuous-thrust transfers between circular orbits\n"
      "(Spencer & Culp) with an Apsis server."};
  app.footer(kExitCodesHelp);
  app.set_version_flag(
      "--version", std::string("apsis ") + apsis::kVersion + " (git " + apsis::kGitRevision + ")");
  app.require_subcommand(1);
  app.fallthrough();

  GlobalOptions global;
  app.add_option("--server", global.server,
                 "Server address: HOST:PORT, dns:///HOST:PORT or a comma-separated list")
      ->envname("APSIS_SERVER")
      ->capture_default_str();
  add_double(&app, "--timeout", global.timeout_s,
             "Deadline for the whole command, in seconds (default 300; health: 5)");
  app.add_option("--tls-ca", global.security.ca_file,
                 "PEM CA bundle to verify the server with (TLS; default roots if only "
                 "--tls-cert/--tls-key)");
  app.add_option("--tls-cert", global.security.cert_file, "PEM client certificate (mutual TLS)");
  app.add_option("--tls-key", global.security.key_file, "PEM private key of --tls-cert");
  app.add_option("--auth-token-file", global.security.token_file,
                 "File with a bearer token sent as 'authorization: Bearer <token>' (needs TLS)");
  app.add_option("--format", global.format, "Output format: table, json or csv")
      ->check(CLI::IsMember({"table", "json", "csv"}))
      ->capture_default_str();

  apsis::client::TransferInputs inputs;
  std::string placement;
  std::string strategy;

  std::string time_system;
  std::string fidelity;

  auto* plan = app.add_subcommand("plan", "Plan one transfer");
  double thrust_to_mass_n_per_kg = 0.0;
  auto* plan_thrust = plan->add_option("--thrust-to-mass", thrust_to_mass_n_per_kg,
                                       "Initial thrust-to-mass ratio T/m0 in N/kg (or --thrust-n "
                                       "with --mass-kg)");
  add_transfer_options(plan, inputs, placement);
  add_strategy_options(plan, inputs, strategy);
  add_epoch_options(plan, inputs, time_system);
  add_electric_options(plan, inputs, fidelity);
  std::string plan_plot;
  plan->add_option("--plot", plan_plot,
                   "Also draw a, e, i, mass and the thrust angles in RTN over the transfer to "
                   "FILE.svg (the plan is asked again with a history when --history-step-s is "
                   "not given)")
      ->type_name("FILE.svg");

  auto* sweep = app.add_subcommand("sweep", "Plan the transfer at many thrust levels (Table 1)");
  std::vector<double> thrust_levels;
  sweep
      ->add_option("--thrust-levels", thrust_levels,
                   "Comma-separated T/m0 levels in N/kg (default: the paper's eight, 1e5 to 0.01)")
      ->delimiter(',');
  SweepSettings sweep_settings;
  sweep->add_flag("--compare-paper", sweep_settings.table.compare_paper,
                  "Print the paper's Table 1 values and our difference from them");
  std::optional<int> fan_out;
  sweep
      ->add_option_function<int>(
          "--fan-out", [&fan_out](const int& n) { fan_out = n; },
          "Spread the sweep over N concurrent PlanTransfer calls on the round-robin channel "
          "(1 = one streaming SweepThrustLevels call; default: the number of server addresses)")
      ->check(CLI::Range(1, 256))
      ->type_name("N");
  add_transfer_options(sweep, inputs, placement);
  add_strategy_options(sweep, inputs, strategy);
  add_epoch_options(sweep, inputs, time_system);
  add_electric_options(sweep, inputs, fidelity);

  auto* trade = app.add_subcommand(
      "trade",
      "Minimum propellant under several transfer-time limits, from the shortest transfer "
      "upward, beside the paper's strategy and the bounds");
  double trade_thrust_to_mass = 0.0;
  trade
      ->add_option("--thrust-to-mass", trade_thrust_to_mass,
                   "Initial thrust-to-mass ratio T/m0 in N/kg")
      ->required();
  std::vector<double> trade_limits;
  trade
      ->add_option("--max-transfer-time-s", trade_limits,
                   "Comma-separated transfer-time limits in seconds (default: the shortest "
                   "transfer time times 1, 1.25, 1.5, 2, 3, 5, then on to the transfer time of "
                   "minimum propellant without a limit when that is longer)")
      ->delimiter(',');
  std::string trade_plot;
  trade
      ->add_option("--plot", trade_plot,
                   "Write an SVG: delta-v against transfer time, with the paper's strategy and "
                   "the bounds marked")
      ->type_name("FILE.svg");
  add_orbit_options(trade, inputs);

  auto* fit = app.add_subcommand(
      "fit",
      "Fit the transfer's control histories (Fourier, polynomial or line), optionally "
      "replay it with the fitted angles");
  apsis::client::FitInputs fit_inputs;
  FitSettings fit_settings;
  fit->add_option("--thrust-to-mass", fit_inputs.thrust_to_mass_n_per_kg,
                  "Initial thrust-to-mass ratio T/m0 in N/kg")
      ->required();
  fit->add_option("--phase", fit_settings.phase,
                  "Phases to fit: first-burn, plane-change, recircularization or all")
      ->check(CLI::IsMember({"first-burn", "plane-change", "recircularization", "all"}))
      ->capture_default_str();
  fit->add_option("--basis", fit_settings.basis, "Shape functions: fourier, polynomial or line")
      ->check(CLI::IsMember({"fourier", "polynomial", "line"}))
      ->capture_default_str();
  auto* coefficients =
      fit->add_option_function<int>(
             "--coefficients", [&fit_inputs](const int& n) { fit_inputs.coefficients = n; },
             "Coefficients per arc (the paper: 317, 81, 563)")
          ->type_name("N");
  auto* max_residual =
      fit->add_option_function<double>(
             "--max-residual", [&fit_inputs](const double& x) { fit_inputs.max_residual = x; },
             "Tolerance on the max |residual|: the smallest count meeting it")
          ->type_name("NUMBER");
  auto* paper_coefficients = fit->add_flag(
      "--paper-coefficients", fit_inputs.paper_coefficients,
      "The paper's counts per phase: 317 first burn, 81 plane change, 563 recircularization");
  coefficients->excludes(max_residual);
  paper_coefficients->excludes(coefficients)->excludes(max_residual);
  fit->add_flag("--clamp-coefficients", fit_inputs.clamp_coefficients_to_samples,
                "Fit an arc with fewer samples than the count with the most it supports");
  fit->add_flag("--replay", fit_inputs.replay,
                "Replay the transfer with the fitted angles and print the deviations");
  fit->add_option("--plot", fit_settings.plot_path,
                  "Write an SVG: per arc the history with the fit, and |difference| (log)")
      ->type_name("FILE.svg");
  fit->add_option("--thrust-error-percent", fit_inputs.thrust_error_percent,
                  "Replay with the thrust this much off nominal (within +-20)")
      ->type_name("PERCENT");
  fit->add_option("--isp-error-percent", fit_inputs.isp_error_percent,
                  "Replay with the specific impulse this much off nominal (within +-20)")
      ->type_name("PERCENT");
  fit->add_option("--position-error-km", fit_inputs.position_error_km,
                  "Replay from a start moved this much along the radial (within +-100)")
      ->type_name("KM");
  fit->add_option("--velocity-error-mps", fit_inputs.velocity_error_mps,
                  "Replay from a start velocity this much off along track (within +-100)")
      ->type_name("MPS");
  fit->add_flag("--smallest-uplink", fit_inputs.find_smallest_uplink,
                "Per arc, search for the fewest coefficients whose guided flight lands (issue "
                "12's tolerance; the flights fly the perturbation flags) and print the count, "
                "the samples it replaces, the ratio, the landing and the flights flown");
  fit->add_option("--export", fit_settings.export_path,
                  "Write the guidance set (coefficients, basis, period, span, phase, law, events) "
                  "as JSON")
      ->type_name("FILE.json");
  add_transfer_options(fit, inputs, placement);

  auto* export_command = app.add_subcommand(
      "export",
      "Plan one transfer and write it as a CCSDS OEM or OCM, a GMAT script or CSV (EME2000, "
      "km, km/s, km/s^2)");
  apsis::client::ExportInputs export_inputs;
  auto* export_thrust =
      export_command->add_option("--thrust-to-mass", export_inputs.thrust_to_mass_n_per_kg,
                                 "Initial thrust-to-mass ratio T/m0 in N/kg (or --thrust-n with "
                                 "--mass-kg)");
  std::string export_format;
  export_command
      ->add_option("--format", export_format,
                   "oem (CCSDS OEM), ocm (CCSDS OCM with the thrust acceleration history), gmat "
                   "(GMAT script + ThrustHistoryFile; needs --output) or csv")
      ->check(CLI::IsMember({"oem", "ocm", "gmat", "csv"}))
      ->required();
  std::string export_output;
  export_command
      ->add_option("--output", export_output,
                   "Write to FILE instead of standard output; gmat also writes FILE's stem with "
                   ".thf beside it, the thrust history the script reads")
      ->type_name("FILE");
  export_command->add_option("--object-name", export_inputs.object_name,
                             "OBJECT_NAME (default: APSIS TRANSFER)");
  export_command->add_option("--object-id", export_inputs.object_id,
                             "OBJECT_ID (default: APSIS-0001)");
  std::string maneuver_frame;
  export_command
      ->add_option("--maneuver-frame", maneuver_frame,
                   "ocm only: axes of the maneuver accelerations, eme2000 (inertial, the default) "
                   "or rtn (radial, transverse, normal of the current state: the one to fly a "
                   "many-revolution transfer with)")
      ->check(CLI::IsMember({"eme2000", "rtn"}, CLI::ignore_case));
  add_transfer_options(export_command, inputs, placement);
  add_strategy_options(export_command, inputs, strategy);
  add_epoch_options(export_command, inputs, time_system);
  add_electric_options(export_command, inputs, fidelity);
  export_command->footer("--history-step-s is the sampling between arc boundaries (default 60 s).");

  auto* health = app.add_subcommand(
      "health", "Ask the server's grpc.health.v1 service; exit 0 only when SERVING");
  std::string health_service;
  health->add_option("--service", health_service,
                     "Service to ask about (default: the whole server)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? to_int(ExitCode::kOk) : to_int(ExitCode::kUsage);
  }

  try {
    if (global.timeout_s && !(std::isfinite(*global.timeout_s) && *global.timeout_s > 0.0)) {
      throw apsis::client::UsageError("--timeout must be a positive number of seconds");
    }
    apply_placement(placement, inputs);
    if (!strategy.empty()) inputs.strategy = apsis::client::parse_strategy(strategy);
    if (!fidelity.empty()) inputs.fidelity = apsis::client::parse_fidelity(fidelity);
    if (!time_system.empty()) inputs.time_system = apsis::client::parse_time_system(time_system);
    if (*sweep && inputs.thrust_n) {
      throw apsis::client::UsageError("sweep takes --thrust-levels in N/kg, not --thrust-n");
    }
    for (const auto& [command, thrust] : {std::pair{plan, plan_thrust},
                                          std::pair{export_command, export_thrust}}) {
      if (*command && thrust->count() == 0 && !inputs.thrust_n) {
        throw apsis::client::UsageError(command->get_name() +
                                        " needs --thrust-to-mass, or --thrust-n with --mass-kg");
      }
    }
    const auto format = apsis::client::parse_output_format(global.format);
    const auto target = apsis::client::parse_server(global.server);

    apsis::client::CallOptions call_options;
    if (global.timeout_s) {
      call_options.timeout =
          std::chrono::milliseconds(static_cast<long long>(std::ceil(*global.timeout_s * 1000.0)));
    } else if (*health) {
      call_options.timeout = kDefaultHealthTimeout;
    } else {
      call_options.timeout = kDefaultTimeout;
    }
    apsis::client::Client client(apsis::client::make_channel(target, global.security),
                                 call_options);

    if (*plan) {
      return run_plan(client, apsis::client::make_plan_request(inputs, thrust_to_mass_n_per_kg),
                      format, plan_plot, global.server);
    }
    if (*sweep) {
      sweep_settings.format = format;
      sweep_settings.concurrent_calls = fan_out.value_or(apsis::client::count_backends(target));
      return run_sweep(client, apsis::client::make_sweep_request(inputs, thrust_levels),
                       sweep_settings, global.server);
    }
    if (*trade) {
      return run_trade(
          client, apsis::client::make_trade_request(inputs, trade_thrust_to_mass, trade_limits),
          format, trade_plot, global.server);
    }
    if (*fit) {
      if (!fit_inputs.coefficients && !fit_inputs.max_residual && !fit_inputs.paper_coefficients) {
        throw apsis::client::UsageError(
            "fit: give --coefficients N, --max-residual X or --paper-coefficients");
      }
      fit_inputs.transfer = inputs;
      fit_inputs.phase = apsis::client::parse_fit_phase(fit_settings.phase);
      fit_inputs.basis = apsis::client::parse_fit_basis(fit_settings.basis);
      fit_inputs.include_samples = !fit_settings.plot_path.empty();
      fit_inputs.include_guidance_set = !fit_settings.export_path.empty();
      apsis::client::check_perturbation_flags(fit_inputs);
      return run_fit(client, apsis::client::make_fit_request(fit_inputs), format, fit_settings,
                     global.server);
    }
    if (*export_command) {
      export_inputs.transfer = inputs;
      if (!time_system.empty()) {
        export_inputs.transfer.time_system = apsis::client::parse_time_system(time_system);
      }
      export_inputs.format = apsis::client::parse_export_format(export_format);
      if (!maneuver_frame.empty()) {
        export_inputs.maneuver_frame = apsis::client::parse_maneuver_frame(maneuver_frame);
      }
      if (export_inputs.format == v1::EXPORT_FORMAT_GMAT) {
        // The script and its thrust history are two files the script links by name.
        if (export_output.empty()) {
          throw apsis::client::UsageError(
              "export --format gmat writes a script and its thrust history file: give "
              "--output FILE.script");
        }
        export_inputs.thrust_history_file_name =
            thrust_history_path(export_output).filename().string();
      }
      return run_export(client, apsis::client::make_export_request(export_inputs), export_output,
                        global.server);
    }
    return run_health(client, health_service, format, global.server);
  } catch (const apsis::client::UsageError& e) {
    std::cerr << "apsis: " << e.what() << "\n";
    return to_int(ExitCode::kUsage);
  } catch (const std::exception& e) {
    std::cerr << "apsis: " << e.what() << "\n";
    return to_int(ExitCode::kOther);
  }
}
