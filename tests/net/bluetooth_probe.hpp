// Whether this kernel has Bluetooth sockets: the tests of the RFCOMM backend's
// clear error run where it has none, and skip (saying so) where it has them.
#pragma once

#include <sys/socket.h>
#include <unistd.h>

#include <bluetooth/bluetooth.h>
#include <bluetooth/rfcomm.h>

namespace piconet::net::test {

inline bool kernel_has_bluetooth() {
  const int fd = ::socket(AF_BLUETOOTH, SOCK_STREAM, BTPROTO_RFCOMM);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

}  // namespace piconet::net::test
