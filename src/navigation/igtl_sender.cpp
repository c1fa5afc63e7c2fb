#include "facereg/navigation/igtl_sender.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <mutex>

#include "facereg/core/error.hpp"
#include "igtlSocket.h"
#include "igtlStatusMessage.h"
#include "igtlTimeStamp.h"
#include "igtlTransformMessage.h"

namespace facereg {
namespace {

// igtl::ClientSocket::ConnectToServer blocks as long as the kernel likes (minutes for a host
// that drops packets); this socket is connected by connect_bounded and then used through
// igtl::Socket's Send with its send timeout.
class AdoptedSocket : public igtl::Socket {
 public:
  using Self = AdoptedSocket;
  using Superclass = igtl::Socket;
  using Pointer = igtl::SmartPointer<Self>;
  igtlTypeMacro(AdoptedSocket, igtl::Socket);
  igtlNewMacro(Self);
  void adopt(int fd) { m_SocketDescriptor = fd; }
};

// A connected TCP socket, or -1 with `error` set; waits at most timeout_ms for the connection.
int connect_bounded(const IgtlEndpoint& to, int timeout_ms, std::string& error) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int gai = getaddrinfo(to.host.c_str(), std::to_string(to.port).c_str(), &hints, &found);
  if (gai != 0) {
    error = gai_strerror(gai);
    return -1;
  }
  int fd = -1;
  error = "no address";
  for (addrinfo* a = found; a && fd < 0; a = a->ai_next) {
    fd = socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      error = std::strerror(errno);
      continue;
    }
    int err = 0;
    if (connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
      err = errno;
      if (err == EINPROGRESS) {
        pollfd p{fd, POLLOUT, 0};
        const int ready = poll(&p, 1, timeout_ms);
        socklen_t len = sizeof(err);
        if (ready == 0)
          err = ETIMEDOUT;
        else if (ready < 0)
          err = errno;
        else
          getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
      }
    }
    if (err != 0) {
      error = std::strerror(err);
      close(fd);
      fd = -1;
    }
  }
  freeaddrinfo(found);
  if (fd >= 0) fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK);  // igtl::Socket expects blocking
  return fd;
}

}  // namespace

void check_igtl_device_name(const std::string& device) {
  if (device.empty() || device.size() > 20)  // the header's fixed 20-byte field
    throw InputError("OpenIGTLink device name '" + device + "': must be 1 to 20 characters");
}

IgtlEndpoint parse_igtl_endpoint(const std::string& host_port) {
  const size_t colon = host_port.rfind(':');
  IgtlEndpoint e;
  if (colon != std::string::npos && colon > 0) {
    e.host = host_port.substr(0, colon);
    const std::string port = host_port.substr(colon + 1);
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (!port.empty() && *end == '\0' && p >= 1 && p <= 65535) e.port = static_cast<int>(p);
  }
  if (e.port == 0) throw InputError("--igtl '" + host_port + "': expected HOST:PORT with a port 1..65535");
  return e;
}

struct IgtlSender::Impl {
  IgtlEndpoint to;
  AdoptedSocket::Pointer socket;

  void send(igtl::MessageBase& message) {
    auto ts = igtl::TimeStamp::New();
    ts->GetTime();
    message.SetTimeStamp(ts);
    message.Pack();
    // Send returns 0 on failure (peer gone, or the send timeout passed).
    if (socket->Send(message.GetPackPointer(), message.GetPackSize()) == 0)
      throw InputError(to.text() + ": OpenIGTLink connection lost while sending " + message.GetDeviceType());
  }
};

IgtlSender::IgtlSender(const IgtlEndpoint& to, int timeout_ms) : impl_(std::make_unique<Impl>()) {
  // A peer that closes mid-send would otherwise end the process with SIGPIPE instead of an error.
  static std::once_flag ignore_sigpipe;
  std::call_once(ignore_sigpipe, [] { std::signal(SIGPIPE, SIG_IGN); });
  impl_->to = to;
  std::string error;
  const int fd = connect_bounded(to, timeout_ms, error);
  if (fd < 0) throw InputError(to.text() + ": cannot connect to an OpenIGTLink receiver (" + error + ")");
  impl_->socket = AdoptedSocket::New();
  impl_->socket->adopt(fd);
  impl_->socket->SetSendTimeout(timeout_ms);
}

IgtlSender::~IgtlSender() {
  if (impl_ && impl_->socket) impl_->socket->CloseSocket();
}

void IgtlSender::send_transform(const std::string& device, const Mat4& matrix) {
  check_igtl_device_name(device);
  auto message = igtl::TransformMessage::New();
  message->SetDeviceName(device.c_str());
  igtl::Matrix4x4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[r][c] = static_cast<float>(matrix(r, c));
  message->SetMatrix(m);
  impl_->send(*message);
}

void IgtlSender::send_status(const std::string& device, const std::string& error_name, const std::string& reason) {
  check_igtl_device_name(device);
  auto message = igtl::StatusMessage::New();
  message->SetDeviceName(device.c_str());
  message->SetCode(igtl::StatusMessage::STATUS_UNKNOWN_ERROR);
  message->SetSubCode(0);
  message->SetErrorName(error_name.substr(0, 20).c_str());
  message->SetStatusString(reason.c_str());
  impl_->send(*message);
}

}  // namespace facereg
