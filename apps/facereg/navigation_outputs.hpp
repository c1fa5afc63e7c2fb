// register's hand-over to navigation (issue 10): the Slicer files beside registration.json
// and the optional OpenIGTLink send. Kept out of cmd_register.cpp so that file stays about
// registering.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "facereg/navigation/igtl_sender.hpp"
#include "facereg/pipeline/register.hpp"

namespace facereg::cli {

struct NavigationArgs {
  std::string igtl;                            // HOST:PORT, empty = no send
  std::string igtl_name = "CtVolumeToCamera";  // the Slicer node the transform lands in
};

// --igtl HOST:PORT, --igtl-name NAME.
void add_navigation_options(CLI::App& cmd, NavigationArgs& args);

// Before anything can fail: no earlier run's transform may stay in `out`.
void clear_navigation_outputs(const std::string& out);

// After an accepted registration: camera_model_to_ct.tfm, ct_volume_to_camera.tfm, camera_face.vtk.
void write_navigation_outputs(const Registration& r, const std::string& out);

// One result on an open connection (register once, track per frame): a TRANSFORM named
// `device` carrying the RAS form of ct_to_camera when `ok`, else a STATUS "RegistrationRefused"
// with `why` and no transform. Throws InputError when the connection is lost.
void send_result(IgtlSender& sender, const std::string& device, bool ok, const Rigid& ct_to_camera, const std::string& why);

// With --igtl: a TRANSFORM (the RAS form of ct_to_camera) when r.ok, else a STATUS with the
// reason and no transform. A connection refused or lost throws InputError (exit 2) naming the
// receiver; `written` (what is already on disk) is added to that line.
void send_to_navigation(const NavigationArgs& args, const Registration& r, const std::string& written);

}  // namespace facereg::cli
