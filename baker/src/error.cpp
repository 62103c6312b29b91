#include "lucent/baker/error.hpp"

namespace lucent {

const char* status_name(Status status) {
    switch (status) {
    case Status::ok: return "ok";
    case Status::usage: return "usage";
    case Status::io: return "io";
    case Status::invalid_input: return "invalid_input";
    case Status::runtime: return "runtime";
    case Status::unsupported: return "unsupported";
    }
    return "unknown";
}

}  // namespace lucent
