#include "commands.hpp"

namespace magcald {

// The options given before the subcommand (--bus), read by the online subcommands.
GlobalOptions& global_options() {
    static GlobalOptions options;
    return options;
}

}  // namespace magcald
