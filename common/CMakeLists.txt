# piconet::common: the math, no I/O. Eigen and nlohmann-json only.
piconet_add_layer(common DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
