# piconet::net: transports (TCP, BlueZ RFCOMM) behind one session type, the hub.
piconet_add_layer(net DEPS piconet::acl Boost::headers Threads::Threads spdlog::spdlog)
