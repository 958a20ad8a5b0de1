# piconet::common: the math, no I/O. Eigen and nlohmann-json; {fmt} (privately)
# for the digits of the traces' numbers (common/shortest_double.hpp).
piconet_add_layer(common DEPS Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE_DEPS fmt::fmt)
