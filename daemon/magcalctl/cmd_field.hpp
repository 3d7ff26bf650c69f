#pragma once
// `magcalctl field`: the geomagnetic model's field at a place and date (offline, lib/geo).
//
//   magcalctl field --lat L --lon L [--alt M] [--date YYYY-MM-DD|decimal year] [--model NAME]
//                   [--model-dir DIR] [--json]
//
// --alt: metres above the WGS-84 ellipsoid (default 0); --date: default today (UTC);
// --model: wmm2025 (default) or igrf14; --model-dir: explicit model directory (else the search of
// lib/geo/model_locator.hpp). --json prints one object with the keys
//   total_nT, horizontal_nT, north_nT, east_nT, down_nT (down positive), declination_deg (east positive),
//   inclination_deg (down positive), model, valid (bool), warning (string, present when not valid),
// plus model_dir (where the model was found), decimal_year, lat_deg, lon_deg, alt_m.
// Exit codes: 0 when the field was computed (also when valid is false: the warning says why, on stderr
// for the human form); 1 for bad arguments or a missing/unreadable model (one line on stderr).
#include <CLI/CLI.hpp>

#include <string>

#include "geo/field_request.hpp"

namespace magcald {

// Adds the `field` subcommand to app; it runs from the subcommand's callback.
void register_field_command(CLI::App& app);

// What the subcommand prints (exposed for tests).
std::string field_to_json(const magcal::geo::FieldRequest& request, const magcal::geo::GeomagneticField& field);
std::string field_to_text(const magcal::geo::FieldRequest& request, const magcal::geo::GeomagneticField& field);
// Today's date (UTC) as YYYY-MM-DD, the default of --date.
std::string today_utc();

}  // namespace magcald

// Also callable unqualified from the global namespace (main.cpp).
using magcald::register_field_command;
