#include "gnss_config.hpp"

#include "toml_reader.hpp"

namespace magcald::bridge {

void parse_gnss(const toml::table& t, const std::string& file, BridgeConfig& cfg, std::vector<ConfigMessage>& errors) {
    TableReader r(t, file, "gnss", static_cast<int>(t.source().begin.line), errors);
    r.require("gpsd", "\"HOST:PORT\" (gpsd's TCP port, usually 2947)");
    GnssConfig g;
    auto e = config_endpoint(r, "gpsd");
    if (auto v = r.number("min_speed_mps", 0.5, 100.0)) g.min_speed_mps = *v;
    r.reject_unknown({"gpsd", "min_speed_mps"});
    if (!e) return;
    g.gpsd = *e;
    cfg.gnss = g;
}

}  // namespace magcald::bridge
