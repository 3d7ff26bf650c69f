#pragma once
// bridge.conf's [gnss] table: where gpsd listens and the speed below which its course is no heading.
//   [gnss]
//   gpsd = "127.0.0.1:2947"   # required
//   min_speed_mps = 3         # 0.5 to 100, default 3
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "bridge_config.hpp"

namespace magcald::bridge {

inline constexpr double kDefaultMinSpeed_mps = 3.0;

// Reads [gnss] from `t` (errors naming file, line and gnss.<key> into `errors`); sets cfg.gnss when valid.
void parse_gnss(const toml::table& t, const std::string& file, BridgeConfig& cfg, std::vector<ConfigMessage>& errors);

}  // namespace magcald::bridge
