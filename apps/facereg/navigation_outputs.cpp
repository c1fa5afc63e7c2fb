#include "navigation_outputs.hpp"

#include "facereg/core/error.hpp"
#include "facereg/navigation/igtl_sender.hpp"
#include "facereg/navigation/slicer_files.hpp"

namespace facereg::cli {

namespace {

// A CLI11 check from a library check that throws InputError: bad usage fails before registering.
CLI::Validator from_library(void (*check)(const std::string&), const std::string& description) {
  return CLI::Validator(
      [check](std::string& value) {
        try {
          check(value);
          return std::string();
        } catch (const InputError& e) {
          return std::string(e.what());
        }
      },
      description);
}

}  // namespace

void add_navigation_options(CLI::App& cmd, NavigationArgs& args) {
  cmd.add_option("--igtl", args.igtl, "Send the result over OpenIGTLink to this receiver (e.g. Slicer's OpenIGTLinkIF server)")
      ->check(from_library([](const std::string& s) { parse_igtl_endpoint(s); }, "HOST:PORT"));
  cmd.add_option("--igtl-name", args.igtl_name, "OpenIGTLink device name: the Slicer transform node's name")
      ->check(from_library(check_igtl_device_name, "1-20 characters"));
}

void clear_navigation_outputs(const std::string& out) { remove_slicer_files(out); }

void write_navigation_outputs(const Registration& r, const std::string& out) { write_slicer_files(r.ct_to_camera, r.face_points, out); }

void send_result(IgtlSender& sender, const std::string& device, bool ok, const Rigid& ct_to_camera, const std::string& why) {
  if (ok)
    sender.send_transform(device, lps_to_ras(ct_to_camera.matrix()));
  else
    sender.send_status(device, "RegistrationRefused", why);
}

void send_to_navigation(const NavigationArgs& args, const Registration& r, const std::string& written) {
  if (args.igtl.empty()) return;
  const IgtlEndpoint to = parse_igtl_endpoint(args.igtl);
  try {
    IgtlSender sender(to);
    send_result(sender, args.igtl_name, r.ok, r.ct_to_camera, r.stage + ": " + r.reason);
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + "; " + written);
  }
}

}  // namespace facereg::cli
