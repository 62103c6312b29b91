#include "args.hpp"

#include "lucent/baker/error.hpp"

#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace lucent::cli {

std::string Args::get(const std::string& name, const std::string& fallback) const {
    auto it = values.find(name);
    return it == values.end() || it->second.empty() ? fallback : it->second.back();
}

const std::vector<std::string>& Args::all(const std::string& name) const {
    static const std::vector<std::string> none;
    auto it = values.find(name);
    return it == values.end() ? none : it->second;
}

Args parse_args(const Command& cmd, int argc, char** argv, int first) {
    Args args;
    bool only_positional = false;
    for (int i = first; i < argc; ++i) {
        const std::string a = argv[i];
        if (only_positional || a.size() < 2 || a[0] != '-') {
            args.positional.push_back(a);
            continue;
        }
        if (a == "--") { only_positional = true; continue; }
        if (a == "--help" || a == "-h") { args.values["help"] = {""}; continue; }
        const Option* opt = nullptr;
        std::string value;
        bool has_inline = false;
        if (a.rfind("--", 0) == 0) {
            std::string name = a.substr(2);
            const size_t eq = name.find('=');
            if (eq != std::string::npos) { value = name.substr(eq + 1); name = name.substr(0, eq); has_inline = true; }
            for (const Option& o : cmd.options) if (o.name == name) opt = &o;
        } else if (a.size() == 2) {
            for (const Option& o : cmd.options) if (o.short_name == a[1]) opt = &o;
        }
        if (!opt) throw Error(Status::usage, "unknown option '" + a + "' for 'lucent " + cmd.name + "'");
        if (opt->value_name.empty()) {
            if (has_inline) throw Error(Status::usage, "option '--" + opt->name + "' takes no value");
            args.values[opt->name] = {""};
            continue;
        }
        if (!has_inline) {
            if (i + 1 >= argc) throw Error(Status::usage, "option '" + a + "' needs a value (" + opt->value_name + ")");
            value = argv[++i];
        }
        auto& slot = args.values[opt->name];
        if (!opt->repeatable) slot.clear();
        slot.push_back(value);
    }
    if (args.has("help")) return args;
    if (args.positional.size() < cmd.min_positional)
        throw Error(Status::usage, "'lucent " + cmd.name + "' needs " + cmd.synopsis.substr(0, cmd.synopsis.find(' ')));
    if (args.positional.size() > cmd.max_positional)
        throw Error(Status::usage, "unexpected argument '" + args.positional[cmd.max_positional] + "'");
    return args;
}

uint32_t parse_uint(const std::string& name, const std::string& value, uint32_t lo, uint32_t hi) {
    uint64_t v = 0;
    bool ok = !value.empty() && value.size() <= 10;
    for (char c : value) {
        ok = ok && c >= '0' && c <= '9';
        if (ok) v = v * 10 + uint64_t(c - '0');
    }
    if (!ok || v < lo || v > hi)
        throw Error(Status::usage, "--" + name + " must be an integer in [" + std::to_string(lo) + ", " +
                                       std::to_string(hi) + "], not '" + value + "'");
    return uint32_t(v);
}

namespace {
std::string shortest(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return text;
}
}  // namespace

double parse_decimal(const std::string& name, const std::string& value, double lo, double hi) {
    bool ok = !value.empty() && value.size() <= 32 && value != ".";
    size_t dots = 0;
    for (char c : value) {
        dots += c == '.';
        ok = ok && ((c >= '0' && c <= '9') || c == '.') && dots <= 1;
    }
    const double v = ok ? std::strtod(value.c_str(), nullptr) : 0.0;
    if (!ok || !(v >= lo) || !(v <= hi))
        throw Error(Status::usage, "--" + name + " must be a decimal number in [" + shortest(lo) + ", " + shortest(hi) +
                                       "], not '" + value + "'");
    return v;
}

std::string command_help(const Command& cmd) {
    std::ostringstream out;
    out << "usage: lucent " << cmd.name << " " << cmd.synopsis << "\n\n" << cmd.description << "\n";
    if (!cmd.options.empty()) out << "\noptions:\n";
    for (const Option& o : cmd.options) {
        std::string left = "  ";
        left += o.short_name ? std::string("-") + o.short_name + ", " : "    ";
        left += "--" + o.name;
        if (!o.value_name.empty()) left += " " + o.value_name;
        if (left.size() < 30) left.resize(30, ' '); else left += "\n" + std::string(30, ' ');
        out << left << o.help << "\n";
    }
    out << "  -h, --help                  show this help\n";
    return out.str();
}

}  // namespace lucent::cli
