// lucent baker: the one error type of the baker library.
//
// Every failure the baker can report carries a Status, and the Status is the
// CLI's exit code (README, "Exit codes"). Library functions throw lucent::Error;
// the CLI catches it at the top, prints "lucent: error: <message>" and exits
// with the status. Nothing else is thrown on purpose: std::bad_alloc escaping a
// stage is mapped to Status::runtime by the CLI.
#pragma once

#include <stdexcept>
#include <string>

namespace lucent {

enum class Status : int {
    ok = 0,
    usage = 1,          // bad command line
    io = 2,             // a file could not be read or written
    invalid_input = 3,  // the input was read but is malformed or not bakeable
    runtime = 4,        // an internal failure (out of memory, library error)
    unsupported = 5,    // valid input using something lucent does not implement
};

// The stable lower-case name of a status ("invalid_input"), for --json output.
const char* status_name(Status status);

class Error : public std::runtime_error {
public:
    Error(Status status, const std::string& message)
        : std::runtime_error(message), status_(status) {}
    Status status() const { return status_; }

private:
    Status status_;
};

}  // namespace lucent
