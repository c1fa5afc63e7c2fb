/// Sends registration results over OpenIGTLink (protocol 2, Debian's libopenigtlink 1.11) to a
/// navigation system such as 3D Slicer's OpenIGTLinkIF listening as a server. One connection,
/// reusable per frame (tracking). Every network step is bounded in time. @file
#pragma once

#include <memory>
#include <string>

#include "facereg/core/types.hpp"

namespace facereg {

struct IgtlEndpoint {
  std::string host;
  int port = 0;
  std::string text() const { return host + ":" + std::to_string(port); }
};

/// "HOST:PORT" (port 1..65535). Throws InputError naming the text.
IgtlEndpoint parse_igtl_endpoint(const std::string& host_port);
/// A device name (the Slicer node's name) is 1 to 20 characters. Throws InputError otherwise.
void check_igtl_device_name(const std::string& device);

class IgtlSender {
 public:
  /// Connects, waiting at most timeout_ms. Throws InputError ("HOST:PORT: cannot connect (...)").
  explicit IgtlSender(const IgtlEndpoint& to, int timeout_ms = 3000);
  ~IgtlSender();
  IgtlSender(const IgtlSender&) = delete;
  IgtlSender& operator=(const IgtlSender&) = delete;

  /// A TRANSFORM message named `device` carrying `matrix` as it is (the caller picks the frame:
  /// Slicer takes it as RAS, see lps_to_ras), stamped with the current time. The protocol holds
  /// float32. Throws InputError when the connection is lost.
  void send_transform(const std::string& device, const Mat4& matrix);
  /// A STATUS message named `device`: code STATUS_UNKNOWN_ERROR, error name `error_name`
  /// (its first 20 characters), status string `reason`. Throws InputError when lost.
  void send_status(const std::string& device, const std::string& error_name, const std::string& reason);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facereg
