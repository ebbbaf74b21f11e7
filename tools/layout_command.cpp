#include "tools/layout_command.hpp"

#include <iostream>
#include <memory>

#include "tools/layout_report.hpp"

namespace omni::tools {
namespace {

struct LayoutOptions {
  std::vector<double> axis_angles_deg = {31, 149, 225, 315};
  kinematics::WheelLayout layout;
  std::vector<int> failed_motors_from_one;
  bool json = false;
  std::string plot_directory;
};

int run_layout(const LayoutOptions& options) {
  kinematics::WheelLayout layout = options.layout;
  layout.axis_angles_rad.clear();
  for (double degrees : options.axis_angles_deg) layout.axis_angles_rad.push_back(kinematics::deg_to_rad(degrees));
  std::vector<int> failed;
  for (int motor : options.failed_motors_from_one) failed.push_back(motor - 1);  // the paper numbers from 1

  Result<LayoutReport> report = make_layout_report(layout, failed);
  if (!report) {
    std::cerr << "omniteam layout: " << report.error().message << "\n";
    return 1;
  }
  if (options.json) {
    std::cout << layout_report_json(report.value()).dump(2) << "\n";
  } else {
    std::cout << layout_report_text(report.value());
  }
  if (!options.plot_directory.empty()) {
    Result<std::vector<std::string>> written = write_layout_plots(report.value(), options.plot_directory);
    if (!written) {
      std::cerr << "omniteam layout: " << written.error().message << "\n";
      return 1;
    }
    // With --json, stdout holds exactly one JSON object; report the files on stderr.
    std::ostream& out = options.json ? std::cerr : std::cout;
    for (const std::string& path : written.value()) out << "wrote " << path << "\n";
  }
  return 0;
}

}  // namespace

void add_layout_command(omni::cli::App& app, int* exit_code) {
  auto options = std::make_shared<LayoutOptions>();
  omni::cli::App* command = app.add_subcommand(
      "layout", "Analyse a wheel layout: D, D+, C_alpha, C_alpha+, projector, kernel, rank, plots");
  command->add_option("--axis-angles-deg", options->axis_angles_deg,
                      "Motor-axis angles [deg], counter-clockwise from the robot's right (x)")
      ->delimiter(',')
      ->capture_default_str();
  command->add_option("--radius-m", options->layout.contact_radius_m, "Centre-to-wheel-contact distance R [m]")
      ->capture_default_str();
  command->add_option("--wheel-radius-m", options->layout.wheel_radius_m, "Omni-wheel radius [m]")
      ->capture_default_str();
  command->add_option("--mass-kg", options->layout.mass_kg, "Robot mass M [kg]")->capture_default_str();
  command->add_option("--alpha", options->layout.inertia_factor, "Inertia factor alpha in I = alpha M R^2")
      ->capture_default_str();
  command->add_option("--failed", options->failed_motors_from_one,
                      "Failed motors, numbered from 1 as in the paper (e.g. 1,3)")
      ->delimiter(',');
  command->add_flag("--json", options->json, "Print one JSON object instead of text");
  command->add_option("--plot", options->plot_directory,
                      "Write effective_motors.svg and roller_share.svg polar plots into this directory");
  command->callback([options, exit_code] { *exit_code = run_layout(*options); });
}

}  // namespace omni::tools
