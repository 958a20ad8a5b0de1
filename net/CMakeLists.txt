# piconet::net: transports (TCP, BlueZ RFCOMM) behind one session type, the hub.
#
# BlueZ is used through its headers only (libbluetooth-dev): sockaddr_rc,
# bdaddr_t and hci_dev_info. Addresses are parsed and printed in net/ (the
# errors must name the wrong part) and an adapter hciN is resolved with one
# HCIGETDEVINFO ioctl, so libbluetooth itself is not linked and static
# binaries need nothing more.
include(CheckIncludeFiles)
check_include_files("sys/socket.h;bluetooth/bluetooth.h;bluetooth/rfcomm.h;bluetooth/hci.h"
                    PICONET_HAVE_BLUEZ_HEADERS LANGUAGE CXX)
if(NOT PICONET_HAVE_BLUEZ_HEADERS)
  message(FATAL_ERROR "net/ needs BlueZ's headers (<bluetooth/rfcomm.h>): install libbluetooth-dev")
endif()


# Frame authentication (net/auth.hpp) uses libcrypto's HMAC-SHA256, its
# constant-time compare and its random generator: a well-kept library that
# Debian packages (libssl-dev), rather than cryptography written here.
find_package(OpenSSL REQUIRED)

piconet_add_layer(net DEPS piconet::acl Boost::headers Threads::Threads spdlog::spdlog
                  PRIVATE_DEPS OpenSSL::Crypto)
