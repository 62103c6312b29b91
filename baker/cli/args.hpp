// The CLI's small argument parser: subcommands, long and short options,
// per-command --help. Parse errors are Error(Status::usage).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace lucent::cli {

struct Option {
    std::string name;        // long name without dashes ("json")
    char short_name = 0;     // 'o', or 0
    std::string value_name;  // empty: a flag; else the option takes a value
    std::string help;
    bool repeatable = false;
};

struct Args {
    std::vector<std::string> positional;
    std::map<std::string, std::vector<std::string>> values;  // flags map to {""}

    bool has(const std::string& name) const { return values.count(name) != 0; }
    std::string get(const std::string& name, const std::string& fallback = "") const;
    const std::vector<std::string>& all(const std::string& name) const;
};

struct Command {
    std::string name;
    std::string summary;    // one line, for `lucent --help`
    std::string synopsis;   // "IN [--json]"
    std::string description;
    std::vector<Option> options;
    size_t min_positional = 0;
    size_t max_positional = 0;
    int (*run)(const Args& args) = nullptr;
};

// Parses argv after the subcommand. "--help"/"-h" anywhere sets "help".
Args parse_args(const Command& cmd, int argc, char** argv, int first);

// The value of option `name` as an integer in [lo, hi], or Error(Status::usage).
uint32_t parse_uint(const std::string& name, const std::string& value, uint32_t lo, uint32_t hi);
// A plain decimal number (digits with at most one '.', no sign, exponent or
// spaces) in [lo, hi], else Error(Status::usage) naming --name.
double parse_decimal(const std::string& name, const std::string& value, double lo, double hi);

// The --help text of a command.
std::string command_help(const Command& cmd);

// Commands (one file each).
extern const Command check_command;
extern const Command sample_command;
extern const Command cells_command;
extern const Command bake_command;
extern const Command export_command;
extern const Command validate_command;
extern const Command inspect_command;
extern const Command render_command;
extern const Command study_command;

}  // namespace lucent::cli
