# piconet::view: the live view, a web page served on loopback and fed over a
# WebSocket (Boost.Beast) with the run's states. Leader UI, above net/: it uses
# net/ for its errors and the common/ scenario for its scene, and nothing below
# it knows it exists.
piconet_add_layer(view DEPS piconet::net piconet::common Boost::headers Threads::Threads
                            spdlog::spdlog nlohmann_json::nlohmann_json)
piconet_compile_lightly(live_view.cpp)
