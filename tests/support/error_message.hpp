#pragma once
// The message a call's roel::Error carries, for tests that check what a refusal names.
#include <string>

#include <roel/core/error.hpp>

namespace roel::testing {

/// The message of the roel::Error `call` throws; if it throws none, a text that says so (so a
/// failed check shows why rather than an empty string).
inline std::string error_message(auto&& call) {
  try {
    call();
  } catch (const roel::Error& error) {
    return error.what();
  }
  return "(no roel::Error thrown)";
}

}  // namespace roel::testing
