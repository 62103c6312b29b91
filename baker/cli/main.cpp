// lucent: the command-line front end. Each subcommand lives in cmd_<name>.cpp.
#include "args.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/version.hpp"

#include <cstdio>
#include <cstring>
#include <new>

namespace {

using lucent::cli::Command;

const Command* const commands[] = {&lucent::cli::check_command,    &lucent::cli::cells_command,
                                   &lucent::cli::bake_command,     &lucent::cli::validate_command,
                                   &lucent::cli::inspect_command,  &lucent::cli::export_command,
                                   &lucent::cli::render_command,   &lucent::cli::study_command,
                                   &lucent::cli::sample_command};

void print_main_help() {
    std::printf("usage: lucent <command> [options]\n\n"
                "lucent bakes cavity-aware thickness tables for real-time translucency.\n\ncommands:\n");
    for (const Command* c : commands) std::printf("  %-10s %s\n", c->name.c_str(), c->summary.c_str());
    std::printf("\nRun 'lucent <command> --help' for a command's options.\n"
                "Exit codes: 0 ok, 1 usage, 2 I/O, 3 invalid input, 4 runtime error, 5 unsupported.\n");
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        print_main_help();
        return int(lucent::Status::usage);
    }
    const std::string name = argv[1];
    if (name == "--help" || name == "-h" || name == "help") {
        if (name == "help" && argc > 2) {
            for (const Command* c : commands)
                if (c->name == argv[2]) { std::fputs(lucent::cli::command_help(*c).c_str(), stdout); return 0; }
        }
        print_main_help();
        return 0;
    }
    if (name == "--version" || name == "version") {
        std::printf("lucent %s\n", LUCENT_VERSION_STRING);
        return 0;
    }
    const Command* cmd = nullptr;
    for (const Command* c : commands)
        if (c->name == name) cmd = c;
    if (!cmd) {
        std::fprintf(stderr, "lucent: error: unknown command '%s'\nSee 'lucent --help'.\n", name.c_str());
        return int(lucent::Status::usage);
    }
    try {
        const lucent::cli::Args args = lucent::cli::parse_args(*cmd, argc, argv, 2);
        if (args.has("help")) {
            std::fputs(lucent::cli::command_help(*cmd).c_str(), stdout);
            return 0;
        }
        return cmd->run(args);
    } catch (const lucent::Error& e) {
        std::fprintf(stderr, "lucent: error: %s\n", e.what());
        if (e.status() == lucent::Status::usage) std::fprintf(stderr, "See 'lucent %s --help'.\n", cmd->name.c_str());
        return int(e.status());
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "lucent: error: out of memory\n");
        return int(lucent::Status::runtime);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "lucent: error: internal error: %s\n", e.what());
        return int(lucent::Status::runtime);
    }
}
